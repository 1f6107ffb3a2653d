"""Output-error fit of the rider's feedback gains (thesis section 4-2-2, eq 4-38..4-41).

The model structure is eq 4-38: the closed loop of the known bicycle, the lateral-force
map ``H_fw`` and the rider model of eq 2-19,

.. math:: K(s) = G_{nm}(s)\\,G_\\tau(s)\\,[K_\\phi(s),\\ K_\\delta(s)],
          \\quad K_x(s) = k_{xp} + k_{xi}/s + k_{xd}s + k_{xdd}s^2,

with the eight gains ``theta`` of :data:`bikeid_core.models.rider.GAIN_NAMES` (sign
convention ``u = +K y``: positive ``k_phi_p`` steers into the fall). The criterion is
the output error of eq 4-40: the FIR model's steer response minus the parametric
model's steer response, both driven by the pre-processed measured force.

The closed loop is :mod:`bikeid_core.models.statespace` (affine in the gains,
exact hold discretisation, exact Frechet sensitivities, FFT/Schur filtering); this
module evaluates it for a :class:`~bikeid_core.ident.problem.FitProblem` and fits it.

An unstable candidate closed loop is scored, by definition, as ten times the error of a
model that gives *no* response, inflated by its growth rate:
``e = 10 (1 + sigma) target`` with ``sigma = fs ln(max |z|) >= 0`` (1/s). Its cost is
at least 100 times that of a zero model, so a trust-region step from any sensible
stable point into the unstable region is rejected; the reported VAF of an unstable
model is 0 % (no usable response), which is how Table 4-1 reports its failing
reductions. An unstable loop has no bounded response: :func:`loop_response` reports it
(``stable=False``, the growth rate, outputs NaN) and :func:`simulate_steer` /
:func:`impulse_response` raise :class:`UnstableLoopError`.

References
----------
de Lange (2011), thesis eq 2-15..2-19, 2-34, 4-20, 4-23, 4-38..4-43.
Ljung (1987), System Identification, chapter 7.
"""
from __future__ import annotations

import time

import numpy as np
import scipy.optimize

from bikeid_core import validate
from bikeid_core.ident.metrics import vaf
from bikeid_core.ident.problem import GAIN_INDEX, FitProblem, FitResult, check_free, check_gains
from bikeid_core.ident.threads import single_threaded
from bikeid_core.models import statespace
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES  # noqa: F401 (FOUR_GAINS: examples)
from bikeid_core.models.statespace import UnstableLoopError

__all__ = [
    "PENALTY_FACTOR",
    "loop_matrices",
    "loop_poles",
    "loop_response",
    "simulate_steer",
    "residual",
    "fit_gains",
    "jacobian",
    "initial_gains",
    "impulse_response",
    "gain_contributions",
    "delay_margin",
    "fit_result",
]

#: An unstable loop's residual is ``PENALTY_FACTOR (1 + sigma) target``: its cost is at
#: least 100x that of a model with no response (VAF 0 %).
PENALTY_FACTOR = 10.0


def loop_matrices(problem: FitProblem, gains, *, has_int=None) -> tuple:
    """State-space matrices of the closed loop w -> [phi, delta, T_delta_u] (eq 2-34, 4-38).

    Parameters
    ----------
    problem : FitProblem
        Bicycle, speed, ``H_fw``, neuromuscular lag and delay model.
    gains : array_like, shape (8,)
        Rider gains in :data:`GAIN_NAMES` order (SI units, see ``rider.RiderGains``).
    has_int : bool, optional
        Keep the integrator state even when both integral gains are zero (for
        matrices that must share one state space, e.g. an affine batch).

    Returns
    -------
    A, B, C, D : ndarray
        For ``delay in ("none", "pade")``: continuous time, ``A`` (n, n) with
        n = 7 (6 without integrator) plus the Pade order, ``B`` (n, 1), ``C`` (3, n),
        ``D`` (3, 1); outputs phi (rad), delta (rad), applied steer torque (N m).
        For ``delay == "exact"``: the discrete-time (dt = 1/fs) matrices with
        ``round(tau_d fs)`` sample delays on the applied torque, plus a fifth item
        ``B1`` so that ``x[k+1] = A x[k] + B w[k] + B1 w[k+1]``.

    References
    ----------
    Thesis eq 2-14..2-19, 2-34, 4-38, 4-42.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], np.zeros(10), np.zeros(10), 200.0)
    >>> A, B, C, D = loop_matrices(p, [1, 0, 20, 0, 0, 2, -4, 0])
    >>> A.shape, B.shape, C.shape
    ((7, 7), (7, 1), (3, 7))
    """
    ol = _open_loop(problem, check_gains(gains), has_int)
    if problem.delay == "exact":
        return statespace.exact_delay_torque(ol, problem.fs, problem.delay_samples, problem.hold)
    return statespace.closed_loop_continuous(ol, problem.delay, problem.tau_d, problem.pade_order)


