"""Double inverted pendulum on a cart, thesis Appendix C.

A cart (lateral displacement ``u``) carries a base pendulum (absolute angle
``phi``, the bicycle frame) with a second pendulum on top (angle ``theta``
*relative* to the base, the rider). Both are uniform rods, ``J_i = m_i l_i^2 / 12``.
The Lagrange equations are derived symbolically (sympy) and linearised about the
upright position, giving ``M q'' + C q' + K q = f`` with ``q = [u, phi, theta]`` and
``f = [F_u, T_phi, T_theta]`` (eq C-1..C-5). Two LQR problems follow: the cart
accelerating into the fall with ``theta = 0`` (§C-1) and the pendulum balanced by the
relative "lean" torque alone with the cart fixed (§C-2).

The thesis gives no masses or lengths; :class:`PendulumParameters` holds the values
this book chooses (documented there), so gains are not comparable with eq C-12.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.linalg
import scipy.signal
import sympy as sm

from bikeid_core import validate
from bikeid_core.thesis import printed  # only for printed_matrices: the printed eq C-3, C-4 as sympy

__all__ = [
    "PendulumParameters",
    "derive_equations",
    "matrices",
    "reduce",
    "cart_lqr",
    "lean_lqr",
    "simulate_lean_noise",
    "coupling",
    "printed_matrices",
    "printed_difference",
]


@dataclass(frozen=True)
class PendulumParameters:
    """Masses, lengths and gravity of the double pendulum on a cart.

    The defaults are this book's choice (the thesis gives none): a base pendulum
    standing for bicycle plus the rider's legs and pelvis, 1 m long and 50 kg, and
    an upper pendulum for the rider's trunk, head and arms, 0.6 m and 40 kg.

    Parameters
    ----------
    m1 : float
        Base pendulum mass [kg].
    l1 : float
        Base pendulum length [m].
    m2 : float
        Upper pendulum mass [kg].
    l2 : float
        Upper pendulum length [m].
    g : float
        Gravitational acceleration [m/s^2].

    Examples
    --------
    >>> PendulumParameters().m1
    50.0
    """

    m1: float = 50.0
    l1: float = 1.0
    m2: float = 40.0
    l2: float = 0.6
    g: float = 9.81

    def __post_init__(self):
        units = {"m1": "kg", "l1": "m", "m2": "kg", "l2": "m", "g": "m/s^2"}
        for name, unit in units.items():
            object.__setattr__(self, name, validate.positive(f"PendulumParameters.{name}", getattr(self, name), unit))


@lru_cache(maxsize=2)
def derive_equations(printed_coordinates: bool = False) -> dict:
    """Derive the linearised equations of motion with sympy (eq C-1..C-5).

    Parameters
    ----------
    printed_coordinates : bool
        Use the upper mass-centre coordinates exactly as printed in the thesis,
        ``x2 = l1/2 sin(theta) + l1 sin(phi) + u``, ``y2 = l1/2 cos(theta) + l1 cos(phi)``,
        instead of the consistent ``x2 = l2/2 sin(phi + theta) + l1 sin(phi) + u``.

    Returns
    -------
    dict
        ``"M"``, ``"C"``, ``"K"``: sympy 3x3 matrices in the symbols
        ``m1, l1, m2, l2, g`` (``"symbols"``); ``"T"``, ``"V"``: energies.

    References
    ----------
    Thesis eq C-1..C-5.

    Examples
    --------
    >>> eq = derive_equations()
    >>> eq["M"].shape
    (3, 3)
    """
    m1, l1, m2, l2, g = sm.symbols("m1 l1 m2 l2 g", positive=True)
    q = sm.Matrix(sm.symbols("u phi theta"))
    qd = sm.Matrix(sm.symbols("u_d phi_d theta_d"))
    qdd = sm.Matrix(sm.symbols("u_dd phi_dd theta_dd"))
    u, phi, theta = q
    x1 = l1 / 2 * sm.sin(phi) + u
    y1 = l1 / 2 * sm.cos(phi)
    if printed_coordinates:
        x2 = l1 / 2 * sm.sin(theta) + l1 * sm.sin(phi) + u
        y2 = l1 / 2 * sm.cos(theta) + l1 * sm.cos(phi)
    else:
        x2 = l2 / 2 * sm.sin(phi + theta) + l1 * sm.sin(phi) + u
        y2 = l2 / 2 * sm.cos(phi + theta) + l1 * sm.cos(phi)

    def rate(expr):  # total time derivative of a function of q
        return sum(expr.diff(qi) * qdi for qi, qdi in zip(q, qd))

    J1, J2 = m1 * l1**2 / 12, m2 * l2**2 / 12
    T = (m1 * (rate(x1) ** 2 + rate(y1) ** 2) / 2 + m2 * (rate(x2) ** 2 + rate(y2) ** 2) / 2
         + J1 * qd[1] ** 2 / 2 + J2 * (qd[1] + qd[2]) ** 2 / 2)
    V = m1 * g * y1 + m2 * g * y2
    Lag = T - V
    # Lagrange: d/dt(dL/dqd_i) - dL/dq_i, with d/dt expanded by the chain rule
    eom = sm.Matrix([
        sum(Lag.diff(qdi).diff(qdj) * qddj + Lag.diff(qdi).diff(qj) * qdj
            for qj, qdj, qddj in zip(q, qd, qdd)) - Lag.diff(qi)
        for qi, qdi in zip(q, qd)
    ])
    zero = {a: 0 for a in (*q, *qd, *qdd)}
    rest = {a: 0 for a in (*qd, *qdd)}
    M = eom.jacobian(qdd).subs(zero)
    C = eom.subs({a: 0 for a in qdd}).jacobian(qd).subs(zero)
    K = eom.subs(rest).jacobian(q).subs(zero)
    simp = lambda A: A.applyfunc(sm.expand)  # noqa: E731  (polynomials after linearisation)
    return {"M": simp(M), "C": simp(C), "K": simp(K), "T": T, "V": V, "symbols": (m1, l1, m2, l2, g)}


def matrices(par: PendulumParameters = PendulumParameters()) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Numeric ``M, C, K`` (3x3) for ``q = [u, phi, theta]``.

    Parameters
    ----------
    par : PendulumParameters

    Returns
    -------
    M : ndarray, shape (3, 3)
        [kg], [kg m], [kg m^2] blocks.
    C : ndarray, shape (3, 3)
        Zero.
    K : ndarray, shape (3, 3)
        [N m/rad] (negative: unstable upright).

    Examples
    --------
    >>> M, C, K = matrices()
    >>> float(M[0, 0])
    90.0
    """
    _check_par(par)
    eq = derive_equations()
    vals = dict(zip(eq["symbols"], (par.m1, par.l1, par.m2, par.l2, par.g)))
    return tuple(np.array(eq[k].subs(vals), dtype=float) for k in ("M", "C", "K"))


