"""Parameter uncertainty of the gain fits (thesis eq 4-24..4-26, 4-43, Appendix D).

* :func:`covariance_jacobian` -- the Gauss-Newton covariance
  ``P = lambda_hat (J^T J)^{-1}`` with ``lambda_hat = e^T e / N`` (eq 4-24,
  D-20, with the factor 1/N and the transpose restored, see Notes);
* :func:`hessian` and :func:`covariance_hessian` -- the same from the Hessian of
  ``V = 1/2 sum e^2`` (eq D-18);
* :func:`compare_covariances` -- both forms of one fit side by side (Appendix D);
* :func:`normalised_covariance` -- eq 4-43, ``P_ij / (theta_i theta_j)``;
* :func:`block_bootstrap` -- a realistic uncertainty: the measured steer angle is
  rebuilt as FIR response plus a circular block bootstrap of the remnant, the
  FIR model is re-estimated and the gains refitted, so the noise the thesis
  removed at the FIR stage is put back;

The tables of chapter 4 and Appendix D built from these are in
:mod:`bikeid_core.report.parametric_fitting` and :mod:`bikeid_core.report.covariance`.

Notes
-----
As printed, eq 4-24 and D-4 read ``lambda [1/N sum psi psi^T]^{-1}``. That is
Ljung's *asymptotic* covariance of ``sqrt(N) (theta_hat - theta_0)``; the
covariance of ``theta_hat`` itself is ``1/N`` of it, ``lambda (sum psi
psi^T)^{-1} = lambda (J^T J)^{-1}``, which is also what RiderID's
``parametricmod.m`` computes. Eq D-20 prints ``jacobian . jacobian^T`` (an
N x N matrix) for ``J^T J``.

References
----------
de Lange (2011), thesis eq 4-24..4-26, 4-43, Appendix D; Ljung (1987) eq 9.17.
"""
from __future__ import annotations

import numpy as np

from bikeid_core import validate
from bikeid_core.ident import fir
from bikeid_core.ident.output_error import fit_gains, jacobian, residual
from bikeid_core.ident.problem import GAIN_INDEX, FitProblem, FitResult
from bikeid_core.ident.threads import single_thread_blas
from bikeid_core.models.rider import FOUR_GAINS  # noqa: F401 (FOUR_GAINS: examples)

__all__ = [
    "noise_variance",
    "covariance_jacobian",
    "covariance_printed",
    "hessian",
    "covariance_hessian",
    "compare_covariances",
    "normalised_covariance",
    "standard_errors",
    "correlation",
    "circular_block_bootstrap",
    "block_bootstrap",
]


def noise_variance(e) -> float:
    """``lambda_hat = (1/N) sum e^2`` (eq 4-25, D-5); e in rad gives rad^2.

    Parameters
    ----------
    e : array_like
        Residuals (rad), any shape (flattened).

    Examples
    --------
    >>> noise_variance([1.0, -1.0, 2.0])
    2.0
    """
    e = np.asarray(e, dtype=float).reshape(-1)
    return float(e @ e) / e.size


def covariance_jacobian(e, J) -> np.ndarray:
    """Gauss-Newton parameter covariance ``lambda_hat (J^T J)^{-1}`` (eq 4-24, D-20).

    Parameters
    ----------
    e : array_like, shape (N,)
        Residual at the optimum (rad).
    J : array_like, shape (N, p)
        Jacobian ``d e / d theta`` at the optimum (``-psi``, eq 4-26, D-19).

    Returns
    -------
    ndarray, shape (p, p)
        Covariance in squared gain units.

    Raises
    ------
    ValueError
        If shapes disagree or ``J^T J`` is singular.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> J = rng.standard_normal((1000, 2)); e = 0.1 * rng.standard_normal(1000)
    >>> P = covariance_jacobian(e, J)
    >>> bool(np.allclose(np.sqrt(np.diag(P)), 0.1 / np.sqrt(1000), rtol=0.1))
    True
    """
    e = np.asarray(e, dtype=float).reshape(-1)
    J = np.asarray(J, dtype=float)
    if J.ndim != 2 or J.shape[0] != e.size:
        raise ValueError(f"J must have shape (N, p) with N = len(e) = {e.size}, got {J.shape}")
    JTJ = J.T @ J
    if np.linalg.cond(JTJ) > 1e15:
        raise ValueError("J^T J is singular: the parameters are not identifiable from this residual")
    return noise_variance(e) * np.linalg.inv(JTJ)


