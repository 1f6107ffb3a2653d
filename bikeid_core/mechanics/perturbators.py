"""Numerical analysis of the perturbator designs of thesis chapter 6.

Built on the linearised equations of :mod:`bikeid_core.mechanics.tmt`
(``M q_ddot + C q_dot + K q = f_ext``, ``q = [phi, x]``):

* *active* contribution: the roll torque produced by the perturbator
  coordinate ``x`` with the roll angle held at zero (eqs 6-15 -- 6-17,
  6-31 -- 6-33, 6-44 -- 6-46) -- :func:`active_roll_torque`;
* *passive* contribution: the inertia, damping and stiffness the design adds
  to the roll equation with ``x`` held at zero (eqs 6-21, 6-22, 6-34, 6-35) --
  :func:`passive_roll_torque`, :func:`coefficients`;
* the motion, force and power needed to produce a desired perturbation
  ``w(t)`` (eqs 6-2 -- 6-4) -- :func:`perturbator_response`;
* the swing's zero-gain frequency (eq 6-20, Fig 6-3) --
  :func:`zero_gain_frequency`, :func:`zero_gain_map`;
* the weighted design scores of Table 6-2 -- :func:`weighted_scores`;
* cresting the perturbation on the perturbator displacement instead of on
  ``w`` (section 7-6) -- :func:`crest_on_displacement`.

The thesis's example parameters, Table 6-1 and the criteria of Table 6-2 are
printed values (:mod:`bikeid_core.thesis.printed`: ``PERTURBATOR_EXAMPLES``,
``TABLE_6_1``, ``TABLE_6_2_*``); the functions here take them as arguments.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from bikeid_core import validate
from bikeid_core.mechanics import tmt as mechanics
from bikeid_core.design import signals
from bikeid_core.thesis import printed  # only for the examples: the thesis's example parameters are inputs

__all__ = [
    "example_coefficients",
    "example_responses",
    "omega",
    "coefficients",
    "active_roll_torque",
    "passive_roll_torque",
    "SwingOptimum",
    "swing_optimum",
    "zero_gain_omega",
    "zero_gain_frequency",
    "ZeroGainMap",
    "zero_gain_map",
    "PerturbatorResponse",
    "perturbator_response",
    "weighted_scores",
    "CrestResult",
    "crest_on_displacement",
]

#: Angular frequency (rad/s) of the frequency-domain expressions.
omega = sp.Symbol("omega", positive=True)


def coefficients(eom: mechanics.PerturbatorEOM, values: dict) -> dict[str, float]:
    """Numeric coefficients ``m_ij``, ``c_ij``, ``k_ij`` of eq 6-1 for one design.

    Parameters
    ----------
    eom : PerturbatorEOM
        Design from :mod:`bikeid_core.mechanics.tmt` with two coordinates.
    values : dict
        Parameter values (kg, m, m/s**2), e.g. ``printed.PERTURBATOR_EXAMPLES["slider"]``.

    Returns
    -------
    dict
        ``m11, m12, m21, m22, c11, ..., k22`` (SI units of ``q = [phi, x]``).
        ``m11``, ``c11``, ``k11`` are the passive contribution (kg m**2,
        N m s/rad, N m/rad).

    References
    ----------
    Thesis eqs 6-1, 6-21, 6-34.

    Examples
    --------
    >>> c = coefficients(mechanics.sliding_mass_perturbator(), {"m": 1.0, "h": 2.0, "g": 9.81})
    >>> round(c["m11"], 3), round(c["k11"], 2), round(c["k12"], 2)   # m h^2, -m g h, -m g
    (4.0, -19.62, -9.81)
    """
    if eom.M.shape != (2, 2):
        raise ValueError(f"the {eom.name} design has no perturbator coordinate (q = {eom.q})")
    M, C, K = eom.numeric(values)
    out = {}
    for label, A in (("m", M), ("c", C), ("k", K)):
        for i in range(2):
            for j in range(2):
                out[f"{label}{i + 1}{j + 1}"] = float(A[i, j])
    return out


def active_roll_torque(eom: mechanics.PerturbatorEOM) -> sp.Expr:
    """Frequency response ``T_phi / x`` of the active contribution (``phi = 0``).

    From the roll row of the linear equations, ``m12 x_dd + c12 x_d + k12 x
    = roll_sign * T_phi``, with ``s = i omega``.

    Parameters
    ----------
    eom : PerturbatorEOM
        Swing, slider or lateral design.

    Returns
    -------
    sympy.Expr
        ``T_phi / x`` as a function of :data:`omega` (N m/rad or N m/m).

    References
    ----------
    Thesis eqs 6-15 -- 6-17, 6-31 -- 6-33, 6-44 -- 6-46.

    Examples
    --------
    >>> sp.factor(active_roll_torque(mechanics.sliding_mass_perturbator()))
    -m*(g + h*omega**2)
    """
    if eom.M.shape != (2, 2):
        raise ValueError(f"the {eom.name} design has no perturbator coordinate (q = {eom.q})")
    s = sp.I * omega
    return sp.expand(eom.roll_sign * (eom.M[0, 1] * s**2 + eom.C[0, 1] * s + eom.K[0, 1]))


def passive_roll_torque(eom: mechanics.PerturbatorEOM) -> sp.Expr:
    """Roll torque of the passive contribution (``x = 0``) in terms of ``phi``.

    ``T_phi = roll_sign * (m11 phi_dd + c11 phi_d + k11 phi)``.

    Parameters
    ----------
    eom : PerturbatorEOM
        Swing, slider or lateral design.

    Returns
    -------
    sympy.Expr
        In the symbols ``phi``, ``phi_d``, ``phi_dd`` (rad, rad/s, rad/s**2).

    References
    ----------
    Thesis eqs 6-21, 6-22, 6-34, 6-35 (printed with theta for phi; see errata).

    Examples
    --------
    >>> passive_roll_torque(mechanics.sliding_mass_perturbator())
    -g*h*m*phi + h**2*m*phi_dd
    """
    phi_d, phi_dd = sp.symbols("phi_d phi_dd", real=True)
    return sp.expand(eom.roll_sign * (eom.M[0, 0] * phi_dd + eom.C[0, 0] * phi_d + eom.K[0, 0] * mechanics.phi))


@dataclass(frozen=True)
class SwingOptimum:
    """The swing arm with the largest inertial coupling (section 6-1-2, after eq 6-18).

    Attributes
    ----------
    r_opt : sympy.Expr
        Swing arm where ``m12 = m r (2 r - sqrt(2) h) / 2`` is most negative (m): ``sqrt(2) h / 4``.
    com_height : sympy.Expr
        Height of the combined mass centre above the contact point there, ``h - r_opt / sqrt(2)`` (m).
    com_height_over_h : sympy.Expr
        ``com_height / h`` (a number).
    m11_at_contact : sympy.Expr
        Passive inertia ``m11`` (kg m**2) for ``h = r / sqrt(2)`` (the mass centre at the contact point).
    """

    r_opt: sp.Expr
    com_height: sp.Expr
    com_height_over_h: sp.Expr
    m11_at_contact: sp.Expr


def swing_optimum(eom: mechanics.PerturbatorEOM | None = None) -> SwingOptimum:
    """Swing arm of the largest inertial coupling, and the mass-centre height and inertia it implies.

    ``d m12 / d r = 0`` gives ``r_opt``; the mass centre hangs ``r_opt / sqrt(2)`` below the hinge.

    Parameters
    ----------
    eom : PerturbatorEOM, optional
        Swing design (default :func:`bikeid_core.mechanics.tmt.swing_perturbator`).

    Returns
    -------
    SwingOptimum

    References
    ----------
    Thesis section 6-1-2, eq 6-18.

    Examples
    --------
    >>> so = swing_optimum()
    >>> so.r_opt, so.com_height, so.m11_at_contact
    (sqrt(2)*h/4, 3*h/4, m*r**2/2)
    """
    eom = mechanics.swing_perturbator() if eom is None else eom
    if eom.name != "swing":
        raise ValueError(f"swing_optimum needs the swing design, got {eom.name!r}")
    (r_opt,) = sp.solve(sp.diff(eom.M[0, 1], mechanics.r), mechanics.r)
    height = sp.simplify(mechanics.h - r_opt / sp.sqrt(2))
    m11 = sp.simplify(eom.M[0, 0].subs(mechanics.h, mechanics.r / sp.sqrt(2)))
    return SwingOptimum(r_opt, height, sp.simplify(height / mechanics.h), m11)


def zero_gain_omega(eom: mechanics.PerturbatorEOM | None = None) -> sp.Expr:
    """Zero-gain frequency ``omega_0`` where ``T_phi / x = 0`` (swing by default).

    Solved from :func:`active_roll_torque` (no damping):
    ``omega_0**2 = k12 / m12``; real only where ``k12 / m12 > 0``.

    Parameters
    ----------
    eom : PerturbatorEOM, optional
        Design (default the swing perturbator).

    Returns
    -------
    sympy.Expr
        ``omega_0`` (rad/s).

    References
    ----------
    Thesis eq 6-20.

    Examples
    --------
    >>> from bikeid_core.mechanics.tmt import g, h, r
    >>> sp.simplify(zero_gain_omega()**2 - sp.sqrt(2) * g / (2 * r - sp.sqrt(2) * h))
    0
    """
    eom = mechanics.swing_perturbator() if eom is None else eom
    if eom.C[0, 1] != 0:
        raise ValueError("zero_gain_omega assumes c12 = 0")
    w2 = sp.Symbol("w2")
    T = active_roll_torque(eom).subs(omega**2, w2)
    (sol,) = sp.solve(sp.Eq(T, 0), w2)
    return sp.sqrt(sp.simplify(sol))


def zero_gain_frequency(r, h, g: float = 9.81) -> np.ndarray:
    """Zero-gain frequency ``omega_0 / (2 pi)`` of the swing, NaN where it does not exist.

    Parameters
    ----------
    r : array_like
        Swing arm (m).
    h : array_like
        Hinge height (m); broadcast with ``r``.
    g : float
        Gravitational acceleration (m/s**2).

    Returns
    -------
    ndarray
        Frequency (Hz); NaN where ``2 r <= sqrt(2) h`` (no zero gain).

    Raises
    ------
    ValueError
        A non-finite ``r`` or ``h`` (a NaN would otherwise come back as "no zero gain"), or a
        non-positive ``r``, ``h`` or ``g``.

    References
    ----------
    Thesis eq 6-20, Fig 6-3.

    Examples
    --------
    >>> round(float(zero_gain_frequency(2.0, 2.0)), 4)
    0.5477
    >>> zero_gain_frequency(float("nan"), 2.0)
    Traceback (most recent call last):
    ...
    ValueError: r and h (m) must be finite, got r=nan, h=2.0
    """
    r, h = np.broadcast_arrays(np.asarray(r, dtype=float), np.asarray(h, dtype=float))
    g = validate.real("g", g, unit="m/s**2")
    bad = ~(np.isfinite(r) & np.isfinite(h))
    if np.any(bad):  # NaN compares False with 0 and would come back as "no zero gain"
        raise ValueError(f"r and h (m) must be finite, got r={float(r[bad].ravel()[0])!r}, "
                         f"h={float(h[bad].ravel()[0])!r}")
    if np.any(r <= 0) or np.any(h <= 0) or not (g > 0):
        raise ValueError("r, h (m) and g (m/s**2) must be positive")
    fn = _zero_gain_lambda()
    denom = 2 * r - np.sqrt(2) * h
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(denom > 0, fn(np.where(denom > 0, r, 1.0), np.where(denom > 0, h, 0.0), g), np.nan)
    return out / (2 * np.pi)


@dataclass(frozen=True)
class ZeroGainMap:
    """Zero-gain frequency of the swing over a grid of ``(r, h)`` (Fig 6-3).

    Attributes
    ----------
    r : ndarray, shape (n_h, n_r)
        Swing arm on the grid (m), from ``numpy.meshgrid``.
    h : ndarray, shape (n_h, n_r)
        Hinge height on the grid (m).
    f0 : ndarray, shape (n_h, n_r)
        Zero-gain frequency (Hz); NaN outside the feasible region.
    feasible : ndarray of bool, shape (n_h, n_r)
        ``2 r > sqrt(2) h`` (a zero gain exists) and ``r < h`` (geometry).
    min_hz : float
        Infimum of ``f0`` over the feasible region (Hz), at ``r = h = size``.
    grid_min_hz : float
        Smallest ``f0`` on the grid (Hz).
    band : (float, float)
        Input band (Hz).
    delta_above_band : float
        Width (m) of the strip ``0 < 2 r - sqrt(2) h < delta`` where ``f0 > band[1]``.
    area_fraction_in_band : float
        Share of the feasible grid points with ``f0`` inside the band.
    area_fraction_above_band : float
        Share of the feasible grid points with ``f0`` above the band.
    """

    r: np.ndarray
    h: np.ndarray
    f0: np.ndarray
    feasible: np.ndarray
    min_hz: float
    grid_min_hz: float
    band: tuple
    delta_above_band: float
    area_fraction_in_band: float
    area_fraction_above_band: float


def zero_gain_map(size: float = 2.0, n: int = 401, band=(0.2, 4.0), g: float = 9.81) -> ZeroGainMap:
    """Evaluate the swing's zero-gain frequency over ``0 < r, h <= size`` (Fig 6-3).

    Parameters
    ----------
    size : float
        Upper end of both axes (m); the thesis plots 0--2 m.
    n : int
        Grid points per axis.
    band : (float, float)
        Input band (Hz) the zero-gain frequency should avoid.
    g : float
        Gravitational acceleration (m/s**2).

    Returns
    -------
    ZeroGainMap

    References
    ----------
    Thesis eq 6-20, the two constraints of section 6-1-2, Fig 6-3.

    Examples
    --------
    >>> zm = zero_gain_map(n=51)
    >>> round(zm.min_hz, 4), bool(zm.grid_min_hz >= zm.min_hz)
    (0.5477, True)
    """
    if not (size > 0) or int(n) < 3:
        raise ValueError(f"need size > 0 (m) and n >= 3 grid points, got size={size!r}, n={n!r}")
    f_lo, f_hi = (float(b) for b in band)
    ax = np.linspace(size / int(n), size, int(n))
    R, H = np.meshgrid(ax, ax)
    feasible = (2 * R > np.sqrt(2) * H) & (R < H)
    f0 = np.where(feasible, zero_gain_frequency(R, H, g), np.nan)
    # infimum: f0 falls as 2r - sqrt(2) h grows, which is largest at r = h = size
    min_hz = float(zero_gain_frequency(size, size, g))
    # f0 > f_hi  <=>  2 r - sqrt(2) h < sqrt(2) g / (2 pi f_hi)**2
    delta = float(np.sqrt(2) * g / (2 * np.pi * f_hi) ** 2)
    n_feas = feasible.sum()
    in_band = feasible & (f0 >= f_lo) & (f0 <= f_hi)
    above = feasible & (f0 > f_hi)
    return ZeroGainMap(R, H, f0, feasible, min_hz, float(np.nanmin(f0)), (f_lo, f_hi), delta,
                       float(in_band.sum() / n_feas), float(above.sum() / n_feas))


@dataclass(frozen=True)
class PerturbatorResponse:
    """Perturbator motion, force and power that produce a perturbation ``w(t)`` (eqs 6-2 -- 6-4).

    Attributes
    ----------
    name : str
        Design name.
    t : ndarray, shape (N,)
        Time (s).
    w : ndarray, shape (N,)
        Desired roll perturbation (N m).
    x : ndarray, shape (N,)
        Perturbator coordinate (rad for the swing, m otherwise).
    xdot : ndarray, shape (N,)
        Its rate (rad/s or m/s).
    f_x : ndarray, shape (N,)
        Actuator force/torque along ``x`` (N m for the swing, N otherwise).
    P_x : ndarray, shape (N,)
        Actuator power ``f_x * xdot`` (W).
    x_unit : str
        Unit of ``x``.
    """

    name: str
    t: np.ndarray
    w: np.ndarray
    x: np.ndarray
    xdot: np.ndarray
    f_x: np.ndarray
    P_x: np.ndarray
    x_unit: str

    @property
    def max_x(self) -> float:
        """``max |x|``."""
        return float(np.max(np.abs(self.x)))

    @property
    def max_xdot(self) -> float:
        """``max |x_dot|``."""
        return float(np.max(np.abs(self.xdot)))

    @property
    def max_force(self) -> float:
        """``max |f_x|``."""
        return float(np.max(np.abs(self.f_x)))

    @property
    def max_power(self) -> float:
        """``max |P_x|``."""
        return float(np.max(np.abs(self.P_x)))

    def maxima(self) -> dict[str, float]:
        """The four Table 6-1 quantities as a dict."""
        return {"max_x": self.max_x, "max_xdot": self.max_xdot, "max_force": self.max_force,
                "max_power": self.max_power}

    def bounds(self) -> dict[str, tuple[float, float]]:
        """Phase-independent bounds ``(rms, sum of amplitudes)`` of ``max |.|`` for x, xdot, f_x.

        Whatever the phases of the sines, ``rms <= max |.| <= sum_k |a_k|``.
        """
        out = {}
        for key, y in (("max_x", self.x), ("max_xdot", self.xdot), ("max_force", self.f_x)):
            Y = np.fft.rfft(y)
            amps = 2 * np.abs(Y[1:]) / y.size
            out[key] = (float(np.sqrt(np.mean(y**2))), float(amps.sum() + abs(Y[0]) / y.size))
        return out


def perturbator_response(eom: mechanics.PerturbatorEOM, values: dict, w, fs: float) -> PerturbatorResponse:
    """Motion, force and power a perturbator needs to produce the roll perturbation ``w``.

    ``x(omega) = w(omega) / (-omega**2 m12 + i omega c12 + k12)`` (eq 6-2),
    ``f_x(omega) = (-omega**2 m22 + i omega c22 + k22) x(omega)`` (eq 6-3, with
    the parentheses the printed form lacks), ``P_x = f_x x_dot`` (eq 6-4).
    ``w`` is treated as one period of a periodic signal (exact for a multisine
    on the DFT grid); frequencies where the active gain is zero (DC for the
    lateral accelerator) get ``x = 0``.

    Parameters
    ----------
    eom : PerturbatorEOM
        Swing, slider or lateral design.
    values : dict
        Parameter values (kg, m, m/s**2).
    w : array_like, shape (N,)
        Desired roll perturbation over one period (N m).
    fs : float
        Sampling frequency (Hz).

    Returns
    -------
    PerturbatorResponse

    References
    ----------
    Thesis eqs 6-2, 6-3, 6-4; Figs 6-4, 6-5, 6-7, 6-8, 6-10, 6-11; Table 6-1.

    Examples
    --------
    >>> fs, N = 100.0, 1000
    >>> t = np.arange(N) / fs
    >>> w = 10.0 * np.cos(2 * np.pi * 1.0 * t)        # 10 N m at 1 Hz
    >>> res = perturbator_response(mechanics.lateral_accelerator(), {"m": 80.0, "h": 1.2}, w, fs)
    >>> round(res.max_x, 5), round(res.max_force, 4)   # 10 / (m h omega**2), 10 / h
    (0.00264, 8.3333)
    """
    if eom.M.shape != (2, 2):
        raise ValueError(f"the {eom.name} design has no perturbator coordinate (q = {eom.q})")
    w = np.asarray(w, dtype=float)
    if w.ndim != 1 or w.size < 4:
        raise ValueError(f"w must be a 1-D signal of at least 4 samples (N m), got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError("w contains non-finite values")
    if not (np.isfinite(fs) and fs > 0):
        raise ValueError(f"fs must be a positive sampling frequency (Hz), got {fs!r}")
    M, C, K = eom.numeric(values)
    N = w.size
    om = 2 * np.pi * np.fft.rfftfreq(N, 1.0 / fs)
    s = 1j * om
    H = M[0, 1] * s**2 + C[0, 1] * s + K[0, 1]  # eq 6-2 denominator
    Z = M[1, 1] * s**2 + C[1, 1] * s + K[1, 1]  # eq 6-3
    W = np.fft.rfft(w)
    X = np.zeros_like(W)
    ok = np.abs(H) > 0
    X[ok] = W[ok] / H[ok]
    x = np.fft.irfft(X, n=N)
    xdot = np.fft.irfft(s * X, n=N)
    f_x = np.fft.irfft(Z * X, n=N)
    return PerturbatorResponse(eom.name, np.arange(N) / fs, w, x, xdot, f_x, f_x * xdot, eom.x_unit)


def weighted_scores(weights: dict, ratings: dict) -> dict[str, float]:
    """Weighted total score per design: ``sum_c weight_c * rating_c`` (Table 6-2).

    Parameters
    ----------
    weights : dict
        Criterion -> weight (fractions summing to 1).
    ratings : dict
        Design -> sequence of ratings (1--10), one per criterion, in the order of ``weights``.

    Returns
    -------
    dict
        Design -> total score (1--10).

    References
    ----------
    Thesis section 6-5-2, Table 6-2.

    Examples
    --------
    >>> s = weighted_scores({"a": 0.5, "b": 0.5}, {"x": (8, 6)})
    >>> round(s["x"], 6)
    7.0
    """
    wv = np.array(list(weights.values()), dtype=float)
    if wv.size == 0 or np.any(wv < 0) or not np.isclose(wv.sum(), 1.0):
        raise ValueError(f"weights must be non-negative and sum to 1, got sum {wv.sum():.4g}")
    out = {}
    for name, rat in ratings.items():
        rv = np.asarray(rat, dtype=float)
        if rv.shape != wv.shape:
            raise ValueError(
                f"design {name!r} has {rv.size} ratings but there are {wv.size} criteria ({list(weights)})"
            )
        if np.any(rv < 1) or np.any(rv > 10):
            raise ValueError(f"ratings of design {name!r} must lie in 1..10, got {rv.tolist()}")
        out[name] = float(wv @ rv)
    return out


@dataclass(frozen=True)
class CrestResult:
    """A multisine crested on the perturbator displacement instead of on ``w`` (section 7-6).

    Attributes
    ----------
    x_w_crested : ndarray, shape (N,)
        Perturbator displacement for the signal crested on ``w``.
    x_x_crested : ndarray, shape (N,)
        Perturbator displacement for the signal crested on ``x``.
    w_w_crested : ndarray, shape (N,)
        Perturbation signal crested on ``w`` (N m).
    w_x_crested : ndarray, shape (N,)
        Perturbation signal crested on ``x`` (N m); same amplitude spectrum.
    max_x_w_crested : float
        ``max |x|`` for the ``w``-crested signal (unit of ``x``).
    max_x_x_crested : float
        ``max |x|`` for the ``x``-crested signal.
    reduction : float
        ``1 - max_x_x_crested / max_x_w_crested`` (fraction).
    max_w_w_crested : float
        ``max |w|`` of the ``w``-crested signal (N m).
    max_w_x_crested : float
        ``max |w|`` of the ``x``-crested signal (N m).
    crest_x_before : float
        Crest factor of ``x`` for the ``w``-crested signal.
    crest_x_after : float
        Crest factor of ``x`` for the ``x``-crested signal.
    """

    x_w_crested: np.ndarray
    x_x_crested: np.ndarray
    w_w_crested: np.ndarray
    w_x_crested: np.ndarray
    max_x_w_crested: float
    max_x_x_crested: float
    reduction: float
    max_w_w_crested: float
    max_w_x_crested: float
    crest_x_before: float
    crest_x_after: float


def crest_on_displacement(ms: signals.Multisine, eom: mechanics.PerturbatorEOM, values: dict,
                          n_starts: int = 1, seed: int = 0) -> CrestResult:
    """Re-optimise the multisine phases for the lowest peak displacement ``max |x|``.

    The amplitude spectrum of ``w`` (and hence of ``x``) is kept; only the
    phases change. The displacement amplitudes ``|W_k / H_k|`` are crested with
    :func:`bikeid_core.design.signals.minimize_crest_factor`, starting from the phases
    of the ``w``-crested signal (and ``n_starts - 1`` seeded random starts);
    because the rms of ``x`` is fixed by the spectrum, a lower crest factor is
    a lower peak.

    Parameters
    ----------
    ms : Multisine
        Signal from :func:`bikeid_core.design.signals.design_multisine`.
    eom : PerturbatorEOM
        Design (the thesis uses the slider).
    values : dict
        Parameter values (kg, m, m/s**2).
    n_starts : int
        Number of starting phase sets (>= 1).
    seed : int
        Seed of ``numpy.random.default_rng`` for the extra starts.

    Returns
    -------
    CrestResult

    References
    ----------
    Thesis section 7-6 ("Cresting of the sliding displacement").

    Examples
    --------
    >>> ms = signals.design_multisine(N=2**12, fs=25.0, n_starts=1)
    >>> cr = crest_on_displacement(ms, mechanics.sliding_mass_perturbator(), {"m": 10.0, "h": 0.7})
    >>> bool(cr.max_x_x_crested <= cr.max_x_w_crested)
    True
    """
    if int(n_starts) < 1:
        raise ValueError(f"n_starts must be >= 1, got {n_starts!r}")
    M, C, K = eom.numeric(values)
    N, lines = ms.N, np.asarray(ms.lines)
    om = 2 * np.pi * lines / ms.T
    s = 1j * om
    H = M[0, 1] * s**2 + C[0, 1] * s + K[0, 1]
    W = np.fft.rfft(ms.w)[lines]
    Xk = W / H
    amp_x = 2 * np.abs(Xk) / N
    phi0 = np.angle(Xk)
    x_before = signals.multisine_from_phases(lines, amp_x, phi0, N)
    rng = np.random.default_rng(seed)
    starts = [phi0] + [rng.uniform(0, 2 * np.pi, lines.size) for _ in range(int(n_starts) - 1)]
    best = None
    for p0 in starts:
        p = signals.minimize_crest_factor(lines, amp_x, p0, N)
        cf = signals.crest_factor(signals.multisine_from_phases(lines, amp_x, p, N))
        if best is None or cf < best[0]:
            best = (cf, p)
    phi_x = best[1]
    x_after = signals.multisine_from_phases(lines, amp_x, phi_x, N)
    # back to w: W_k = H_k X_k, same |W_k|
    Wk = H * 0.5 * N * amp_x * np.exp(1j * phi_x)
    Wfull = np.zeros(N // 2 + 1, dtype=complex)
    Wfull[lines] = Wk
    w_after = np.fft.irfft(Wfull, n=N)
    mb, ma = float(np.max(np.abs(x_before))), float(np.max(np.abs(x_after)))
    return CrestResult(x_before, x_after, np.asarray(ms.w), w_after, mb, ma, 1 - ma / mb,
                       float(np.max(np.abs(ms.w))), float(np.max(np.abs(w_after))),
                       signals.crest_factor(x_before), signals.crest_factor(x_after))


# --------------------------------------------------------------------------- private

_ZERO_GAIN_LAMBDA = None


def _zero_gain_lambda():
    """``omega_0(r, h, g)`` lambdified from :func:`zero_gain_omega` (cached)."""
    global _ZERO_GAIN_LAMBDA
    if _ZERO_GAIN_LAMBDA is None:
        _ZERO_GAIN_LAMBDA = sp.lambdify((mechanics.r, mechanics.h, mechanics.g), zero_gain_omega(), "numpy")
    return _ZERO_GAIN_LAMBDA


def example_coefficients() -> dict[str, dict[str, float]]:
    """Numeric ``m_ij, c_ij, k_ij`` of the thesis's three examples.

    Returns
    -------
    dict
        Design -> :func:`coefficients` for
        :data:`bikeid_core.thesis.printed.PERTURBATOR_EXAMPLES`.

    Examples
    --------
    >>> round(example_coefficients()["slider"]["m11"], 3)
    4.9
    """
    return {name: coefficients(mechanics.design(name), par) for name, par in printed.PERTURBATOR_EXAMPLES.items()}


def example_responses(w, fs: float) -> dict[str, PerturbatorResponse]:
    """Motion, force and power of the thesis's three examples for the perturbation ``w`` (eqs 6-2 -- 6-4).

    Parameters
    ----------
    w : array_like, shape (N,)
        One period of the desired roll perturbation (N m), e.g. the book's multisine ``ms.w``.
    fs : float
        Sampling rate (Hz).

    Returns
    -------
    dict
        Design (``swing``, ``slider``, ``lateral``) -> :func:`perturbator_response` for
        :data:`bikeid_core.thesis.printed.PERTURBATOR_EXAMPLES`.

    Examples
    --------
    >>> w = 40 * np.sin(2 * np.pi * np.arange(1000) / 1000)
    >>> r = example_responses(w, 10.0)
    >>> sorted(r), round(r["lateral"].max_force / 40, 4) == round(1 / 1.2, 4)
    (['lateral', 'slider', 'swing'], True)
    """
    return {name: perturbator_response(mechanics.design(name), par, w, fs)
            for name, par in printed.PERTURBATOR_EXAMPLES.items()}
