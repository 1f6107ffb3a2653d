"""Linearised Whipple bicycle model (thesis chapter 2-1).

The roll and steer equations of the linearised Whipple bicycle (with a rigid
rider, thesis eq 2-2),

.. math:: M \\ddot q + v C_1 \\dot q + (g K_0 + v^2 K_2) q = f,

with :math:`q = [\\phi, \\delta]^T` (rad) and :math:`f = [T_\\phi, T_\\delta]^T`
(N m). The canonical matrices are computed from the Meijaard et al. (2007)
benchmark parameters by :func:`bicycleparameters.bicycle.benchmark_par_to_canonical`;
nothing is re-derived here. :class:`WhippleModel` gives the state space form
(eq 2-7 to 2-9) with state ``x = [phi_dot, delta_dot, phi, delta]``, the
eigenvalues over a speed range and the weave and capsize speeds;
:func:`heading_and_path` integrates the heading and rear-contact path
(eq 2-3 to 2-5) and :func:`lateral_acceleration` is eq 2-6.

References
----------
Meijaard, Papadopoulos, Ruina & Schwab (2007), Proc. R. Soc. A 463, 1955-1982.
de Lange (2011), MSc thesis TU Delft, chapter 2-1.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bikeid_core import validate
from bikeid_core.thesis import printed

__all__ = [
    "PARAMETER_NAMES",
    "STATE_NAMES",
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "benchmark_parameters",
    "validate_parameters",
    "canonical_matrices",
    "WhippleModel",
    "heading_and_path",
    "lateral_acceleration",
    "thesis_model",
]


#: Meijaard et al. (2007) benchmark parameter names (SI units: m, rad, kg, kg m^2, m/s^2).
PARAMETER_NAMES = (
    "w", "c", "lam", "g", "rR", "rF", "mR", "mB", "mH", "mF",
    "xB", "zB", "xH", "zH", "IRxx", "IRyy", "IBxx", "IByy", "IBzz", "IBxz",
    "IFxx", "IFyy", "IHxx", "IHyy", "IHzz", "IHxz",
)
#: State names of :meth:`WhippleModel.A` (units rad/s, rad/s, rad, rad).
STATE_NAMES = ("phi_dot", "delta_dot", "phi", "delta")
#: Input names of :meth:`WhippleModel.B` (N m).
INPUT_NAMES = ("T_phi", "T_delta")
#: Output names of :meth:`WhippleModel.state_space` (rad).
OUTPUT_NAMES = ("phi", "delta")

# physically plausible ranges (open below) of the parameters that must be positive: a value
# outside is a unit or typing mistake (a mass in grams, a length in mm), not a bicycle
_RANGES = {
    "w": (0.0, 10.0, "wheelbase, m"), "g": (0.0, 100.0, "gravity, m/s^2"),
    "rR": (0.0, 5.0, "rear wheel radius, m"), "rF": (0.0, 5.0, "front wheel radius, m"),
    **{m: (0.0, 1000.0, "mass, kg") for m in ("mR", "mB", "mH", "mF")},
    **{i: (0.0, 1000.0, "inertia, kg m^2") for i in ("IRxx", "IRyy", "IBxx", "IByy", "IBzz",
                                                    "IFxx", "IFyy", "IHxx", "IHyy", "IHzz")},
    "c": (None, None, "trail, m"), "lam": (None, None, "steer axis tilt, rad"),
    "IBxz": (None, None, "product of inertia, kg m^2"), "IHxz": (None, None, "product of inertia, kg m^2"),
}


def benchmark_parameters() -> dict[str, float]:
    """Return the Meijaard et al. (2007) benchmark bicycle parameters.

    Taken from ``dtk.bicycle.benchmark_parameters`` (DynamicistToolKit, a
    dependency of ``bicycleparameters``), which holds the full-precision
    values of Meijaard et al. (2007, Table 1). The text file
    ``app-data/bicycles/Benchmark/Parameters/BenchmarkBenchmark.txt`` shipped
    with ``bicycleparameters`` is *not* used: it rounds ``IHxx``, ``IHzz`` and
    ``IHxz`` (0.0589, 0.0071, -0.0076 instead of 0.05892, 0.00708, -0.00756),
    which moves the weave speed by 1e-4 m/s.

    Returns
    -------
    dict[str, float]
        The 26 parameters of :data:`PARAMETER_NAMES` in SI units: lengths in m
        (``w, c, rR, rF, xB, zB, xH, zH``), ``lam`` in rad, ``g`` in m/s^2,
        masses in kg, inertias in kg m^2.

    References
    ----------
    Meijaard et al. (2007), Table 1.

    Examples
    --------
    >>> par = benchmark_parameters()
    >>> par["w"], par["mB"], round(par["lam"], 6)
    (1.02, 85.0, 0.314159)
    """
    from dtk.bicycle import benchmark_parameters as _dtk_benchmark

    raw = _dtk_benchmark()
    return {name: float(raw[name]) for name in PARAMETER_NAMES}


def validate_parameters(par: dict) -> dict[str, float]:
    """Check a Meijaard parameter dict and return a plain-float copy.

    Parameters
    ----------
    par : dict
        Must hold every name of :data:`PARAMETER_NAMES` (extra keys are
        ignored); values are floats (or objects with ``nominal_value``, such
        as ``uncertainties`` numbers, whose nominal value is used).

    Returns
    -------
    dict[str, float]
        The 26 parameters as floats.

    Raises
    ------
    TypeError
        Naming the parameter when its value is not a real scalar (text such as
        ``"85"``, a vector, a bool).
    ValueError
        Naming the culprit when a parameter is missing, non-finite or
        non-physical (mass, inertia, radius, wheelbase or gravity not positive or
        absurdly large -- masses and inertias above 1000, radii above 5 m, a wheelbase
        above 10 m, g above 100 m/s^2; steer axis tilt outside (-pi/2, pi/2); a body
        inertia tensor that is not positive definite).

    Examples
    --------
    >>> p = validate_parameters(benchmark_parameters())
    >>> validate_parameters(dict(p, mB=-1.0))
    Traceback (most recent call last):
    ...
    ValueError: parameter 'mB' (mass, kg) must be in (0.0, 1000.0], got -1.0
    >>> validate_parameters(dict(p, w="1.02"))
    Traceback (most recent call last):
    ...
    TypeError: parameter 'w' (wheelbase, m) must be a real number, got str '1.02'
    """
    if not isinstance(par, dict):
        raise ValueError(f"par must be a dict of Meijaard parameters, got {type(par).__name__}")
    missing = [n for n in PARAMETER_NAMES if n not in par]
    if missing:
        raise ValueError(f"parameter dict lacks {missing}; Meijaard names needed: {PARAMETER_NAMES}")
    out = {}
    for name in PARAMETER_NAMES:
        value = getattr(par[name], "nominal_value", par[name])
        lo, hi, what = _RANGES.get(name, (None, None, "m"))
        out[name] = validate.real(f"parameter {name!r} ({what})", value, lo, hi, lo_open=lo is not None)
    if not -math.pi / 2 < out["lam"] < math.pi / 2:
        raise ValueError(f"parameter 'lam' (steer axis tilt, rad) must lie in (-pi/2, pi/2), got {out['lam']}")
    for body in ("B", "H"):
        ixx, izz, ixz = out[f"I{body}xx"], out[f"I{body}zz"], out[f"I{body}xz"]
        if ixx * izz - ixz**2 <= 0.0:
            raise ValueError(
                f"inertia of body {body} is not positive definite: I{body}xx*I{body}zz - I{body}xz^2 = "
                f"{ixx * izz - ixz**2:.4g} <= 0")
    return out


def canonical_matrices(par: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Canonical matrices M, C1, K0, K2 of the linearised Whipple bicycle (eq 2-2).

    Parameters
    ----------
    par : dict
        Meijaard et al. (2007) parameters (see :func:`validate_parameters`);
        extra keys are ignored, the dict is not modified.

    Returns
    -------
    M : ndarray, shape (2, 2)
        Mass matrix (kg m^2).
    C1 : ndarray, shape (2, 2)
        Velocity-proportional damping-like matrix (kg m).
    K0 : ndarray, shape (2, 2)
        Gravity-proportional stiffness matrix (kg m).
    K2 : ndarray, shape (2, 2)
        Speed-squared-proportional stiffness matrix (kg).

    References
    ----------
    Meijaard et al. (2007), Appendix A; thesis eq 2-2;
    ``bicycleparameters.bicycle.benchmark_par_to_canonical``.

    Examples
    --------
    >>> M, C1, K0, K2 = canonical_matrices(benchmark_parameters())
    >>> np.round(M, 6)
    array([[80.81722 ,  2.319413],
           [ 2.319413,  0.297842]])
    """
    from bicycleparameters.bicycle import benchmark_par_to_canonical

    p = validate_parameters(par)
    M, C1, K0, K2 = benchmark_par_to_canonical(dict(p))
    return tuple(np.asarray(X, dtype=float).reshape(2, 2) for X in (M, C1, K0, K2))