def loop_poles(problem: FitProblem, gains) -> np.ndarray:
    """Poles of the fit problem's closed loop: continuous eigenvalues (1/s), or for ``"exact"``
    the discrete eigenvalues mapped to ``fs * log(z)`` (1/s).

    The loop is the one the fit simulates (:func:`loop_matrices`, set up by a
    :class:`FitProblem`); :func:`bikeid_core.models.loop.closed_loop_poles` gives the poles
    of the model layer's loop from a bicycle and a :class:`~bikeid_core.models.rider.RiderModel`.

    Parameters
    ----------
    problem : FitProblem
        The model set-up.
    gains : array_like, shape (8,)
        Rider gains.

    Returns
    -------
    ndarray, complex, shape (n,)
        Sorted by decreasing real part.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], np.zeros(10), np.zeros(10), 200.0)
    >>> bool(loop_poles(p, np.zeros(8)).real.max() > 0)   # benchmark bike, 3 m/s: weave unstable
    True
    """
    mats = loop_matrices(problem, gains)
    lam = np.linalg.eigvals(mats[0])
    if problem.delay == "exact":
        lam = problem.fs * np.log(lam.astype(complex) + 0j)
    return lam[np.argsort(-lam.real, kind="stable")]


def loop_response(problem: FitProblem, gains, w=None) -> tuple[np.ndarray, bool, float]:
    """Response of the fit problem's closed loop from rest: outputs [phi, delta, T_delta_u].

    The discrete loop of :func:`loop_matrices` (the fit's hold and delay), with a stability
    verdict; :func:`bikeid_core.models.loop.simulate` simulates a model-layer system.

    Parameters
    ----------
    problem : FitProblem
        Model set-up; its ``w`` is used unless ``w`` is given.
    gains : array_like, shape (8,)
        Rider gains.
    w : array_like, shape (N,), optional
        Lateral force (N) sampled at ``problem.fs``; must be finite.

    Returns
    -------
    y : ndarray, shape (N, 3)
        phi (rad), delta (rad), applied steer torque (N m); all NaN when the loop is
        unstable (no bounded response).
    stable : bool
        Whether the closed loop is asymptotically stable.
    sigma : float
        Growth rate (1/s) of the most unstable mode, ``fs ln max|z|`` (< 0 when stable;
        inf when the discretisation overflowed, e.g. for absurd gains).

    Raises
    ------
    ValueError
        When ``w`` holds NaN/inf or is not 1-D.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(400), 200.0)
    >>> y, stable, sigma = loop_response(p, [1, 0, 20, 0, 0, 2, -4, 0])
    >>> y.shape, stable
    ((400, 3), True)
    >>> bool(np.isnan(loop_response(p, np.zeros(8))[0]).all())     # uncontrolled at 3 m/s: unstable
    True
    """
    w = problem.w if w is None else validate.finite_array("w", w, ndim=1)
    Phi, g0, g1, C, D = _discrete(problem, gains)
    if not np.all(np.isfinite(Phi)):
        return np.full((w.size, 3), np.nan), False, float("inf")
    out = statespace.filter_response(Phi, g0, g1, C, D, w, problem.fs)
    if out is None:
        y, stable, sigma = statespace.filter_recursive(Phi, g0, g1, C, D, w, problem.fs)
    else:
        y, stable, sigma, _ = out
    if not stable:
        return np.full((w.size, 3), np.nan), False, sigma
    return y, stable, sigma


def simulate_steer(problem: FitProblem, gains) -> np.ndarray:
    """Steer-angle response (rad) of the closed loop to ``problem.w``; shape (N,).

    Parameters
    ----------
    problem : FitProblem
        Criterion set-up; its lateral force ``w`` (N) drives the loop.
    gains : array_like, shape (8,)
        Rider gains in ``GAIN_NAMES`` order.

    Raises
    ------
    UnstableLoopError
        When the closed loop is unstable.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(400), 200.0)
    >>> simulate_steer(p, [1, 0, 20, 0, 0, 2, -4, 0]).shape
    (400,)
    """
    y, stable, sigma = loop_response(problem, gains)
    _raise_unstable(stable, sigma, gains)
    return y[:, 1]


