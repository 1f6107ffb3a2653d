"""Parametric rider model (thesis chapter 2-2, eq 2-13 to 2-20).

The rider steers with torque ``u = T_delta_u`` computed from the roll and steer
angles ``y = [phi, delta]`` (eq 2-13, sign convention u = +K y, so a positive
``k_phi_p`` steers into the fall):

.. math::

    K(s) = G_{nm}(s)\\, G_\\tau(s)\\, [K_\\phi(s),\\; K_\\delta(s)],\\qquad
    K_\\phi(s) = k_{\\phi p} + k_{\\phi i}/s + k_{\\phi d} s + k_{\\phi dd} s^2

(same for delta), with neuromuscular lag (eq 2-17, with the ``s`` the printed
equation lacks)

.. math:: G_{nm}(s) = \\frac{\\omega_c^2}{s^2 + 2\\zeta\\omega_c s + \\omega_c^2}

and transport delay ``G_tau = exp(-tau_d s)`` (eq 2-18), either ignored, replaced
by a Padé approximation (eq 4-42) or, in discrete time, an exact integer
number of samples (see :mod:`bikeid_core.models.loop`).

References
----------
de Lange (2011), MSc thesis TU Delft, section 2-2 and eq 4-42;
de Vlugt et al. (2003); Happee et al. (2009); McRuer & Jex (1967).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from bikeid_core.thesis import printed

__all__ = [
    "GAIN_NAMES",
    "FOUR_GAINS",
    "GAIN_UNITS",
    "OMEGA_C",
    "ZETA",
    "TAU_D_PRINTED",
    "DELAY_KINDS",
    "RiderGains",
    "RiderModel",
    "neuromuscular_lag",
    "pade_delay",
    "neuromuscular_matrices",
    "pade_matrices",
]

#: The eight feedback gains of eq 2-20, in thesis order.
GAIN_NAMES = ("k_phi_p", "k_phi_i", "k_phi_d", "k_phi_dd",
              "k_delta_p", "k_delta_i", "k_delta_d", "k_delta_dd")
#: The reduced four-gain rider model: roll-angle proportional and derivative, steer-angle integral
#: and derivative gains, the structure the thesis selects for run 105 (Table 4-1) and the 2013 paper
#: identifies for every run (its Table 2); a subset of :data:`GAIN_NAMES`, in that order.
FOUR_GAINS = ("k_phi_p", "k_phi_d", "k_delta_i", "k_delta_d")
#: Units of the gains, same order as :data:`GAIN_NAMES`.
GAIN_UNITS = ("N m/rad", "N m/(rad s)", "N m s/rad", "N m s^2/rad",
              "N m/rad", "N m/(rad s)", "N m s/rad", "N m s^2/rad")
#: Neuromuscular cut-off frequency (rad/s): 2 pi times the f_c printed below eq 2-17 (a model input).
OMEGA_C = printed.NEUROMUSCULAR_EQ_2_17["f_c"] * 2.0 * math.pi
#: Damping ratio used in this book (the printed one, ``printed.NEUROMUSCULAR_EQ_2_17["zeta"]``, is an
#: erratum): the value that reproduces thesis Table 4-2
#: (determined in the system-description chapter, see erratum ``zeta-table-4-2``).
ZETA = 1.0 / math.sqrt(2.0)
#: Transport delay printed below eq 2-18 (s); the models' default delay (a model input).
TAU_D_PRINTED = printed.TAU_D_EQ_2_18
#: Allowed values of :attr:`RiderModel.delay`.
DELAY_KINDS = ("none", "pade", "exact")


@dataclass(frozen=True)
class RiderGains:
    """The eight rider feedback gains of eq 2-15, 2-16 and 2-20.

    Parameters
    ----------
    k_phi_p : float
        Roll angle gain (N m/rad).
    k_phi_i : float
        Roll angle integral gain (N m/(rad s)).
    k_phi_d : float
        Roll rate gain (N m s/rad).
    k_phi_dd : float
        Roll acceleration gain (N m s^2/rad).
    k_delta_p : float
        Steer angle gain (N m/rad).
    k_delta_i : float
        Steer angle integral gain (N m/(rad s)).
    k_delta_d : float
        Steer rate gain (N m s/rad).
    k_delta_dd : float
        Steer acceleration gain (N m s^2/rad).

    References
    ----------
    Thesis eq 2-15, 2-16, 2-20.

    Examples
    --------
    >>> g = RiderGains(k_phi_p=50.0, k_phi_d=40.0)
    >>> g.as_array()[:3].tolist()
    [50.0, 0.0, 40.0]
    >>> RiderGains.from_array(g.as_array()) == g
    True
    >>> g.replace(k_phi_p=0.0).k_phi_p
    0.0
    """

    k_phi_p: float = 0.0
    k_phi_i: float = 0.0
    k_phi_d: float = 0.0
    k_phi_dd: float = 0.0
    k_delta_p: float = 0.0
    k_delta_i: float = 0.0
    k_delta_d: float = 0.0
    k_delta_dd: float = 0.0

    def __post_init__(self):
        for name in GAIN_NAMES:
            value = getattr(self, name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"gain {name!r} must be a real number, got {value!r}") from None
            if not math.isfinite(value):
                raise ValueError(f"gain {name!r} must be finite, got {value}")
            object.__setattr__(self, name, value)

    def as_array(self) -> np.ndarray:
        """Gains as an array.

        Returns
        -------
        ndarray, shape (8,)
            In :data:`GAIN_NAMES` order (units :data:`GAIN_UNITS`).
        """
        return np.array([getattr(self, n) for n in GAIN_NAMES], dtype=float)

    @classmethod
    def from_array(cls, a) -> "RiderGains":
        """Gains from an array.

        Parameters
        ----------
        a : array_like, shape (8,)
            Gains in :data:`GAIN_NAMES` order (units :data:`GAIN_UNITS`).

        Returns
        -------
        RiderGains

        Raises
        ------
        ValueError
            If ``a`` does not have shape (8,) or holds non-finite values.
        """
        a = np.asarray(a, dtype=float)
        if a.shape != (len(GAIN_NAMES),):
            raise ValueError(f"gain array must have shape (8,) in order {GAIN_NAMES}, got {a.shape}")
        return cls(*(float(x) for x in a))

    def replace(self, **kw) -> "RiderGains":
        """Copy with some gains replaced.

        Parameters
        ----------
        **kw : float
            New values, keyed by names from :data:`GAIN_NAMES`.

        Returns
        -------
        RiderGains
        """
        unknown = set(kw) - set(GAIN_NAMES)
        if unknown:
            raise ValueError(f"unknown gain name(s) {sorted(unknown)}; valid: {GAIN_NAMES}")
        return dataclasses.replace(self, **kw)

    def as_dict(self) -> dict[str, float]:
        """Gains as a dict keyed by :data:`GAIN_NAMES` (in that order)."""
        return {n: getattr(self, n) for n in GAIN_NAMES}


@dataclass(frozen=True)
class RiderModel:
    """Rider controller K(s) of eq 2-19: gains, neuromuscular lag and delay.

    Parameters
    ----------
    gains : RiderGains
        Feedback gains (eq 2-20).
    omega_c : float, optional
        Neuromuscular cut-off frequency (rad/s), > 0; default :data:`OMEGA_C`.
    zeta : float, optional
        Neuromuscular damping ratio (-), > 0; default :data:`ZETA`.
    tau_d : float, optional
        Transport delay (s), >= 0; must be 0 when ``delay == "none"``.
    delay : {"none", "pade", "exact"}, optional
        How the delay is modelled: ignored (tau_d must be 0), Padé
        approximation of order ``pade_order`` (eq 4-42 for order 2), or an
        exact integer number of samples ``round(tau_d * fs)`` in discrete time.
    pade_order : int, optional
        Order of the Padé approximation (>= 1), default 2.

    References
    ----------
    Thesis eq 2-17 to 2-19, 4-42.

    Examples
    --------
    >>> rider = RiderModel(RiderGains(k_phi_p=50.0, k_phi_d=40.0))
    >>> rider.frequency_response([0.0]).round(6).tolist()
    [[(50+0j), 0j]]
    """

    gains: RiderGains
    omega_c: float = OMEGA_C
    zeta: float = ZETA
    tau_d: float = 0.0
    delay: str = "none"
    pade_order: int = 2

    def __post_init__(self):
        if not isinstance(self.gains, RiderGains):
            raise ValueError(f"gains must be a RiderGains instance, got {type(self.gains).__name__}")
        omega_c, zeta = _check_nm(self.omega_c, self.zeta)
        object.__setattr__(self, "omega_c", omega_c)
        object.__setattr__(self, "zeta", zeta)
        tau_d = _check_tau(self.tau_d)
        object.__setattr__(self, "tau_d", tau_d)
        if self.delay not in DELAY_KINDS:
            raise ValueError(f"delay must be one of {DELAY_KINDS}, got {self.delay!r}")
        if self.delay == "none" and tau_d != 0.0:
            raise ValueError(
                f"tau_d={tau_d} s given with delay='none'; use delay='pade' or 'exact', or tau_d=0")
        if isinstance(self.pade_order, bool) or int(self.pade_order) != self.pade_order or self.pade_order < 1:
            raise ValueError(f"pade_order must be an integer >= 1, got {self.pade_order!r}")
        object.__setattr__(self, "pade_order", int(self.pade_order))

    def replace(self, **kw) -> "RiderModel":
        """Copy with fields replaced and re-validated.

        Parameters
        ----------
        **kw
            Field values, e.g. ``gains=...``, ``zeta=...``, ``tau_d=..., delay="pade"``.

        Returns
        -------
        RiderModel
        """
        return dataclasses.replace(self, **kw)

    def frequency_response(self, omega) -> np.ndarray:
        """K(j omega) of eq 2-19, evaluated pointwise.

        The delay is exp(-j omega tau_d) for ``"exact"``, the Padé
        approximation for ``"pade"`` and 1 for ``"none"``.

        Parameters
        ----------
        omega : array_like, shape (n,)
            Angular frequencies (rad/s). At omega = 0 the integral terms are
            infinite unless their gains are zero.

        Returns
        -------
        ndarray, shape (n, 2), complex
            ``[K_phi, K_delta]`` including lag and delay (N m/rad).
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        if omega.ndim != 1 or not np.all(np.isfinite(omega)):
            raise ValueError("omega must be a finite 1-D array (rad/s)")
        s = 1j * omega
        k = self.gains.as_array()
        with np.errstate(divide="ignore", invalid="ignore"):
            inv_s = np.where(s == 0, np.inf, 1.0 / np.where(s == 0, 1.0, s))
        out = np.empty((omega.size, 2), dtype=complex)
        for j in range(2):
            kp, ki, kd, kdd = k[4 * j: 4 * j + 4]
            integral = ki * inv_s if ki != 0.0 else 0.0
            out[:, j] = kp + integral + kd * s + kdd * s**2
        gnm = self.omega_c**2 / (s**2 + 2 * self.zeta * self.omega_c * s + self.omega_c**2)
        if self.delay == "exact":
            gtau = np.exp(-s * self.tau_d)
        elif self.delay == "pade":
            a, b, c, d = pade_matrices(self.tau_d, self.pade_order)
            gtau = _ss_freq(a, b, c, d, s)
        else:
            gtau = 1.0
        return out * (gnm * gtau)[:, None]


