"""Direct closed-loop identification: the rider model fitted to the measured roll and steer angles.

The two-stage method (:mod:`~bikeid_core.ident.fir`, then
:mod:`~bikeid_core.ident.output_error`) fits the closed loop to the FIR model's steer
response; where the loop decays slower than the FIR window the truncated impulse response
biases the gains. The direct method fits the *same* closed loop (eq 2-34, 4-38: the bicycle,
``H_fw`` of eq 3-1, the rider's PID + second-derivative gains on roll and steer, the
neuromuscular lag and the delay model, :mod:`bikeid_core.models.statespace`) directly to the
pre-processed measured angles, with the pull force as the input:

.. math:: \\hat\\theta = \\arg\\min_\\theta \\sum_{c \\in \\{\\phi, \\delta\\}} \\sum_k
          \\left(\\frac{y_c[k] - \\bar y_c(\\theta)[k]}{s_c}\\right)^2,

an output-error criterion in the time domain (Ljung 1987, section 7-2). The force is external
-- applied by the experimenter, independent of the rider's remnant -- so the estimate is
consistent in closed loop even though the remnant is coloured (Ljung section 13-4, the direct
approach with an output-error model; the noise model only affects efficiency).

* **Both channels.** Each channel is divided by its residual standard deviation ``s_c``
  (rad): a first fit with ``s_c`` the measured channel's standard deviation, then a second
  fit from its optimum with ``s_c`` that fit's residual RMS (one iteration of the weights).
  With the weights ``s_c`` the residual of the fit has unit variance per channel.
* **Spectral weighting** is not this method's: the frequency-domain fit weighted by the
  remnant's 2 x 2 cross-spectrum, on the tapered record, is the Whittle method
  (:mod:`bikeid_core.ident.whittle`).
* **Cost.** ``FitResult.cost`` is :func:`comparable_cost`, the criterion with weights fixed by
  the data, so that best-of-starts and structure comparisons by ``cost`` rank fits correctly
  (the fit's own weighted ``0.5 e^T e`` is about N for every fit).
* **Output means.** The pre-processing removes the means of the measured angles over the kept
  samples (:func:`bikeid_core.data.preprocess.preprocess`); the model's angles get the same
  treatment (``y_bar = y - mean(y)``, the sensitivities likewise): it is the least-squares
  estimate of a constant offset per channel, profiled out exactly.
* **Initial state.** The simulation starts from rest at the first kept sample. That is a
  documented assumption, not an estimate: it holds when the record starts in a quiet segment
  before the first pulse (run 105: the first pulse starts 8.5 s into the kept record; the
  synthetic runs keep :data:`bikeid_core.ident.synthetic.QUIET_S` = 6 s). When the
  pre-processing starts the record just after a pulse (``Preprocessed.i_start > 0``) the state
  at the start is not at rest; :func:`problem_from_preprocessed` then refuses the run.
* **Jacobian.** Exact for the discretised model (the Frechet derivative of the hold-equivalent
  matrix exponential, ``output_error``'s sensitivities of both angles); central differences
  only for an exact delay of 0 samples.
* **Intervals** (:func:`intervals`): the residuals are coloured, so the plain Gauss-Newton
  covariance ``(J^T J)^{-1}`` (``kind="gauss_newton"``) is too narrow. ``"newey_west"`` is the
  Bartlett heteroscedasticity-and-autocorrelation-consistent sandwich
  ``A^{-1} Omega A^{-1}`` of the per-sample scores (Newey & West 1987); ``"spectral"`` the
  same sandwich with ``Omega = sum_f J(f)^H S(f) J(f)``, the Jacobian's DFT weighted by the
  smoothed 2 x 2 cross-spectrum of the residuals (the frequency-domain form of
  ``J^T Cov(e) J``). :func:`block_bootstrap` refits the whole method on the fitted model's
  response plus circular block resamples of the two-channel remnant.

References
----------
de Lange (2011), thesis eq 2-34, 4-23, 4-37..4-42. Ljung (1987), System Identification,
sections 7-2, 9-3, 13-4. Newey & West (1987), Econometrica 55, 703-708. Politis & Romano
(1992), A circular block-resampling procedure for stationary data.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
import scipy.optimize

from bikeid_core import validate
from bikeid_core.ident import output_error
from bikeid_core.ident.metrics import daniell_cross_spectrum, vaf
from bikeid_core.ident.output_error import PENALTY_FACTOR
from bikeid_core.ident.problem import (DELAYS, GAIN_INDEX, FitProblem, FitResult, check_free,
                                       check_gains, force_map)
from bikeid_core.ident.threads import single_thread_blas, single_threaded
from bikeid_core.ident.uncertainty import circular_block_bootstrap, covariance_jacobian
from bikeid_core.models import whipple
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES, OMEGA_C, TAU_D_PRINTED, ZETA  # noqa: F401 (examples)
from bikeid_core.models.statespace import HOLDS, UnstableLoopError

__all__ = [
    "METHOD",
    "INTERVAL_KINDS",
    "RECOMMENDED_INTERVAL",
    "NEWEY_WEST_LAG_S",
    "SPECTRAL_SMOOTHING_HZ",
    "DirectProblem",
    "problem_from_preprocessed",
    "simulate_angles",
    "residual",
    "jacobian",
    "loop_poles",
    "initial_gains",
    "fit_gains",
    "comparable_cost",
    "intervals",
    "block_bootstrap",
    "refit_bootstrap",
]

#: Name of the method in results (``FitResult.method``, the JSON's ``method``).
METHOD = "direct"
#: Interval kinds of :func:`intervals`.
INTERVAL_KINDS = ("gauss_newton", "newey_west", "spectral")
#: The interval the method recommends: the one whose coverage of the true gains came closest to
#: 95 % on synthetic runs with run 105's remnant as output noise (20 runs at each of 2.2, 4.3 and
#: 7.4 m/s, four gains, ``scripts/direct_study.py``): spectral 221/240 = 92 %, Newey-West 87 %,
#: Gauss-Newton 23 %.
RECOMMENDED_INTERVAL = "spectral"
#: Bartlett window of the Newey-West covariance (s): about the remnant's correlation time and
#: the block length of the bootstrap (400 samples at 200 Hz).
NEWEY_WEST_LAG_S = 2.0
#: Width of the Daniell (moving-average) smoothing of the residual cross-periodogram (Hz).
SPECTRAL_SMOOTHING_HZ = 0.2
#: Floor of a channel's weight ``s_c`` relative to the channel's RMS (noise-free data).
_MIN_NOISE_FRACTION = 1e-6
#: Tolerances of a first pass whose weights are re-estimated (the last pass uses the caller's).
_LOOSE_XTOL, _LOOSE_FTOL = 1e-6, 1e-8
#: z of a two-sided 95 % normal interval.
_Z95 = 1.959963984540054


@dataclass(frozen=True, eq=False)
class DirectProblem:
    """Everything the direct criterion needs: the closed-loop set-up and the measured angles.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle with passive rider (``A(v)`` (4x4), ``B()`` (4x2)).
    v : float
        Forward speed (m/s), > 0.
    H_fw : array_like, shape (2,)
        Lateral force map (m), eq 2-24 / 3-1.
    w : array_like, shape (N,)
        Pre-processed lateral pull force (N), the input.
    roll, steer : array_like, shape (N,)
        Pre-processed measured roll and steer angle (rad), means removed.
    fs : float
        Sample rate (Hz).
    omega_c : float, optional
        Neuromuscular cut-off frequency (rad/s).
    zeta : float, optional
        Neuromuscular damping ratio (-).
    delay : {"none", "pade", "exact"}, optional
        Time-delay model (as :class:`~bikeid_core.ident.problem.FitProblem`).
    tau_d : float, optional
        Time delay (s).
    pade_order : int, optional
        Order of the Pade approximation.
    hold : {"foh", "zoh"}, optional
        Inter-sample assumption for the force.
    noise_std : (float, float), optional
        Channel weights ``(s_roll, s_steer)`` (rad); None: :func:`fit_gains` estimates them
        (a first fit weighted by the channels' RMS, then the residual RMS of that fit).
    remove_mean : bool, optional
        Remove the model angles' means over the record, as the pre-processing does for the
        measured ones (default True).

    Raises
    ------
    TypeError, ValueError
        For non-numeric, out-of-range, non-finite or mismatched inputs.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(200); w[10:20] = 50.0
    >>> p = DirectProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(200), np.zeros(200), 200.0)
    >>> p.n_samples, p.delay, p.measured.shape
    (200, 'none', (200, 2))
    """

    bike: object
    v: float
    H_fw: np.ndarray
    w: np.ndarray
    roll: np.ndarray
    steer: np.ndarray
    fs: float
    omega_c: float = OMEGA_C
    zeta: float = ZETA
    delay: str = "none"
    tau_d: float = TAU_D_PRINTED
    pade_order: int = 2
    hold: str = "foh"
    noise_std: tuple | None = None
    remove_mean: bool = True

    def __post_init__(self):
        # the closed-loop set-up is validated (and later simulated) by the two-stage problem
        model = FitProblem(bike=self.bike, v=self.v, H_fw=self.H_fw, w=self.w, target=self.steer,
                           fs=self.fs, measured=self.steer, omega_c=self.omega_c, zeta=self.zeta,
                           delay=self.delay, tau_d=self.tau_d, pade_order=self.pade_order,
                           hold=self.hold)
        roll = validate.finite_array("roll", self.roll, shape=(model.n_samples,))
        roll = np.array(roll, dtype=float)
        roll.setflags(write=False)
        for name in ("v", "H_fw", "w", "fs", "omega_c", "zeta", "tau_d", "pade_order"):
            object.__setattr__(self, name, getattr(model, name))
        object.__setattr__(self, "steer", model.target)
        object.__setattr__(self, "roll", roll)
        if self.noise_std is not None:
            s = validate.finite_array("noise_std", self.noise_std, shape=(2,))
            if not np.all(s > 0):
                raise ValueError(f"noise_std must be two positive numbers (s_roll, s_steer) in rad, got {s.tolist()}")
            object.__setattr__(self, "noise_std", (float(s[0]), float(s[1])))
        if not isinstance(self.remove_mean, (bool, np.bool_)):
            raise TypeError(f"remove_mean must be True or False, got {validate.describe(self.remove_mean)}")
        object.__setattr__(self, "remove_mean", bool(self.remove_mean))
        object.__setattr__(self, "_model", model)

    @property
    def model(self) -> FitProblem:
        """The closed-loop set-up as a two-stage :class:`FitProblem` (target: the measured steer)."""
        return self._model

    @property
    def n_samples(self) -> int:
        """Number of samples N."""
        return int(self.w.size)

    @property
    def delay_samples(self) -> int:
        """Exact delay in samples, ``round(tau_d * fs)``."""
        return int(round(self.tau_d * self.fs))

    @property
    def measured(self) -> np.ndarray:
        """Measured ``[roll, steer]`` (rad), shape (N, 2)."""
        return np.column_stack([self.roll, self.steer])

    def with_(self, **changes) -> "DirectProblem":
        """Return a copy with some fields changed (e.g. ``delay="pade"``).

        Parameters
        ----------
        **changes
            New values of fields, by field name.
        """
        return replace(self, **changes)

    def settings(self) -> dict:
        """JSON-ready record of the set-up: the two-stage problem's settings plus ``method``,
        ``noise_std`` (rad or None), ``remove_mean``, ``initial_state`` and ``weighting``
        (``"channel"``: each channel divided by its ``noise_std``)."""
        out = self.model.settings()
        out.update({"method": METHOD, "noise_std": None if self.noise_std is None else list(self.noise_std),
                    "remove_mean": self.remove_mean, "initial_state": "rest", "weighting": "channel"})
        return out


def problem_from_preprocessed(pre, parameters, *, speed: float, delay: str = "none", H_fw="thesis",
                              hold: str = "foh", tau_d: float | None = None, bike=None) -> DirectProblem:
    """Build the direct criterion from a pre-processed run.

    Parameters
    ----------
    pre : bikeid_core.data.preprocess.Preprocessed
        The pre-processed run: ``w`` (N), ``roll``, ``steer`` (rad, means removed), ``fs``.
    parameters : dict
        The run's bicycle + rider parameters (``Run.parameters``).
    speed : float
        Forward speed (m/s), e.g. ``pre.mean_speed``.
    delay : {"none", "pade", "exact"}, optional
        Time-delay model.
    H_fw : {"thesis", "virtual_power"} or array_like, optional
        Lateral force map (:func:`bikeid_core.ident.problem.force_map`).
    hold : {"foh", "zoh"}, optional
        Inter-sample assumption for the force.
    tau_d : float, optional
        Delay (s); default ``rider.TAU_D_PRINTED``.
    bike : WhippleModel, optional
        Override the run's own bicycle model.

    Returns
    -------
    DirectProblem

    Raises
    ------
    ValueError
        When the kept record starts right after a pulse (``pre.i_start > 0``): the model's
        state at rest at the first sample would be wrong.

    Examples
    --------
    >>> from bikeid_core.ident import synthetic
    >>> from bikeid_core.data.preprocess import preprocess
    >>> run = synthetic.simulate_run(3.0, {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0,
    ...     "k_delta_d": -6.0}, bicycle="benchmark", remnant_scale=0.0, duration=20.0)
    >>> p = problem_from_preprocessed(preprocess(run), run.parameters, speed=3.0)
    >>> p.n_samples, p.settings()["method"]
    (4000, 'direct')
    """
    if int(pre.i_start) > 0:
        raise ValueError(
            f"run {pre.run_id}: the pre-processing starts the kept record at sample {pre.i_start}, just after "
            "a pulse near the start of the file, so the bicycle is not at rest there; the direct method "
            "starts its model at rest and needs a quiet segment before the first pulse "
            "(use the two-stage method for this run)")
    if bike is None:
        bike = whipple.WhippleModel.from_parameters(parameters)
    validate.choice("delay", delay, DELAYS)
    validate.choice("hold", hold, HOLDS)
    return DirectProblem(bike=bike, v=speed, H_fw=force_map(H_fw, parameters), w=pre.w, roll=pre.roll,
                         steer=pre.steer, fs=pre.fs, delay=delay,
                         tau_d=TAU_D_PRINTED if tau_d is None else tau_d, hold=hold)


def simulate_angles(problem: DirectProblem, gains) -> np.ndarray:
    """Model roll and steer angle (rad) driven by ``problem.w`` from rest, means removed.

    Parameters
    ----------
    problem : DirectProblem
        Model set-up.
    gains : array_like, shape (8,)
        Rider gains in ``GAIN_NAMES`` order (SI).

    Returns
    -------
    ndarray, shape (N, 2)
        ``[phi, delta]``; their means over the record removed when ``problem.remove_mean``.

    Raises
    ------
    UnstableLoopError
        When the closed loop is unstable (no bounded response).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p = DirectProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(400), np.zeros(400), 200.0)
    >>> y = simulate_angles(p, [1, 0, 20, 0, 0, 2, -4, 0])
    >>> y.shape, bool(abs(y.mean(axis=0)).max() < 1e-15)
    ((400, 2), True)
    """
    y, stable, sigma = _simulate(problem, check_gains(gains))
    if not stable:
        raise UnstableLoopError(
            f"the closed loop with gains {np.asarray(gains, dtype=float).tolist()} is unstable "
            f"(growth rate {sigma:.3g} 1/s): it has no bounded response", sigma)
    return y


def residual(problem: DirectProblem, gains) -> np.ndarray:
    """Weighted output error of both channels, stacked ``[roll (N), steer (N)]``, shape (2N,).

    ``(y_c - y_bar_c) / s_c`` with ``s_c`` the channel weight (``problem.noise_std``, or the
    measured channel's RMS when None); for an unstable loop ``PENALTY_FACTOR (1 + sigma) y_c / s_c``
    (as the two-stage fit, :data:`bikeid_core.ident.output_error.PENALTY_FACTOR`).

    Parameters
    ----------
    problem : DirectProblem
        Criterion set-up.
    gains : array_like, shape (8,)
        Rider gains.

    Returns
    -------
    ndarray, shape (2 N,)
        Dimensionless (rad / rad).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p0 = DirectProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(400), np.zeros(400), 200.0)
    >>> g = [1, 0, 20, 0, 0, 2, -4, 0]
    >>> y = simulate_angles(p0, g); p = p0.with_(roll=y[:, 0], steer=y[:, 1])
    >>> residual(p, g).shape, float(abs(residual(p, g)).max())
    ((800,), 0.0)
    """
    k = check_gains(gains)
    y, stable, sigma = _simulate(problem, k)
    M = problem.measured
    E = M * (PENALTY_FACTOR * (1.0 + max(sigma, 0.0))) if not stable else M - y
    return _weigh(problem, E[:, :, None])[:, :, 0].T.reshape(-1)


@single_threaded
def jacobian(problem: DirectProblem, gains, free=GAIN_NAMES) -> np.ndarray:
    """Jacobian ``d residual / d theta_free`` of :func:`residual`, shape (2N, n_free).

    Exact for the discretised model (``output_error``'s Frechet sensitivities of both angles,
    mean removed and weighted as the residual); central differences for an exact delay of 0
    samples or an unstable loop.

    Parameters
    ----------
    problem : DirectProblem
        Criterion set-up.
    gains : array_like, shape (8,)
        Point of evaluation (all eight gains).
    free : sequence of str, optional
        Gains to differentiate with respect to.

    Returns
    -------
    ndarray, shape (2 N, n_free)
        Per gain unit.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(300); w[10:30] = 50.0
    >>> p = DirectProblem(bike, 3.0, [0.9, 0.01], w, np.ones(300), np.ones(300), 200.0)
    >>> jacobian(p, [1, 0, 20, 0, 0, 2, -4, 0], ("k_phi_p", "k_delta_i")).shape
    (600, 2)
    """
    k = check_gains(gains)
    free = check_free(free)
    idx = np.array([GAIN_INDEX[n] for n in free], dtype=int)
    L = np.zeros((8, idx.size))
    L[idx, np.arange(idx.size)] = 1.0

    def to_gains(x):
        g = k.copy()
        g[idx] = x
        return g
    has_int = bool(k[1] != 0.0 or k[5] != 0.0 or "k_phi_i" in free or "k_delta_i" in free)
    return _jacobian(problem, to_gains, k[idx], L, idx, has_int)


def loop_poles(problem: DirectProblem, gains) -> np.ndarray:
    """Closed-loop poles (1/s), by decreasing real part (``output_error.loop_poles``).

    Parameters
    ----------
    problem : DirectProblem
        Model set-up.
    gains : array_like, shape (8,)
        Rider gains.

    Returns
    -------
    ndarray, complex, shape (n,)

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> p = DirectProblem(bike, 3.0, [0.9, 0.01], np.zeros(10), np.zeros(10), np.zeros(10), 200.0)
    >>> bool(loop_poles(p, [1, 0, 20, 0, 0, 2, -4, 0]).real.max() < 0)
    True
    """
    return output_error.loop_poles(problem.model, gains)


def initial_gains(problem: DirectProblem, seed: int, free=GAIN_NAMES, **kwargs) -> np.ndarray:
    """Seeded, stability-filtered random start (``output_error.initial_gains`` on the closed loop).

    The candidates are screened for a stable closed loop and ranked by the steer output
    error against the measured steer angle (the direct criterion's steer channel). When no
    candidate stabilises the loop (the stable region is small at low speed), the search is
    repeated once with four times as many candidates from the same seed.

    Parameters
    ----------
    problem : DirectProblem
        Criterion set-up.
    seed : int
        Seed of ``numpy.random.default_rng``.
    free : sequence of str, optional
        Gains to draw; the others are 0.
    **kwargs
        ``n_candidates``, ``n_evaluate``, ``magnitude``, ``signs`` of
        :func:`bikeid_core.ident.output_error.initial_gains`.

    Returns
    -------
    ndarray, shape (8,)

    Raises
    ------
    ValueError
        When no candidate of either search stabilises the loop (the message diagnoses the bicycle).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p = DirectProblem(bike, 3.0, [0.9, 0.01], w, np.ones(400), np.ones(400), 200.0)
    >>> g = initial_gains(p, 1, FOUR_GAINS, n_candidates=500)
    >>> bool(loop_poles(p, g).real.max() < 0)
    True
    """
    try:
        return output_error.initial_gains(problem.model, seed, free, **kwargs)
    except ValueError:
        # the stable region is small at low speed: one retry with 4x the candidates (same seed)
        kw = dict(kwargs)
        kw["n_candidates"] = 4 * int(kw.get("n_candidates", 4000))
        return output_error.initial_gains(problem.model, seed, free, **kw)


@single_threaded
def fit_gains(problem: DirectProblem, theta0, free=GAIN_NAMES, *, fixed=None, max_nfev: int = 200,
              xtol: float = 1e-8, ftol: float = 1e-10) -> FitResult:
    """Fit the rider gains to both measured angles (trust-region reflective, exact Jacobian).

    With ``problem.noise_std`` None the channel weights are estimated: a first fit weighted
    by the measured channels' RMS, then, from its optimum, a fit weighted by that fit's
    residual RMS per channel (the result's ``noise_std``).

    Parameters
    ----------
    problem : DirectProblem
        Criterion set-up; the measured angles must not be all zero.
    theta0 : array_like
        Start: shape (8,) (the free entries are used) or (n_free,).
    free : sequence of str, optional
        Gains to fit; the others are fixed (0 unless ``fixed``).
    fixed : dict, optional
        Values of fixed gains (default 0).
    max_nfev, xtol, ftol : optional
        Passed to :func:`scipy.optimize.least_squares` (per weighting pass). The defaults stop
        where the gains move by about 1e-6 of themselves on run 105, far below their standard
        errors (about 1 %); tighter tolerances cost 10-15 % more time for no visible change.

    Returns
    -------
    FitResult
        ``method="direct"``; ``residual`` and ``jacobian`` are the weighted, stacked ones of
        :func:`residual` / :func:`jacobian` (2N rows, unit variance per channel at the
        optimum); ``cost`` is :func:`comparable_cost` (weights fixed by the data, so that
        best-of-starts and structure comparisons by ``cost`` work); ``vaf_fir`` and ``vaf_measured`` are both the VAF (%) of the model's steer
        angle against the *measured* steer angle (what the reduction compares; there is no FIR
        response in this method), ``vaf_roll`` that of the roll angle; ``noise_std`` the
        weights ``(s_roll, s_steer)`` (rad).

    Raises
    ------
    ValueError
        Unknown gain names, all-zero measurements, a start of the wrong shape or an unstable
        starting point (use :func:`initial_gains`).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(1200); w[10:40] = 50.0
    >>> p0 = DirectProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(1200), np.zeros(1200), 200.0)
    >>> true = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> y = simulate_angles(p0, true); p = p0.with_(roll=y[:, 0], steer=y[:, 1])
    >>> r = fit_gains(p, true * 1.2, free=FOUR_GAINS)
    >>> bool(np.allclose(r.gains, true, rtol=1e-6)), round(r.vaf_fir, 3), r.method
    (True, 100.0, 'direct')
    """
    t0 = time.perf_counter()
    M = problem.measured
    if not np.any(M != 0.0):
        raise ValueError("the measured roll and steer angles are all zero: there is nothing to fit")
    free = check_free(free)
    base = np.zeros(8)
    for name, val in (fixed or {}).items():
        if name not in GAIN_INDEX:
            raise ValueError(f"unknown gain {name!r} in fixed; names are {GAIN_NAMES}")
        base[GAIN_INDEX[name]] = validate.real(f"fixed[{name!r}]", val)
    theta0 = validate.finite_array("theta0", theta0, ndim=1)
    idx = np.array([GAIN_INDEX[n] for n in free], dtype=int)
    if theta0.shape == (8,):
        x0 = theta0[idx].copy()
    elif theta0.shape == (len(free),):
        x0 = theta0.copy()
    else:
        raise ValueError(f"theta0 must have shape (8,) or ({len(free)},), got {theta0.shape}")
    L = np.zeros((8, idx.size))
    L[idx, np.arange(idx.size)] = 1.0
    has_int = bool(np.any(L[[1, 5]] != 0.0) or base[1] != 0.0 or base[5] != 0.0)

    def to_gains(x):
        return base + L @ x

    _, stable0, sigma0 = _simulate(problem, to_gains(x0))
    if not stable0:
        raise ValueError(
            f"starting gains give an unstable closed loop (growth rate {sigma0:.3g} 1/s); "
            "start from a stabilising point, e.g. bikeid_core.ident.direct.initial_gains(problem, seed)")
    nfev = 0

    def solve(p, x, loose=False):
        # a pass whose weights are re-estimated afterwards need not converge tightly
        sol = scipy.optimize.least_squares(
            lambda x_: residual(p, to_gains(x_)), x, method="trf",
            jac=lambda x_: _jacobian(p, to_gains, x_, L, idx, has_int), x_scale="jac",
            max_nfev=max_nfev, xtol=max(xtol, _LOOSE_XTOL) if loose else xtol,
            ftol=max(ftol, _LOOSE_FTOL) if loose else ftol, gtol=1e-15)
        return sol.x, sol.nfev

    # channel weights: given, or the measured channels' RMS and then the residual RMS
    p = problem.with_(noise_std=problem.noise_std or tuple(_rms(M)))
    x, nfev = solve(p, x0, loose=problem.noise_std is None)
    if problem.noise_std is None:
        p = problem.with_(noise_std=_noise_from_fit(problem, to_gains(x)))
        x, n2 = solve(p, x)
        nfev += n2
    J = _jacobian(p, to_gains, x, L, idx, has_int)
    return _fit_result(p, to_gains(x), free, J, nfev, time.perf_counter() - t0)


def intervals(problem: DirectProblem, fit: FitResult, kind: str = RECOMMENDED_INTERVAL, *,
              lag_s: float = NEWEY_WEST_LAG_S, smoothing_hz: float = SPECTRAL_SMOOTHING_HZ) -> dict:
    """Standard errors and 95 % intervals of a direct fit's free gains.

    Kinds (``A = J^T J`` of the weighted, stacked Jacobian; ``e`` the weighted residual):

    * ``"gauss_newton"``: ``lambda_hat A^{-1}`` with ``lambda_hat = e^T e / 2N``
      (``uncertainty.covariance_jacobian``); assumes white residuals -- too narrow for a
      rider's coloured remnant;
    * ``"newey_west"``: ``A^{-1} Omega A^{-1}``, ``Omega = sum_{|l| <= L} (1 - |l|/(L+1)) Gamma_l``
      with ``Gamma_l = sum_k g_k g_{k-l}^T`` of the scores ``g_k = sum_c J_c[k] e_c[k]``
      (both channels of a sample together, so their cross-correlation counts) and
      ``L = lag_s fs`` samples;
    * ``"spectral"``: ``A^{-1} Omega A^{-1}``, ``Omega = (1/N) sum_f Re J(f)^H S(f) J(f)``
      over the full DFT grid, ``J(f)`` the DFT of the two channels' Jacobian (2 x p) and
      ``S(f)`` the 2 x 2 cross-periodogram of the residuals smoothed over ``smoothing_hz``
      (Daniell): ``J^T Cov(e) J`` for a stationary coloured remnant.

    Parameters
    ----------
    problem : DirectProblem
        The criterion of the fit (its ``fs``).
    fit : FitResult
        A direct fit (:func:`fit_gains`).
    kind : str, optional
        One of :data:`INTERVAL_KINDS`; default :data:`RECOMMENDED_INTERVAL`.
    lag_s : float, optional
        Bartlett window of ``"newey_west"`` (s).
    smoothing_hz : float, optional
        Smoothing width of ``"spectral"`` (Hz).

    Returns
    -------
    dict
        ``kind``, ``method`` (a sentence saying how it was computed), ``stderr``
        (gain -> standard error), ``ci95`` (gain -> (low, high), ``gain -/+ 1.96 stderr``),
        ``covariance`` (ndarray (p, p)) and the ``settings`` used.

    Raises
    ------
    ValueError
        For an unknown kind, a fit that is not a direct fit of this problem, or a singular
        ``J^T J`` (gains not identifiable).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(1200); w[10:40] = 50.0
    >>> p0 = DirectProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(1200), np.zeros(1200), 200.0)
    >>> true = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> y = simulate_angles(p0, true) + 1e-4 * np.random.default_rng(0).standard_normal((1200, 2))
    >>> p = p0.with_(roll=y[:, 0], steer=y[:, 1])
    >>> r = fit_gains(p, true, free=FOUR_GAINS)
    >>> ci = intervals(p, r, "newey_west")
    >>> ci["kind"], len(ci["ci95"]), bool(ci["ci95"]["k_phi_p"][0] < r.gains[0] < ci["ci95"]["k_phi_p"][1])
    ('newey_west', 4, True)
    """
    validate.choice("kind", kind, INTERVAL_KINDS)
    if getattr(fit, "method", None) != METHOD:
        raise ValueError(f"intervals() needs a direct fit (FitResult.method == 'direct'), got "
                         f"method={getattr(fit, 'method', None)!r}")
    N = problem.n_samples
    e = np.asarray(fit.residual, dtype=float)
    J = np.asarray(fit.jacobian, dtype=float)
    if e.shape != (2 * N,) or J.shape[0] != 2 * N:
        raise ValueError(f"the fit's residual has {e.size} entries; this problem's direct criterion has "
                         f"{2 * N}: the fit does not belong to this problem")
    p = J.shape[1]
    d = np.sqrt(np.sum(J**2, axis=0))                   # column scaling: gains of different units
    d = np.where(d > 0, d, 1.0)
    Js = J / d[None, :]
    if kind == "gauss_newton":
        P = covariance_jacobian(e, Js)
        how = "Gauss-Newton lambda (J^T J)^-1, white residuals assumed"
        settings = {}
    else:
        A = Js.T @ Js
        if np.linalg.cond(A) > 1e15:
            raise ValueError("J^T J is singular: the parameters are not identifiable from this residual")
        Ai = np.linalg.inv(A)
        E = e.reshape(2, N)
        Jc = Js.reshape(2, N, p)
        if kind == "newey_west":
            lag = validate.integer("lag", int(round(validate.positive("lag_s", lag_s, "s") * problem.fs)), 0, N - 1)
            Omega = _newey_west(np.einsum("cnp,cn->np", Jc, E), lag)
            how = f"Newey-West (Bartlett, {lag} samples) sandwich of the two-channel scores"
            settings = {"lag_s": float(lag_s), "lag_samples": lag}
        else:
            width = validate.positive("smoothing_hz", smoothing_hz, "Hz")
            Omega = _spectral_middle(Jc, E, problem.fs, width)
            how = (f"sandwich with the residuals' 2x2 cross-spectrum (periodogram smoothed over "
                   f"{width:g} Hz) weighting the Jacobian's DFT")
            settings = {"smoothing_hz": float(width)}
        P = Ai @ Omega @ Ai
        P = 0.5 * (P + P.T)
    P = P / np.outer(d, d)
    se = np.sqrt(np.maximum(np.diag(P), 0.0))
    theta = fit.theta
    return {"kind": kind, "method": how,
            "stderr": {n: float(s) for n, s in zip(fit.free, se)},
            "ci95": {n: (float(g - _Z95 * s), float(g + _Z95 * s)) for n, g, s in zip(fit.free, theta, se)},
            "covariance": P, "settings": settings}


def block_bootstrap(problem: DirectProblem, fit: FitResult, *, n_boot: int = 40, block_length: int = 400,
                    seed: int = 0) -> dict:
    """Remnant block bootstrap of the direct method: resample the remnant, refit the gains.

    The two-channel remnant ``v = y - y_bar(theta_hat)`` (rad) is resampled with one circular
    block bootstrap (``uncertainty.circular_block_bootstrap``, the same blocks for roll and
    steer, so their cross-correlation is kept); each replicate's measurement is the fitted
    model's response plus the resampled remnant, its means removed as the pre-processing
    does; the gains are refitted from the optimum with the fit's channel weights.

    Parameters
    ----------
    problem : DirectProblem
        The criterion of the fit.
    fit : FitResult
        A direct fit (:func:`fit_gains`), stable.
    n_boot : int, optional
        Number of replicates.
    block_length : int, optional
        Block length (samples).
    seed : int, optional
        Seed of the block draws.

    Returns
    -------
    dict
        ``kind`` ("bootstrap"), ``gains`` (ndarray (n_boot, 8), NaN rows for failed
        replicates), ``std`` and ``robust_std`` (ndarray (8,)), ``stderr`` (gain -> robust
        standard error), ``ci95`` (gain -> 2.5 / 97.5 percentiles), ``n_unstable``,
        ``n_runaway`` (a gain beyond 10x its optimum), ``n_boot``, ``block_length``, ``seed``.

    Raises
    ------
    ValueError
        For an unstable or non-direct fit or bad arguments.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(1200); w[10:40] = 50.0
    >>> p0 = DirectProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(1200), np.zeros(1200), 200.0)
    >>> true = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> y = simulate_angles(p0, true) + 1e-4 * np.random.default_rng(0).standard_normal((1200, 2))
    >>> p = p0.with_(roll=y[:, 0], steer=y[:, 1])
    >>> r = fit_gains(p, true, free=("k_phi_p", "k_delta_d"), fixed={"k_phi_d": 20.0, "k_delta_i": 2.0})
    >>> b = block_bootstrap(p, r, n_boot=3, block_length=100, seed=1)
    >>> b["gains"].shape, b["n_unstable"], sorted(b["ci95"])
    ((3, 8), 0, ['k_delta_d', 'k_phi_p'])
    """
    if getattr(fit, "method", None) != METHOD or not fit.stable:
        raise ValueError("block_bootstrap() needs a stable direct fit (direct.fit_gains)")
    n_boot = validate.integer("n_boot", n_boot, 1)
    block_length = validate.integer("block_length", block_length, 1, problem.n_samples)
    seed = validate.integer("seed", seed, 0)
    pw = problem.with_(noise_std=fit.noise_std)
    return refit_bootstrap(pw, fit, fit_gains, n_boot=n_boot, block_length=block_length, seed=seed)


def refit_bootstrap(problem, fit: FitResult, refit, *, n_boot: int, block_length: int, seed: int) -> dict:
    """The resample-and-refit loop of the direct and Whittle bootstraps, and its summary.

    The two-channel remnant ``v = y - y_bar(theta_hat)`` (rad) is resampled with one circular
    block bootstrap (``uncertainty.circular_block_bootstrap``, the same blocks for roll and
    steer); each replicate (the fitted response plus the resample, means removed) is refitted
    from the optimum by ``refit`` with the fit's weighting (30 evaluations at most, ``xtol``
    1e-7, ``ftol`` 1e-9).

    Parameters
    ----------
    problem : DirectProblem
        The criterion with the fit's weights (a :class:`DirectProblem` or a subclass, e.g. the
        Whittle problem with its spectrum).
    fit : FitResult
        The stable fit.
    refit : callable
        ``refit(problem, theta0, free, *, fixed, max_nfev, xtol, ftol) -> FitResult`` (the
        method's ``fit_gains``).
    n_boot, block_length, seed : int
        Replicates, block length (samples) and seed of the block draws (already validated).

    Returns
    -------
    dict
        As :func:`block_bootstrap`.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(1200); w[10:40] = 50.0
    >>> p0 = DirectProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(1200), np.zeros(1200), 200.0)
    >>> true = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> y = simulate_angles(p0, true) + 1e-4 * np.random.default_rng(0).standard_normal((1200, 2))
    >>> r = fit_gains(p0.with_(roll=y[:, 0], steer=y[:, 1]), true, free=FOUR_GAINS)
    >>> p = p0.with_(roll=y[:, 0], steer=y[:, 1], noise_std=r.noise_std)
    >>> refit_bootstrap(p, r, fit_gains, n_boot=2, block_length=100, seed=0)["gains"].shape
    (2, 8)
    """
    y_fit = simulate_angles(problem, fit.gains)
    V = problem.measured - y_fit
    vb = [circular_block_bootstrap(V[:, c], n_boot, block_length, seed) for c in range(2)]
    G = np.full((n_boot, 8), np.nan)
    n_bad = 0
    fixed = {n: float(g) for n, g in zip(GAIN_NAMES, fit.gains) if n not in fit.free and g != 0.0}
    with single_thread_blas():
        for b in range(n_boot):
            Yb = y_fit + np.column_stack([vb[0][:, b], vb[1][:, b]])
            Yb -= Yb.mean(axis=0)
            pb = problem.with_(roll=Yb[:, 0], steer=Yb[:, 1])
            try:
                rb = refit(pb, fit.gains, fit.free, fixed=fixed, max_nfev=30, xtol=1e-7, ftol=1e-9)
            except ValueError:
                rb = None
            if rb is None or not rb.stable:
                n_bad += 1
                continue
            G[b] = rb.gains
    ok = np.all(np.isfinite(G), axis=1)
    idx = [GAIN_INDEX[n] for n in fit.free]
    if ok.sum() > 1:
        std = np.std(G[ok], axis=0, ddof=1)
        q = np.percentile(G[ok], [2.5, 15.87, 84.13, 97.5], axis=0)
        robust = 0.5 * (q[2] - q[1])
        runaway = int(np.any(np.abs(G[ok]) > 10.0 * np.abs(fit.gains)[None, :] + 1e-12, axis=1).sum())
        ci = {n: (float(q[0, i]), float(q[3, i])) for n, i in zip(fit.free, idx)}
    else:
        std = robust = np.full(8, np.nan)
        runaway = 0
        ci = {n: (float("nan"), float("nan")) for n in fit.free}
    return {"kind": "bootstrap", "gains": G, "std": std, "robust_std": robust,
            "stderr": {n: float(robust[i]) for n, i in zip(fit.free, idx)}, "ci95": ci,
            "n_unstable": int(n_bad), "n_runaway": runaway, "n_boot": int(n_boot),
            "block_length": int(block_length), "seed": int(seed)}


# --------------------------------------------------------------------- private
def _simulate(problem, k):
    """(y (N, 2) mean-removed, stable, sigma); y NaN when unstable."""
    y, stable, sigma = output_error.loop_response(problem.model, k)
    y = y[:, :2]
    if stable and problem.remove_mean:
        y = y - y.mean(axis=0)
    return y, stable, sigma


def _rms(M):
    return np.sqrt(np.mean(np.asarray(M) ** 2, axis=0))


def _weigh(problem, X):
    """Weight errors or sensitivities X (N, 2, m) of both channels as the criterion does."""
    return X / _weights(problem)[None, :, None]


def _weights(problem):
    if problem.noise_std is not None:
        return np.asarray(problem.noise_std, dtype=float)
    s = _rms(problem.measured)
    return np.where(s > 0, s, 1.0)


def _noise_from_fit(problem, gains):
    """Residual RMS per channel (rad), floored at a tiny fraction of the channel's RMS."""
    y, stable, _ = _simulate(problem, gains)
    M = problem.measured
    s_meas = np.where(_rms(M) > 0, _rms(M), 1.0)
    s = _rms(M - y) if stable else s_meas
    return tuple(float(v) for v in np.maximum(s, _MIN_NOISE_FRACTION * s_meas))