def residual(problem: FitProblem, gains) -> np.ndarray:
    """Output error ``e = target - delta_model`` (rad) of eq 4-40, with the
    instability penalty ``e = PENALTY_FACTOR (1 + sigma) target`` for unstable
    loops (sigma: growth rate in 1/s); shape (N,).

    Parameters
    ----------
    problem : FitProblem
        Criterion set-up; ``target`` is the steer angle to match (rad).
    gains : array_like, shape (8,)
        Rider gains in ``GAIN_NAMES`` order.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p = FitProblem(bike, 2.0, [0.9, 0.01], w, np.ones(400), 200.0)
    >>> bool(np.all(residual(p, np.zeros(8)) >= PENALTY_FACTOR))   # uncontrolled bike at 2 m/s: unstable
    True
    """
    y, stable, sigma = loop_response(problem, gains)
    if not stable:
        return problem.target * (PENALTY_FACTOR * (1.0 + max(sigma, 0.0)))
    return problem.target - y[:, 1]


@single_threaded
def fit_gains(problem: FitProblem, theta0, free=GAIN_NAMES, *, fixed=None, basis=None,
              beta0=None, max_nfev: int = 400, xtol: float = 1e-10, ftol: float = 1e-12) -> FitResult:
    """Least-squares fit of the rider gains (eq 4-40, 4-41) by trust-region reflective.

    Parameters
    ----------
    problem : FitProblem
        Criterion set-up; its target must not be all zero.
    theta0 : array_like
        Starting values: shape (8,) (all gains; the free ones are used) or
        (n_free,). With ``basis``: the reference gains ``theta_ref`` (8,).
    free : sequence of str, optional
        Names of the gains to fit; the others are fixed (to 0 unless ``fixed``).
    fixed : dict, optional
        Values for fixed gains (default 0), e.g. for continuation.
    basis : ndarray, shape (8, k), optional
        Fit ``theta = theta_ref * (basis @ beta)`` (element-wise scaling by the
        reference, i.e. normalised coordinates of eq 4-43) instead of
        individual gains; ``beta`` starts at ``beta0`` or else at the
        least-squares projection of 1.
    beta0 : array_like, shape (k,), optional
        Start of ``beta`` for basis fits.
    max_nfev, xtol, ftol : optional
        Passed to :func:`scipy.optimize.least_squares`.

    Returns
    -------
    FitResult

    Raises
    ------
    ValueError
        For unknown gain names, an all-zero target (an unstable model would "fit" it at
        cost 0) or an unstable starting point (use :func:`initial_gains`).

    References
    ----------
    Thesis eq 4-40, 4-41 (``lsqnonlin``, trust region); Ljung (1987) ch. 7.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(600); w[10:30] = 50.0
    >>> p0 = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(600), 200.0)
    >>> true = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> p = p0.with_(target=simulate_steer(p0, true))
    >>> r = fit_gains(p, true * 1.2, free=FOUR_GAINS)
    >>> bool(np.allclose(r.gains, true, rtol=1e-4)), round(r.vaf_fir, 3)
    (True, 100.0)
    """
    t0 = time.perf_counter()
    _check_target(problem)
    free = check_free(free)
    base = np.zeros(8)
    if fixed:
        for name, val in fixed.items():
            if name not in GAIN_INDEX:
                raise ValueError(f"unknown gain {name!r} in fixed; names are {GAIN_NAMES}")
            base[GAIN_INDEX[name]] = validate.real(f"fixed[{name!r}]", val)
    theta0 = validate.finite_array("theta0", theta0, ndim=1)
    idx = np.array([GAIN_INDEX[n] for n in free], dtype=int)
    if basis is not None:
        T = validate.finite_array("basis", basis, ndim=2)
        if T.shape[0] != 8 or theta0.shape != (8,):
            raise ValueError("basis must have shape (8, k) and theta0 shape (8,) (the reference gains)")
        L = theta0[:, None] * T                      # gains = base + L beta
        x0 = np.linalg.lstsq(T, (theta0 != 0).astype(float), rcond=None)[0] if beta0 is None \
            else np.asarray(beta0, dtype=float)
        names = tuple(f"beta_{i}" for i in range(T.shape[1]))
    else:
        T = None
        L = np.zeros((8, idx.size))
        L[idx, np.arange(idx.size)] = 1.0
        if theta0.shape == (8,):
            x0 = theta0[idx].copy()
        elif theta0.shape == (len(free),):
            x0 = theta0.copy()
        else:
            raise ValueError(f"theta0 must have shape (8,) or ({len(free)},), got {theta0.shape}")
        names = free
    rows = np.flatnonzero(np.any(L != 0.0, axis=1))
    has_int = bool(np.any(L[[1, 5]] != 0.0) or base[1] != 0.0 or base[5] != 0.0)

    def to_gains(x):
        return base + L @ x

    def fun(x):
        return residual(problem, to_gains(x))

    def jac(x):
        S = _steer_sensitivities(problem, to_gains(x), rows, has_int)
        if S is not None:
            return -S @ L[rows]
        return _central_differences(problem, to_gains, x)

    _, stable0, sigma0 = loop_response(problem, to_gains(x0))
    if not stable0:
        raise ValueError(
            f"starting gains give an unstable closed loop (growth rate {sigma0:.3g} 1/s); "
            "start from a stabilising point, e.g. bikeid_core.ident.output_error.initial_gains(problem, seed)")
    sol = scipy.optimize.least_squares(fun, x0, method="trf", jac=jac, x_scale="jac",
                                       max_nfev=max_nfev, xtol=xtol, ftol=ftol, gtol=1e-15)
    J = jac(sol.x)
    return fit_result(problem, to_gains(sol.x), names, J, sol.nfev, time.perf_counter() - t0, basis=T)