def neuromuscular_lag(omega_c: float = OMEGA_C, zeta: float = ZETA):
    """Neuromuscular lag G_nm(s) = omega_c^2 / (s^2 + 2 zeta omega_c s + omega_c^2) (eq 2-17).

    The printed eq 2-17 lacks the ``s`` in the middle term of the
    denominator; it is restored here (the printed form is not a filter with a
    damping ratio).

    Parameters
    ----------
    omega_c : float, optional
        Cut-off (natural) frequency (rad/s), > 0.
    zeta : float, optional
        Damping ratio (-), > 0.

    Returns
    -------
    control.TransferFunction
        SISO, unit static gain.

    References
    ----------
    Thesis eq 2-17; de Vlugt et al. (2003); Happee et al. (2009).

    Examples
    --------
    >>> G = neuromuscular_lag(10.0, 1.0)
    >>> G.num[0][0].tolist(), G.den[0][0].tolist()
    ([100.0], [1.0, 20.0, 100.0])
    """
    import control

    omega_c, zeta = _check_nm(omega_c, zeta)
    return control.tf([omega_c**2], [1.0, 2.0 * zeta * omega_c, omega_c**2])


def pade_delay(tau_d: float, order: int = 2):
    """Padé approximation of exp(-tau_d s) (eq 4-42 for ``order=2``).

    Parameters
    ----------
    tau_d : float
        Delay (s), >= 0; 0 gives the unit transfer function.
    order : int, optional
        Numerator and denominator degree, >= 1.

    Returns
    -------
    control.TransferFunction
        SISO all-pass approximation.

    References
    ----------
    Thesis eq 4-42: (1 - tau s/2 + tau^2 s^2/12) / (1 + tau s/2 + tau^2 s^2/12).

    Examples
    --------
    >>> P = pade_delay(0.03)
    >>> np.round(P.num[0][0] / P.num[0][0][-1], 8).tolist()
    [7.5e-05, -0.015, 1.0]
    """
    import control

    a, b, c, d = pade_matrices(tau_d, order)
    if a.size == 0:
        return control.tf([float(d[0, 0])], [1.0])
    return control.tf(control.ss(a, b, c, d))