def reduce(M: np.ndarray, C: np.ndarray, K: np.ndarray, T: np.ndarray):
    """Project the equations onto ``q = T q~``: ``T^T M T`` etc. (eq C-6, C-7, C-9, C-10).

    Parameters
    ----------
    M, C, K : ndarray, shape (n, n)
    T : ndarray, shape (n, m)
        Reduction matrix.

    Returns
    -------
    tuple of three ndarrays, shape (m, m)

    Examples
    --------
    >>> M, C, K = matrices()
    >>> reduce(M, C, K, np.eye(3)[:, :2])[0].shape
    (2, 2)
    """
    T = np.asarray(T, dtype=float)
    if T.ndim != 2 or T.shape[0] != np.shape(M)[0]:
        raise ValueError(f"reduction matrix T must have shape ({np.shape(M)[0]}, m), got {T.shape}")
    return tuple(T.T @ np.asarray(X, dtype=float) @ T for X in (M, C, K))


def cart_lqr(par: PendulumParameters = PendulumParameters(), q_u: float = 0.01, q_phi: float = 1.0,
             r: float = 1.0):
    """LQR of §C-1: the cart accelerates into the fall, rider rigid (``theta = 0``).

    State ``x = [u_dot, phi_dot, u, phi]``, input the cart force ``F_u`` [N],
    ``Q = diag(0, 0, q_u, q_phi)``, ``R = r``. The thesis gives no weights for §C-1;
    the small ``q_u`` makes the cart position detectable (without it the Riccati
    equation has no stabilising solution).

    Parameters
    ----------
    par : PendulumParameters
    q_u : float
        Weight on the cart position [1/m^2].
    q_phi : float
        Weight on the base angle [1/rad^2].
    r : float
        Weight on the force [1/N^2].

    Returns
    -------
    K : ndarray, shape (1, 4)
        Gains of ``F_u = -K x`` ([N s/m, N s/rad, N/m, N/rad]).
    poles : ndarray of complex, shape (4,)
    A, B : ndarray
        State-space matrices, shapes (4, 4), (4, 1).

    Examples
    --------
    >>> K, p, A, B = cart_lqr()
    >>> bool(p.real.max() < 0 and K[0, 3] < 0)
    True
    """
    _check_par(par)
    q_u = validate.positive("q_u", q_u, unit="1/m^2")
    q_phi = validate.real("q_phi", q_phi, 0.0, unit="1/rad^2")
    r = validate.positive("r", r, unit="1/N^2")
    T = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    A, B = _state_space(*reduce(*matrices(par), T), np.array([[1.0], [0.0]]))
    return (*_lqr(A, B, np.diag([0.0, 0.0, q_u, q_phi]), np.array([[r]])), A, B)