@single_threaded
def jacobian(problem: FitProblem, gains, free=GAIN_NAMES) -> np.ndarray:
    """Jacobian ``d e / d theta_free`` of the residual (eq D-9), shape (N, n_free).

    Exact derivative of the discretised model (Frechet derivative of the
    hold-equivalent matrix exponential); central differences for an exact delay of 0
    samples or an unstable loop.

    Parameters
    ----------
    problem : FitProblem
        Criterion set-up.
    gains : array_like, shape (8,)
        All eight gains (the point of evaluation).
    free : sequence of str, optional
        Gains to differentiate with respect to.

    Returns
    -------
    ndarray, shape (N, n_free)
        rad per gain unit; equals ``-psi`` of eq 4-26.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(300); w[10:30] = 50.0
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(300), 200.0)
    >>> g = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> J = jacobian(p, g, ("k_phi_p", "k_delta_i"))
    >>> J.shape
    (300, 2)
    """
    k = check_gains(gains)
    free = check_free(free)
    idx = [GAIN_INDEX[n] for n in free]
    has_int = bool(k[1] != 0.0 or k[5] != 0.0 or "k_phi_i" in free or "k_delta_i" in free)
    S = _steer_sensitivities(problem, k, idx, has_int)
    if S is not None:
        return -S

    def to_gains(x):
        g = k.copy()
        g[idx] = x
        return g
    return _central_differences(problem, to_gains, k[idx])