def neuromuscular_matrices(omega_c: float = OMEGA_C, zeta: float = ZETA):
    """State-space matrices of G_nm (eq 2-17): state ``[u, u_dot]``, output u.

    Parameters
    ----------
    omega_c : float, optional
        Cut-off frequency (rad/s).
    zeta : float, optional
        Damping ratio (-).

    Returns
    -------
    A : ndarray, shape (2, 2)
    B : ndarray, shape (2, 1)
    C : ndarray, shape (1, 2)
    D : ndarray, shape (1, 1)
        ``D`` is zero: G_nm is strictly proper.

    Examples
    --------
    >>> A, B, C, D = neuromuscular_matrices(10.0, 1.0)
    >>> A.tolist(), B.ravel().tolist()
    ([[0.0, 1.0], [-100.0, -20.0]], [0.0, 100.0])
    """
    omega_c, zeta = _check_nm(omega_c, zeta)
    A = np.array([[0.0, 1.0], [-omega_c**2, -2.0 * zeta * omega_c]])
    B = np.array([[0.0], [omega_c**2]])
    C = np.array([[1.0, 0.0]])
    D = np.zeros((1, 1))
    return A, B, C, D


def pade_matrices(tau_d: float, order: int = 2):
    """State-space matrices of the Padé approximation of exp(-tau_d s).

    Parameters
    ----------
    tau_d : float
        Delay (s), >= 0.
    order : int, optional
        Order (>= 1).

    Returns
    -------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, 1)
    C : ndarray, shape (1, n)
    D : ndarray, shape (1, 1)
        ``n = order`` (``n = 0`` when ``tau_d == 0``, with D = 1). Observable
        canonical form of the monic-denominator Padé transfer function,
        diagonally balanced (:func:`scipy.linalg.matrix_balance`) for
        numerical conditioning (well conditioned even for tau_d = 1e-6 s at
        order 6). The one Padé realisation of the package: the closed loops of
        :mod:`bikeid_core.models.loop`, the fit and the rider's frequency
        response all use it.

    References
    ----------
    Thesis eq 4-42.

    Examples
    --------
    >>> A, B, C, D = pade_matrices(0.03, 2)
    >>> A.shape, float(D[0, 0])
    ((2, 2), 1.0)
    """
    tau_d = _check_tau(tau_d)
    if isinstance(order, bool) or int(order) != order or order < 1:
        raise ValueError(f"order must be an integer >= 1, got {order!r}")
    order = int(order)
    if tau_d == 0.0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
    # Padé coefficients of exp(-x): den_k = (2n-k)! n! / ((2n)! k! (n-k)!), num_k = (-1)^k den_k
    n = order
    den = np.array([math.factorial(2 * n - k) * math.factorial(n)
                    / (math.factorial(2 * n) * math.factorial(k) * math.factorial(n - k))
                    for k in range(n + 1)])  # ascending powers of x = tau s
    num = den * (-1.0) ** np.arange(n + 1)
    # descending powers of s, monic denominator
    den_s = (den * tau_d ** np.arange(n + 1))[::-1]
    num_s = (num * tau_d ** np.arange(n + 1))[::-1]
    num_s, den_s = num_s / den_s[0], den_s / den_s[0]
    d0 = num_s[0]
    rem = num_s[1:] - d0 * den_s[1:]  # strictly proper part numerator, length n
    # observable canonical form
    A = np.zeros((n, n))
    A[:, 0] = -den_s[1:]
    A[:-1, 1:] = np.eye(n - 1)
    B = rem.reshape(n, 1)
    C = np.zeros((1, n))
    C[0, 0] = 1.0
    D = np.array([[d0]])
    # diagonal similarity scaling: the companion form has coefficients up to (1/tau)^n
    from scipy.linalg import matrix_balance

    A, (scale, _) = matrix_balance(A, permute=False, separate=True)
    B = B / scale[:, None]
    C = C * scale[None, :]
    return A, B, C, D


