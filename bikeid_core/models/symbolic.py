"""Symbolic closed loop G(s, theta) and its parameter sensitivities (sympy).

Thesis section 5-5-3 derives the model sensitivity ``dG_delta/dtheta`` with the
Matlab symbolic toolbox from the closed loop of eq 2-34 with the rider of
eq 2-19. Here the same derivation is done in sympy, exploiting the structure:

* the bicycle enters only through ``A(s) = M s^2 + v C1 s + g K0 + v^2 K2``
  (eq 2-2); ``H_yf = A(s)^-1`` is a 2x2 inverse written out with the
  adjugate, so ``P_yw = H_yf H_fw`` and ``P_yu = H_yf H_fu`` (eqs 2-29, 2-30)
  are explicit in the matrix entries;
* the rider has one output (``T_delta,u``), so the "inverse" in eq 2-34 is
  the scalar ``1 / (1 - K P_yu)``:
  ``G = P_yw + P_yu (K P_yw) / (1 - K P_yu)``;
* ``K = G_nm G_tau [K_phi, K_delta]`` (eq 2-19) is linear in the gains, each
  gain multiplying a basis ``b(s)`` in ``{1, 1/s, s, s^2}`` (eqs 2-15, 2-16).

sympy differentiates ``G`` with respect to each gain (no simplification of the
full rational function is needed) and :func:`sympy.lambdify` (with common
sub-expression elimination) turns ``G`` and all derivatives into one numpy
function of ``s`` and the numeric model data; the delay ``G_tau`` is an input
value (1, a Padé value or ``exp(-s tau_d)``), so any delay model works on a
frequency grid. The derivation takes well under a second and is cached.

The analytic result the symbolic one must equal (checked in the tests) is
``dG/dk = P_yu (dK/dk G) / (1 - K P_yu)``, with ``dK/dk G = G_nm G_tau b_k G_c``
for a gain on channel ``c`` (phi or delta).
"""
from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np
import sympy as sp

from bikeid_core.models import rider
from bikeid_core.models.rider import GAIN_NAMES
# The printed eq 3-1 H_fw is the default input map (a model input, thesis section 3-1).
from bikeid_core.thesis import printed

__all__ = [
    "GAIN_BASIS",
    "GAIN_CHANNEL",
    "SymbolicClosedLoop",
    "derive_closed_loop",
    "closed_loop_sensitivities",
    "delay_response",
]

#: Power of s each gain multiplies (eqs 2-15, 2-16): p -> 0, i -> -1, d -> 1, dd -> 2.
GAIN_BASIS = {name: {"p": 0, "i": -1, "d": 1, "dd": 2}[name.split("_")[-1]] for name in GAIN_NAMES}
#: Rider input channel of each gain: 0 = roll angle phi, 1 = steer angle delta.
GAIN_CHANNEL = {name: 0 if "_phi_" in name else 1 for name in GAIN_NAMES}

_OUTPUTS = {"phi": 0, "delta": 1}


@dataclass(frozen=True)
class SymbolicClosedLoop:
    """The closed loop of eq 2-34 and its gain sensitivities, symbolic and lambdified.

    Attributes
    ----------
    output : str
        ``"phi"`` or ``"delta"`` (the row of G).
    free : tuple of str
        Gains differentiated, in order.
    G : sympy.Expr
        Closed-loop transfer function from w to the output.
    dG : tuple of sympy.Expr
        ``dG / dk`` for each free gain.
    symbols : dict[str, sympy.Symbol]
        Symbols used: ``s``, ``v``, ``g``, ``M11`` ... ``K2_22``, ``H_fw1``, ``H_fw2``,
        ``omega_c``, ``zeta``, ``G_tau`` and the eight gains.
    numeric : callable
        ``numeric(s, *args) -> (G, dG_1, ..., dG_m)``, see :func:`closed_loop_sensitivities`.
    derivation_time : float
        Wall time of the derivation and lambdification (s).
    """

    output: str
    free: tuple
    G: sp.Expr
    dG: tuple
    symbols: dict
    numeric: object
    derivation_time: float

    def analytic_dG(self, name: str) -> sp.Expr:
        """The closed form ``P_yu G_nm G_tau b_k G_c / (1 - K P_yu)`` for gain ``name``.

        Parameters
        ----------
        name : str
            One of :data:`GAIN_NAMES`.

        Returns
        -------
        sympy.Expr
        """
        if name not in GAIN_NAMES:
            raise ValueError(f"unknown gain {name!r}; expected one of {GAIN_NAMES}")
        parts = _closed_loop_parts()
        G_rows = parts["G_rows"]
        c = GAIN_CHANNEL[name]
        s = parts["symbols"]["s"]
        b = s ** GAIN_BASIS[name]
        i = _OUTPUTS[self.output]
        return parts["P_yu"][i] * parts["G_nm"] * parts["symbols"]["G_tau"] * b * G_rows[c] / (1 - parts["L"])