@single_threaded
def initial_gains(problem: FitProblem, seed: int, free=GAIN_NAMES, *, n_candidates: int = 4000,
                  n_evaluate: int = 40, magnitude=(0.1, 300.0), signs=None) -> np.ndarray:
    """Seeded, stability-filtered random search for a starting point (thesis: "random search").

    Draws ``n_candidates`` gain vectors with log-uniform magnitudes in
    ``magnitude`` (scaled per gain type: p x 1, i x 1, d x 0.3, dd x 0.01) and
    signs from ``signs`` (default: ``k_phi_p, k_phi_d > 0`` -- steer into the
    fall, the physical premise of the model -- all others random), keeps the
    ones with a stable closed loop (one batched eigenvalue call), evaluates the
    criterion for up to ``n_evaluate`` of them and returns the best. It never
    looks at published gains.

    Parameters
    ----------
    problem : FitProblem
        Criterion set-up (the delay model is respected).
    seed : int
        Seed of ``numpy.random.default_rng``.
    free : sequence of str, optional
        Gains to draw; the others are 0.
    n_candidates : int, optional
        Number of random draws.
    n_evaluate : int, optional
        Number of stable candidates whose criterion is evaluated.
    magnitude : (float, float), optional
        Log-uniform range of the gain magnitudes before per-type scaling.
    signs : dict, optional
        ``{name: +1 | -1 | 0}`` (0: random sign).

    Returns
    -------
    ndarray, shape (8,)

    Raises
    ------
    ValueError
        When no candidate stabilises the loop; the message says whether the bicycle
        itself looks wrong (a steer torque with no effect on roll, an input gain far
        outside that of a real bicycle).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], w, np.ones(400), 200.0)
    >>> free = FOUR_GAINS
    >>> g = initial_gains(p, seed=1, free=free, n_candidates=1000, n_evaluate=5)
    >>> bool(loop_poles(p, g).real.max() < 0)
    True
    """
    free = check_free(free)
    n_candidates = validate.integer("n_candidates", n_candidates, 1)
    n_evaluate = validate.integer("n_evaluate", n_evaluate, 1)
    rng = np.random.default_rng(seed)
    sgn = {"k_phi_p": 1, "k_phi_d": 1}
    if signs:
        sgn.update(signs)
    scale = {"p": 1.0, "i": 1.0, "d": 0.3, "dd": 0.01}
    lo, hi = np.log(magnitude[0]), np.log(magnitude[1])
    G = np.zeros((n_candidates, 8))
    for name in free:
        kind = name.rsplit("_", 1)[1]
        mag = np.exp(rng.uniform(lo, hi, n_candidates)) * scale[kind]
        s = sgn.get(name, 0)
        sign = np.full(n_candidates, float(s)) if s else rng.choice([-1.0, 1.0], n_candidates)
        G[:, GAIN_INDEX[name]] = sign * mag
    # batch stability screen on the continuous (delay-free or Pade) closed loop
    screen = problem if problem.delay != "exact" else problem.with_(delay="pade")
    has_int = ("k_phi_i" in free) or ("k_delta_i" in free)
    idx = [GAIN_INDEX[n] for n in free]
    A0 = loop_matrices(screen, np.zeros(8), has_int=has_int)[0]
    dA = np.stack([loop_matrices(screen, np.eye(8)[i], has_int=has_int)[0] - A0 for i in idx])
    A = A0[None] + np.tensordot(G[:, idx], dA, axes=(1, 0))      # affine in the gains
    lam = np.linalg.eigvals(A)
    ok = np.flatnonzero(lam.real.max(axis=1) < -1e-3)
    if ok.size == 0:
        raise ValueError(f"none of {n_candidates} random gain vectors over {free} stabilises the closed "
                         f"loop; {_bicycle_diagnosis(problem)}")
    best, best_cost = None, np.inf
    for i in ok[:n_evaluate]:
        r = residual(problem, G[i])
        c = float(r @ r)
        if c < best_cost:
            best, best_cost = G[i], c
    return best.copy()


def impulse_response(problem: FitProblem, gains, n: int) -> np.ndarray:
    """Closed-loop response to a unit impulse of w (1 N s): shape (n, 3).

    The impulse is one sample of height ``fs`` (N, area 1 N s) held for one
    sample (zero-order hold), so the result is in rad/(N s) (and N m/(N s)),
    the units of the FIR coefficients of ``bikeid_core.ident.fir``.

    Parameters
    ----------
    problem : FitProblem
        Model set-up (``fs``, delay model).
    gains : array_like, shape (8,)
        Rider gains.
    n : int
        Number of samples, >= 2.

    Returns
    -------
    ndarray, shape (n, 3)
        phi, delta (rad/(N s)) and applied steer torque (N m/(N s)).

    Raises
    ------
    UnstableLoopError
        When the closed loop is unstable.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], np.zeros(10), np.zeros(10), 200.0)
    >>> impulse_response(p, [1, 0, 20, 0, 0, 2, -4, 0], 300).shape
    (300, 3)
    """
    w = np.zeros(validate.integer("n", n, 2))
    w[0] = problem.fs
    y, stable, sigma = loop_response(problem.with_(hold="zoh"), gains, w)
    _raise_unstable(stable, sigma, gains)
    return y


