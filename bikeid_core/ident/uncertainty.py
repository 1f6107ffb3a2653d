"""Parameter uncertainty of the gain fits (thesis eq 4-24..4-26, 4-43, Appendix D).

* :func:`covariance_jacobian` -- the Gauss-Newton covariance
  ``P = lambda_hat (J^T J)^{-1}`` with ``lambda_hat = e^T e / N`` (eq 4-24,
  D-20, with the factor 1/N and the transpose restored, see Notes);
* :func:`hessian` and :func:`covariance_hessian` -- the same from the Hessian of
  ``V = 1/2 sum e^2`` (eq D-18);
* :func:`normalised_covariance` -- eq 4-43, ``P_ij / (theta_i theta_j)``;
* :func:`block_bootstrap` -- a realistic uncertainty: the measured steer angle is
  rebuilt as FIR response plus a circular block bootstrap of the remnant, the
  FIR model is re-estimated and the gains refitted, so the noise the thesis
  removed at the FIR stage is put back;
* :func:`covariance_forms`, :func:`printed_covariance_check`,
  :func:`normalised_covariances`, :func:`standard_error_table` and
  :func:`standard_error_summary` -- the tables of chapter 4 and Appendix D.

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

from bikeid_core.ident.fit import FitProblem, FitResult, fit_gains, jacobian, single_thread_blas

__all__ = [
    "noise_variance",
    "covariance_jacobian",
    "covariance_printed",
    "hessian",
    "covariance_hessian",
    "normalised_covariance",
    "standard_errors",
    "correlation",
    "circular_block_bootstrap",
    "block_bootstrap",
    "covariance_forms",
    "printed_covariance_check",
    "normalised_covariances",
    "standard_error_table",
    "standard_error_summary",
]


def noise_variance(e) -> float:
    """``lambda_hat = (1/N) sum e^2`` (eq 4-25, D-5); e in rad gives rad^2.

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
    >>> from bikeid_core.ident import fit
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(300); w[10:30] = 50.0
    >>> p0 = fit.FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(300), 200.0)
    >>> g = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> p = p0.with_(target=fit.simulate_steer(p0, g))
    >>> r = fit.fit_gains(p, g * 1.05, free=("k_phi_p", "k_phi_d", "k_delta_i", "k_delta_d"))
    >>> H = hessian(p, r)
    >>> bool(np.allclose(H, r.jacobian.T @ r.jacobian, rtol=1e-3))   # zero residual: H = J^T J
    True
    """
    if result.basis is not None:
        raise ValueError("hessian() needs a plain gain fit (result.basis is None)")
    from bikeid_core.ident.fit import residual

    free = result.free
    theta = result.theta
    H = np.empty((theta.size, theta.size))
    with single_thread_blas():
        for j in range(theta.size):
            h = rel_step * max(abs(theta[j]), 1e-3)
            grads = []
            for sgn in (1.0, -1.0):
                g = result.gains.copy()
                g[_gain_index(free[j])] += sgn * h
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

    >>> standard_errors(np.diag([4.0, 9.0]))
    array([2., 3.])
    """
    return np.sqrt(np.diag(np.asarray(P, dtype=float)))


def correlation(P) -> np.ndarray:
    """Correlation matrix ``P_ij / sqrt(P_ii P_jj)``.

    >>> correlation(np.array([[4.0, 2.0], [2.0, 4.0]]))
    array([[1. , 0.5],
           [0.5, 1. ]])
    """
    s = standard_errors(P)
    return np.asarray(P, dtype=float) / np.outer(s, s)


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
    from bikeid_core.ident import fir

    v = np.asarray(remnant, dtype=float).reshape(-1)
    if v.size != problem.n_samples:
        raise ValueError(f"remnant has {v.size} samples, problem has {problem.n_samples}")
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