def _jacobian(problem, to_gains, x, L, idx, has_int):
    k = to_gains(x)
    rows = np.flatnonzero(np.any(L != 0.0, axis=1))
    S = output_error._steer_sensitivities(problem.model, k, rows, has_int, outputs=(0, 1))
    if S is None:
        return _central_differences(problem, to_gains, x)
    if problem.remove_mean:
        S = S - S.mean(axis=0)
    S = _weigh(problem, S)
    N = problem.n_samples
    return -(S.transpose(1, 0, 2).reshape(2 * N, -1) @ L[rows])


def _central_differences(problem, to_gains, x, rel_step=1e-5):
    x = np.asarray(x, dtype=float)
    J = np.empty((2 * problem.n_samples, x.size))
    for j in range(x.size):
        h = rel_step * max(abs(x[j]), 1e-3)
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        J[:, j] = (residual(problem, to_gains(xp)) - residual(problem, to_gains(xm))) / (2 * h)
    return J


def comparable_cost(problem: DirectProblem, gains) -> float:
    """The direct criterion with weights fixed by the data, comparable between fits.

    ``0.5 sum_c sum_k ((y_c[k] - y_bar_c[k]) / rms(y_c))^2 = (N / 2) sum_c (1 - VAF_c / 100)``:
    each channel weighted by the measured angle's RMS, which is the same for every start,
    structure and delay model of one run. The fit itself weights by the *residual* RMS, so its
    own ``0.5 e^T e`` is about N whatever the fit (the weights adapt to the residual) and cannot
    rank starts; this is what ``FitResult.cost`` holds for the direct method. An unstable loop
    scores ``PENALTY_FACTOR^2 (1 + sigma)^2 N``.

    Parameters
    ----------
    problem : DirectProblem
        Criterion set-up.
    gains : array_like, shape (8,)
        Rider gains.

    Returns
    -------
    float
        Dimensionless, >= 0.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p0 = DirectProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(400), np.zeros(400), 200.0)
    >>> g = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> y = simulate_angles(p0, g); p = p0.with_(roll=y[:, 0], steer=y[:, 1])
    >>> comparable_cost(p, g), round(comparable_cost(p, 1.1 * g) / 400, 4) > 0
    (0.0, True)
    """
    k = check_gains(gains)
    y, stable, sigma = _simulate(problem, k)
    M = problem.measured
    E = M * (PENALTY_FACTOR * (1.0 + max(sigma, 0.0))) if not stable else M - y
    s = _rms(M)
    E = E / np.where(s > 0, s, 1.0)[None, :]
    return 0.5 * float(np.sum(E**2))