@single_threaded
def gain_contributions(problem: FitProblem, gains, w=None) -> dict:
    """Split the applied steer torque into each gain's contribution (Fig 4-15).

    ``T_delta_u = G_nm G_tau (sum_i k_i s_i)`` with ``s_i`` one of phi,
    int phi, phi_dot, phi_ddot, delta, ...; by linearity each ``k_i s_i`` is
    passed through the same lag (and delay), so the contributions add up to the
    torque.

    Parameters
    ----------
    problem : FitProblem
        Model set-up (``delay`` "none" or "pade").
    gains : array_like, shape (8,)
        Rider gains.
    w : array_like, shape (N,), optional
        Force (N); default ``problem.w``.

    Returns
    -------
    dict
        ``{name: ndarray (N,)}`` for the non-zero gains (N m), plus ``"total"``.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(400), 200.0)
    >>> c = gain_contributions(p, [1, 0, 20, 0, 0, 2, -4, 0])
    >>> parts = sum(v for k, v in c.items() if k != "total")
    >>> bool(np.allclose(parts, c["total"], atol=1e-9))
    True
    """
    if problem.delay == "exact":
        raise ValueError("gain_contributions supports delay 'none' or 'pade'")
    k = check_gains(gains)
    w = problem.w if w is None else validate.finite_array("w", w, ndim=1)
    A, B, C, D = loop_matrices(problem, k)
    n = A.shape[0]
    A_b = problem.bike.A(problem.v)
    Bb = problem.bike.B()
    bw = Bb @ problem.H_fw
    bu = Bb[:, 1]
    cT = C[2]                      # applied torque in closed-loop states
    # rider signals s = Cs x + Ds w, in GAIN_NAMES order, with int phi / int delta
    # as two extra integrator states (indices n, n + 1)
    m = n + 2
    Cs = np.zeros((8, m))
    Ds = np.zeros(8)
    Cs[0, 2] = 1.0                 # phi
    Cs[1, n] = 1.0                 # int phi
    Cs[2, 0] = 1.0                 # phi_dot
    Cs[3, :4] = A_b[0]             # phi_ddot
    Cs[3, :n] += bu[0] * cT
    Ds[3] = bw[0]
    Cs[4, 3] = 1.0                 # delta
    Cs[5, n + 1] = 1.0             # int delta
    Cs[6, 1] = 1.0                 # delta_dot
    Cs[7, :4] = A_b[1]             # delta_ddot
    Cs[7, :n] += bu[1] * cT
    Ds[7] = bw[1]
    Al, Bl, Cl, _ = statespace.lag_matrices(problem.omega_c, problem.zeta, problem.delay, problem.tau_d,
                                            problem.pade_order)
    nl = Al.shape[0]
    active = [i for i in range(8) if k[i] != 0.0]
    M = m + nl * len(active)
    Aa = np.zeros((M, M))
    Ba = np.zeros((M, 1))
    Aa[:n, :n] = A
    Ba[:n] = B
    Aa[n, 2] = 1.0
    Aa[n + 1, 3] = 1.0
    Ca = np.zeros((len(active) + 1, M))
    for j, i in enumerate(active):
        sl = slice(m + nl * j, m + nl * (j + 1))
        Aa[sl, sl] = Al
        Aa[sl, :m] += k[i] * np.outer(Bl[:, 0], Cs[i])
        Ba[sl, 0] += k[i] * Bl[:, 0] * Ds[i]
        Ca[j, sl] = Cl[0]
    Ca[-1, :n] = cT
    Phi, G0, G1 = statespace.discretise(Aa, Ba, 1.0 / problem.fs, problem.hold)
    y, _, _ = statespace.filter_recursive(Phi, G0[:, 0], G1[:, 0], Ca, np.zeros((Ca.shape[0], 1)), w,
                                          problem.fs, keep_unstable=True)
    out = {GAIN_NAMES[i]: y[:, j] for j, i in enumerate(active)}
    out["total"] = y[:, -1]
    return out