@functools.lru_cache(maxsize=None)
def derive_closed_loop(free: tuple = GAIN_NAMES, output: str = "delta") -> SymbolicClosedLoop:
    """Derive ``G(s, theta)`` (eq 2-34 with 2-19) and ``dG/dk`` for each free gain.

    Parameters
    ----------
    free : tuple of str
        Gains to differentiate (subset of :data:`GAIN_NAMES`, any order).
    output : {"delta", "phi"}
        Output of the closed loop (thesis chapter 5 uses ``delta``).

    Returns
    -------
    SymbolicClosedLoop
        Cached per ``(free, output)``.

    References
    ----------
    Thesis eqs 2-15 -- 2-19, 2-29 -- 2-34 and section 5-5-3.

    Examples
    --------
    >>> cl = derive_closed_loop(("k_phi_p", "k_delta_i"))
    >>> cl.free, cl.derivation_time < 5.0
    (('k_phi_p', 'k_delta_i'), True)
    """
    free = tuple(free)
    unknown = [k for k in free if k not in GAIN_NAMES]
    if unknown or len(set(free)) != len(free) or not free:
        raise ValueError(f"free must be distinct gains from {GAIN_NAMES}, got {free!r}")
    if output not in _OUTPUTS:
        raise ValueError(f"output must be 'delta' or 'phi', got {output!r}")
    t0 = time.perf_counter()
    parts = _closed_loop_parts()
    sy = parts["symbols"]
    G = parts["G_rows"][_OUTPUTS[output]]
    dG = tuple(sp.diff(G, sy[k]) for k in free)
    args = _argument_symbols(sy)
    numeric = sp.lambdify(args, [G, *dG], modules="numpy", cse=True)
    return SymbolicClosedLoop(
        output=output, free=free, G=G, dG=dG, symbols=sy, numeric=numeric,
        derivation_time=time.perf_counter() - t0,
    )