def covariance_printed(e, J) -> np.ndarray:
    """Eq 4-24 / D-4 exactly as printed: ``lambda_hat [(1/N) J^T J]^{-1}`` (N times too large).

    Parameters
    ----------
    e : array_like, shape (N,)
        Residuals (rad).
    J : array_like, shape (N, n)
        Jacobian of the residuals with respect to the n free gains.

    Examples
    --------
    >>> J = np.eye(4)[:, :2]; e = np.ones(4)
    >>> float(covariance_printed(e, J)[0, 0] / covariance_jacobian(e, J)[0, 0])
    4.0
    """
    e = np.asarray(e, dtype=float).reshape(-1)
    return e.size * covariance_jacobian(e, J)


def hessian(problem: FitProblem, result: FitResult, rel_step: float = 1e-4) -> np.ndarray:
    """Hessian ``d^2 V / d theta^2`` of ``V = 1/2 sum e^2`` (eq D-2, D-8) at a fit.

    Central differences of the exact gradient ``J^T e``, so the second-order
    term ``sum e_t d^2 e_t / d theta^2`` that Gauss-Newton neglects is included.

    Parameters
    ----------
    problem : FitProblem
        The criterion the fit minimised.
    result : FitResult
        A plain gain fit (not a basis fit).
    rel_step : float, optional
        Relative step (of ``max(|theta_i|, 1e-3)``).

    Returns
    -------
    ndarray, shape (p, p)
        Symmetrised Hessian (rad^2 per squared gain unit).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> from bikeid_core.ident.output_error import fit_gains, simulate_steer
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(300); w[10:30] = 50.0
    >>> p0 = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(300), 200.0)
    >>> g = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> p = p0.with_(target=simulate_steer(p0, g))
    >>> r = fit_gains(p, g * 1.05, free=FOUR_GAINS)
    >>> H = hessian(p, r)
    >>> bool(np.allclose(H, r.jacobian.T @ r.jacobian, rtol=1e-3))   # zero residual: H = J^T J
    True
    """
    if result.basis is not None:
        raise ValueError("hessian() needs a plain gain fit (result.basis is None)")
    free = result.free
    theta = result.theta
    H = np.empty((theta.size, theta.size))
    with single_thread_blas():
        for j in range(theta.size):
            h = rel_step * max(abs(theta[j]), 1e-3)
            grads = []
            for sgn in (1.0, -1.0):
                g = result.gains.copy()
                g[GAIN_INDEX[free[j]]] += sgn * h
                e = residual(problem, g)
                grads.append(jacobian(problem, g, free).T @ e)
            H[:, j] = (grads[0] - grads[1]) / (2 * h)
    return 0.5 * (H + H.T)


def covariance_hessian(e, H) -> np.ndarray:
    """Parameter covariance from the Hessian, ``lambda_hat H^{-1}`` (eq D-18, corrected as D-20).

    Parameters
    ----------
    e : array_like, shape (N,)
        Residual at the optimum (rad).
    H : array_like, shape (p, p)
        Hessian of ``V = 1/2 sum e^2`` (see :func:`hessian`).

    Returns
    -------
    ndarray, shape (p, p)

    Examples
    --------
    >>> covariance_hessian(np.ones(4), 2 * np.eye(2))
    array([[0.5, 0. ],
           [0. , 0.5]])
    """
    return noise_variance(e) * np.linalg.inv(np.asarray(H, dtype=float))


def normalised_covariance(P, theta) -> np.ndarray:
    """Eq 4-43: covariance of ``theta_i / theta_hat_i``, ``P_ij / (theta_i theta_j)``.

    Parameters
    ----------
    P : array_like, shape (p, p)
        Covariance (squared gain units).
    theta : array_like, shape (p,)
        Optimum (non-zero gains).

    Returns
    -------
    ndarray, shape (p, p)
        Dimensionless.

    Examples
    --------
    >>> normalised_covariance(np.array([[4.0, 1.0], [1.0, 1.0]]), [2.0, -1.0])
    array([[ 1. , -0.5],
           [-0.5,  1. ]])
    """
    theta = np.asarray(theta, dtype=float).reshape(-1)
    if np.any(theta == 0):
        raise ValueError("normalised_covariance needs non-zero gains (eq 4-43 divides by them)")
    return np.asarray(P, dtype=float) / np.outer(theta, theta)


def standard_errors(P) -> np.ndarray:
    """Standard errors ``sqrt(diag P)`` (the thesis's "sem").

    Parameters
    ----------
    P : array_like, shape (n, n)
        Covariance matrix of the gains (units of the gains squared).

    Examples
    --------
    >>> standard_errors(np.diag([4.0, 9.0]))
    array([2., 3.])
    """
    return np.sqrt(np.diag(np.asarray(P, dtype=float)))