@dataclass(frozen=True, eq=False)
class WhippleModel:
    """Linearised roll-steer dynamics of a bicycle with rigid rider (eq 2-2, 2-7..2-10).

    Parameters
    ----------
    M : array_like, shape (2, 2)
        Mass matrix (kg m^2), symmetric positive definite.
    C1 : array_like, shape (2, 2)
        Damping-like matrix per unit speed (kg m).
    K0 : array_like, shape (2, 2)
        Stiffness matrix per unit gravity (kg m).
    K2 : array_like, shape (2, 2)
        Stiffness matrix per unit speed squared (kg).
    g : float, optional
        Gravitational acceleration (m/s^2), default 9.81.
    params : dict or None, optional
        The Meijaard parameters the matrices came from (kept for the
        geometry: ``w``, ``c``, ``lam``), or None.

    References
    ----------
    Thesis eq 2-2, 2-7 to 2-10; Meijaard et al. (2007).

    Examples
    --------
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> bike.A(5.0).shape, bike.B().shape
    ((4, 4), (4, 2))
    >>> round(bike.weave_speed(), 6), round(bike.capsize_speed(), 6)
    (4.292383, 6.024262)
    """

    M: np.ndarray
    C1: np.ndarray
    K0: np.ndarray
    K2: np.ndarray
    g: float = 9.81
    params: dict | None = field(default=None)

    def __post_init__(self):
        for name in ("M", "C1", "K0", "K2"):
            X = np.array(getattr(self, name), dtype=float)
            if X.shape != (2, 2):
                raise ValueError(f"{name} must have shape (2, 2), got {X.shape}")
            if not np.all(np.isfinite(X)):
                raise ValueError(f"{name} must be finite, got {X.tolist()}")
            X.setflags(write=False)
            object.__setattr__(self, name, X)
        M = self.M
        if abs(M[0, 1] - M[1, 0]) > 1e-9 * max(1.0, np.abs(M).max()):
            raise ValueError(f"M must be symmetric, got {M.tolist()}")
        if M[0, 0] <= 0 or np.linalg.det(M) <= 0:
            raise ValueError(f"M must be positive definite, got {M.tolist()}")
        g = float(self.g)
        if not math.isfinite(g) or g <= 0:
            raise ValueError(f"g (m/s^2) must be finite and > 0, got {self.g}")
        object.__setattr__(self, "g", g)
        object.__setattr__(self, "_Minv", np.linalg.inv(M))

    @classmethod
    def from_parameters(cls, par: dict) -> "WhippleModel":
        """Build the model from Meijaard parameters (``g`` taken from ``par``).

        Parameters
        ----------
        par : dict
            Meijaard et al. (2007) parameters, see :func:`validate_parameters`.

        Returns
        -------
        WhippleModel

        Examples
        --------
        >>> WhippleModel.from_parameters(benchmark_parameters()).g
        9.81
        """
        p = validate_parameters(par)
        M, C1, K0, K2 = canonical_matrices(p)
        return cls(M, C1, K0, K2, g=p["g"], params=p)

    def A(self, v: float) -> np.ndarray:
        """State matrix (eq 2-9) for ``x = [phi_dot, delta_dot, phi, delta]``.

        Parameters
        ----------
        v : float
            Forward speed (m/s), >= 0.

        Returns
        -------
        ndarray, shape (4, 4)
            Units 1/s (velocity rows: 1/s^2 on the angle columns).

        Examples
        --------
        >>> bike = WhippleModel.from_parameters(benchmark_parameters())
        >>> bike.A(0.0)[2:, :].tolist()
        [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]
        """
        v = _check_speed(v)
        Mi = self._Minv
        A = np.zeros((4, 4))
        A[:2, :2] = -v * Mi @ self.C1
        A[:2, 2:] = -Mi @ (self.g * self.K0 + v**2 * self.K2)
        A[2, 0] = A[3, 1] = 1.0
        return A

    def B(self) -> np.ndarray:
        """Input matrix (eq 2-9) for ``f = [T_phi, T_delta]`` (N m).

        Returns
        -------
        ndarray, shape (4, 2)
            Units 1/(kg m^2).

        Examples
        --------
        >>> WhippleModel.from_parameters(benchmark_parameters()).B()[2:].tolist()
        [[0.0, 0.0], [0.0, 0.0]]
        """
        B = np.zeros((4, 2))
        B[:2, :] = self._Minv
        return B

    @staticmethod
    def C() -> np.ndarray:
        """Output matrix (eq 2-9) selecting ``y = [phi, delta]``; shape (2, 4).

        Examples
        --------
        >>> WhippleModel.C().tolist()
        [[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
        """
        return np.hstack([np.zeros((2, 2)), np.eye(2)])

    def state_space(self, v: float):
        """Bicycle as a ``control.StateSpace`` (eq 2-7 to 2-9).

        Parameters
        ----------
        v : float
            Forward speed (m/s), >= 0.

        Returns
        -------
        control.StateSpace
            Inputs ``[T_phi, T_delta]`` (N m), outputs ``[phi, delta]`` (rad),
            states ``[phi_dot, delta_dot, phi, delta]``.

        Examples
        --------
        >>> sys = WhippleModel.from_parameters(benchmark_parameters()).state_space(5.0)
        >>> sys.ninputs, sys.noutputs, sys.nstates
        (2, 2, 4)
        """
        import control

        return control.ss(self.A(v), self.B(), self.C(), np.zeros((2, 2)),
                          inputs=list(INPUT_NAMES), outputs=list(OUTPUT_NAMES),
                          states=list(STATE_NAMES), name=f"whipple_v{float(v):g}")

    def transfer_function(self, v: float):
        """Transfer function matrix H_yf(s) (eq 2-10) as ``control.TransferFunction``.

        Parameters
        ----------
        v : float
            Forward speed (m/s), >= 0.

        Returns
        -------
        control.TransferFunction
            2x2, from ``[T_phi, T_delta]`` (N m) to ``[phi, delta]`` (rad).

        Examples
        --------
        >>> H = WhippleModel.from_parameters(benchmark_parameters()).transfer_function(5.0)
        >>> H.ninputs, H.noutputs
        (2, 2)
        """
        import control

        return control.ss2tf(self.state_space(v))

    def frequency_response(self, v: float, omega) -> np.ndarray:
        """H_yf(j omega) = C (j omega I - A)^-1 B (eq 2-10), evaluated pointwise.

        Parameters
        ----------
        v : float
            Forward speed (m/s).
        omega : array_like, shape (n,)
            Angular frequencies (rad/s).

        Returns
        -------
        ndarray, shape (n, 2, 2), complex
            ``H[k, i, j]``: output i (phi, delta; rad) per input j (T_phi, T_delta; N m).

        Examples
        --------
        >>> bike = WhippleModel.from_parameters(benchmark_parameters())
        >>> bike.frequency_response(5.0, [1.0, 10.0]).shape
        (2, 2, 2)
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        if omega.ndim != 1 or not np.all(np.isfinite(omega)):
            raise ValueError("omega must be a finite 1-D array of angular frequencies (rad/s)")
        A, B, C = self.A(v), self.B(), self.C()
        sI_A = 1j * omega[:, None, None] * np.eye(4) - A
        return C @ np.linalg.solve(sI_A, np.broadcast_to(B, (omega.size, 4, 2)))

    def eigenvalues(self, v) -> np.ndarray:
        """Eigenvalues of A(v) for each speed, sorted by real part (descending).

        Parameters
        ----------
        v : float or array_like, shape (n_v,)
            Forward speeds (m/s), >= 0.

        Returns
        -------
        ndarray, shape (n_v, 4), complex
            Eigenvalues (1/s); for a scalar ``v``, shape (1, 4).

        Examples
        --------
        >>> bike = WhippleModel.from_parameters(benchmark_parameters())
        >>> bike.eigenvalues([0.0, 5.0]).shape
        (2, 4)
        """
        vs = np.atleast_1d(np.asarray(v, dtype=float))
        if vs.ndim != 1:
            raise ValueError(f"v must be a scalar or 1-D array of speeds (m/s), got shape {vs.shape}")
        A = np.stack([self.A(vi) for vi in vs])
        ev = np.linalg.eigvals(A).astype(complex)
        order = np.lexsort((ev.imag, -ev.real), axis=-1)
        return np.take_along_axis(ev, order, axis=-1)

    def weave_speed(self, v_range=(0.0, 10.0), n_grid: int = 201) -> float:
        """Speed (m/s) at which the weave mode becomes stable (real part crosses 0 from above).

        The weave mode is the oscillatory eigenvalue pair; its largest real
        part is bracketed on a speed grid and the root refined with
        :func:`scipy.optimize.brentq` (xtol 1e-12 m/s).

        Parameters
        ----------
        v_range : tuple of float, optional
            Speed interval (m/s) searched.
        n_grid : int, optional
            Number of grid speeds used for bracketing.

        Returns
        -------
        float
            Weave speed v_w (m/s); 4.292382 m/s for the benchmark
            (Meijaard et al. 2007).

        Raises
        ------
        ValueError
            If no stabilising crossing of the weave mode is found in ``v_range``.

        Examples
        --------
        >>> round(WhippleModel.from_parameters(benchmark_parameters()).weave_speed(), 5)
        4.29238
        """
        return self._crossing(self._weave_real, v_range, n_grid, falling=True, what="weave")

    def capsize_speed(self, v_range=(0.0, 10.0), n_grid: int = 201) -> float:
        """Speed (m/s) at which the capsize mode becomes unstable (real eigenvalue crosses 0 upward).

        Searched above the weave speed when one exists (the capsize mode is
        the real eigenvalue closest to zero there), refined with
        :func:`scipy.optimize.brentq`.

        Parameters
        ----------
        v_range : tuple of float, optional
            Speed interval (m/s) searched.
        n_grid : int, optional
            Number of grid speeds used for bracketing.

        Returns
        -------
        float
            Capsize speed v_c (m/s); 6.024262 m/s for the benchmark.

        Raises
        ------
        ValueError
            If no destabilising crossing of a real eigenvalue is found.

        Examples
        --------
        >>> round(WhippleModel.from_parameters(benchmark_parameters()).capsize_speed(), 5)
        6.02426
        """
        lo, hi = v_range
        try:
            lo = max(lo, self.weave_speed(v_range, n_grid))
        except ValueError:
            pass
        return self._crossing(self._capsize_real, (lo, hi), n_grid, falling=False, what="capsize")

    # ----------------------------------------------------------------- private
    def _weave_real(self, v: float) -> float:
        ev = np.linalg.eigvals(self.A(v))
        osc = ev[np.abs(ev.imag) > 1e-9]
        return float(osc.real.max()) if osc.size else math.nan

    def _capsize_real(self, v: float) -> float:
        ev = np.linalg.eigvals(self.A(v))
        real = ev[np.abs(ev.imag) <= 1e-9].real
        return float(real.max()) if real.size else math.nan

    def _crossing(self, fun, v_range, n_grid, falling, what):
        from scipy.optimize import brentq

        lo, hi = (float(x) for x in v_range)
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
            raise ValueError(f"v_range must satisfy 0 <= lo < hi (m/s), got {v_range}")
        grid = np.linspace(lo, hi, int(n_grid))
        vals = np.array([fun(v) for v in grid])
        for i in range(len(grid) - 1):
            a, b = vals[i], vals[i + 1]
            if not (math.isfinite(a) and math.isfinite(b)):
                continue
            if (falling and a > 0 >= b) or (not falling and a < 0 <= b):
                if b == 0.0:
                    return float(grid[i + 1])
                return float(brentq(fun, grid[i], grid[i + 1], xtol=1e-12, rtol=1e-14))
        raise ValueError(f"no {what} speed found in v_range={v_range} (m/s)")


def heading_and_path(t, delta, v, w, c, lam, delta_dot=None):
    """Heading and rear-contact path from the steer angle (eq 2-3 to 2-5).

    Integrates psi_dot = (v delta + c delta_dot) cos(lam) / w,
    x_p_dot = v cos(psi), y_p_dot = v sin(psi) with the trapezoidal rule,
    starting from psi = x_p = y_p = 0.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing time (s).
    delta : array_like, shape (n,)
        Steer angle (rad).
    v : float or array_like, shape (n,)
        Forward speed (m/s), >= 0.
    w : float
        Wheelbase (m), > 0.
    c : float
        Trail (m).
    lam : float
        Steer axis tilt (rad).
    delta_dot : array_like, shape (n,), optional
        Steer rate (rad/s); by default ``numpy.gradient(delta, t)``.

    Returns
    -------
    psi : ndarray, shape (n,)
        Heading (rad).
    x_p, y_p : ndarray, shape (n,)
        Rear contact point coordinates (m).

    References
    ----------
    Thesis eq 2-3, 2-4, 2-5; Meijaard et al. (2007).

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 101)
    >>> psi, x, y = heading_and_path(t, np.zeros(101), 5.0, 1.02, 0.08, np.pi / 10)
    >>> round(float(x[-1]), 9), float(y[-1])
    (5.0, 0.0)
    """
    t = _as_1d(t, "t")
    n = t.size
    if n < 2 or not np.all(np.diff(t) > 0):
        raise ValueError("t must hold at least 2 strictly increasing times (s)")
    delta = _as_1d(delta, "delta", n)
    v = np.broadcast_to(np.asarray(v, dtype=float), (n,)) if np.ndim(v) == 0 else _as_1d(v, "v", n)
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        raise ValueError("v (forward speed, m/s) must be finite and >= 0")
    w, c, lam = _check_geometry(w, c, lam)
    delta_dot = np.gradient(delta, t) if delta_dot is None else _as_1d(delta_dot, "delta_dot", n)
    from scipy.integrate import cumulative_trapezoid

    psi_dot = (v * delta + c * delta_dot) * math.cos(lam) / w
    psi = cumulative_trapezoid(psi_dot, t, initial=0.0)
    x_p = cumulative_trapezoid(v * np.cos(psi), t, initial=0.0)
    y_p = cumulative_trapezoid(v * np.sin(psi), t, initial=0.0)
    return psi, x_p, y_p


def lateral_acceleration(delta, delta_dot, v, w, c, lam):
    """Lateral rear-contact acceleration from steering, eq 2-6 (m/s^2).

    y_p'' = v psi_dot = (v^2/w) delta cos(lam) + (v c / w) delta_dot cos(lam).

    Parameters
    ----------
    delta : float or ndarray
        Steer angle (rad).
    delta_dot : float or ndarray
        Steer rate (rad/s), broadcast with ``delta``.
    v : float
        Forward speed (m/s), >= 0.
    w : float
        Wheelbase (m), > 0.
    c : float
        Trail (m).
    lam : float
        Steer axis tilt (rad).

    Returns
    -------
    ndarray
        Lateral acceleration (m/s^2), broadcast shape of the inputs.

    References
    ----------
    Thesis eq 2-6.

    Examples
    --------
    >>> round(float(lateral_acceleration(0.01, 0.0, 5.0, 1.02, 0.08, 0.0)), 6)
    0.245098
    """
    v = _check_speed(v)
    w, c, lam = _check_geometry(w, c, lam)
    delta = np.asarray(delta, dtype=float)
    delta_dot = np.asarray(delta_dot, dtype=float)
    if not (np.all(np.isfinite(delta)) and np.all(np.isfinite(delta_dot))):
        raise ValueError("delta and delta_dot must be finite")
    return (v**2 * delta + v * c * delta_dot) * math.cos(lam) / w


def thesis_model(g: float = 9.81) -> "WhippleModel":
    """The Davis bicycle with rigid rider from the matrices printed in thesis section 3-1-2.

    Parameters
    ----------
    g : float, optional
        Gravitational acceleration (m/s^2), default 9.81.

    Returns
    -------
    WhippleModel
        Model with ``M, C1, K0, K2`` = :data:`bikeid_core.thesis.printed.MATRICES_3_1_2` and ``params=None``.

    References
    ----------
    de Lange (2011), section 3-1-2.

    Examples
    --------
    >>> bool(thesis_model().M[0, 0] == printed.MATRICES_3_1_2["M"][0, 0])
    True
    """
    return WhippleModel(*(np.array(printed.MATRICES_3_1_2[k]) for k in ("M", "C1", "K0", "K2")), g=g)


def _check_speed(v) -> float:
    return validate.real("v (forward speed)", v, 0.0, unit="m/s")


def _check_geometry(w, c, lam):
    w = validate.positive("w (wheelbase)", w, unit="m")
    c = validate.real("c (trail)", c, unit="m")
    lam = validate.real("lam (steer axis tilt)", lam, -math.pi / 2, math.pi / 2, lo_open=True, hi_open=True,
                        unit="rad")
    return w, c, lam


def _as_1d(x, name, n=None):
    a = validate.finite_array(name, x, ndim=1)
    if n is not None and a.size != n:
        raise ValueError(f"{name} must have the same length as t ({n}), got {a.size}")
    return a