def closed_loop_sensitivities(
    bike, v: float, gains, f_hz, free=None, H_fw=None, omega_c: float | None = None,
    zeta: float | None = None, tau_d: float = 0.0, delay: str = "none", pade_order: int = 2,
    output: str = "delta", normalized: bool = False,
):
    """Evaluate ``G(j 2 pi f)`` and ``dG/dk`` for the free gains on a frequency grid.

    Parameters
    ----------
    bike : object with attributes ``M, C1, K0, K2`` (2x2) and ``g`` (m/s^2)
        E.g. ``bikeid_core.models.whipple.WhippleModel``.
    v : float
        Forward speed (m/s).
    gains : RiderModel, RiderGains, dict or array_like (8,)
        Rider gains in the order of :data:`GAIN_NAMES` (units N m/rad, N m/(rad s),
        N m s/rad, N m s^2/rad). A ``bikeid_core.models.rider.RiderModel`` also sets
        ``omega_c``, ``zeta``, ``tau_d``, ``delay`` and ``pade_order``.
    f_hz : array_like, shape (n,)
        Frequencies (Hz), > 0 (the integral gain has a pole at 0).
    free : sequence of str, optional
        Gains to differentiate; default: the non-zero gains.
    H_fw : array_like, shape (2,), optional
        Map from w (N) to ``[T_phi, T_delta]`` (m); default the printed eq 3-1
        (:data:`bikeid_core.thesis.printed.H_FW_EQ_3_1`).
    omega_c, zeta : float, optional
        Neuromuscular lag (eq 2-17): cut-off (rad/s) and damping; default
        ``bikeid_core.models.rider.OMEGA_C`` and ``bikeid_core.models.rider.ZETA``.
    tau_d : float
        Time delay (s), eq 2-18.
    delay : {"none", "pade", "exact"}
        How ``G_tau`` is evaluated (``"none"`` ignores ``tau_d``).
    pade_order : int
        Order of the Padé approximation (eq 4-42 is order 2).
    output : {"delta", "phi"}
        Closed-loop output.
    normalized : bool
        If True return ``k dG/dk`` (sensitivity to the normalised gain
        ``k / k_hat``, as in the thesis's covariance normalisation eq 4-43).

    Returns
    -------
    G : ndarray, shape (n,), complex
        Closed-loop frequency response (rad/N).
    dG : ndarray, shape (len(free), n), complex
        Sensitivities (rad/N per gain unit; or rad/N if normalized).
    free : tuple of str
        The gains, in the order of the rows of ``dG``.

    References
    ----------
    Thesis eq 2-34, 2-19, section 5-5-3 (Figs 5-2 -- 5-4).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> I = np.eye(2)
    >>> bike = SimpleNamespace(M=I, C1=0 * I, K0=I, K2=0 * I, g=1.0)
    >>> G, dG, free = closed_loop_sensitivities(bike, 1.0, np.zeros(8), [1.0], free=["k_delta_p"],
    ...                                         H_fw=(0.0, 1.0), omega_c=10.0, zeta=1.0)
    >>> s = 2j * np.pi
    >>> bool(np.isclose(G[0], 1 / (s**2 + 1)))
    True
    """
    if hasattr(gains, "gains") and hasattr(gains, "omega_c"):  # a rider.RiderModel
        rm = gains
        gains, omega_c, zeta = rm.gains, rm.omega_c, rm.zeta
        tau_d, delay, pade_order = rm.tau_d, rm.delay, rm.pade_order
    gains = _gain_array(gains)
    if free is None:
        free = tuple(k for k, g in zip(GAIN_NAMES, gains) if g != 0.0)
        if not free:
            raise ValueError("all gains are zero: pass free=... to choose the gains to differentiate")
    free = tuple(free)
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    if f.ndim != 1 or np.any(f <= 0) or not np.all(np.isfinite(f)):
        raise ValueError("f_hz must be a 1-D array of positive, finite frequencies (Hz)")
    omega_c, zeta = _rider_constants(omega_c, zeta)
    H_fw = np.asarray(printed.H_FW_EQ_3_1 if H_fw is None else H_fw, dtype=float)
    if H_fw.shape != (2,):
        raise ValueError(f"H_fw must have shape (2,), got {H_fw.shape}")
    s = 2j * np.pi * f
    G_tau = delay_response(s, tau_d, delay, pade_order)
    cl = derive_closed_loop(free, output)
    mats = [np.asarray(getattr(bike, n), dtype=float) for n in ("M", "C1", "K0", "K2")]
    for n, X in zip(("M", "C1", "K0", "K2"), mats):
        if X.shape != (2, 2):
            raise ValueError(f"bike.{n} must be 2x2, got shape {X.shape}")
    vals = [X.ravel()[i] for X in mats for i in range(4)]
    out = cl.numeric(s, float(v), float(bike.g), *vals, H_fw[0], H_fw[1], omega_c, zeta, G_tau, *gains)
    G = np.broadcast_to(np.asarray(out[0], dtype=complex), s.shape).copy()
    dG = np.array([np.broadcast_to(np.asarray(d, dtype=complex), s.shape) for d in out[1:]])
    if normalized:
        dG = dG * np.array([gains[GAIN_NAMES.index(k)] for k in free])[:, None]
    return G, dG, free


def delay_response(s, tau_d: float, delay: str = "none", pade_order: int = 2):
    """Frequency response of the delay ``G_tau`` (eq 2-18) or its Padé approximation (eq 4-42).

    Parameters
    ----------
    s : array_like, complex
        Laplace variable values (rad/s), e.g. ``2j pi f``.
    tau_d : float
        Delay (s), >= 0.
    delay : {"none", "pade", "exact"}
        ``"none"`` returns 1, ``"exact"`` ``exp(-s tau_d)``, ``"pade"`` the
        diagonal Padé approximant of order ``pade_order``.
    pade_order : int
        Padé order (>= 1).

    Returns
    -------
    ndarray, complex, shape of ``s``

    Examples
    --------
    >>> s = np.array([1j])
    >>> bool(np.isclose(delay_response(s, 0.03, "pade")[0], np.exp(-0.03j), atol=1e-8))
    True
    """
    s = np.asarray(s, dtype=complex)
    if tau_d < 0 or not np.isfinite(tau_d):
        raise ValueError(f"tau_d must be a finite delay >= 0 (s), got {tau_d!r}")
    if delay == "none" or tau_d == 0.0:
        return np.ones_like(s)
    if delay == "exact":
        return np.exp(-s * tau_d)
    if delay == "pade":
        n = int(pade_order)
        if n < 1:
            raise ValueError(f"pade_order must be >= 1, got {pade_order!r}")
        from math import factorial

        c = [factorial(2 * n - j) * factorial(n) / (factorial(2 * n) * factorial(j) * factorial(n - j))
             for j in range(n + 1)]
        z = -s * tau_d
        num = sum(cj * z**j for j, cj in enumerate(c))
        den = sum(cj * (-z) ** j for j, cj in enumerate(c))
        return num / den
    raise ValueError(f"delay must be 'none', 'pade' or 'exact', got {delay!r}")