def correlation(P) -> np.ndarray:
    """Correlation matrix ``P_ij / sqrt(P_ii P_jj)``.

    Parameters
    ----------
    P : array_like, shape (n, n)
        Covariance matrix of the gains, positive diagonal.

    Examples
    --------
    >>> correlation(np.array([[4.0, 2.0], [2.0, 4.0]]))
    array([[1. , 0.5],
           [0.5, 1. ]])
    """
    s = standard_errors(P)
    return np.asarray(P, dtype=float) / np.outer(s, s)


def compare_covariances(problem: FitProblem, result: FitResult, rel_step: float = 1e-4) -> dict:
    """Jacobian (eq D-20) and Hessian (eq D-18) covariance of one fit, and how far they differ.

    The two agree when the second-order term ``sum_t e_t d^2 e_t / d theta^2`` of the Hessian
    is small against ``J^T J``: when the residual is noise, not model error.

    Parameters
    ----------
    problem : FitProblem
        The criterion the fit minimised.
    result : FitResult
        A plain gain fit (its ``residual``, ``jacobian`` and ``free`` gains).
    rel_step : float, optional
        Relative step of :func:`hessian`.

    Returns
    -------
    dict
        ``P_J`` (:func:`covariance_jacobian`) and ``P_H`` (:func:`covariance_hessian`), shape
        (p, p) in the gains' units squared; ``se_jacobian``, ``se_hessian`` (p,): their standard
        errors; ``relative_residual`` ``||e|| / ||y||``; ``second_order``
        ``||H - J^T J||_2 / ||J^T J||_2``; ``max_correlation_change``: the largest change of a
        correlation between two gains (all three dimensionless).

    References
    ----------
    Thesis eq D-2, D-18, D-20; Ljung (1987) eq 9.17.

    Examples
    --------
    >>> from bikeid_core.ident.synthetic import KNOWN_TRUTH_GAINS, hann_pulses, synthetic_problem
    >>> p = synthetic_problem(noise="white", noise_level=0.05, noise_seed=1, w=hann_pulses(600, starts=(10,)))
    >>> r = fit_gains(p, KNOWN_TRUTH_GAINS, FOUR_GAINS)
    >>> c = compare_covariances(p, r)
    >>> c["se_jacobian"].shape, bool(c["second_order"] < 0.1)
    ((4,), True)
    """
    J, e = result.jacobian, result.residual
    H = hessian(problem, result, rel_step)
    JTJ = J.T @ J
    P_J, P_H = covariance_jacobian(e, J), covariance_hessian(e, H)
    return {"P_J": P_J, "P_H": P_H, "se_jacobian": standard_errors(P_J), "se_hessian": standard_errors(P_H),
            "relative_residual": float(np.sqrt(e @ e / (problem.target @ problem.target))),
            "second_order": float(np.linalg.norm(H - JTJ, 2) / np.linalg.norm(JTJ, 2)),
            "max_correlation_change": float(np.abs(correlation(P_J) - correlation(P_H)).max())}