def delay_margin(problem: FitProblem, gains, omega=None) -> dict:
    """Phase margin and delay margin of the rider loop at the steer-torque input.

    The loop is broken at the applied steer torque (delay-free model):
    ``L(s) = K(s) P_yu(s)``. For a stable closed loop, any pure delay smaller
    than ``tau_max = PM / omega_gc`` keeps it stable (for the crossing with the
    smallest such ratio).

    Parameters
    ----------
    problem : FitProblem
        Model set-up (delay ignored).
    gains : array_like, shape (8,)
        Rider gains.
    omega : array_like, optional
        Frequency grid (rad/s); default ``logspace(-2, 3, 20000)``.

    Returns
    -------
    dict
        ``{"omega_gc": [rad/s], "phase_margin_deg": [...], "delay_margin_s": float}``.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], np.zeros(10), np.zeros(10), 200.0)
    >>> dm = delay_margin(p, [1, 0, 20, 0, 0, 2, -4, 0])
    >>> dm["delay_margin_s"] > 0
    True
    """
    k = check_gains(gains)
    ol = _open_loop(problem, k)
    A_S, B_S = ol.S()
    n, iT = ol.n, ol.iT
    omega = np.logspace(-2, 3, 20000) if omega is None else validate.finite_array("omega", omega, ndim=1)
    # open loop from T_a (input 1) to T (state iT): L = e_T (sI - A_S)^-1 b_T ; u = +K y => positive feedback
    I = np.eye(n)
    L = np.array([np.linalg.solve(1j * wk * I - A_S, B_S[:, 1])[iT] for wk in omega])
    mag = np.abs(L)
    cross = np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0)
    # positive feedback: return difference 1 - L; critical point L = +1, phase margin from angle(L)
    pm, wgc, dms = [], [], []
    for c in cross:
        f = (1.0 - mag[c]) / (mag[c + 1] - mag[c])
        wc = omega[c] + f * (omega[c + 1] - omega[c])
        Lc = L[c] + f * (L[c + 1] - L[c])
        phase = np.angle(Lc)                     # distance from the critical angle 0
        margin = abs(phase)
        # a delay adds phase lag -omega tau; the critical angle is reached when omega tau = margin
        # in the direction of the lag: positive phase needs tau = phase/omega, negative: (2pi+phase)/omega
        lag_needed = phase if phase > 0 else 2 * np.pi + phase
        pm.append(np.degrees(margin))
        wgc.append(wc)
        dms.append(lag_needed / wc)
    return {"omega_gc": wgc, "phase_margin_deg": pm,
            "delay_margin_s": float(min(dms)) if dms else float("inf")}


def fit_result(problem: FitProblem, gains, free, jac, nfev: int = 0, elapsed: float = 0.0,
               basis=None) -> FitResult:
    """The :class:`FitResult` of given gains: residual, cost, both VAFs and stability.

    Parameters
    ----------
    problem : FitProblem
        Criterion set-up.
    gains : array_like, shape (8,)
        All eight gains.
    free : tuple of str
        Names of the fitted parameters.
    jac : ndarray, shape (N, len(free))
        Jacobian at ``gains``.
    nfev : int, optional
        Residual evaluations used.
    elapsed : float, optional
        Wall time (s).
    basis : ndarray, optional
        Basis of a reduced parameterisation (see :class:`FitResult`).

    Returns
    -------
    FitResult
        For an unstable loop: residual = target, VAFs 0 %.
    """
    y, stable, _ = loop_response(problem, gains)
    if stable:
        e = problem.target - y[:, 1]
        v_fir = vaf(problem.target, y[:, 1])
        v_meas = vaf(problem.measured, y[:, 1]) if problem.measured is not None else float("nan")
    else:
        e = problem.target.copy()
        v_fir, v_meas = 0.0, 0.0
    return FitResult(gains=np.asarray(gains, dtype=float), free=tuple(free), cost=0.5 * float(e @ e),
                     vaf_fir=v_fir, vaf_measured=v_meas, stable=stable, residual=e, jacobian=jac,
                     nfev=int(nfev), time_s=float(elapsed), delay=problem.delay, basis=basis)


# --------------------------------------------------------------------- private
def _open_loop(problem, k, has_int=None):
    return statespace.open_loop(problem.bike.A(problem.v), problem.bike.B(), problem.H_fw, k,
                                problem.omega_c, problem.zeta, has_int)


def _discrete(problem, gains, has_int=None):
    with np.errstate(over="ignore", invalid="ignore"):
        mats = loop_matrices(problem, gains, has_int=has_int)
        if problem.delay == "exact":
            Phi, G0, C, D, G1 = mats
            return Phi, G0[:, 0], G1[:, 0], C, D
        A, B, C, D = mats
        Phi, G0, G1 = statespace.discretise(A, B, 1.0 / problem.fs, problem.hold)
    return Phi, G0[:, 0], G1[:, 0], C, D


def _raise_unstable(stable, sigma, gains):
    if not stable:
        raise UnstableLoopError(
            f"the closed loop with gains {np.asarray(gains, dtype=float).tolist()} is unstable "
            f"(growth rate {sigma:.3g} 1/s): it has no bounded response", sigma)


def _check_target(problem):
    if not np.any(problem.target != 0.0):
        raise ValueError("problem.target is all zero: there is nothing to fit (an unstable model would "
                         "score cost 0); check the FIR identification of the run")