def _fit_result(problem, gains, free, J, nfev, elapsed):
    y, stable, _ = _simulate(problem, gains)
    e = residual(problem, gains)
    if stable:
        v_steer = float(vaf(problem.steer, y[:, 1]))
        v_roll = float(vaf(problem.roll, y[:, 0]))
    else:
        v_steer = v_roll = 0.0
    cost = comparable_cost(problem, gains)
    return FitResult(gains=np.asarray(gains, dtype=float), free=tuple(free), cost=cost,
                     vaf_fir=v_steer, vaf_measured=v_steer, stable=bool(stable), residual=e, jacobian=J,
                     nfev=int(nfev), time_s=float(elapsed), delay=problem.delay, basis=None,
                     vaf_roll=v_roll, method=METHOD, noise_std=tuple(float(s) for s in _weights(problem)))


def _newey_west(g, lag):
    """Bartlett-weighted sum of the autocovariances of the scores g (N, p), lags -lag..lag."""
    N, p = g.shape
    nfft = 1 << int(np.ceil(np.log2(2 * N)))
    G = np.fft.rfft(g, nfft, axis=0)                                   # (F, p)
    # cross-correlations R[l]_{ij} = sum_k g_k,i g_{k-l},j for l = 0..lag
    R = np.fft.irfft(G[:, :, None] * G[:, None, :].conj(), nfft, axis=0)[:lag + 1]   # (lag+1, p, p)
    wts = 1.0 - np.arange(lag + 1) / (lag + 1.0)
    Omega = R[0].copy()
    if lag > 0:
        S = np.tensordot(wts[1:], R[1:], axes=(0, 0))
        Omega += S + S.T
    return Omega


def _spectral_middle(Jc, E, fs, width_hz):
    """(1/N) sum over the full DFT grid of Re J(f)^H S(f) J(f); Jc (2, N, p), E (2, N)."""
    _, N, p = Jc.shape
    Jf = np.fft.rfft(Jc, axis=1)                                       # (2, F, p)
    Ps = daniell_cross_spectrum(E.T, fs, width_hz).transpose(1, 2, 0)
    # full-grid weights of the one-sided sum: 1 at 0 (and Nyquist for even N), 2 elsewhere
    F = Jf.shape[1]
    wf = np.full(F, 2.0)
    wf[0] = 1.0
    if N % 2 == 0:
        wf[-1] = 1.0
    Omega = np.einsum("f,cfi,cdf,dfj->ij", wf, Jf.conj(), Ps, Jf, optimize=True).real / N
    return 0.5 * (Omega + Omega.T)