def covariance_forms(problem: FitProblem, result: FitResult, rel_step: float = 1e-4) -> dict:
    """Jacobian and Hessian covariance of one fit side by side (Appendix D).

    Parameters
    ----------
    problem : FitProblem
        The criterion the fit minimised.
    result : FitResult
        A plain gain fit.
    rel_step : float, optional
        Relative step of :func:`hessian`.

    Returns
    -------
    dict
        ``P_J`` (eq D-20 corrected, :func:`covariance_jacobian`) and ``P_H`` (eq D-18,
        :func:`covariance_hessian`), shape (p, p); ``se`` (pandas.DataFrame, index the free
        gains, columns ``SE Jacobian, eq D-20``, ``SE Hessian, eq D-18``,
        ``difference (%)``); ``summary`` (dict: the relative residual ``‖e‖/‖y‖``, the size
        of the second-order term ``‖H − JᵀJ‖₂ / ‖JᵀJ‖₂`` and the largest change of a
        correlation, ``max |Δ correlation|``).

    References
    ----------
    Thesis eq D-2, D-18, D-20; Ljung (1987) eq 9.17.

    Examples
    --------
    >>> from bikeid_core.ident import fit
    >>> p = fit.synthetic_problem(noise="white", noise_level=0.05, noise_seed=1,
    ...                           w=fit.pulse_train(600, starts=(10,)))
    >>> r = fit.fit_gains(p, fit.KNOWN_TRUTH_GAINS, fit.REDUCED_FREE)
    >>> f = covariance_forms(p, r)
    >>> f["se"].shape, bool(f["summary"]["‖H − JᵀJ‖₂ / ‖JᵀJ‖₂"] < 0.1)
    ((4, 3), True)
    """
    import pandas as pd

    J, e = result.jacobian, result.residual
    H = hessian(problem, result, rel_step)
    JTJ = J.T @ J
    P_J = covariance_jacobian(e, J)
    P_H = covariance_hessian(e, H)
    rows = {}
    for g, sj, sh in zip(result.free, standard_errors(P_J), standard_errors(P_H)):
        rows[g] = {"SE Jacobian, eq D-20": sj, "SE Hessian, eq D-18": sh,
                   "difference (%)": 100 * (sh / sj - 1)}
    summary = {
        "relative residual ‖e‖/‖y‖": float(np.sqrt(e @ e / (problem.target @ problem.target))),
        "‖H − JᵀJ‖₂ / ‖JᵀJ‖₂": float(np.linalg.norm(H - JTJ, 2) / np.linalg.norm(JTJ, 2)),
        "max |Δ correlation|": float(np.abs(correlation(P_J) - correlation(P_H)).max()),
    }
    return {"P_J": P_J, "P_H": P_H, "se": pd.DataFrame(rows).T, "summary": summary}


def printed_covariance_check(e, J) -> "pd.DataFrame":
    """The two printing slips of eq D-4 / 4-24 and eq D-20, computed.

    Parameters
    ----------
    e : array_like, shape (n,)
        Residual at the optimum (rad).
    J : array_like, shape (n, p)
        Jacobian of the residual.

    Returns
    -------
    pandas.DataFrame
        One column ``value``: the ratio of the (1,1) entries of the printed eq D-4
        covariance and the corrected one (= n), n, the rank of ``J Jᵀ`` (eq D-20 as
        printed; n x n of rank p) and p.

    Examples
    --------
    >>> printed_covariance_check(np.ones(4), np.eye(4)[:, :2])["value"].tolist()
    [4.0, 4.0, 2.0, 2.0]
    """
    import pandas as pd

    J = np.asarray(J, dtype=float)
    n, p = J.shape
    P_J = covariance_jacobian(e, J)
    P_printed = covariance_printed(e, J)
    return pd.DataFrame({
        "value": [float(P_printed[0, 0] / P_J[0, 0]), float(n), float(np.linalg.matrix_rank(J)), float(p)],
    }, index=["P(printed eq D-4) / P(eq D-20 with JᵀJ), entry (1,1)", "number of samples n",
              "rank of J Jᵀ (eq D-20 as printed)", "number of parameters p"])


def normalised_covariances(sequence) -> tuple[list, list, list]:
    """Normalised Jacobian covariances (eq 4-43, 4-24) of the stable steps of a sequence.

    Parameters
    ----------
    sequence : list of FitResult
        A reduction sequence.

    Returns
    -------
    matrices : list of ndarray, shape (p_i, p_i)
        Dimensionless normalised covariances.
    names : list of tuple of str
        Free gains of each step.
    titles : list of str
        ``"step i: p gains, VAF x %"`` (for ``plotting.fit.plot_covariances``).

    Examples
    --------
    >>> from bikeid_core.ident import fit
    >>> p = fit.synthetic_problem(w=fit.pulse_train(600, starts=(10,)))
    >>> r = fit.fit_gains(p, fit.KNOWN_TRUTH_GAINS, fit.REDUCED_FREE)
    >>> mats, names, titles = normalised_covariances([r])
    >>> mats[0].shape, titles[0][:15]
    ((4, 4), 'step 0: 4 gains')
    """
    mats, names, titles = [], [], []
    for i, s in enumerate(sequence):
        if not s.stable:
            continue
        P = covariance_jacobian(s.residual, s.jacobian)
        mats.append(normalised_covariance(P, s.theta))
        names.append(s.free)
        titles.append(f"step {i}: {len(s.free)} gains, VAF {s.vaf_fir:.2f} %")
    return mats, names, titles