def circular_block_bootstrap(v, n_boot: int, block_length: int, seed: int) -> np.ndarray:
    """Circular block bootstrap resamples of a series (Politis & Romano 1992).

    Blocks of ``block_length`` consecutive samples (wrapping around the end)
    start at uniformly drawn positions and are concatenated to the length of
    ``v``; this keeps the remnant's autocorrelation within a block.

    Parameters
    ----------
    v : array_like, shape (N,)
        Series (e.g. the steer remnant, rad).
    n_boot : int
        Number of resamples.
    block_length : int
        Block length (samples), 1 <= block_length <= N.
    seed : int
        Seed for ``numpy.random.default_rng``.

    Returns
    -------
    ndarray, shape (N, n_boot)

    Examples
    --------
    >>> b = circular_block_bootstrap(np.arange(10.0), 2, 5, seed=0)
    >>> b.shape, bool(np.all(np.diff(b[:5, 0]) % 10 == 1))
    ((10, 2), True)
    """
    v = np.asarray(v, dtype=float).reshape(-1)
    N = v.size
    if not 1 <= block_length <= N:
        raise ValueError(f"block_length must be in [1, {N}], got {block_length}")
    if n_boot < 1:
        raise ValueError(f"n_boot must be >= 1, got {n_boot}")
    rng = np.random.default_rng(seed)
    n_blocks = -(-N // block_length)
    starts = rng.integers(0, N, size=(n_boot, n_blocks))
    offs = np.arange(block_length)
    idx = (starts[:, :, None] + offs[None, None, :]) % N
    return v[idx.reshape(n_boot, -1)[:, :N]].T


def block_bootstrap(problem: FitProblem, fits, remnant, *, n_boot: int = 40,
                    block_length: int = 400, seed: int = 0, fir_kwargs=None) -> dict:
    """Realistic gain uncertainty: remnant block bootstrap through the whole chain.

    For each replicate ``b`` the steer angle is rebuilt as
    ``delta_b = target + v_b`` (FIR response plus a circular block bootstrap
    of the remnant ``v = delta - target``), the FIR model is re-estimated
    from ``(w, delta_b)`` with ``fir.estimate_fir`` (all replicates in one
    call), simulated, and every fit in ``fits`` is refitted from its own
    optimum on the new target with the same free gains.

    Parameters
    ----------
    problem : FitProblem
        The original criterion (its ``w``, ``target`` and ``fs`` are used).
    fits : dict of str -> FitResult
        The fits to bootstrap (plain gain fits), e.g. ``{"full": r8, "selected": r4}``.
    remnant : array_like, shape (N,)
        Steer remnant ``delta - G_hat w`` (rad), eq 4-37.
    n_boot : int, optional
        Number of replicates.
    block_length : int, optional
        Block length (samples); default 400 (2 s, longer than the remnant's
        correlation time and the FIR length scale).
    seed : int, optional
        Seed of the block draws.
    fir_kwargs : dict, optional
        Extra arguments for ``fir.estimate_fir``.

    Returns
    -------
    dict
        ``{name: {"gains": ndarray (n_boot, 8), "std": ndarray (8,),
        "robust_std": ndarray (8,), "vaf_fir": ndarray (n_boot,),
        "n_unstable": int, "n_runaway": int, "n_boot": int}}``; ``std`` is the
        bootstrap standard deviation, ``robust_std`` half the 15.9-84.1
        percentile range (equal to the standard deviation for a normal
        distribution, insensitive to run-away replicates), ``n_runaway`` the
        replicates with a gain beyond 10x its optimum (0 for fixed gains).

    Examples
    --------
    >>> import bikeid_core.ident.uncertainty as u     # doctest: +SKIP
    >>> out = u.block_bootstrap(problem, {"full": r8}, remnant, n_boot=5)  # doctest: +SKIP
    """
    v = validate.finite_array("remnant", remnant, shape=(problem.n_samples,))
    n_boot = validate.integer("n_boot", n_boot, 1)
    block_length = validate.integer("block_length", block_length, 1, problem.n_samples)
    vb = circular_block_bootstrap(v, n_boot, block_length, seed)
    Y = problem.target[:, None] + vb
    model = fir.estimate_fir(problem.w, Y, problem.fs, **(fir_kwargs or {}))
    targets = fir.simulate_fir(model, problem.w)
    out = {}
    with single_thread_blas():
        for name, res in fits.items():
            G = np.zeros((n_boot, 8))
            vafs = np.zeros(n_boot)
            n_bad = 0
            for b in range(n_boot):
                pb = problem.with_(target=targets[:, b], measured=Y[:, b])
                try:
                    # warm start at the optimum; the tolerances are far below the spread
                    rb = fit_gains(pb, res.gains, res.free, max_nfev=30, xtol=1e-7, ftol=1e-9)
                except ValueError:
                    rb = None
                if rb is None or not rb.stable:
                    n_bad += 1
                    G[b] = np.nan
                    vafs[b] = np.nan
                    continue
                G[b] = rb.gains
                vafs[b] = rb.vaf_fir
            ok = np.all(np.isfinite(G), axis=1)
            if ok.sum() > 1:
                std = np.std(G[ok], axis=0, ddof=1)
                q16, q84 = np.percentile(G[ok], [15.87, 84.13], axis=0)
                runaway = np.any(np.abs(G[ok]) > 10.0 * np.abs(res.gains)[None, :] + 1e-12, axis=1)
            else:
                std = q16 = q84 = np.full(8, np.nan)
                runaway = np.zeros(0, dtype=bool)
            out[name] = {"gains": G, "std": std, "robust_std": 0.5 * (q84 - q16), "vaf_fir": vafs,
                         "n_unstable": int(n_bad), "n_runaway": int(runaway.sum()), "n_boot": int(n_boot)}
    return out
