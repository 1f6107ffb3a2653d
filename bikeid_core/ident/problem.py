"""The output-error fit problem of thesis section 4-2-2: what the criterion of eq 4-40 needs.

:class:`FitProblem` holds the known bicycle, the lateral-force map, the rider's fixed
dynamics (neuromuscular lag, delay model, hold) and the data: the pre-processed force
``w`` and the fit target, the FIR model's steer response. :class:`FitResult` is the
outcome of one least-squares fit (:func:`bikeid_core.ident.output_error.fit_gains`).

:func:`problem_from_fir` builds the problem from a run that has already been
pre-processed and FIR-identified (no reloading, no second pre-processing);
:func:`problem_from_run` pre-processes and FIR-identifies a run (loading it first when given its
number) and calls it.

References
----------
de Lange (2011), thesis eq 2-17..2-19, 2-24, 3-1, 4-38..4-42.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from bikeid_core import validate
from bikeid_core.data.loader import load_run
from bikeid_core.data.preprocess import preprocess
from bikeid_core.ident import fir
from bikeid_core.models import external, whipple
from bikeid_core.models.rider import GAIN_NAMES, OMEGA_C, TAU_D_PRINTED, ZETA
from bikeid_core.models.statespace import HOLDS
from bikeid_core.thesis import printed  # eq 3-1 H_fw: a printed model input

__all__ = [
    "DELAYS",
    "HOLDS",
    "GAIN_INDEX",
    "FitProblem",
    "FitResult",
    "problem_from_fir",
    "problem_from_run",
    "force_map",
    "check_gains",
    "check_free",
]

#: Delay models: none, Pade (eq 4-42), exact (integer sample delay, discrete time).
DELAYS = ("none", "pade", "exact")
#: Position of each gain name in :data:`bikeid_core.models.rider.GAIN_NAMES`.
GAIN_INDEX = {name: i for i, name in enumerate(GAIN_NAMES)}


@dataclass(frozen=True, eq=False)
class FitProblem:
    """Everything the output-error criterion of eq 4-40 needs.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle with passive rider (anything with ``A(v)`` (4x4) and ``B()``
        (4x2) for ``x = [phi_dot, delta_dot, phi, delta]``, ``f = [T_phi, T_delta]``).
    v : float
        Forward speed (m/s), > 0 (at standstill steering cannot balance a bicycle).
    H_fw : array_like, shape (2,)
        Map from the lateral force w (N) to the generalised forces
        ``[T_phi, T_delta]`` (m), eq 2-24 / 3-1.
    w : array_like, shape (N,)
        Pre-processed measured lateral force (N), sampled at ``fs``.
    target : array_like, shape (N,)
        Steer response of the FIR model to ``w`` (rad): the fit target.
    fs : float
        Sample rate (Hz).
    measured : array_like, shape (N,), optional
        Measured (pre-processed) steer angle (rad), for the second VAF.
    omega_c : float, optional
        Neuromuscular cut-off frequency (rad/s), default ``rider.OMEGA_C``.
    zeta : float, optional
        Neuromuscular damping ratio (-), default ``rider.ZETA``.
    delay : {"none", "pade", "exact"}, optional
        Time-delay model: none, Pade approximation (eq 4-42) or an exact delay of
        ``round(tau_d fs)`` samples on the applied torque in discrete time.
    tau_d : float, optional
        Time delay (s), used by ``"pade"`` and ``"exact"``; default ``rider.TAU_D_PRINTED`` (eq 2-18).
    pade_order : int, optional
        Order of the Pade approximation, default 2 (eq 4-42).
    hold : {"foh", "zoh"}, optional
        Inter-sample assumption for ``w`` when discretising: first-order
        (linear interpolation, MATLAB ``lsim``'s choice for smooth inputs) or
        zero-order hold.

    Raises
    ------
    TypeError
        For a non-numeric scalar (e.g. ``fs="200"``).
    ValueError
        For out-of-range values, non-finite or mismatched arrays.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(200); w[10:20] = 50.0
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(200), 200.0)
    >>> p.n_samples, p.delay
    (200, 'none')
    """

    bike: object
    v: float
    H_fw: np.ndarray
    w: np.ndarray
    target: np.ndarray
    fs: float
    measured: np.ndarray | None = None
    omega_c: float = OMEGA_C
    zeta: float = ZETA
    delay: str = "none"
    tau_d: float = TAU_D_PRINTED
    pade_order: int = 2
    hold: str = "foh"

    def __post_init__(self):
        fs = validate.positive("fs", self.fs, "Hz")
        v = validate.real("v", self.v, unit="m/s")
        if not v > 0:
            raise ValueError(f"v must be in (0, inf) m/s, got {v}: a bicycle at standstill (or reversing) cannot "
                             "be balanced by steering, so no rider gains stabilise it; pass the run's forward speed")
        H = validate.finite_array("H_fw", self.H_fw)
        if H.shape in ((2, 1), (1, 2)):
            H = H.reshape(2)
        if H.shape != (2,):
            raise ValueError(f"H_fw must be 2 numbers [T_phi/w, T_delta/w] (m), got shape {H.shape}")
        w = validate.finite_array("w", self.w, ndim=1, min_len=2)
        target = validate.finite_array("target", self.target, shape=(w.size,))
        measured = self.measured
        if measured is not None:
            measured = validate.finite_array("measured", measured, shape=(w.size,))
        validate.choice("delay", self.delay, DELAYS)
        validate.choice("hold", self.hold, HOLDS)
        tau_d = validate.real("tau_d", self.tau_d, 0.0, None, unit="s")
        omega_c = validate.positive("omega_c", self.omega_c, "rad/s")
        zeta = validate.positive("zeta", self.zeta)
        pade_order = validate.integer("pade_order", self.pade_order, 1, None)
        for name, val in (("H_fw", H), ("w", w), ("target", target), ("measured", measured)):
            if val is not None:
                val = np.array(val, dtype=float)
                val.setflags(write=False)
            object.__setattr__(self, name, val)
        for name, val in (("v", v), ("fs", fs), ("tau_d", tau_d), ("omega_c", omega_c),
                          ("zeta", zeta), ("pade_order", pade_order)):
            object.__setattr__(self, name, val)

    @property
    def n_samples(self) -> int:
        """Number of samples N."""
        return int(self.w.size)

    @property
    def delay_samples(self) -> int:
        """Exact delay in samples, ``round(tau_d * fs)``."""
        return int(round(self.tau_d * self.fs))

    def with_(self, **changes) -> "FitProblem":
        """Return a copy with some fields changed (e.g. ``delay="pade"``).

        Parameters
        ----------
        **changes
            New values of fields, by field name.
        """
        return replace(self, **changes)

    def settings(self) -> dict:
        """JSON-ready record of the model set-up: ``H_fw`` (m), ``zeta``, ``omega_c``
        (rad/s), ``delay``, ``tau_d`` (s), ``pade_order``, ``hold``, ``fs`` (Hz), ``v`` (m/s)."""
        return {"H_fw": [float(h) for h in self.H_fw], "zeta": float(self.zeta),
                "omega_c": float(self.omega_c), "delay": self.delay, "tau_d": float(self.tau_d),
                "pade_order": int(self.pade_order), "hold": self.hold, "fs": float(self.fs),
                "v": float(self.v)}


@dataclass(frozen=True, eq=False)
class FitResult:
    """Outcome of one least-squares fit.

    Attributes
    ----------
    gains : ndarray, shape (8,)
        All eight gains in :data:`GAIN_NAMES` order (0 when fixed).
    free : tuple of str
        Names of the fitted gains.
    cost : float
        ``0.5 * sum(e**2)`` (rad^2) at the optimum (eq D-2).
    vaf_fir : float
        VAF (%, eq 4-23) of the model's steer response against the FIR response.
    vaf_measured : float
        VAF (%) against the measured steer angle (NaN when not given).
    stable : bool
        True when the closed loop is asymptotically stable.
    residual : ndarray, shape (N,)
        ``target - model`` (rad).
    jacobian : ndarray, shape (N, n_free)
        ``d residual / d theta_free`` at the optimum.
    nfev : int
        Residual evaluations used by the optimiser.
    time_s : float
        Wall time of the fit (s).
    delay : str
        Delay model of the problem.
    basis : ndarray or None
        For fits in a reduced linear parameterisation ``theta = theta_ref * (T @ beta)``
        (orthogonal reduction), the matrix T (8, k); None for plain gain fits.
    vaf_roll : float
        VAF (%) of the model's roll response against the measured roll angle (the direct
        method; NaN for the two-stage fit, which does not model roll).
    method : str
        ``"two-stage"`` (FIR, then :mod:`~bikeid_core.ident.output_error`) or ``"direct"``
        (:mod:`~bikeid_core.ident.direct`).
    noise_std : tuple of float or None
        The direct method's channel weights: the roll and steer residual standard
        deviations (rad) the residual and Jacobian are divided by; None for the two-stage fit.
    noise_spectrum : ndarray or None
        The Whittle method's weighting (:mod:`~bikeid_core.ident.whittle`): the per-bin
        cross-spectrum (N // 2 + 1, 2, 2) (rad^2) of the tapered remnant the residual was
        whitened with; None otherwise.
    """

    gains: np.ndarray
    free: tuple
    cost: float
    vaf_fir: float
    vaf_measured: float
    stable: bool
    residual: np.ndarray
    jacobian: np.ndarray
    nfev: int
    time_s: float
    delay: str
    basis: np.ndarray | None = field(default=None)
    vaf_roll: float = float("nan")
    method: str = "two-stage"
    noise_std: tuple | None = None
    noise_spectrum: np.ndarray | None = None

    @property
    def theta(self) -> np.ndarray:
        """Free gains, shape (n_free,)."""
        return np.array([self.gains[GAIN_INDEX[n]] for n in self.free])

    def gains_dict(self) -> dict:
        """The eight gains as ``{name: value}`` (0.0 for fixed gains)."""
        return {n: float(g) for n, g in zip(GAIN_NAMES, self.gains)}

    def as_step(self) -> dict:
        """JSON-ready reduction step ``{free, gains, vaf_fir, vaf_measured, cost, stable}``."""
        return {
            "free": list(self.free),
            "gains": self.gains_dict(),
            "vaf_fir": float(self.vaf_fir),
            "vaf_measured": float(self.vaf_measured) if np.isfinite(self.vaf_measured) else None,
            "cost": float(self.cost),
            "stable": bool(self.stable),
        }


def problem_from_fir(identified, parameters, *, speed: float, delay: str = "none", H_fw="thesis",
                     hold: str = "foh", tau_d: float | None = None, bike=None) -> FitProblem:
    """Build the criterion of eq 4-40 from a run that is already pre-processed and FIR-identified.

    Parameters
    ----------
    identified : fir.RunFIR
        FIR identification of the pre-processed run (``fir.identify_run(pre)``): its
        ``w`` (N), ``steer_fir`` (the target, rad), ``steer`` (measured, rad) and ``fs``.
    parameters : dict
        The run's bicycle + rider parameters (``Run.parameters``, Meijaard set).
    speed : float
        Forward speed (m/s), e.g. ``Preprocessed.mean_speed``.
    delay : {"none", "pade", "exact"}, optional
        Time-delay model.
    H_fw : {"thesis", "virtual_power"} or array_like, optional
        ``"thesis"``: eq 3-1 ``printed.H_FW_EQ_3_1`` (Autolev, what RiderID used);
        ``"virtual_power"``: ``external.lateral_force_map(parameters)``
        (eq 2-24 at the default rope point); or two numbers (m).
    hold : {"foh", "zoh"}, optional
        Inter-sample assumption for the force.
    tau_d : float, optional
        Delay (s); default ``rider.TAU_D_PRINTED`` (0.03 s, eq 2-18).
    bike : WhippleModel, optional
        Override the run's own bicycle model.

    Returns
    -------
    FitProblem

    Examples
    --------
    >>> from bikeid_core.data.loader import load_run
    >>> from bikeid_core.data.preprocess import preprocess
    >>> run = load_run(105); pre = preprocess(run)          # doctest: +SKIP
    >>> p = problem_from_fir(fir.identify_run(pre), run.parameters, speed=pre.mean_speed)  # doctest: +SKIP
    """
    if bike is None:
        bike = whipple.WhippleModel.from_parameters(parameters)
    H = force_map(H_fw, parameters)
    return FitProblem(bike=bike, v=speed, H_fw=H, w=identified.w, target=identified.steer_fir,
                      fs=identified.fs, measured=identified.steer, delay=delay,
                      tau_d=TAU_D_PRINTED if tau_d is None else tau_d, hold=hold)


def force_map(H_fw, parameters):
    """The lateral-force map ``H_fw`` (m) a problem uses: by name, or two numbers as given.

    Parameters
    ----------
    H_fw : {"thesis", "virtual_power"} or array_like
        ``"thesis"``: eq 3-1 ``printed.H_FW_EQ_3_1``; ``"virtual_power"``:
        ``external.lateral_force_map(parameters)`` (eq 2-24); or two numbers (m).
    parameters : dict
        The run's bicycle + rider parameters (only for ``"virtual_power"``).

    Returns
    -------
    ndarray or array_like
        ``[T_phi / w, T_delta / w]`` (m); checked by the problem that takes it.

    Examples
    --------
    >>> [round(float(h), 4) for h in force_map("thesis", {})]
    [0.91, 0.0144]
    """
    if isinstance(H_fw, str):
        if H_fw == "thesis":
            return printed.H_FW_EQ_3_1
        if H_fw == "virtual_power":
            return external.lateral_force_map(parameters)
        raise ValueError(f"H_fw must be 'thesis', 'virtual_power' or two numbers, got {H_fw!r}")
    return H_fw


def problem_from_run(run=105, *, delay: str = "none", H_fw="thesis", hold: str = "foh",
                     tau_d: float | None = None, data_dir=None, bike=None) -> FitProblem:
    """Pre-process and FIR-identify a measured run with the thesis settings, and build its criterion.

    Parameters
    ----------
    run : int or bikeid_core.data.loader.Run, optional
        A UC Davis run number (default 105), loaded from ``data_dir``, or a loaded run (measured
        or simulated, e.g. ``ident.synthetic.simulate_run``).
    delay, H_fw, hold, tau_d, bike
        See :func:`problem_from_fir`.
    data_dir : path, optional
        Folder of the measured runs (default ``config.data_dir()``); only with a run number.

    Returns
    -------
    FitProblem

    Raises
    ------
    FileNotFoundError
        When the run is not available (see :mod:`bikeid_core.data.loader`).

    Examples
    --------
    >>> p = problem_from_run(105)                       # doctest: +SKIP
    >>> p.n_samples, round(p.v, 2)                      # doctest: +SKIP
    (11747, 3.17)
    """
    if isinstance(run, (int, np.integer)):
        run = load_run(int(run), data_dir)
    pre = preprocess(run)
    return problem_from_fir(fir.identify_run(pre), run.parameters, speed=pre.mean_speed, delay=delay,
                            H_fw=H_fw, hold=hold, tau_d=tau_d, bike=bike)


def check_gains(gains, name: str = "gains") -> np.ndarray:
    """Eight finite gains in :data:`GAIN_NAMES` order as a float array, shape (8,).

    Parameters
    ----------
    gains : array_like
        The gains to check, expected shape (8,).
    name : str, optional
        Argument name used in the error message.

    Examples
    --------
    >>> check_gains([1, 0, 20, 0, 0, 2, -4, 0]).shape
    (8,)
    """
    k = validate.finite_array(name, gains)
    if k.shape != (8,):
        raise ValueError(f"{name} must be 8 numbers in order {GAIN_NAMES}, got shape {k.shape}")
    return k


def check_free(free) -> tuple:
    """Distinct gain names, returned in :data:`GAIN_NAMES` order.

    Parameters
    ----------
    free : str or sequence of str
        Names from ``GAIN_NAMES`` (one name may be given as a str); not empty, no repeats.

    Examples
    --------
    >>> check_free(("k_delta_i", "k_phi_p"))
    ('k_phi_p', 'k_delta_i')
    """
    if isinstance(free, str):
        free = (free,)
    free = tuple(free)
    bad = [n for n in free if n not in GAIN_INDEX]
    if bad or not free or len(set(free)) != len(free):
        raise ValueError(f"free must be distinct names from {GAIN_NAMES}, got {free}")
    return tuple(n for n in GAIN_NAMES if n in free)