def lean_lqr(par: PendulumParameters = PendulumParameters(), Q=None, R=None):
    """LQR of §C-2: balance by the relative (lean) torque ``T_theta`` only, cart fixed.

    State ``x = [phi_dot, theta_dot, phi, theta]``; default weights of §C-2,
    ``Q = diag(0, 0, 1, 0)`` (base angle), ``R = [1]``.

    Parameters
    ----------
    par : PendulumParameters
    Q : ndarray, shape (4, 4), optional
    R : ndarray, shape (1, 1), optional

    Returns
    -------
    K : ndarray, shape (1, 4)
        Gains of ``T_theta = -K x`` ([N m s/rad, N m s/rad, N m/rad, N m/rad]).
    poles : ndarray of complex, shape (4,)
    A, B : ndarray
        State-space matrices, shapes (4, 4), (4, 1); ``B`` for ``T_theta``.

    References
    ----------
    Thesis §C-2, eq C-11, C-12.

    Examples
    --------
    >>> K, p, A, B = lean_lqr()
    >>> bool(p.real.max() < 0)
    True
    """
    _check_par(par)
    Q = np.diag([0.0, 0.0, 1.0, 0.0]) if Q is None else validate.finite_array("Q", Q)
    R = np.array([[1.0]]) if R is None else np.atleast_2d(validate.finite_array("R", R))
    if Q.shape != (4, 4) or R.shape != (1, 1):
        raise ValueError(f"Q must be (4, 4) and R (1, 1); got {Q.shape} and {R.shape}")
    T = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    A, B = _state_space(*reduce(*matrices(par), T), np.array([[0.0], [1.0]]))
    return (*_lqr(A, B, Q, R), A, B)


def simulate_lean_noise(par: PendulumParameters = PendulumParameters(), duration: float = 20.0,
                        fs: float = 100.0, sigma: float = 10.0, seed: int = 2011):
    """Closed-loop response of the §C-2 lean LQR to a white-noise torque on the base (Fig C-2).

    The disturbance ``T_phi`` (zero-order hold, standard deviation ``sigma``) acts on
    the base pendulum, i.e. the generalised force of ``phi``.

    Parameters
    ----------
    par : PendulumParameters
    duration : float
        Simulated time [s].
    fs : float
        Sample rate of the disturbance and output [Hz].
    sigma : float
        Standard deviation of ``T_phi`` [N m].
    seed : int
        Seed for ``numpy.random.default_rng``.

    Returns
    -------
    dict
        ``t`` [s], ``phi``, ``theta`` [rad], ``T_theta``, ``T_phi`` [N m], all shape (n,).

    Examples
    --------
    >>> out = simulate_lean_noise(duration=1.0)
    >>> out["phi"].shape
    (100,)
    """
    _check_par(par)
    duration = validate.positive("duration", duration, unit="s")
    fs = validate.positive("fs", fs, unit="Hz")
    sigma = validate.real("sigma", sigma, 0.0, unit="N m")
    seed = validate.integer("seed", seed, 0)
    K, _, A, B = lean_lqr(par)
    Mr = reduce(*matrices(par), np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))[0]
    Bw = np.vstack([np.linalg.solve(Mr, [[1.0], [0.0]]), np.zeros((2, 1))])
    n = int(round(duration * fs))
    rng = np.random.default_rng(seed)
    w = sigma * rng.standard_normal(n)
    Acl = A - B @ K
    Ad, Bd, *_ = scipy.signal.cont2discrete((Acl, Bw, np.eye(4), np.zeros((4, 1))), 1.0 / fs, method="zoh")
    # x[k+1] = Ad x[k] + Bd w[k], in modal coordinates with one first-order filter per mode
    x = _lsim_discrete(Ad, Bd[:, 0], w)
    t = np.arange(n) / fs
    return {"t": t, "phi": x[:, 2], "theta": x[:, 3], "T_theta": -(x @ K.T)[:, 0], "T_phi": w}