def _ss_freq(a, b, c, d, s):
    if a.size == 0:
        return np.full(s.shape, d[0, 0], dtype=complex)
    n = a.shape[0]
    sol = np.linalg.solve(s[:, None, None] * np.eye(n) - a, np.broadcast_to(b, (s.size, n, 1)))
    return (c @ sol)[:, 0, 0] + d[0, 0]


def _check_nm(omega_c, zeta):
    try:
        omega_c, zeta = float(omega_c), float(zeta)
    except (TypeError, ValueError):
        raise ValueError(f"omega_c and zeta must be real numbers, got {omega_c!r}, {zeta!r}") from None
    if not math.isfinite(omega_c) or omega_c <= 0:
        raise ValueError(f"omega_c (rad/s) must be finite and > 0, got {omega_c}")
    if not math.isfinite(zeta) or zeta <= 0:
        raise ValueError(f"zeta (damping ratio) must be finite and > 0, got {zeta}")
    return omega_c, zeta


def _check_tau(tau_d):
    try:
        tau_d = float(tau_d)
    except (TypeError, ValueError):
        raise ValueError(f"tau_d (s) must be a real number, got {tau_d!r}") from None
    if not math.isfinite(tau_d) or tau_d < 0:
        raise ValueError(f"tau_d (delay, s) must be finite and >= 0, got {tau_d}")
    return tau_d