# --------------------------------------------------------------------------- private


@functools.lru_cache(maxsize=None)
def _closed_loop_parts() -> dict:
    """Build the symbolic plant and rider once (eqs 2-2, 2-15 -- 2-19, 2-29 -- 2-34)."""
    s, v, g = sp.symbols("s v g")
    names = {}
    mats = {}
    for X in ("M", "C1", "K0", "K2"):
        entries = sp.symbols(f"{X}_11 {X}_12 {X}_21 {X}_22")
        for e in entries:
            names[str(e)] = e
        mats[X] = sp.Matrix(2, 2, entries)
    H1, H2, omega_c, zeta, G_tau = sp.symbols("H_fw1 H_fw2 omega_c zeta G_tau")
    k = {name: sp.Symbol(name) for name in GAIN_NAMES}
    A = mats["M"] * s**2 + v * mats["C1"] * s + g * mats["K0"] + v**2 * mats["K2"]
    detA = A.det()
    adjA = sp.Matrix([[A[1, 1], -A[0, 1]], [-A[1, 0], A[0, 0]]])
    H_yf = adjA / detA  # eq 2-10 with the 2x2 inverse written out
    P_yw = H_yf * sp.Matrix([H1, H2])  # eq 2-30
    P_yu = H_yf * sp.Matrix([0, 1])  # H_fu = [0, 1]^T, eq 2-14
    G_nm = omega_c**2 / (s**2 + 2 * zeta * omega_c * s + omega_c**2)  # eq 2-17 (with the s)
    K_phi = k["k_phi_p"] + k["k_phi_i"] / s + k["k_phi_d"] * s + k["k_phi_dd"] * s**2  # eq 2-15
    K_delta = k["k_delta_p"] + k["k_delta_i"] / s + k["k_delta_d"] * s + k["k_delta_dd"] * s**2  # eq 2-16
    K = G_nm * G_tau * sp.Matrix([[K_phi, K_delta]])  # eq 2-19, 1x2
    L = (K * P_yu)[0, 0]  # scalar loop gain
    a = (K * P_yw)[0, 0]
    G_rows = [P_yw[i] + P_yu[i] * a / (1 - L) for i in range(2)]  # eq 2-34, scalar inverse
    symbols = {"s": s, "v": v, "g": g, **names, "H_fw1": H1, "H_fw2": H2,
               "omega_c": omega_c, "zeta": zeta, "G_tau": G_tau, **k}
    return {"symbols": symbols, "G_rows": G_rows, "P_yu": P_yu, "P_yw": P_yw, "G_nm": G_nm, "L": L}


def _argument_symbols(sy: dict) -> list:
    mats = [sy[f"{X}_{ij}"] for X in ("M", "C1", "K0", "K2") for ij in ("11", "12", "21", "22")]
    return [sy["s"], sy["v"], sy["g"], *mats, sy["H_fw1"], sy["H_fw2"], sy["omega_c"], sy["zeta"],
            sy["G_tau"], *[sy[k] for k in GAIN_NAMES]]


def _gain_array(gains) -> np.ndarray:
    if hasattr(gains, "as_array"):
        arr = np.asarray(gains.as_array(), dtype=float)
    elif isinstance(gains, dict):
        bad = [k for k in gains if k not in GAIN_NAMES]
        if bad:
            raise ValueError(f"unknown gain names {bad}; expected names from {GAIN_NAMES}")
        arr = np.array([float(gains.get(k, 0.0)) for k in GAIN_NAMES])
    else:
        arr = np.asarray(gains, dtype=float)
    if arr.shape != (8,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"gains must be 8 finite values in the order {GAIN_NAMES}, got shape {arr.shape}")
    return arr


def _rider_constants(omega_c, zeta):
    omega_c = rider.OMEGA_C if omega_c is None else omega_c
    zeta = rider.ZETA if zeta is None else zeta
    if not (omega_c > 0 and zeta > 0):
        raise ValueError(f"omega_c (rad/s) and zeta must be positive, got {omega_c!r}, {zeta!r}")
    return float(omega_c), float(zeta)