def coupling(out: dict) -> tuple[float, float]:
    """Correlation coefficient and least-squares slope of ``theta`` on ``phi``.

    Parameters
    ----------
    out : dict
        Output of :func:`simulate_lean_noise`.

    Returns
    -------
    rho : float
        Correlation coefficient of ``phi`` and ``theta`` [-].
    slope : float
        ``theta ~ slope * phi`` [rad/rad].

    Examples
    --------
    >>> rho, slope = coupling(simulate_lean_noise(duration=5.0))
    >>> bool(rho < 0 and slope < 0)
    True
    """
    phi, theta = np.asarray(out["phi"]), np.asarray(out["theta"])
    rho = float(np.corrcoef(phi, theta)[0, 1])
    slope = float(phi @ theta / (phi @ phi))
    return rho, slope


def _check_par(par):
    if not isinstance(par, PendulumParameters):
        raise TypeError(f"par must be a PendulumParameters, got {type(par).__name__}")
    return par


def _state_space(M, C, K, F):
    """``x = [q_dot, q]``, ``x_dot = A x + B f`` with input map ``F`` (n, m)."""
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[-Minv @ C, -Minv @ K], [np.eye(n), np.zeros((n, n))]])
    B = np.vstack([Minv @ F, np.zeros((n, F.shape[1]))])
    return A, B


def _lqr(A, B, Q, R):
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ P)
    p = np.linalg.eigvals(A - B @ K)
    return K, p[np.lexsort((-p.imag, np.round(p.real, 9)))]


def _lsim_discrete(Ad, bd, w):
    """States of ``x[k+1] = Ad x[k] + bd w[k]``, ``x[0] = 0``; returns shape (n, 4)."""
    lam, V = np.linalg.eig(Ad)
    c = np.linalg.solve(V, bd.astype(complex))
    z = np.stack([scipy.signal.lfilter([0.0, ci], [1.0, -li], w.astype(complex)) for li, ci in zip(lam, c)], axis=1)
    return (z @ V.T).real


def printed_matrices() -> dict:
    """The mass and stiffness matrices as printed in the thesis (eq C-3, C-4).

    Returns
    -------
    dict
        ``"M"``, ``"C"``, ``"K"``: sympy 3x3 matrices in the symbols of
        :func:`bikeid_core.mechanics.pendulum.derive_equations` (``C`` is zero).

    Examples
    --------
    >>> printed_matrices()["K"][0, 0]
    0
    """
    symbols = derive_equations()["symbols"]
    names = {str(x): x for x in symbols}

    def parse(rows):
        return sm.Matrix([[sm.sympify(e, locals=names) for e in row] for row in rows])

    return {"M": parse(printed.EQ_C3_C4["M"]), "C": sm.zeros(3, 3), "K": parse(printed.EQ_C3_C4["K"])}


def printed_difference(printed_coordinates: bool = False) -> dict:
    """Derived minus printed matrices of eq C-3, C-4, simplified (sympy).

    Zero matrices mean the derivation reproduces the print exactly.

    Parameters
    ----------
    printed_coordinates : bool, default False
        Derive with the mass-centre coordinates of the upper pendulum as printed
        (:func:`derive_equations`) instead of the consistent ones.

    Returns
    -------
    dict
        ``"M"``, ``"C"``, ``"K"``: sympy 3x3 matrices, derived minus printed.

    Examples
    --------
    >>> d = printed_difference()
    >>> all(d[k] == sm.zeros(3, 3) for k in ("M", "C", "K"))
    True
    """
    derived, pr = derive_equations(printed_coordinates=printed_coordinates), printed_matrices()
    return {k: sm.simplify(derived[k] - pr[k]) for k in ("M", "C", "K")}
