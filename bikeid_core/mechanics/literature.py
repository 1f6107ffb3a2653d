"""Literature rider models of thesis Appendix A: van Lunteren–Stassen and LQR.

Appendix A of de Lange (2011) analyses two rider models from the literature:

* the van Lunteren–Stassen rider (van Lunteren & Stassen 1970; Stassen &
  van Lunteren 1973), which *prescribes* steer angle ``delta`` and rider lean
  angle ``theta`` as delayed lead filters of the roll angle ``phi`` acting on a
  one-degree-of-freedom roll equation (eq A-1..A-5, Tables A-1 and A-2);
* an infinite-horizon LQR for the Batavus Stratos with a leaning rider
  (three degrees of freedom, §A-2, eq A-16..A-22).

Sign convention: the roll equation is eq A-1,
``m11 phi'' + c11 phi' + k11 phi = T_phi - (N12 delta) - (N13 theta)``, and the
rider is ``delta = H_delta(s) phi``, ``theta = H_theta(s) phi`` (eq A-4, A-5 with
``e = -phi``), so the closed-loop characteristic function is

``D(s) + N12(s) H_delta(s) + N13(s) H_theta(s)``,

with ``D = m11 s^2 + c11 s + k11`` and ``N1j = m1j s^2 + c1j s + k1j``.  Delays
``exp(-tau s)`` multiply ``H_delta`` and ``H_theta``.

The printed coefficients of Tables A-1, A-2 and the §A-2 matrices are the *model
input* of these literature models: they are read from :mod:`bikeid_core.thesis.printed`
(the thesis's printed results, such as Table A-3, are compared in
:mod:`bikeid_core.report.lunteren_stassen`). Apart from that only numpy, scipy and
python-control are used.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import control
import numpy as np
import scipy.linalg

from bikeid_core import validate
from bikeid_core.thesis import printed

__all__ = [
    "published_model",
    "lqr_pid_gains",
    "V_LUNTEREN_STASSEN",
    "G",
    "STRATOS_M0",
    "STRATOS_C1",
    "STRATOS_K0",
    "STRATOS_K2",
    "RollEquation",
    "LSController",
    "TABLE_A1",
    "TABLE_A2",
    "lunteren_stassen_speed_coefficients",
    "stratos_roll_equation",
    "characteristic_polynomial",
    "roll_loop_poles",
    "roll_loop_poles_pade",
    "characteristic_function",
    "count_rhp_roots",
    "find_rhp_roots",
    "loop_frequency_response",
    "crossover_frequencies",
    "loop_slope",
    "lean_impulse",
    "rider_torque_response",
    "stratos_state_space",
    "lqr_gains",
]

#: Forward speed of all van Lunteren–Stassen experiments, 15 km/h (§A-1, printed; model input) [m/s].
V_LUNTEREN_STASSEN = printed.V_LUNTEREN_STASSEN_KMH / 3.6
#: Gravitational acceleration used for the Stratos coefficients [m/s^2].
G = 9.81

# Batavus Stratos with leaning rider, q = [phi, delta, theta] (§A-2 as printed; model input).
#: Mass matrix [kg m^2].
STRATOS_M0 = printed.STRATOS_MATRICES_A2["M0"]
#: Velocity-damping matrix C1 (multiplied by v) [kg m].
STRATOS_C1 = printed.STRATOS_MATRICES_A2["C1"]
#: Gravity stiffness matrix K0 (multiplied by g) [kg m].
STRATOS_K0 = printed.STRATOS_MATRICES_A2["K0"]
#: Velocity stiffness matrix K2 (multiplied by v^2) [kg].
STRATOS_K2 = printed.STRATOS_MATRICES_A2["K2"]


@dataclass(frozen=True)
class RollEquation:
    """Coefficients of the one-degree-of-freedom roll equation (eq A-1, Table A-2).

    Parameters
    ----------
    name : str
        Label, e.g. ``"lunteren_stassen"``.
    m11, c11, k11 : float
        Roll inertia [kg m^2], damping [N m s/rad], stiffness [N m/rad].
    m12, c12, k12 : float
        Steer-to-roll coupling: inertia [kg m^2], damping [N m s/rad],
        stiffness [N m/rad].
    m13, c13, k13 : float
        Lean-to-roll coupling, same units.

    Examples
    --------
    >>> TABLE_A2["stratos"].D.tolist() == [TABLE_A2["stratos"].m11, 0.0, TABLE_A2["stratos"].k11]
    True
    """

    name: str
    m11: float
    c11: float
    k11: float
    m12: float
    c12: float
    k12: float
    m13: float
    c13: float
    k13: float

    def __post_init__(self):
        for f in ("m11", "c11", "k11", "m12", "c12", "k12", "m13", "c13", "k13"):
            val = getattr(self, f)
            if not np.isfinite(val):
                raise ValueError(f"RollEquation {self.name!r}: {f}={val!r} must be finite")
        if self.m11 <= 0:
            raise ValueError(f"RollEquation {self.name!r}: m11={self.m11} must be positive")

    @property
    def D(self) -> np.ndarray:
        """``[m11, c11, k11]``: roll polynomial, highest power first."""
        return np.array([self.m11, self.c11, self.k11], dtype=float)

    @property
    def N12(self) -> np.ndarray:
        """``[m12, c12, k12]``: steer coupling polynomial."""
        return np.array([self.m12, self.c12, self.k12], dtype=float)

    @property
    def N13(self) -> np.ndarray:
        """``[m13, c13, k13]``: lean coupling polynomial."""
        return np.array([self.m13, self.c13, self.k13], dtype=float)

    def with_steer_sign_flipped(self) -> "RollEquation":
        """Return the equation with ``c12, k12`` negated (the published sign, Table A-2)."""
        return replace(self, name=self.name + "_published", c12=-self.c12, k12=-self.k12)


@dataclass(frozen=True)
class LSController:
    """A van Lunteren–Stassen rider (Table A-1).

    ``H_delta(s) = K_delta (1 + T_delta s) exp(-tau_delta s)`` [rad/rad] and
    ``H_theta(s) = K_theta (1 + T_theta s) exp(-tau_theta s)`` [rad/rad].

    Parameters
    ----------
    name : str
        ``"1969"`` or ``"1972"``.
    K_delta, T_delta, tau_delta : float
        Steer gain [-], lead time [s], delay [s].
    K_theta, T_theta, tau_theta : float
        Lean gain [-], lead time [s], delay [s].

    Examples
    --------
    >>> TABLE_A1["1972"].H_delta
    array([3.6])
    """

    name: str
    K_delta: float
    T_delta: float
    tau_delta: float
    K_theta: float
    T_theta: float
    tau_theta: float

    def __post_init__(self):
        for f in ("tau_delta", "tau_theta"):
            if not getattr(self, f) >= 0:
                raise ValueError(f"LSController {self.name!r}: {f}={getattr(self, f)!r} must be >= 0 s")

    @property
    def H_delta(self) -> np.ndarray:
        """Polynomial of the steer filter without delay, highest power first."""
        return np.trim_zeros(np.array([self.K_delta * self.T_delta, self.K_delta]), "f")

    @property
    def H_theta(self) -> np.ndarray:
        """Polynomial of the lean filter without delay, highest power first."""
        return np.trim_zeros(np.array([self.K_theta * self.T_theta, self.K_theta]), "f")

    def with_lean_sign_flipped(self) -> "LSController":
        """Return the controller with ``K_theta`` negated (the published sign, Table A-1)."""
        return replace(self, name=self.name + "_published", K_theta=-self.K_theta)


#: Table A-1 (corrected signs, as printed in the thesis; model input): the two riders.
TABLE_A1 = {name: LSController(name, **row) for name, row in printed.TABLE_A1.items()}

#: Table A-2 (corrected signs, as printed in the thesis; model input): the two bicycles.
TABLE_A2 = {name: RollEquation(name, **row) for name, row in printed.TABLE_A2.items()}


def lunteren_stassen_speed_coefficients(v: float = V_LUNTEREN_STASSEN, c12_per_v: float = 25.0,
                                        k12_per_v2: float = 57.5) -> RollEquation:
    """Lunteren–Stassen roll equation with speed-proportional steer coupling.

    The printed ``c12 = 104.2`` and ``k12 = 998.3`` of Table A-2 equal
    ``25.0 v`` and ``57.5 v^2`` at ``v = 15 km/h`` rounded to four digits; this
    function returns the unrounded values (a hypothesis of this book, supported by
    Table A-3 being reproduced to all printed digits with them; the 1970 paper was
    not available to confirm it).

    Parameters
    ----------
    v : float
        Forward speed [m/s].
    c12_per_v : float
        ``c12 / v`` [N s/rad].
    k12_per_v2 : float
        ``k12 / v^2`` [N s^2/(m rad)].

    Returns
    -------
    RollEquation

    References
    ----------
    Thesis Table A-2; van Lunteren & Stassen (1970).

    Examples
    --------
    >>> round(lunteren_stassen_speed_coefficients().c12, 3)
    104.167
    """
    v = validate.positive("v", v, unit="m/s")
    base = TABLE_A2["lunteren_stassen"]
    return replace(base, name="lunteren_stassen_unrounded", c12=c12_per_v * v, k12=k12_per_v2 * v**2)


def stratos_roll_equation(v: float = V_LUNTEREN_STASSEN, g: float = G) -> RollEquation:
    """Roll row of the Stratos 3-DOF model (§A-2) as a :class:`RollEquation`.

    ``[m1j, c1j, k1j] = [M0[0, j], v C1[0, j], g K0[0, j] + v^2 K2[0, j]]``.

    Parameters
    ----------
    v : float
        Forward speed [m/s].
    g : float
        Gravitational acceleration [m/s^2].

    Returns
    -------
    RollEquation

    References
    ----------
    Thesis §A-2 matrices and Table A-2 (which they reproduce to the printed digits).

    Examples
    --------
    >>> round(float(stratos_roll_equation().k12), 1)
    1305.6
    """
    v = validate.real("v", v, 0.0, unit="m/s")
    g = validate.positive("g", g, unit="m/s^2")
    C = v * STRATOS_C1[0]
    K = g * STRATOS_K0[0] + v**2 * STRATOS_K2[0]
    M = STRATOS_M0[0]
    return RollEquation("stratos_matrices", M[0], C[0], K[0], M[1], C[1], K[1], M[2], C[2], K[2])


def characteristic_polynomial(bike: RollEquation, rider: LSController, signs: str = "eq A-1") -> np.ndarray:
    """Closed-loop characteristic polynomial with the delays omitted.

    ``D + N12 H_delta + N13 H_theta`` with the minus signs of eq A-1 (``signs="eq A-1"``,
    eq A-4, A-5, A-9), or ``D - N12 H_delta - N13 H_theta`` with the plus signs printed in
    the entries of ``H_phi`` in eq A-2 (``signs="eq A-2"``).

    Parameters
    ----------
    bike : RollEquation
        Roll equation (Table A-2).
    rider : LSController
        Rider (Table A-1).
    signs : {"eq A-1", "eq A-2"}
        Which sign convention of the coupling terms.

    Returns
    -------
    ndarray, shape (n + 1,)
        Coefficients, highest power first (leading zeros trimmed with ``"eq A-1"``).

    References
    ----------
    Thesis eq A-1, A-2, A-9.

    Examples
    --------
    >>> characteristic_polynomial(TABLE_A2["stratos"], TABLE_A1["1972"]).round(3).tolist()
    [2.455, 143.78, 574.23, 3542.2]
    >>> characteristic_polynomial(TABLE_A2["stratos"], TABLE_A1["1972"], "eq A-2").round(3).tolist()
    [-2.455, 32.06, -574.23, -5156.0]
    """
    validate.choice("signs", signs, ("eq A-1", "eq A-2"))
    if signs == "eq A-2":
        return np.polyadd(bike.D, -np.polyadd(np.polymul(bike.N12, rider.H_delta),
                                              np.polymul(bike.N13, rider.H_theta)))
    p = np.polyadd(bike.D, np.polymul(bike.N12, rider.H_delta))
    return np.trim_zeros(np.polyadd(p, np.polymul(bike.N13, rider.H_theta)), "f")


def roll_loop_poles(bike: RollEquation, rider: LSController, signs: str = "eq A-1") -> np.ndarray:
    """Closed-loop poles with the delays omitted (Table A-3).

    Parameters
    ----------
    bike : RollEquation
        Roll equation (Table A-2).
    rider : LSController
        Rider (Table A-1).
    signs : {"eq A-1", "eq A-2"}
        Sign convention of the coupling terms, see :func:`characteristic_polynomial`.

    Returns
    -------
    ndarray of complex, shape (n,)
        Sorted by real part (most negative first), then imaginary part.

    References
    ----------
    Thesis eq A-9 and Table A-3.

    Examples
    --------
    >>> roll_loop_poles(TABLE_A2["lunteren_stassen"], TABLE_A1["1969"]).real.round(3)
    array([-23.954,  -1.23 ,  -0.731])
    """
    return _sort_poles(np.roots(characteristic_polynomial(bike, rider, signs)))


def roll_loop_poles_pade(bike: RollEquation, rider: LSController, order: int = 2) -> np.ndarray:
    """Closed-loop poles with each delay replaced by a Padé approximant.

    Parameters
    ----------
    bike : RollEquation
    rider : LSController
    order : int
        Padé order (numerator = denominator degree), >= 1.

    Returns
    -------
    ndarray of complex
        Poles sorted by real part, most positive last.

    References
    ----------
    Thesis §A-1-1 (delays of Table A-1), eq 4-42 (Padé).

    Examples
    --------
    >>> p = roll_loop_poles_pade(TABLE_A2["stratos"], TABLE_A1["1972"], 2)
    >>> bool(p.real.max() > 0)
    True
    """
    if int(order) != order or order < 1:
        raise ValueError(f"Padé order={order!r} must be a positive integer")
    n1, d1 = control.pade(rider.tau_delta, int(order))
    n2, d2 = control.pade(rider.tau_theta, int(order))
    p = np.polymul(bike.D, np.polymul(d1, d2))
    p = np.polyadd(p, np.polymul(np.polymul(bike.N12, rider.H_delta), np.polymul(n1, d2)))
    p = np.polyadd(p, np.polymul(np.polymul(bike.N13, rider.H_theta), np.polymul(n2, d1)))
    return _sort_poles(np.roots(np.trim_zeros(p, "f")))


def characteristic_function(bike: RollEquation, rider: LSController, s) -> np.ndarray:
    """Exact characteristic quasi-polynomial with the delays.

    ``Q(s) = D(s) + N12(s) H_delta(s) exp(-tau_delta s) + N13(s) H_theta(s) exp(-tau_theta s)``.

    Parameters
    ----------
    bike : RollEquation
    rider : LSController
    s : complex or array_like
        Laplace variable [rad/s].

    Returns
    -------
    ndarray of complex, shape of ``s``

    Examples
    --------
    >>> round(complex(characteristic_function(TABLE_A2["stratos"], TABLE_A1["1972"], 0.0)).real, 6)
    3542.2
    """
    s = np.asarray(s, dtype=complex)
    return (
        np.polyval(bike.D, s)
        + np.polyval(np.polymul(bike.N12, rider.H_delta), s) * np.exp(-rider.tau_delta * s)
        + np.polyval(np.polymul(bike.N13, rider.H_theta), s) * np.exp(-rider.tau_theta * s)
    )


def count_rhp_roots(bike: RollEquation, rider: LSController, omega_max: float,
                    re_max: float = 2000.0, n: int = 50_000) -> int:
    """Number of roots of :func:`characteristic_function` with ``0 < Re s < re_max``, ``|Im s| < omega_max``.

    Argument principle: the winding number of ``Q`` around the rectangle's
    boundary, sampled with ``n`` points per edge (phase unwrapped).

    Parameters
    ----------
    bike : RollEquation
    rider : LSController
    omega_max : float
        Half height of the rectangle [rad/s].
    re_max : float
        Right edge [1/s].
    n : int
        Samples per edge.

    Returns
    -------
    int

    Examples
    --------
    >>> count_rhp_roots(TABLE_A2["stratos"], replace(TABLE_A1["1972"], tau_delta=0, tau_theta=0), 100.0, 100.0, 20_000)
    0
    """
    if not (omega_max > 0 and re_max > 0):
        raise ValueError(f"omega_max={omega_max!r} and re_max={re_max!r} must be positive")
    x = np.linspace(0.0, 1.0, int(n))
    # counter-clockwise: up the imaginary axis (offset slightly right), across the top, down, back
    eps = 1e-9
    edges = [
        eps + 1j * (-omega_max + 2 * omega_max * x),
        eps + re_max * x + 1j * omega_max,
        re_max + 1j * (omega_max - 2 * omega_max * x),
        re_max - re_max * x - 1j * omega_max + eps,
    ]
    path = np.concatenate(edges)[::-1]  # reverse: the list above runs clockwise
    phase = np.unwrap(np.angle(characteristic_function(bike, rider, path)))
    return int(round((phase[-1] - phase[0]) / (2 * np.pi)))


def find_rhp_roots(bike: RollEquation, rider: LSController, omega_max: float,
                   re_max: float = 300.0, n_grid: int = 40) -> np.ndarray:
    """Roots of the exact quasi-polynomial in the right half plane (Newton from a grid).

    Parameters
    ----------
    bike : RollEquation
    rider : LSController
    omega_max : float
        Search ``0 <= Im s <= omega_max`` [rad/s] (roots come in conjugate pairs).
    re_max : float
        Search ``0 < Re s <= re_max`` [1/s].
    n_grid : int
        Start points per axis.

    Returns
    -------
    ndarray of complex
        Distinct roots with ``Re s > 0`` and ``Im s >= 0``, sorted by ``Im s``.

    Examples
    --------
    >>> r = find_rhp_roots(TABLE_A2["stratos"], TABLE_A1["1972"], 200.0)
    >>> bool(len(r) >= 1 and r.real.min() > 0)
    True
    """
    d0 = np.polyder(bike.D)
    a = np.polymul(bike.N12, rider.H_delta)
    b = np.polymul(bike.N13, rider.H_theta)
    da, db = np.polyder(a), np.polyder(b)
    t1, t2 = rider.tau_delta, rider.tau_theta
    re, im = np.meshgrid(np.linspace(0.5, re_max, n_grid), np.linspace(0.0, omega_max, n_grid))
    s = (re + 1j * im).ravel()
    with np.errstate(all="ignore"):
        for _ in range(60):
            e1, e2 = np.exp(-t1 * s), np.exp(-t2 * s)
            q = np.polyval(bike.D, s) + np.polyval(a, s) * e1 + np.polyval(b, s) * e2
            dq = (np.polyval(d0, s) + (np.polyval(da, s) - t1 * np.polyval(a, s)) * e1
                  + (np.polyval(db, s) - t2 * np.polyval(b, s)) * e2)
            s = s - q / dq
    ok = np.isfinite(s)
    s = s[ok]
    res = np.abs(characteristic_function(bike, rider, s)) / (1 + np.abs(s) ** 3)
    s = s[(res < 1e-8) & (s.real > 1e-6) & (s.imag >= -1e-9) & (s.imag <= omega_max)]
    s = np.where(np.abs(s.imag) < 1e-9, s.real + 0j, s)
    roots: list[complex] = []
    for z in s[np.argsort(s.imag)]:
        if not any(abs(z - r) < 1e-6 * (1 + abs(z)) for r in roots):
            roots.append(complex(z))
    return np.array(roots, dtype=complex)


def loop_frequency_response(bike: RollEquation, rider: LSController, omega,
                            delays: bool = True) -> np.ndarray:
    """Open-loop ``L(j omega) = C H_phi`` from error ``e`` to ``phi`` (eq A-13).

    ``L = (N12 H_delta + N13 H_theta) / D`` so that ``1 + L`` is the closed loop
    characteristic function divided by ``D``.

    Parameters
    ----------
    bike : RollEquation
    rider : LSController
    omega : array_like
        Angular frequencies [rad/s].
    delays : bool
        Include ``exp(-j omega tau)``.

    Returns
    -------
    ndarray of complex, shape of ``omega``

    References
    ----------
    Thesis eq A-12, A-13, Fig A-2.

    Examples
    --------
    >>> abs(loop_frequency_response(TABLE_A2["stratos"], TABLE_A1["1972"], [0.0])[0]).round(3)
    np.float64(5.39)
    """
    s = 1j * np.asarray(omega, dtype=float)
    t1 = rider.tau_delta if delays else 0.0
    t2 = rider.tau_theta if delays else 0.0
    num = (np.polyval(np.polymul(bike.N12, rider.H_delta), s) * np.exp(-t1 * s)
           + np.polyval(np.polymul(bike.N13, rider.H_theta), s) * np.exp(-t2 * s))
    return num / np.polyval(bike.D, s)


def crossover_frequencies(bike: RollEquation, rider: LSController,
                          omega_range=(0.01, 1000.0), delays: bool = False) -> np.ndarray:
    """Frequencies where ``|L(j omega)| = 1`` (eq A-12, Fig A-2).

    Parameters
    ----------
    bike : RollEquation
    rider : LSController
    omega_range : tuple of float
        Search interval [rad/s].
    delays : bool
        Include the delays (they change ``|L|`` because the two paths have
        different delays).

    Returns
    -------
    ndarray, shape (n_crossings,)
        Crossover frequencies [rad/s], ascending (Brent's method on a log grid).

    Examples
    --------
    >>> crossover_frequencies(TABLE_A2["stratos"], TABLE_A1["1972"]).round(2)
    array([ 5.81, 35.63])
    """
    import scipy.optimize

    def f(logw):
        return np.log(np.abs(loop_frequency_response(bike, rider, [np.exp(logw)], delays)[0]))

    grid = np.linspace(np.log(omega_range[0]), np.log(omega_range[1]), 2000)
    vals = np.log(np.abs(loop_frequency_response(bike, rider, np.exp(grid), delays)))
    idx = np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0]
    return np.array([np.exp(scipy.optimize.brentq(f, grid[i], grid[i + 1], xtol=1e-12)) for i in idx])


def loop_slope(bike: RollEquation, rider: LSController, omega: float, delays: bool = False,
               rel_step: float = 1e-3) -> float:
    """Slope ``d ln|L| / d ln omega`` of the open loop's magnitude at ``omega`` (Fig A-2).

    A central difference in ``ln omega`` with half-step ``rel_step``; McRuer's crossover model
    has slope -1 at the crossover.

    Parameters
    ----------
    bike : RollEquation
    rider : LSController
    omega : float
        Frequency [rad/s], > 0.
    delays : bool
        Include the delays.
    rel_step : float
        Half-step in ``ln omega``, > 0.

    Returns
    -------
    float
        The slope [-] (-1 for ``omega_c / (j omega)``).

    Examples
    --------
    >>> wc = crossover_frequencies(TABLE_A2["stratos"], TABLE_A1["1972"])[0]
    >>> round(loop_slope(TABLE_A2["stratos"], TABLE_A1["1972"], wc), 2)
    -1.85
    """
    omega = validate.positive("omega", omega, unit="rad/s")
    rel_step = validate.positive("rel_step", rel_step)
    mag = np.abs(loop_frequency_response(bike, rider, omega * np.exp([-rel_step, rel_step]), delays))
    return float(np.diff(np.log(mag))[0] / (2 * rel_step))


def lean_impulse(M: np.ndarray = STRATOS_M0) -> np.ndarray:
    """Velocity jump after a unit lean-torque impulse, ``qdot+ = M^-1 [0, 0, 1]`` (eq A-14).

    Parameters
    ----------
    M : ndarray, shape (3, 3)
        Mass matrix for ``q = [phi, delta, theta]`` [kg m^2].

    Returns
    -------
    ndarray, shape (3,)
        ``[phi_dot, delta_dot, theta_dot]`` [rad/s] per N m s.

    Examples
    --------
    >>> lean_impulse().round(4)
    array([-0.0979, -0.0858,  0.5597])
    """
    M = np.asarray(M, dtype=float)
    if M.shape != (3, 3):
        raise ValueError(f"mass matrix M must have shape (3, 3), got {M.shape}")
    return np.linalg.solve(M, np.array([0.0, 0.0, 1.0]))


def rider_torque_response(rider: LSController, omega, v: float = V_LUNTEREN_STASSEN,
                          g: float = G, delays: bool = False, matrices=None) -> np.ndarray:
    """Rider torques per unit roll error for the Stratos, eq A-15.

    ``[T_phi, T_delta, T_theta] = Z(s) [H_u; I] C e`` with the dynamic stiffness
    ``Z(s) = M0 s^2 + v C1 s + g K0 + v^2 K2`` and
    ``H_u = -[N12, N13] / D`` (the roll row of ``Z``; eq A-1), ``C = -[H_delta; H_theta]``.
    ``T_phi`` is zero by construction.

    Parameters
    ----------
    rider : LSController
    omega : array_like
        Angular frequencies [rad/s].
    v : float
        Forward speed [m/s].
    g : float
        Gravitational acceleration [m/s^2].
    delays : bool
        Include the rider delays.
    matrices : tuple of four ndarrays, shape (3, 3), optional
        ``(M0, C1, K0, K2)``; default the printed Stratos matrices.

    Returns
    -------
    ndarray of complex, shape (3, n_omega)
        ``T_phi/e, T_delta/e, T_theta/e`` [N m/rad].

    References
    ----------
    Thesis eq A-15 and Fig A-4.

    Examples
    --------
    >>> rider_torque_response(TABLE_A1["1972"], [0.0])[1:, 0].real.round(2)
    array([-30.37, 267.08])
    """
    w = np.asarray(omega, dtype=float)
    s = 1j * w
    t1 = rider.tau_delta if delays else 0.0
    t2 = rider.tau_theta if delays else 0.0
    c = -np.vstack([np.polyval(rider.H_delta, s) * np.exp(-t1 * s),
                    np.polyval(rider.H_theta, s) * np.exp(-t2 * s)])  # (2, n)
    if matrices is None:
        matrices = (STRATOS_M0, STRATOS_C1, STRATOS_K0, STRATOS_K2)
    M0, C1, K0, K2 = (np.asarray(m, dtype=float) for m in matrices)
    for name, m in zip(("M0", "C1", "K0", "K2"), (M0, C1, K0, K2)):
        if m.shape != (3, 3):
            raise ValueError(f"matrix {name} must have shape (3, 3), got {m.shape}")
    Z = (M0[:, :, None] * s**2 + v * C1[:, :, None] * s
         + (g * K0 + v**2 * K2)[:, :, None])  # (3, 3, n)
    Hu = -Z[0, 1:, :] / Z[0, 0, :]  # (2, n)
    q = np.vstack([np.sum(Hu * c, axis=0), c])  # (3, n): [phi, delta, theta] / e
    return np.einsum("ijn,jn->in", Z, q)


def stratos_state_space(v: float, g: float = G) -> tuple[np.ndarray, np.ndarray]:
    """State-space matrices of the Stratos with rider lean (eq A-16, eq 2-9).

    ``x = [phi_dot, delta_dot, theta_dot, phi, delta, theta]``, ``u = [T_delta, T_theta]``.

    Parameters
    ----------
    v : float
        Forward speed [m/s].
    g : float
        Gravitational acceleration [m/s^2].

    Returns
    -------
    A : ndarray, shape (6, 6)
    B : ndarray, shape (6, 2)

    Examples
    --------
    >>> A, B = stratos_state_space(4.0)
    >>> A.shape, B.shape
    ((6, 6), (6, 2))
    """
    v = validate.real("v", v, unit="m/s")
    g = validate.positive("g", g, unit="m/s^2")
    Minv = np.linalg.inv(STRATOS_M0)
    K = g * STRATOS_K0 + v**2 * STRATOS_K2
    A = np.block([[-Minv @ (v * STRATOS_C1), -Minv @ K], [np.eye(3), np.zeros((3, 3))]])
    B = np.vstack([Minv[:, 1:], np.zeros((3, 2))])
    return A, B


def lqr_gains(v: float, phi_max: float = printed.EQ_A19_A20["phi_max"],
              T_delta_max: float = printed.EQ_A19_A20["T_delta_max"],
              T_theta_max: float = printed.EQ_A19_A20["T_theta_max"], g: float = G,
              gain: str = "lqr") -> tuple[np.ndarray, np.ndarray]:
    """Infinite-horizon LQR for the Stratos with rider lean (eq A-18..A-22).

    ``Q = diag(0, 0, 0, phi_max^-2, 0, 0)``, ``R = diag(T_delta_max^-2, T_theta_max^-2)``
    (eq A-19, A-20; the default scales are the printed ones, a model input),
    ``u = -K x`` with the LQR gain ``K = R^-1 B^T P`` (``gain="lqr"``) or the formula
    printed in eq A-21, ``K = R B^T P`` (``gain="eq A-21"``); ``P`` solves the algebraic
    Riccati equation.

    Parameters
    ----------
    v : float
        Forward speed [m/s], finite.
    phi_max : float
        Roll angle scale [rad], > 0.
    T_delta_max, T_theta_max : float
        Torque scales [N m], > 0.
    g : float
        Gravitational acceleration [m/s^2].
    gain : {"lqr", "eq A-21"}
        Gain formula.

    Returns
    -------
    K : ndarray, shape (2, 6)
        Gains; rows ``T_delta, T_theta``; columns as the state
        (N m s/rad for rates, N m/rad for angles).
    poles : ndarray of complex, shape (6,)
        Closed-loop poles ``eig(A - B K)`` [1/s].

    References
    ----------
    Thesis eq A-18 to A-22.

    Examples
    --------
    >>> K, p = lqr_gains(4.0)
    >>> bool(p.real.max() < 0)
    True
    >>> K21, _ = lqr_gains(4.0, gain="eq A-21")
    >>> round(float(K[0, 3] / K21[0, 3]), 6)   # 1 / R^2 with R = I/4
    16.0
    """
    validate.choice("gain", gain, ("lqr", "eq A-21"))
    phi_max = validate.positive("phi_max", phi_max, unit="rad")
    T_delta_max = validate.positive("T_delta_max", T_delta_max, unit="N m")
    T_theta_max = validate.positive("T_theta_max", T_theta_max, unit="N m")
    A, B = stratos_state_space(v, g)
    Q = np.zeros((6, 6))
    Q[3, 3] = phi_max**-2
    R = np.diag([T_delta_max**-2, T_theta_max**-2])
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ P) if gain == "lqr" else R @ B.T @ P
    return K, _sort_poles(np.linalg.eigvals(A - B @ K))


def _sort_poles(p: np.ndarray) -> np.ndarray:
    """Sort by real part, then by imaginary part (positive first), with exact-real cleanup."""
    p = np.asarray(p, dtype=complex)
    p = np.where(np.abs(p.imag) < 1e-10 * (1 + np.abs(p)), p.real + 0j, p)
    return p[np.lexsort((-p.imag, np.round(p.real, 9)))]


#: LQR state column of each PID gain of the thesis (``k = -K[T_delta, column]``).
LQR_PID_COLUMN = {"k_phi_p": 3, "k_phi_d": 0, "k_delta_p": 4, "k_delta_d": 1}


def lqr_pid_gains(v: float) -> dict[str, float]:
    """The Stratos LQR steer-torque gains read as the rider model's PID gains (§A-2-1).

    ``k_phi_p = -K[T_delta, phi]``, ``k_phi_d = -K[T_delta, phi_dot]``,
    ``k_delta_p = -K[T_delta, delta]``, ``k_delta_d = -K[T_delta, delta_dot]`` with ``K`` of
    :func:`lqr_gains` (``u = -K x``).

    Parameters
    ----------
    v : float
        Forward speed [m/s], finite.

    Returns
    -------
    dict
        Gain name (:data:`LQR_PID_COLUMN`) -> value [N m/rad or N m s/rad].

    Examples
    --------
    >>> sorted(lqr_pid_gains(4.0))
    ['k_delta_d', 'k_delta_p', 'k_phi_d', 'k_phi_p']
    """
    K, _ = lqr_gains(v)
    return {name: float(-K[0, col]) for name, col in LQR_PID_COLUMN.items()}


def published_model(bike: str, rider: str) -> tuple[RollEquation, LSController]:
    """Bicycle and rider with the signs as originally published (the thesis's corrections undone).

    The thesis flips ``c12, k12`` of the Lunteren–Stassen bicycle and ``K_theta`` of both
    riders; the Stratos coefficients come from the thesis's own model, so only its rider's
    lean sign is undone.

    Parameters
    ----------
    bike : {"lunteren_stassen", "stratos"}
    rider : {"1969", "1972"}

    Returns
    -------
    tuple of RollEquation and LSController

    Examples
    --------
    >>> b, r = published_model("lunteren_stassen", "1969")
    >>> b.c12 == -TABLE_A2["lunteren_stassen"].c12, r.K_theta == -TABLE_A1["1969"].K_theta
    (True, True)
    """
    validate.choice("bike", bike, TABLE_A2)
    validate.choice("rider", rider, TABLE_A1)
    b, r = TABLE_A2[bike], TABLE_A1[rider]
    if bike == "lunteren_stassen":
        b = b.with_steer_sign_flipped()
    return b, r.with_lean_sign_flipped()
