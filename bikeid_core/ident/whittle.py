"""The Whittle method: the closed loop fitted in the frequency domain, weighted by the remnant's spectrum.

The direct method (:mod:`bikeid_core.ident.direct`) weighs every frequency alike; a rider's
remnant is strongly coloured and its roll and steer parts are correlated, so output error
leaves much of the record's precision unused (:mod:`bikeid_core.ident.crb`). This method is
the prediction-error estimate of the *same* closed loop (the bicycle, ``H_fw``, the rider's
gains, the neuromuscular lag, the delay model, from rest; the pull force as input) with the
remnant's 2 x 2 cross-spectrum as the noise model -- the frequency-domain (Whittle) form of
the Gaussian likelihood (Whittle 1953; Ljung 1987, sections 7-2, 7-4; Pintelon & Schoukens
2012, ch. 9):

.. math:: \\hat\\theta = \\arg\\min_\\theta \\sum_{k \\ge 1} w_k\\, E_k(\\theta)^H
          \\left(c\\, \\hat S_k\\right)^{-1} E_k(\\theta), \\qquad
          E_k(\\theta) = \\mathrm{DFT}\\left[h \\cdot (y - \\bar y(\\theta))\\right](f_k),

* ``y - y_bar(theta)`` the two-channel output error (means removed as the pre-processing
  removes them, :func:`bikeid_core.ident.direct.simulate_angles`);
* **the taper** ``h``: a Tukey window, 1 in the middle and a raised-cosine ramp of
  ``taper_s`` seconds at each end (``c = sum h^2``). The record is not periodic, so the
  DFT of the untapered error leaks its low-frequency power into the bins where the remnant is
  tiny, where the weighting trusts it most; the ramps lie in the quiet segments before the
  first and after the last pulse (at most half of each: 3 s inside 6 s of quiet), where the
  force is zero and only the remnant and the decaying response are tapered away. A record
  with less quiet gets a shorter ramp (recorded, ``taper_s``); under :data:`MIN_TAPER_S`
  it is refused;
* **the weighting** ``S_hat``: the Daniell-smoothed (``smoothing_hz``) cross-periodogram of
  the tapered residual (:func:`bikeid_core.ident.metrics.daniell_cross_spectrum`), estimated
  from a first output-error (direct) fit and re-estimated from the Whittle fit, which is
  refitted with it (:data:`SPECTRUM_PASSES`); the residual is whitened by the inverse
  Cholesky factor, so it has unit variance per channel and bin at the optimum. Each channel's
  power is floored at :data:`POWER_FLOOR` of its largest value. ``f = 0`` carries no weight
  (the means are removed);
* ``w_k`` = 2 for the interior bins (each stands for ``f_k`` and ``-f_k``), 1 at Nyquist;
* **Jacobian**: exact -- the direct method's Frechet sensitivities of both angles, mean
  removed, tapered, DFT'd and whitened like the residual;
* **cost** (``FitResult.cost``, :func:`comparable_cost`): the Whittle likelihood with the
  spectrum profiled out, ``(1/2) sum_k w_k log det (S_hat_k(theta) + delta)``: the same
  for every start, structure and delay model of one run (the weighted sum of squares is
  about 2N for every fit, because the weights adapt to the residual, and cannot rank them);
  ``delta`` is a floor fixed by the measured angles' power (a noise-free fit is finite);
* **starts**: the chain's seeded starts are fitted by the direct method (:data:`PREFIT_METHOD`,
  ``chain.best_of_starts``), and the Whittle fit begins at the best of them: the output-error
  estimate is consistent, so the Whittle optimum is the nearby one;
* **carried between the chain's steps** (:func:`refine_problem`): after the best of the
  seeded starts the chain fixes the weighting at that fit's spectrum, and the delay cascade,
  the reduction's refits and the bootstrap fit with it (one Whittle pass each, no first fit);
* **intervals** (:func:`intervals`): ``"fisher"``, the inverse of ``J^T J`` of the whitened
  Jacobian (the Fisher information with the estimated spectrum as the truth), and
  ``"sandwich"``, ``A^{-1} B A^{-1}`` with ``B`` from the smoothed cross-periodogram of the
  whitened residual (robust to a weighting that is not the remnant's spectrum).

The model assumptions are the direct method's (initial state at rest, a record that starts
in a quiet segment; :func:`bikeid_core.ident.direct.problem_from_preprocessed`).

References
----------
Whittle (1953), Arkiv for Matematik 2, 423-434. Ljung (1987), System Identification, sections
7-2, 7-4, 9-3, 13-4. Pintelon & Schoukens (2012), System Identification: A Frequency Domain
Approach, 2nd ed., ch. 9. Harris (1978), Proc. IEEE 66, 51-83 (the Tukey window). de Lange
(2011), thesis eq 2-34, 4-37, 4-38.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, fields

import numpy as np
import scipy.optimize

from bikeid_core import validate
from bikeid_core.ident import direct
from bikeid_core.ident.metrics import daniell_cross_spectrum, daniell_smooth, vaf
from bikeid_core.ident.output_error import PENALTY_FACTOR
from bikeid_core.ident.problem import GAIN_INDEX, FitResult, check_free, check_gains
from bikeid_core.ident.pulses import detect_pulses
from bikeid_core.ident.threads import single_threaded
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES  # noqa: F401 (examples)

__all__ = [
    "METHOD",
    "PREFIT_METHOD",
    "TAPER_S",
    "MIN_TAPER_S",
    "SMOOTHING_HZ",
    "SPECTRUM_PASSES",
    "POWER_FLOOR",
    "INTERVAL_KINDS",
    "RECOMMENDED_INTERVAL",
    "WhittleProblem",
    "problem_from_preprocessed",
    "prefit_problem",
    "taper_window",
    "simulate_angles",
    "residual_spectrum",
    "residual",
    "jacobian",
    "comparable_cost",
    "loop_poles",
    "initial_gains",
    "fit_gains",
    "fit_from_prefit",
    "refine_problem",
    "intervals",
    "block_bootstrap",
]

#: Name of the method in results (``FitResult.method``, the JSON's ``method``).
METHOD = "whittle"
#: The method whose best of the seeded starts begins a Whittle fit (``chain.best_of_starts``).
PREFIT_METHOD = "direct"
#: Length of each raised-cosine ramp of the taper (s), at most half of the quiet segment.
TAPER_S = 3.0
#: Shortest ramp accepted (s): a record with less than twice this of quiet at an end is refused.
MIN_TAPER_S = 1.0
#: Width of the Daniell smoothing of the residual cross-periodogram (Hz). Measured
#: (``scripts/whittle_study.py``, 20-24 runs per case, four gains): with 0.2 Hz the weights are
#: noisy (about 12 bins of a 60 s record) and the Fisher interval covered 85 % (Clopper-Pearson
#: 75-92 %) at 3.2 m/s with an output remnant of run 105's spectrum, with 0.5 Hz 92.5 %
#: (84-97 %), and the error fell to the direct method's or below there.
SMOOTHING_HZ = 0.5
#: Estimates of the weighting: from the first (direct) fit, then once from the Whittle fit.
SPECTRUM_PASSES = 2
#: Floor of each channel's power in the weighting, relative to its largest value.
POWER_FLOOR = 1e-10
#: Interval kinds of :func:`intervals`.
INTERVAL_KINDS = ("fisher", "sandwich")
#: The interval the method recommends. Measured with :data:`SMOOTHING_HZ` (four gains, the 2013
#: table's rows, ``scripts/whittle_study.py``; coverage and its Clopper-Pearson 95 % band):
#: torque remnant at run 105's level, 24 runs per speed: Fisher 93.8 % (86.9-97.7 %) at 3.2 m/s,
#: 100 % (96.2-100 %, too wide: standard error / spread 1.4) at 7.4 m/s; sandwich 91.7 % and
#: 99.0 %; output remnant with run 105's spectrum, 20 runs: Fisher 92.5 % at both speeds
#: (84.4-97.2 %), sandwich 91.2 %. The Fisher interval is never the narrower one.
RECOMMENDED_INTERVAL = "fisher"
#: Floor of the profiled log-determinant cost, relative to the measured angles' power per bin.
_COST_FLOOR = 1e-10
#: Tolerances of the first (direct) fit and of a pass whose weighting is re-estimated afterwards.
_FIRST_XTOL, _FIRST_FTOL = 1e-6, 1e-8
_LOOSE_XTOL, _LOOSE_FTOL = 1e-4, 1e-6
_Z95 = 1.959963984540054


@dataclass(frozen=True, eq=False)
class WhittleProblem(direct.DirectProblem):
    """The Whittle criterion: the direct method's closed loop, the taper and the weighting.

    Parameters
    ----------
    bike, v, H_fw, w, roll, steer, fs, omega_c, zeta, delay, tau_d, pade_order, hold, noise_std, remove_mean
        As :class:`bikeid_core.ident.direct.DirectProblem` (``noise_std``: the channel
        weights of the first, output-error fit).
    taper_s : float, optional
        Requested ramp of the Tukey taper at each end (s); default :data:`TAPER_S`. The ramp
        used (``taper_used_s``) is at most half of the shorter quiet segment (before the
        first, after the last pulse of ``w``, ``ident.pulses.detect_pulses``).
    smoothing_hz : float, optional
        Width of the Daniell smoothing of the weighting spectrum (Hz).
    noise_spectrum : ndarray, complex, shape (N // 2 + 1, 2, 2), optional
        The weighting: per-bin cross-spectrum ``E[X X^H] / sum h^2`` of the tapered remnant
        (rad^2; :func:`residual_spectrum`), Hermitian positive semi-definite. None:
        :func:`fit_gains` estimates it.

    Raises
    ------
    ValueError
        A quiet segment shorter than ``2 MIN_TAPER_S``, or a spectrum of the wrong shape.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(4000); w[1500:1550] = -200.0
    >>> p = WhittleProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(4000), np.zeros(4000), 200.0)
    >>> p.taper_used_s, p.settings()["method"]
    (3.0, 'whittle')
    """

    taper_s: float | None = None
    smoothing_hz: float = SMOOTHING_HZ
    noise_spectrum: np.ndarray | None = None

    def __post_init__(self):
        super().__post_init__()
        req = TAPER_S if self.taper_s is None else validate.positive("taper_s", self.taper_s, "s")
        object.__setattr__(self, "taper_s", float(req))
        object.__setattr__(self, "smoothing_hz", float(validate.positive("smoothing_hz", self.smoothing_hz, "Hz")))
        N, fs = self.n_samples, self.fs
        pulses = detect_pulses(self.w, fs)
        quiet = (pulses[0, 0] / fs, (N - pulses[-1, 1]) / fs) if len(pulses) else (N / fs / 2, N / fs / 2)
        used = min(req, 0.5 * min(quiet))
        if used < MIN_TAPER_S:
            raise ValueError(
                f"the record has {quiet[0]:.2f} s of quiet before the first pulse and {quiet[1]:.2f} s after the "
                f"last; the Whittle method's taper needs at least {2 * MIN_TAPER_S:g} s at each end (its ramp, "
                f"at most half of the quiet, would be {used:.2f} s < {MIN_TAPER_S:g} s): use the direct method")
        h = taper_window(N, int(round(used * fs)))
        h.setflags(write=False)
        object.__setattr__(self, "taper_used_s", float(used))
        object.__setattr__(self, "quiet_s", (float(quiet[0]), float(quiet[1])))
        object.__setattr__(self, "_taper", h)
        object.__setattr__(self, "_c", float(np.sum(h**2)))
        # the direct criterion with unit channel weights: its Jacobian is minus the sensitivities
        object.__setattr__(self, "_unit", direct.DirectProblem(
            **{f.name: getattr(self, f.name) for f in fields(direct.DirectProblem)
               if f.name not in ("noise_std", "remove_mean")}, noise_std=(1.0, 1.0), remove_mean=True))
        if self.noise_spectrum is not None:
            S = np.asarray(self.noise_spectrum, dtype=complex)
            F = N // 2 + 1
            if S.shape != (F, 2, 2) or not np.all(np.isfinite(S)):
                raise ValueError(f"noise_spectrum must be finite with shape ({F}, 2, 2) (the rfft grid of "
                                 f"{N} samples), got shape {S.shape}")
            W = _whitening(S) / np.sqrt(self._c)
            W.setflags(write=False)
            object.__setattr__(self, "_whiten", W)

    @property
    def taper(self) -> np.ndarray:
        """The taper ``h`` (shape (N,), 0 at the ends, 1 in the middle)."""
        return self._taper

    def as_direct(self) -> direct.DirectProblem:
        """The same closed loop and data as a :class:`~bikeid_core.ident.direct.DirectProblem`."""
        return direct.DirectProblem(**{f.name: getattr(self, f.name) for f in fields(direct.DirectProblem)})

    def settings(self) -> dict:
        """JSON-ready record: the direct set-up's settings plus ``method``, ``taper``
        (``"tukey"``), ``taper_s`` (requested), ``taper_used_s``, ``quiet_s`` (before the
        first and after the last pulse, s), ``spectrum_smoothing_hz``, ``spectrum_passes``,
        ``power_floor``, ``weighting``."""
        out = super().settings()
        out.update({"method": METHOD, "weighting": "inverse 2x2 residual cross-spectrum", "taper": "tukey",
                    "taper_s": self.taper_s, "taper_used_s": self.taper_used_s, "quiet_s": list(self.quiet_s),
                    "spectrum_smoothing_hz": self.smoothing_hz, "spectrum_passes": SPECTRUM_PASSES,
                    "power_floor": POWER_FLOOR})
        return out


def problem_from_preprocessed(pre, parameters, *, speed: float, taper_s: float | None = None,
                              smoothing_hz: float = SMOOTHING_HZ, **kwargs) -> WhittleProblem:
    """Build the Whittle criterion from a pre-processed run (as the direct method's).

    Parameters
    ----------
    pre : bikeid_core.data.preprocess.Preprocessed
        The pre-processed run.
    parameters : dict
        The run's bicycle + rider parameters (``Run.parameters``).
    speed : float
        Forward speed (m/s).
    taper_s : float, optional
        Requested taper ramp (s), default :data:`TAPER_S`.
    smoothing_hz : float, optional
        Smoothing of the weighting spectrum (Hz).
    **kwargs
        ``delay``, ``H_fw``, ``hold``, ``tau_d``, ``bike`` of
        :func:`bikeid_core.ident.direct.problem_from_preprocessed`.

    Returns
    -------
    WhittleProblem

    Raises
    ------
    ValueError
        A record that does not start at rest, or too little quiet for the taper.

    Examples
    --------
    >>> from bikeid_core.ident import synthetic
    >>> from bikeid_core.data.preprocess import preprocess
    >>> run = synthetic.simulate_run(3.0, {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0,
    ...     "k_delta_d": -6.0}, bicycle="benchmark", remnant_scale=0.0, duration=20.0)
    >>> p = problem_from_preprocessed(preprocess(run), run.parameters, speed=3.0)
    >>> p.n_samples, p.taper_used_s
    (4000, 3.0)
    """
    d = direct.problem_from_preprocessed(pre, parameters, speed=speed, **kwargs)
    return WhittleProblem(**{f.name: getattr(d, f.name) for f in fields(direct.DirectProblem)},
                          taper_s=taper_s, smoothing_hz=smoothing_hz)


def prefit_problem(problem: WhittleProblem) -> direct.DirectProblem:
    """The direct criterion of the same loop and data (:data:`PREFIT_METHOD`'s problem).

    Parameters
    ----------
    problem : WhittleProblem

    Returns
    -------
    bikeid_core.ident.direct.DirectProblem

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> p = WhittleProblem(bike, 3.0, [0.9, 0.01], np.zeros(2000), np.ones(2000), np.ones(2000), 200.0)
    >>> type(prefit_problem(p)).__name__
    'DirectProblem'
    """
    return problem.as_direct()


def taper_window(n: int, n_ramp: int) -> np.ndarray:
    """Tukey window: raised-cosine ramps of ``n_ramp`` samples at both ends, 1 between.

    ``h[k] = (1 - cos(pi (k + 1/2) / n_ramp)) / 2`` for ``k < n_ramp`` and symmetric at the end.

    Parameters
    ----------
    n : int
        Length (samples).
    n_ramp : int
        Ramp length (samples), ``0 <= 2 n_ramp <= n``.

    Returns
    -------
    ndarray, shape (n,)

    Examples
    --------
    >>> h = taper_window(10, 2)
    >>> h.round(3).tolist()
    [0.146, 0.854, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.854, 0.146]
    """
    n = validate.integer("n", n, lo=1)
    n_ramp = validate.integer("n_ramp", n_ramp, lo=0, hi=n // 2)
    h = np.ones(n)
    if n_ramp > 0:
        r = 0.5 * (1.0 - np.cos(np.pi * (np.arange(n_ramp) + 0.5) / n_ramp))
        h[:n_ramp] = r
        h[n - n_ramp:] = r[::-1]
    return h


def simulate_angles(problem: WhittleProblem, gains) -> np.ndarray:
    """Model roll and steer angle (rad), means removed (:func:`bikeid_core.ident.direct.simulate_angles`).

    Parameters
    ----------
    problem : WhittleProblem
        Model set-up.
    gains : array_like, shape (8,)
        Rider gains.

    Returns
    -------
    ndarray, shape (N, 2)

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(2000); w[1000:1020] = 50.0
    >>> p = WhittleProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(2000), np.zeros(2000), 200.0)
    >>> simulate_angles(p, [1, 0, 20, 0, 0, 2, -4, 0]).shape
    (2000, 2)
    """
    return direct.simulate_angles(problem, gains)


def residual_spectrum(problem: WhittleProblem, gains) -> np.ndarray:
    """Per-bin cross-spectrum of the tapered output error, ``(F, 2, 2)`` (rad^2): the weighting.

    ``daniell_cross_spectrum(h (y - y_bar(theta)), fs, smoothing_hz, norm=sum h^2)``, the
    estimate of ``E[V V^H] / N`` of the remnant (``(fs/2)`` times its one-sided density).

    Parameters
    ----------
    problem : WhittleProblem
        Criterion set-up.
    gains : array_like, shape (8,)
        Rider gains of a stable loop.

    Returns
    -------
    ndarray, complex, shape (N // 2 + 1, 2, 2)

    Raises
    ------
    UnstableLoopError
        For an unstable loop.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(2000); w[1000:1020] = 50.0
    >>> rng = np.random.default_rng(0)
    >>> p = WhittleProblem(bike, 3.0, [0.9, 0.01], w, rng.standard_normal(2000), rng.standard_normal(2000), 200.0)
    >>> S = residual_spectrum(p, [1, 0, 20, 0, 0, 2, -4, 0])
    >>> S.shape, round(float(np.mean(S[1:, 0, 0].real)), 0)
    ((1001, 2, 2), 1.0)
    """
    E = problem.measured - simulate_angles(problem, gains)
    return daniell_cross_spectrum(problem.taper[:, None] * E, problem.fs, problem.smoothing_hz, norm=problem._c)


def residual(problem: WhittleProblem, gains) -> np.ndarray:
    """Whitened, tapered DFT of the output error, stacked real: shape ``(4 (N // 2),)``.

    ``sqrt(w_k) L_k^{-1} E_k / sqrt(c)`` for ``k = 1 .. N // 2`` (``L_k L_k^H`` the weighting
    spectrum), real parts then imaginary parts, each ``(bins, 2 channels)``; for an unstable
    loop the measured angles times ``PENALTY_FACTOR (1 + sigma)`` stand for the error (as the
    direct method). Its squared norm is about 2N at the optimum.

    Parameters
    ----------
    problem : WhittleProblem
        Criterion set-up with ``noise_spectrum``.
    gains : array_like, shape (8,)
        Rider gains.

    Returns
    -------
    ndarray, shape (4 (N // 2),)
        Dimensionless.

    Raises
    ------
    ValueError
        When the problem has no weighting spectrum (``fit_gains`` estimates it).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(2000); w[1000:1020] = 50.0
    >>> rng = np.random.default_rng(0)
    >>> p = WhittleProblem(bike, 3.0, [0.9, 0.01], w, rng.standard_normal(2000), rng.standard_normal(2000), 200.0)
    >>> g = [1, 0, 20, 0, 0, 2, -4, 0]
    >>> pw = p.with_(noise_spectrum=residual_spectrum(p, g))
    >>> e = residual(pw, g); e.shape, round(float(e @ e / 4000), 1)
    ((4000,), 1.0)
    """
    k = check_gains(gains)
    y, stable, sigma = direct._simulate(problem, k)
    M = problem.measured
    E = M * (PENALTY_FACTOR * (1.0 + max(sigma, 0.0))) if not stable else M - y
    return _transform(problem, E[:, :, None])[:, 0]


@single_threaded
def jacobian(problem: WhittleProblem, gains, free=GAIN_NAMES) -> np.ndarray:
    """Jacobian of :func:`residual`, shape ``(4 (N // 2), n_free)``: the exact sensitivities transformed alike.

    Parameters
    ----------
    problem : WhittleProblem
        Criterion set-up with ``noise_spectrum``.
    gains : array_like, shape (8,)
        Point of evaluation.
    free : sequence of str, optional
        Gains to differentiate with respect to.

    Returns
    -------
    ndarray, shape (4 (N // 2), n_free)

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(2000); w[1000:1020] = 50.0
    >>> rng = np.random.default_rng(0)
    >>> p = WhittleProblem(bike, 3.0, [0.9, 0.01], w, rng.standard_normal(2000), rng.standard_normal(2000), 200.0)
    >>> g = [1, 0, 20, 0, 0, 2, -4, 0]
    >>> jacobian(p.with_(noise_spectrum=residual_spectrum(p, g)), g, ("k_phi_p",)).shape
    (4000, 1)
    """
    free = check_free(free)
    N = problem.n_samples
    X = direct.jacobian(problem._unit, check_gains(gains), free).reshape(2, N, len(free)).transpose(1, 0, 2)
    return _transform(problem, X)


def comparable_cost(problem: WhittleProblem, gains) -> float:
    """The profiled Whittle likelihood ``(1/2) sum_k w_k log det (S_hat_k(theta) + delta)``.

    ``S_hat(theta)`` = :func:`residual_spectrum` (the spectrum profiled out of the Whittle
    likelihood: ``log det S + tr(S^{-1} P)`` is smallest at ``S = P``), ``delta`` =
    ``1e-10`` times each measured channel's mean power per bin (fixed by the data, so a
    noise-free fit scores a finite value). Comparable between starts, structures and delay
    models of one run (same N, taper and smoothing); lower is better; may be negative. An
    unstable loop scores as its penalised residual (:func:`residual`).

    Parameters
    ----------
    problem : WhittleProblem
        Criterion set-up.
    gains : array_like, shape (8,)
        Rider gains.

    Returns
    -------
    float

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(2000); w[1000:1030] = -200.0
    >>> p0 = WhittleProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(2000), np.zeros(2000), 200.0)
    >>> g = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> y = simulate_angles(p0, g) + 1e-4 * np.random.default_rng(0).standard_normal((2000, 2))
    >>> p = p0.with_(roll=y[:, 0], steer=y[:, 1])
    >>> bool(comparable_cost(p, g) < comparable_cost(p, 1.05 * g))
    True
    """
    k = check_gains(gains)
    y, stable, sigma = direct._simulate(problem, k)
    M = problem.measured
    E = M * (PENALTY_FACTOR * (1.0 + max(sigma, 0.0))) if not stable else M - y
    h = problem.taper[:, None]
    P = daniell_cross_spectrum(h * E, problem.fs, problem.smoothing_hz, norm=problem._c)
    delta = _COST_FLOOR * np.mean((h * M) ** 2, axis=0) * problem.n_samples / problem._c
    delta = np.where(delta > 0, delta, 1e-300)
    a = P[:, 0, 0].real + delta[0]
    c = P[:, 1, 1].real + delta[1]
    det = np.maximum(a * c - np.abs(P[:, 0, 1]) ** 2, a * c * 1e-12)
    wk = _bin_weights(problem.n_samples)
    return 0.5 * float(np.sum(wk[1:] * np.log(det[1:])))


def loop_poles(problem: WhittleProblem, gains) -> np.ndarray:
    """Closed-loop poles (1/s), by decreasing real part (:func:`bikeid_core.ident.direct.loop_poles`).

    Parameters
    ----------
    problem : WhittleProblem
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
    >>> p = WhittleProblem(bike, 3.0, [0.9, 0.01], np.zeros(2000), np.zeros(2000), np.zeros(2000), 200.0)
    >>> bool(loop_poles(p, [1, 0, 20, 0, 0, 2, -4, 0]).real.max() < 0)
    True
    """
    return direct.loop_poles(problem, gains)


def initial_gains(problem: WhittleProblem, seed: int, free=GAIN_NAMES, **kwargs) -> np.ndarray:
    """Seeded, stability-filtered random start (:func:`bikeid_core.ident.direct.initial_gains`).

    Parameters
    ----------
    problem : WhittleProblem
        Criterion set-up.
    seed : int
        Seed of ``numpy.random.default_rng``.
    free : sequence of str, optional
        Gains to draw.
    **kwargs
        ``n_candidates``, ``n_evaluate``, ``magnitude``, ``signs``.

    Returns
    -------
    ndarray, shape (8,)

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(2000); w[1000:1020] = 50.0
    >>> p = WhittleProblem(bike, 3.0, [0.9, 0.01], w, np.ones(2000), np.ones(2000), 200.0)
    >>> g = initial_gains(p, 1, FOUR_GAINS, n_candidates=500)
    >>> bool(loop_poles(p, g).real.max() < 0)
    True
    """
    return direct.initial_gains(problem, seed, free, **kwargs)


@single_threaded
def fit_gains(problem: WhittleProblem, theta0, free=GAIN_NAMES, *, fixed=None, max_nfev: int = 200,
              xtol: float = 1e-8, ftol: float = 1e-10, first_fit: bool = True) -> FitResult:
    """Fit the rider gains by the Whittle criterion (trust-region reflective, exact Jacobian).

    Without ``problem.noise_spectrum``: a first output-error fit (the direct criterion, one
    pass weighted by the measured channels' RMS, loose tolerances; skipped with
    ``first_fit=False``), the weighting estimated
    from its residual (:func:`residual_spectrum`), a Whittle fit, the weighting re-estimated
    from that fit's residual and the final Whittle fit (:data:`SPECTRUM_PASSES` = 2). With
    it: one Whittle fit with that weighting (the chain's later steps, the bootstrap).

    Parameters
    ----------
    problem : WhittleProblem
        Criterion set-up.
    theta0 : array_like
        Start: shape (8,) (the free entries are used) or (n_free,); a stable loop.
    free : sequence of str, optional
        Gains to fit.
    fixed : dict, optional
        Values of fixed gains (default 0).
    max_nfev, xtol, ftol : optional
        Of :func:`scipy.optimize.least_squares` (the last pass; earlier passes stop at 1e-6 /
        1e-8 (the direct fit) and 1e-4 / 1e-6).
    first_fit : bool, optional
        Without ``noise_spectrum``: begin with the direct fit from ``theta0`` (True), or take
        ``theta0`` as an output-error optimum already and estimate the weighting there (False,
        :func:`fit_from_prefit`).

    Returns
    -------
    FitResult
        ``method="whittle"``; ``residual``, ``jacobian`` the whitened ones (:func:`residual`,
        :func:`jacobian`); ``cost`` :func:`comparable_cost`; ``vaf_fir`` = ``vaf_measured``
        the steer VAF (%) against the measured steer angle (untapered), ``vaf_roll`` the
        roll's; ``noise_spectrum`` the weighting used; ``noise_std`` the first fit's channel
        weights (rad).

    Raises
    ------
    ValueError
        Unknown gain names, all-zero measurements, a start of the wrong shape or unstable.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(2400); w[1200:1240] = -200.0
    >>> p0 = WhittleProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(2400), np.zeros(2400), 200.0)
    >>> true = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> y = simulate_angles(p0, true) + 1e-5 * np.random.default_rng(0).standard_normal((2400, 2))
    >>> p = p0.with_(roll=y[:, 0], steer=y[:, 1])
    >>> r = fit_gains(p, true * 1.1, free=FOUR_GAINS)
    >>> bool(np.allclose(r.gains, true, rtol=1e-3)), r.method
    (True, 'whittle')
    """
    t0 = time.perf_counter()
    if not isinstance(problem, WhittleProblem):
        raise TypeError(f"problem must be a WhittleProblem (whittle.problem_from_preprocessed), got "
                        f"{type(problem).__name__}")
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

    def to_gains(x):
        return base + L @ x

    _, stable0, sigma0 = direct._simulate(problem, to_gains(x0))
    if not stable0:
        raise ValueError(
            f"starting gains give an unstable closed loop (growth rate {sigma0:.3g} 1/s); "
            "start from a stabilising point, e.g. bikeid_core.ident.whittle.initial_gains(problem, seed)")

    def solve(p, x, loose=False):
        sol = scipy.optimize.least_squares(
            lambda x_: residual(p, to_gains(x_)), x, method="trf",
            jac=lambda x_: jacobian(p, to_gains(x_), free), x_scale="jac", max_nfev=max_nfev,
            xtol=max(xtol, _LOOSE_XTOL) if loose else xtol, ftol=max(ftol, _LOOSE_FTOL) if loose else ftol,
            gtol=1e-15)
        return sol.x, sol.nfev

    if problem.noise_spectrum is not None:
        x, nfev = solve(problem, x0)
        return _fit_result(problem, to_gains(x), free, nfev, time.perf_counter() - t0, problem.noise_std)
    x, nfev, noise_std = x0, 0, problem.noise_std
    if first_fit:
        d = problem.as_direct()
        d = d.with_(noise_std=d.noise_std or tuple(np.sqrt(np.mean(M**2, axis=0))))
        first = direct.fit_gains(d, to_gains(x0), free, fixed=_fixed_of(base, free), xtol=_FIRST_XTOL,
                                 ftol=_FIRST_FTOL)
        x = first.theta if first.stable else x0
        nfev, noise_std = first.nfev, first.noise_std
    for i in range(SPECTRUM_PASSES):      # the weighting of the previous optimum, then refit
        p = problem.with_(noise_spectrum=residual_spectrum(problem, to_gains(x)))
        x, n = solve(p, x, loose=i < SPECTRUM_PASSES - 1)
        nfev += n
    return _fit_result(p, to_gains(x), free, nfev, time.perf_counter() - t0, noise_std)


def fit_from_prefit(problem: WhittleProblem, fit: FitResult) -> FitResult:
    """The Whittle fit begun at a direct fit's optimum (what the chain does after its seeded starts).

    :func:`fit_gains` from ``fit.gains`` with ``fit``'s free set (its other gains fixed) and
    ``first_fit=False``: the weighting is estimated from ``fit``'s residual, then re-estimated
    once (:data:`SPECTRUM_PASSES`).

    Parameters
    ----------
    problem : WhittleProblem
        The criterion.
    fit : FitResult
        A stable fit of the same loop and data, e.g. the direct method's best of the seeded
        starts (``chain.best_of_starts`` with :data:`PREFIT_METHOD`).

    Returns
    -------
    FitResult
        As :func:`fit_gains`.

    Examples
    --------
    >>> r = fit_from_prefit(problem, direct_fit)     # doctest: +SKIP
    """
    return fit_gains(problem, fit.gains, fit.free, fixed=_fixed_of(fit.gains, fit.free), first_fit=False)


def refine_problem(problem: WhittleProblem, fit: FitResult) -> WhittleProblem:
    """The criterion with the weighting fixed at a fit's spectrum (what the chain carries on).

    Called by :func:`bikeid_core.ident.chain.fit_chain` after the best of the seeded starts,
    so that the delay cascade and the reduction's refits weigh by the same spectrum (one
    Whittle pass per refit).

    Parameters
    ----------
    problem : WhittleProblem
        The criterion.
    fit : FitResult
        A Whittle fit of it (its ``noise_spectrum``).

    Returns
    -------
    WhittleProblem

    Examples
    --------
    >>> refine_problem(problem, fit).noise_spectrum is fit.noise_spectrum   # doctest: +SKIP
    True
    """
    if getattr(fit, "method", None) != METHOD or fit.noise_spectrum is None:
        return problem
    return problem.with_(noise_spectrum=fit.noise_spectrum)


def intervals(problem: WhittleProblem, fit: FitResult, kind: str = RECOMMENDED_INTERVAL) -> dict:
    """Standard errors and 95 % intervals of a Whittle fit's free gains.

    With ``J`` the whitened Jacobian (:func:`jacobian`, ``A = J^T J``):

    * ``"fisher"``: ``A^{-1}``, the inverse Fisher information of the Whittle likelihood with
      the estimated spectrum taken as the remnant's;
    * ``"sandwich"``: ``A^{-1} B A^{-1}``, ``B = sum_k (w_k^2 / 2) Re J_k^H P_k J_k`` with
      ``J_k`` the whitened Jacobian's bin k (2 x p, complex) and ``P_k`` the Daniell-smoothed
      (``smoothing_hz``) cross-periodogram of the whitened residual (``I`` when the weighting
      is the remnant's spectrum, then ``B = A``).

    Parameters
    ----------
    problem : WhittleProblem
        The criterion of the fit.
    fit : FitResult
        A Whittle fit (:func:`fit_gains`).
    kind : {"fisher", "sandwich"}, optional
        Default :data:`RECOMMENDED_INTERVAL`.

    Returns
    -------
    dict
        ``kind``, ``method`` (a sentence), ``stderr`` (gain -> standard error), ``ci95``
        (gain -> ``gain -/+ 1.96 stderr``), ``covariance`` (p, p), ``settings``.

    Raises
    ------
    ValueError
        Unknown kind, a fit that is not a Whittle fit of this problem, singular ``J^T J``.

    Examples
    --------
    >>> ci = intervals(problem, fit)      # doctest: +SKIP
    """
    validate.choice("kind", kind, INTERVAL_KINDS)
    if getattr(fit, "method", None) != METHOD:
        raise ValueError(f"intervals() needs a Whittle fit (FitResult.method == 'whittle'), got "
                         f"method={getattr(fit, 'method', None)!r}")
    nb = problem.n_samples // 2
    e = np.asarray(fit.residual, dtype=float)
    J = np.asarray(fit.jacobian, dtype=float)
    if e.shape != (4 * nb,) or J.shape[0] != 4 * nb:
        raise ValueError(f"the fit's residual has {e.size} entries; this problem's Whittle criterion has "
                         f"{4 * nb}: the fit does not belong to this problem")
    p = J.shape[1]
    d = np.sqrt(np.sum(J**2, axis=0))
    d = np.where(d > 0, d, 1.0)
    Js = J / d[None, :]
    A = Js.T @ Js
    if np.linalg.cond(A) > 1e15:
        raise ValueError("J^T J is singular: the parameters are not identifiable from this residual")
    Ai = np.linalg.inv(A)
    if kind == "fisher":
        P = Ai
        how = ("inverse Fisher information of the Whittle likelihood (whitened Jacobian, the estimated 2x2 "
               "residual cross-spectrum as the remnant's)")
        settings = {}
    else:
        wk = _bin_weights(problem.n_samples)[1:]
        Z = (e.reshape(2, nb, 2)[0] + 1j * e.reshape(2, nb, 2)[1]) / np.sqrt(wk)[:, None]      # (nb, 2)
        Jr = Js.reshape(2, nb, 2, p)
        Jz = (Jr[0] + 1j * Jr[1]) / np.sqrt(wk)[:, None, None]                              # (nb, 2, p)
        m = max(1, int(round(problem.smoothing_hz * problem.n_samples / problem.fs)))
        Pz = np.concatenate([np.zeros((1, 2, 2), complex),
                             Z[:, :, None] * Z[:, None, :].conj()])
        Pz = daniell_smooth(Pz, m)[1:]
        B = np.einsum("k,kci,kcd,kdj->ij", wk**2 / 2.0, Jz.conj(), Pz, Jz, optimize=True).real
        B = 0.5 * (B + B.T)
        P = Ai @ B @ Ai
        how = (f"sandwich A^-1 B A^-1 of the Whittle fit, B from the whitened residual's cross-periodogram "
               f"smoothed over {problem.smoothing_hz:g} Hz")
        settings = {"smoothing_hz": problem.smoothing_hz}
    P = 0.5 * (P + P.T) / np.outer(d, d)
    se = np.sqrt(np.maximum(np.diag(P), 0.0))
    theta = fit.theta
    return {"kind": kind, "method": how, "stderr": {n: float(s) for n, s in zip(fit.free, se)},
            "ci95": {n: (float(g - _Z95 * s), float(g + _Z95 * s)) for n, g, s in zip(fit.free, theta, se)},
            "covariance": P, "settings": settings}


def block_bootstrap(problem: WhittleProblem, fit: FitResult, *, n_boot: int = 40, block_length: int = 400,
                    seed: int = 0) -> dict:
    """Remnant block bootstrap of the Whittle method: resample the remnant, refit with the fit's weighting.

    As :func:`bikeid_core.ident.direct.block_bootstrap` (one circular block resample of the
    two-channel remnant ``y - y_bar(theta_hat)``, the same blocks for both channels, added to
    the fitted response, means removed), each replicate refitted from the optimum by the
    Whittle criterion with the fit's weighting spectrum.

    Parameters
    ----------
    problem : WhittleProblem
        The criterion of the fit.
    fit : FitResult
        A stable Whittle fit.
    n_boot : int, optional
        Number of replicates.
    block_length : int, optional
        Block length (samples).
    seed : int, optional
        Seed of the block draws.

    Returns
    -------
    dict
        As :func:`bikeid_core.ident.direct.block_bootstrap`: ``kind``, ``gains`` (n_boot, 8),
        ``std``, ``robust_std``, ``stderr``, ``ci95``, ``n_unstable``, ``n_runaway``,
        ``n_boot``, ``block_length``, ``seed``.

    Raises
    ------
    ValueError
        For an unstable or non-Whittle fit or bad arguments.

    Examples
    --------
    >>> b = block_bootstrap(problem, fit, n_boot=3)      # doctest: +SKIP
    """
    if getattr(fit, "method", None) != METHOD or not fit.stable or fit.noise_spectrum is None:
        raise ValueError("block_bootstrap() needs a stable Whittle fit (whittle.fit_gains)")
    n_boot = validate.integer("n_boot", n_boot, 1)
    block_length = validate.integer("block_length", block_length, 1, problem.n_samples)
    seed = validate.integer("seed", seed, 0)
    pw = problem.with_(noise_spectrum=fit.noise_spectrum)
    return direct.refit_bootstrap(pw, fit, fit_gains, n_boot=n_boot, block_length=block_length, seed=seed)


# --------------------------------------------------------------------- private
def _fixed_of(gains, free):
    return {n: float(g) for n, g in zip(GAIN_NAMES, gains) if n not in free and g != 0.0}


def _bin_weights(N):
    """Weights of the rfft bins in a sum over the full N-point grid: 1 at 0 (and Nyquist), 2 elsewhere."""
    w = np.full(N // 2 + 1, 2.0)
    w[0] = 1.0
    if N % 2 == 0:
        w[-1] = 1.0
    return w


def _transform(problem, X):
    """Taper, DFT, whiten and stack real errors/sensitivities X (N, 2, m): (4 (N // 2), m)."""
    W = getattr(problem, "_whiten", None)
    if W is None:
        raise ValueError("the Whittle criterion needs the weighting spectrum (noise_spectrum); "
                         "whittle.fit_gains estimates it")
    N = problem.n_samples
    Xf = np.fft.rfft(problem.taper[:, None, None] * X, axis=0)[1:N // 2 + 1]
    Z = np.einsum("kcd,kdm->kcm", W[1:N // 2 + 1], Xf)
    Z *= np.sqrt(_bin_weights(N)[1:N // 2 + 1])[:, None, None]
    return np.concatenate([Z.real, Z.imag], axis=0).reshape(-1, X.shape[2])


def _whitening(S, floor=POWER_FLOOR):
    """Inverse Cholesky factors W(f) = L(f)^{-1}, L L^H = S(f), of a 2x2 spectrum (F, 2, 2).

    Bin 0 gets W = 0 (the means are removed); each channel's power is floored at ``floor``
    times its largest value."""
    S = np.asarray(S, dtype=complex)
    s00 = S[:, 0, 0].real
    s11 = S[:, 1, 1].real
    f0 = floor * max(float(s00.max()), 1e-300)
    f1 = floor * max(float(s11.max()), 1e-300)
    l11 = np.sqrt(np.maximum(s00, f0))
    l21 = S[:, 1, 0] / l11
    l22 = np.sqrt(np.maximum(s11 - np.abs(l21) ** 2, f1))
    W = np.zeros(S.shape, dtype=complex)
    W[:, 0, 0] = 1.0 / l11
    W[:, 1, 1] = 1.0 / l22
    W[:, 1, 0] = -l21 / (l11 * l22)
    W[0] = 0.0
    return W


def _fit_result(problem, gains, free, nfev, elapsed, noise_std):
    y, stable, _ = direct._simulate(problem, gains)
    e = residual(problem, gains)
    J = jacobian(problem, gains, free) if stable else np.zeros((e.size, len(free)))
    if stable:
        v_steer = float(vaf(problem.steer, y[:, 1]))
        v_roll = float(vaf(problem.roll, y[:, 0]))
    else:
        v_steer = v_roll = 0.0
    return FitResult(gains=np.asarray(gains, dtype=float), free=tuple(free), cost=comparable_cost(problem, gains),
                     vaf_fir=v_steer, vaf_measured=v_steer, stable=bool(stable), residual=e, jacobian=J,
                     nfev=int(nfev), time_s=float(elapsed), delay=problem.delay, basis=None, vaf_roll=v_roll,
                     method=METHOD, noise_std=None if noise_std is None else tuple(map(float, noise_std)),
                     noise_spectrum=problem.noise_spectrum)