def _bicycle_diagnosis(problem) -> str:
    """Why no gains stabilise: look at the bicycle before blaming the search."""
    B = np.asarray(problem.bike.B(), dtype=float)
    A = np.asarray(problem.bike.A(problem.v), dtype=float)
    b_steer = float(np.abs(B[:2, 1]).max())
    lam = np.linalg.eigvals(A)
    ctrb = np.column_stack([np.linalg.matrix_power(A, i) @ B[:, 1] for i in range(4)])
    s = np.linalg.svd(ctrb, compute_uv=False)
    hints = []
    if not np.all(np.isfinite(A)) or not np.all(np.isfinite(B)):
        hints.append("the bicycle matrices are not finite")
    if s[-1] <= 1e-9 * s[0]:
        hints.append(f"the steer torque cannot control the bicycle at v = {problem.v:g} m/s "
                     "(controllability matrix rank deficient)")
    if not 1e-2 <= b_steer <= 1e2:
        hints.append(f"the bicycle's acceleration per N m of steer torque is {b_steer:.3g} "
                     "(1/(kg m^2)), far outside that of a real bicycle and rider (about 0.1..50): "
                     "check the mass and inertia parameters")
    if not hints:
        hints.append(f"the bicycle looks plausible (uncontrolled eigenvalues {np.round(lam, 2).tolist()} 1/s); "
                     "increase n_candidates or widen magnitude")
    return "; ".join(hints)


def _steer_sensitivities(problem, gains, idx, has_int, outputs=None):
    """d delta / d theta_j for j in idx (N, len(idx)), exact for the discretised model.

    ``outputs`` (indices into [phi, delta, T]) gives the sensitivities of those outputs
    instead, shape (N, len(outputs), len(idx)) (the direct method uses ``(0, 1)``).

    The continuous matrices are affine in the gains, so dA_j, dB_j are exact
    differences; the derivative of the hold-equivalent discretisation is the
    Frechet derivative of the block matrix exponential (for "exact" that of
    the open system S, closed through the delay line afterwards). Returns None
    when the loop is unstable or the derivative is not available in closed
    form (exact delay of 0 samples).
    """
    k = check_gains(gains)
    dt = 1.0 / problem.fs
    exact = problem.delay == "exact"
    if exact:
        d = problem.delay_samples
        if d == 0:
            return None

    def matrices(g):
        if exact:
            return _open_loop(problem, g, has_int).S()
        A, B, _, _ = loop_matrices(problem, g, has_int=has_int)
        return A, B

    A, B = matrices(k)
    dA, dB = [], []
    for j in idx:
        kj = k.copy()
        kj[j] += 1.0
        Aj, Bj = matrices(kj)
        dA.append(Aj - A)
        dB.append(Bj - B)
    with np.errstate(over="ignore", invalid="ignore"):
        (Phi, G0, G1), dmats = statespace.discretisation_derivative(A, B, dA, dB, dt, problem.hold)
    if not np.all(np.isfinite(Phi)):
        return None
    if exact:
        iT = A.shape[0] - 2
        Phi, g0_c, C, _, g1_c = statespace.close_torque_delay(d, Phi, G0, G1, iT)
        dcl = [statespace.close_torque_delay(d, a, b, c, iT, constants=False) for a, b, c in dmats]
        dPhi = np.stack([m[0] for m in dcl])
        dg0 = np.stack([m[1][:, 0] for m in dcl])
        dg1 = np.stack([m[4][:, 0] for m in dcl])
        g0, g1 = g0_c[:, 0], g1_c[:, 0]
    else:
        C = loop_matrices(problem, k, has_int=has_int)[2]
        dPhi = np.stack([m[0] for m in dmats])
        dg0 = np.stack([m[1][:, 0] for m in dmats])
        dg1 = np.stack([m[2][:, 0] for m in dmats])
        g0, g1 = G0[:, 0], G1[:, 0]
    c_sens = C[1] if outputs is None else C[list(outputs)]
    out = statespace.filter_response(Phi, g0, g1, C, np.zeros((3, 1)), problem.w, problem.fs,
                                     dPhi=dPhi, dg0=dg0, dg1=dg1, c_sens=c_sens)
    if out is None or not out[1]:
        return None
    return out[3]


def _central_differences(problem, to_gains, x, rel_step=1e-5):
    """Central-difference Jacobian of the residual w.r.t. x, shape (N, len(x))."""
    x = np.asarray(x, dtype=float)
    J = np.empty((problem.n_samples, x.size))
    for j in range(x.size):
        h = rel_step * max(abs(x[j]), 1e-3)
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        J[:, j] = (residual(problem, to_gains(xp)) - residual(problem, to_gains(xm))) / (2 * h)
    return J
