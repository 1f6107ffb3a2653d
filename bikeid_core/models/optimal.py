"""Optimal (LQR) steering of the Whipple bicycle with heading, and the inverse problem.

The plant is the roll-steer bicycle (:class:`~bikeid_core.models.whipple.WhippleModel`,
thesis eq 2-9) with the heading angle ``psi`` as a fifth state (thesis eq 2-3,
``psi_dot = (v delta + c delta_dot) cos(lam) / w``); the control input is the rider's steer
torque ``u = T_delta`` (N m):

.. math::

    \\dot{\\mathbf x} = \\mathbf A(v)\\mathbf x + \\mathbf b\\,u,\\qquad
    \\mathbf x = [\\dot\\phi,\\ \\dot\\delta,\\ \\phi,\\ \\delta,\\ \\psi]^T .

The LQR minimises ``J = int(x^T Q x + r u^2) dt`` with diagonal ``Q = diag(q)`` and ``r = 1``
(only the ratios ``q_i / r`` matter: scaling Q and r together leaves the gain unchanged), and
gives ``u = -K x`` with ``K = b^T P / r``.

**The mapping from the rider's PID to state feedback.** The identified rider (thesis eq 2-20,
``u = +K y`` before the neuromuscular lag) steers with
``k_phi_p phi + k_phi_d phi_dot + k_delta_p delta + k_delta_i xi + k_delta_d delta_dot``
where ``xi = int(delta) dt``. By eq 2-3 (from rest, psi = 0 when xi = delta = 0)
``psi = (v cos(lam) / w) xi + (c cos(lam) / w) delta``, so the same law in the LQR's states is

.. math::

    \\mathbf K = -\\left[k_{\\phi d},\\ k_{\\delta d},\\ k_{\\phi p},\\
    k_{\\delta p} - k_{\\delta i}\\frac{c}{v},\\ k_{\\delta i}\\frac{w}{v\\cos\\lambda}\\right]

(:func:`pid_to_state_feedback`; the inverse is :func:`state_feedback_to_pid`). The integral
gain is thus a heading gain ``k_psi = k_delta_i w / (v cos(lam))``, and a rider with
``k_delta_p = 0`` has the steer-angle feedback ``-k_delta_i c / v`` of the trail term. The
neuromuscular lag and delay of the rider model are not part of the LQR plant: the LQR is a
static state feedback and is compared with the gains the lag acts on.

:func:`fit_weights` solves the inverse problem: the log-weights ``log10 q`` whose LQR gains
are closest, in relative terms, to given PID gains; :func:`return_difference` gives Kalman's
test (1964) of whether a single-input state feedback is optimal for *some* ``Q >= 0`` at all:
``|1 + K (j omega I - A)^-1 b| >= 1`` at every frequency.

References
----------
de Lange (2011), thesis eq 2-3, 2-9, 2-20 and appendix A-2 (LQR, eq A-18..A-22).
Schwab, de Lange, Happee & Moore (2013), section on optimal control.
Kalman (1964), When is a linear control system optimal? J. Basic Eng. 86:51-60.
Anderson & Moore (1990), Optimal control: linear quadratic methods, ch. 5.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.optimize

from bikeid_core import validate
from bikeid_core.models.rider import FOUR_GAINS

__all__ = [
    "STATE_NAMES",
    "PID_NAMES",
    "heading_state_space",
    "pid_to_state_feedback",
    "state_feedback_to_pid",
    "lqr",
    "lqr_pid_gains",
    "return_difference",
    "fit_weights",
]

#: States of the LQR plant (rad/s, rad/s, rad, rad, rad).
STATE_NAMES = ("phi_dot", "delta_dot", "phi", "delta", "psi")
#: PID gains an LQR state feedback maps to (``models.rider.GAIN_NAMES`` names).
PID_NAMES = ("k_phi_p", "k_phi_d", "k_delta_p", "k_delta_i", "k_delta_d")


def heading_state_space(bike, v: float) -> tuple[np.ndarray, np.ndarray]:
    """Bicycle with heading: ``x = [phi_dot, delta_dot, phi, delta, psi]``, input steer torque.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle with rigid rider; its ``params`` must hold the geometry ``w`` (m), ``c`` (m),
        ``lam`` (rad).
    v : float
        Forward speed (m/s), > 0.

    Returns
    -------
    A : ndarray, shape (5, 5)
        State matrix (1/s; eq 2-9 plus eq 2-3 as the last row).
    b : ndarray, shape (5,)
        Input vector for ``u = T_delta`` (1/(kg m^2)).

    References
    ----------
    Thesis eq 2-3 and 2-9.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> A, b = heading_state_space(WhippleModel.from_parameters(benchmark_parameters()), 5.0)
    >>> A.shape, b.shape, float(A[4, 4])
    ((5, 5), (5,), 0.0)
    """
    v = validate.positive("v", v, unit="m/s")
    w, c, lam = _geometry(bike)
    A = np.zeros((5, 5))
    A[:4, :4] = bike.A(v)
    A[4, 1] = c * math.cos(lam) / w
    A[4, 3] = v * math.cos(lam) / w
    b = np.zeros(5)
    b[:4] = bike.B()[:, 1]
    return A, b


def pid_to_state_feedback(gains, v: float, bike) -> np.ndarray:
    """State-feedback gain ``K`` (``u = -K x``) equivalent to the rider's PID gains.

    Parameters
    ----------
    gains : dict
        ``k_phi_p`` (N m/rad), ``k_phi_d`` (N m s/rad), ``k_delta_i`` (N m/(rad s)),
        ``k_delta_d`` (N m s/rad) and optionally ``k_delta_p`` (N m/rad, default 0); other
        keys of ``GAIN_NAMES`` must be 0 (``k_phi_i``, ``k_phi_dd``, ``k_delta_dd`` have no
        state-feedback equivalent here).
    v : float
        Forward speed (m/s), > 0.
    bike : WhippleModel
        Provides the geometry ``w, c, lam``.

    Returns
    -------
    ndarray, shape (5,)
        ``K`` for :data:`STATE_NAMES` (N m s/rad, N m s/rad, N m/rad, N m/rad, N m/rad).

    References
    ----------
    Module docstring (mapping), thesis eq 2-3 and 2-20.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> g = {"k_phi_p": 30.0, "k_phi_d": 25.0, "k_delta_i": 100.0, "k_delta_d": -3.0}
    >>> K = pid_to_state_feedback(g, 4.0, bike)
    >>> back = state_feedback_to_pid(K, 4.0, bike)
    >>> {k: round(x, 9) for k, x in back.items()} == dict(g, k_delta_p=0.0)
    True
    """
    v = validate.positive("v", v, unit="m/s")
    w, c, lam = _geometry(bike)
    g = _pid(gains)
    return -np.array([g["k_phi_d"], g["k_delta_d"], g["k_phi_p"],
                      g["k_delta_p"] - g["k_delta_i"] * c / v,
                      g["k_delta_i"] * w / (v * math.cos(lam))])


def state_feedback_to_pid(K, v: float, bike) -> dict:
    """PID gains of a state feedback ``u = -K x`` (inverse of :func:`pid_to_state_feedback`).

    Parameters
    ----------
    K : array_like, shape (5,)
        Gain for :data:`STATE_NAMES`.
    v : float
        Forward speed (m/s), > 0.
    bike : WhippleModel
        Provides the geometry ``w, c, lam``.

    Returns
    -------
    dict
        :data:`PID_NAMES` -> gain (SI units of ``models.rider.GAIN_UNITS``).
    """
    v = validate.positive("v", v, unit="m/s")
    K = validate.finite_array("K", K, shape=(5,))
    w, c, lam = _geometry(bike)
    k_delta_i = -K[4] * v * math.cos(lam) / w
    return {"k_phi_p": float(-K[2]), "k_phi_d": float(-K[0]),
            "k_delta_p": float(-K[3] + k_delta_i * c / v), "k_delta_i": float(k_delta_i),
            "k_delta_d": float(-K[1])}


def lqr(bike, v: float, q, r: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """LQR steer-torque gain of the bicycle with heading for ``Q = diag(q)``, ``R = r``.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle (with geometry in ``params``).
    v : float
        Forward speed (m/s), > 0.
    q : array_like, shape (5,)
        State weights for :data:`STATE_NAMES` (>= 0; units 1/(state unit)^2 relative to
        ``r`` in 1/(N m)^2). ``q_psi > 0`` is needed for a heading gain.
    r : float, optional
        Control weight (> 0).

    Returns
    -------
    K : ndarray, shape (5,)
        ``u = -K x``.
    poles : ndarray, complex, shape (5,)
        Eigenvalues of ``A - b K`` (1/s), sorted by decreasing real part.

    Raises
    ------
    ValueError
        For negative or non-finite weights, or when the Riccati equation has no stabilising
        solution (e.g. ``q_psi = 0`` leaves the heading integrator undetectable; the solver
        then reports failure).

    References
    ----------
    Thesis eq A-18..A-22; Anderson & Moore (1990).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> K, p = lqr(bike, 4.0, [0.0, 0.0, 100.0, 0.0, 10.0])
    >>> bool(p.real.max() < 0)
    True
    """
    q = validate.finite_array("q", q, shape=(5,))
    if np.any(q < 0):
        raise ValueError(f"q must be >= 0, got {q.tolist()}")
    r = validate.positive("r", r)
    A, b = heading_state_space(bike, v)
    B = b[:, None]
    P = _care(A, b, q, r)
    if P is None:
        try:
            P = scipy.linalg.solve_continuous_are(A, B, np.diag(q), np.array([[r]]))
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise ValueError(f"no stabilising LQR solution at v={v} m/s for q={q.tolist()}: {exc}") from None
    K = (B.T @ P)[0] / r
    poles = np.linalg.eigvals(A - B @ K[None, :])
    return K, poles[np.argsort(-poles.real, kind="stable")]


def lqr_pid_gains(bike, v: float, q, r: float = 1.0) -> dict:
    """LQR gains of :func:`lqr` expressed as PID gains (:func:`state_feedback_to_pid`).

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    v : float
        Forward speed (m/s).
    q : array_like, shape (5,)
        State weights.
    r : float, optional
        Control weight.

    Returns
    -------
    dict
        :data:`PID_NAMES` -> gain.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> g = lqr_pid_gains(bike, 4.0, [0.0, 0.0, 100.0, 0.0, 10.0])
    >>> g["k_phi_p"] > 0, g["k_delta_i"] > 0
    (True, True)
    """
    K, _ = lqr(bike, v, q, r)
    return state_feedback_to_pid(K, v, bike)


def return_difference(bike, v: float, K, omega=None) -> dict:
    """Kalman's optimality test for a single-input state feedback ``u = -K x``.

    A stabilising ``K`` of a controllable single-input plant is the LQR gain for some
    ``Q >= 0`` (and ``r = 1``) if and only if ``|1 + K (j omega I - A)^-1 b| >= 1`` at every
    frequency (Kalman 1964). This does not restrict Q to be diagonal.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    v : float
        Forward speed (m/s).
    K : array_like, shape (5,)
        State feedback for :data:`STATE_NAMES`.
    omega : array_like, optional
        Frequencies (rad/s); default ``logspace(-3, 3, 4000)``.

    Returns
    -------
    dict
        ``min`` (minimum of the return difference magnitude, -), ``omega_min`` (rad/s),
        ``optimal`` (bool: ``min >= 1 - 1e-9`` and the closed loop is stable), ``stable``.

    References
    ----------
    Kalman (1964); Anderson & Moore (1990), section 5.2.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> K, _ = lqr(bike, 4.0, [1.0, 1.0, 100.0, 1.0, 10.0])
    >>> return_difference(bike, 4.0, K)["optimal"]
    True
    """
    A, b = heading_state_space(bike, v)
    K = validate.finite_array("K", K, shape=(5,))
    omega = np.logspace(-3, 3, 4000) if omega is None else validate.finite_array("omega", omega, ndim=1)
    I = np.eye(5)
    Ab = np.array([np.linalg.solve(1j * wk * I - A, b) for wk in omega])
    F = np.abs(1.0 + Ab @ K)
    i = int(np.argmin(F))
    stable = bool(np.linalg.eigvals(A - np.outer(b, K)).real.max() < 0)
    return {"min": float(F[i]), "omega_min": float(omega[i]), "stable": stable,
            "optimal": bool(stable and F[i] >= 1.0 - 1e-9)}


def fit_weights(bike, v: float, gains, *, sigma=None, names=FOUR_GAINS,
                seed: int = 0, n_starts: int = 6, bounds=(-6.0, 8.0)) -> dict:
    """Inverse optimal control: diagonal ``Q`` (``r = 1``) whose LQR gains match ``gains``.

    Minimises ``sum_i ((k_lqr_i - k_i) / (sigma_i |k_i|))^2`` over ``theta = log10 q`` within
    ``bounds`` from ``n_starts`` seeded random starts (``scipy.optimize.least_squares``),
    keeping the best. The weights' linearised covariance in sigma units is
    ``V diag(1/s^2) V^T`` from the singular values ``s`` of the residual Jacobian; a weight
    whose standard error exceeds one decade (or that lies in a direction the gains do not
    constrain) is reported as not determined.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle (stand-in for the run's).
    v : float
        Forward speed (m/s).
    gains : dict
        Identified PID gains (names of :data:`PID_NAMES`; ``k_delta_p`` defaults to 0).
    sigma : dict, optional
        Relative uncertainty of each fitted gain (-); default 0.1 for each.
    names : sequence of str, optional
        The gains matched (non-zero in ``gains``).
    seed : int, optional
        Seed of the random starts.
    n_starts : int, optional
        Number of starts (>= 1).
    bounds : (float, float), optional
        Bounds on ``log10 q``.

    Returns
    -------
    dict
        ``log10_q`` (dict state -> value), ``se_log10_q`` (dict state -> standard error in
        decades, None when not determined), ``determined`` (dict state -> bool),
        ``lqr_gains`` (dict, :data:`PID_NAMES`), ``rel_error`` (dict name -> (lqr - id) / id),
        ``cost`` (half the sum of squared sigma-residuals), ``singular_values``, ``poles``
        (of the LQR loop, 1/s), ``at_bound`` (dict state -> bool), ``n_starts``.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> truth = lqr_pid_gains(bike, 4.0, [1.0, 0.1, 100.0, 1.0, 10.0])
    >>> out = fit_weights(bike, 4.0, truth, names=("k_phi_p", "k_phi_d", "k_delta_p", "k_delta_i", "k_delta_d"))
    >>> max(abs(e) for e in out["rel_error"].values()) < 1e-4
    True
    """
    v = validate.positive("v", v, unit="m/s")
    seed = validate.integer("seed", seed, 0)
    n_starts = validate.integer("n_starts", n_starts, 1)
    lo, hi = (validate.real("bounds[0]", bounds[0]), validate.real("bounds[1]", bounds[1]))
    if not lo < hi:
        raise ValueError(f"bounds must be increasing, got {bounds}")
    g = _pid(gains)
    names = tuple(names)
    bad = [n for n in names if n not in PID_NAMES or g[n] == 0.0]
    if bad or not names:
        raise ValueError(f"names must be non-zero gains from {PID_NAMES}, got {names} (bad: {bad})")
    sig = {n: 0.1 for n in names} if sigma is None else {n: validate.positive(f"sigma[{n}]", sigma[n]) for n in names}
    target = np.array([g[n] for n in names])
    scale = np.array([sig[n] for n in names]) * np.abs(target)

    A, b = heading_state_space(bike, v)

    def resid(theta):
        P = _care(A, b, 10.0 ** theta, 1.0)
        if P is None:
            try:
                k = lqr_pid_gains(bike, v, 10.0 ** theta)
            except ValueError:
                return np.full(target.size, 1e6)
        else:
            k = state_feedback_to_pid(b @ P, v, bike)
        return (np.array([k[n] for n in names]) - target) / scale

    rng = np.random.default_rng(seed)
    best = None
    for _ in range(n_starts):
        x0 = rng.uniform(lo + 1.0, hi - 1.0, size=5)
        try:
            sol = scipy.optimize.least_squares(resid, x0, bounds=(lo, hi), x_scale=1.0, diff_step=1e-6)
        except ValueError:
            continue
        if best is None or sol.cost < best.cost:
            best = sol
    if best is None:
        raise ValueError(f"no LQR weights found at v={v} m/s for gains {g}")
    theta = best.x
    J = _jac(resid, theta)
    U, s, Vt = np.linalg.svd(J, full_matrices=True)
    s_full = np.zeros(5)
    s_full[:s.size] = s
    ok = s_full > 1e-8 * max(1.0, s_full.max())
    inv2 = np.full(5, np.inf)
    inv2[ok] = 1.0 / s_full[ok] ** 2
    V2 = Vt.T ** 2                                   # V2[i, j]: share of weight i in direction j
    var = np.array([np.sum(V2[i, ok] * inv2[ok]) + (np.inf if np.any(V2[i, ~ok] > 1e-12) else 0.0)
                    for i in range(5)])
    at_bound = (theta <= lo + 1e-6) | (theta >= hi - 1e-6)
    se = np.sqrt(var)
    determined = (se < 1.0) & ~at_bound
    k = lqr_pid_gains(bike, v, 10.0 ** theta)
    _, poles = lqr(bike, v, 10.0 ** theta)
    return {"log10_q": dict(zip(STATE_NAMES, theta.tolist())),
            "se_log10_q": {n: (float(x) if d else None) for n, x, d in zip(STATE_NAMES, se, determined)},
            "determined": dict(zip(STATE_NAMES, determined.tolist())),
            "at_bound": dict(zip(STATE_NAMES, at_bound.tolist())),
            "lqr_gains": k, "rel_error": {n: (k[n] - g[n]) / g[n] for n in names},
            "cost": float(best.cost), "singular_values": s.tolist(), "poles": poles,
            "n_starts": n_starts}


def _care(A, b, q, r):
    """Stabilising solution of the Riccati equation from the Hamiltonian's stable eigenvectors.

    About 40 times faster than ``scipy.linalg.solve_continuous_are`` for n = 5; returns None
    (the caller then uses scipy) unless the solution is symmetric, leaves ``A - b K`` stable and
    satisfies the Riccati equation to a relative residual of 1e-9.
    """
    n = A.shape[0]
    H = np.block([[A, -np.outer(b, b) / r], [-np.diag(q), -A.T]])
    lam, V = np.linalg.eig(H)
    stable = lam.real < 0
    if stable.sum() != n:
        return None
    X1, X2 = V[:n, stable], V[n:, stable]
    try:
        P = np.real(np.linalg.solve(X1.T, X2.T).T)
    except np.linalg.LinAlgError:
        return None
    P = 0.5 * (P + P.T)
    res = A.T @ P + P @ A - np.outer(P @ b, P @ b) / r + np.diag(q)
    scale = max(1.0, np.abs(A.T @ P).max(), np.abs(q).max())
    if not np.all(np.isfinite(P)) or np.abs(res).max() > 1e-9 * scale:
        return None
    if np.linalg.eigvals(A - np.outer(b, b @ P) / r).real.max() >= 0:
        return None
    return P


def _jac(fun, x, step=1e-5):
    f0 = fun(x)
    J = np.empty((f0.size, x.size))
    for i in range(x.size):
        d = np.zeros_like(x)
        d[i] = step
        J[:, i] = (fun(x + d) - fun(x - d)) / (2 * step)
    return J


def _pid(gains) -> dict:
    if not hasattr(gains, "keys"):
        raise ValueError(f"gains must be a dict of gain names, got {type(gains).__name__}")
    other = {k: v for k, v in gains.items() if k not in PID_NAMES and float(v) != 0.0}
    if other:
        raise ValueError(f"gains {sorted(other)} have no state-feedback equivalent here (must be 0); "
                         f"allowed: {PID_NAMES}")
    out = {}
    for n in PID_NAMES:
        x = gains.get(n, 0.0)
        out[n] = validate.real(n, float(x)) if x is not None else 0.0
    return out


def _geometry(bike):
    par = getattr(bike, "params", None)
    if not par or not all(k in par for k in ("w", "c", "lam")):
        raise ValueError("bike.params must hold the geometry w (m), c (m), lam (rad): build the model "
                         "with WhippleModel.from_parameters")
    return float(par["w"]), float(par["c"]), float(par["lam"])