def standard_error_table(problem: FitProblem, fits: dict, bootstrap: dict) -> "pd.DataFrame":
    """Standard errors of the gains three ways: Jacobian (thesis), Jacobian with the
    remnant's noise level, and the remnant block bootstrap.

    Parameters
    ----------
    problem : FitProblem
        The criterion (its ``measured`` steer angle gives the remnant noise level).
    fits : dict of str -> FitResult
        E.g. ``{"full": r8, "selected": r4}``.
    bootstrap : dict
        Output of :func:`block_bootstrap` with the same keys.

    Returns
    -------
    pandas.DataFrame
        Index (fit, gain); columns ``gain``, ``SE Jacobian (thesis)`` (eq 4-24 / D-20 with
        the factor 1/N restored), ``SE Jacobian, remnant λ`` (the same, scaled to the noise
        variance of ``measured - model``), ``SE bootstrap (std)``, ``SE bootstrap
        (robust)`` and ``robust / thesis``; gain units.

    Examples
    --------
    >>> se = standard_error_table(problem, {"full": full}, chapter["bootstrap"])   # doctest: +SKIP
    """
    import pandas as pd

    from bikeid_core.ident.fit import simulate_steer

    rows = {}
    for label, res in fits.items():
        P = covariance_jacobian(res.residual, res.jacobian)
        lam_meas = noise_variance(problem.measured - simulate_steer(problem, res.gains))
        se_j = dict(zip(res.free, standard_errors(P)))
        se_m = dict(zip(res.free, standard_errors(P) * np.sqrt(lam_meas / noise_variance(res.residual))))
        b = bootstrap[label]
        for n in res.free:
            i = _gain_index(n)
            rows[(label, n)] = {"gain": res.gains[i], "SE Jacobian (thesis)": se_j[n],
                                "SE Jacobian, remnant λ": se_m[n],
                                "SE bootstrap (std)": b["std"][i], "SE bootstrap (robust)": b["robust_std"][i]}
    table = pd.DataFrame(rows).T
    table["robust / thesis"] = table["SE bootstrap (robust)"] / table["SE Jacobian (thesis)"]
    return table


def standard_error_summary(fits: dict, bootstrap: dict, block_length: int = 400) -> dict:
    """JSON-ready standard errors: Jacobian and bootstrap, per fit, for the free gains.

    Parameters
    ----------
    fits : dict of str -> FitResult
        E.g. ``{"full": r8, "selected": r4}``.
    bootstrap : dict
        Output of :func:`block_bootstrap` with the same keys.
    block_length : int, optional
        The bootstrap's block length (samples), recorded.

    Returns
    -------
    dict
        ``{name: {"free", "jacobian", "bootstrap_std", "bootstrap_robust", "n_runaway"}}``
        plus ``n_boot`` (of the first fit) and ``block_length``.

    Examples
    --------
    >>> std = standard_error_summary({"full": full}, chapter["bootstrap"])   # doctest: +SKIP
    """
    out = {}
    for name, res in fits.items():
        idx = [_gain_index(n) for n in res.free]
        b = bootstrap[name]
        out[name] = {"free": list(res.free),
                     "jacobian": standard_errors(covariance_jacobian(res.residual, res.jacobian)),
                     "bootstrap_std": b["std"][idx], "bootstrap_robust": b["robust_std"][idx],
                     "n_runaway": b["n_runaway"]}
    out["n_boot"] = bootstrap[next(iter(fits))]["n_boot"]
    out["block_length"] = block_length
    return out


def _gain_index(name):
    from bikeid_core.models.rider import GAIN_NAMES
    return GAIN_NAMES.index(name)
