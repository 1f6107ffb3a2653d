"""Synthetic runs with known rider gains, in the file format of a measured run.

A synthetic run is what the UC Davis instrumented bicycle would have recorded if the rider
were exactly the book's model: the closed loop of the bicycle, the force map ``H_fw`` and the
rider with given gains (the same discrete-time model the parametric fit uses,
:func:`bikeid_core.ident.output_error.loop_response`: neuromuscular lag, no delay, first-order hold), driven
by a train of lateral pull-force pulses like those of run 105, with, optionally, a remnant of
one of two kinds (``remnant_kind``):

* ``"output"`` -- noise added to the measured roll and steer angles (the output noise ``v`` of
  thesis eq 4-37), each with the power spectrum of run 105's FIR remnant, drawn independently;
* ``"torque"`` -- the rider's remnant as torque noise *inside* the loop: a steer torque added to
  the rider's command before the neuromuscular lag and a roll torque on the bicycle (a lean of
  the upper body), with a 2x2 cross-spectrum fitted to run 105 (:func:`torque_remnant_model`)
  so that run 105's loop turns it into run 105's roll and steer remnant (auto- and
  cross-spectra) inside :data:`TORQUE_BAND_HZ`. The loop feeds it back: the remnant then depends
  on the gains and the speed and is correlated with the rider's torque, as a real rider's is.
  Outside that band run 105's measured angle remnant (its 2x2 cross-spectrum) is added to the
  angles as sensor noise, so the remnant is run 105's at every frequency: no band of the record
  is noise-free (:func:`simulated_remnant_spectrum` is the resulting cross-spectrum).

* :func:`pulse_train` -- the force: Hann-shaped pulses of run-105 size, sign and spacing;
* :func:`noise_with_psd` -- Gaussian noise with the power spectrum of run 105's FIR remnant
  (:func:`bikeid_core.ident.metrics.remnant_spectrum` of ``RunFIR.remnant_roll/steer``), scaled;
* :func:`remnant_inputs`, :func:`remnant_response` -- where the torque remnant enters the loop
  and the loop's frequency response from it to the angles;
* :func:`torque_remnant_model`, :func:`correlated_noise` -- the torque spectrum fitted to run 105
  (and the measured remnant outside its band) and Gaussian noise with a given cross-spectral matrix;
* :func:`simulated_remnant_spectrum` -- the angle remnant's cross-spectrum of a torque-remnant
  synthetic run at any speed and gains (what a bound on the gains needs);
* :data:`KNOWN_TRUTH_GAINS`, :func:`hann_pulses`, :func:`synthetic_problem` -- the known-truth
  output-error problems of chapter 4 and Appendix D (the delay-free loop of the benchmark
  bicycle with known gains, driven by seeded pulses, seeded noise added);
* :func:`simulated_pulse_run` -- the FIR chapter's known truth: pulses through a given closed
  loop (a ``control.StateSpace``), low-pass output noise, the true impulse response;
* :func:`simulate_run` -- a :class:`SyntheticRun` (a ``Run`` with ``metadata``: the true
  gains and every setting), the same signal names and units as a loaded export;
* :func:`write_run` -- the run as a BicycleDataProcessor-style ``.mat`` file (same variable
  names, 200 Hz, the bicycle parameters, plus ``BikeidSynthetic``: a JSON string holding the
  true gains and settings), written atomically; :func:`read_metadata` reads that back.

``bikeid simulate`` on the command line calls these; ``bikeid identify`` on a noise-free
synthetic run recovers its gains.

References
----------
de Lange (2011), thesis eq 2-34, 4-37, 4-38; section 3-2 (the pull-force perturbations).
"""
from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np
import scipy.io
import scipy.signal

from bikeid_core import __version__, validate
from bikeid_core.data.loader import Run, load_run
from bikeid_core.data.preprocess import preprocess
from bikeid_core.files import atomic_path
from bikeid_core.ident import fir
from bikeid_core.ident import output_error
from bikeid_core.ident.output_error import loop_response, simulate_steer
from bikeid_core.ident.problem import DELAYS, FitProblem, problem_from_fir
from bikeid_core.models import loop, statespace, whipple
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES, OMEGA_C, TAU_D_PRINTED
from bikeid_core.thesis import printed  # eq 3-1 H_fw: a printed model input

__all__ = [
    "KNOWN_TRUTH_GAINS",
    "hann_pulses",
    "synthetic_problem",
    "BICYCLES",
    "PULSE_WIDTH_S",
    "PULSE_PEAK_N",
    "PULSE_SPACING_S",
    "QUIET_S",
    "METADATA_VARIABLE",
    "SyntheticRun",
    "pulse_train",
    "remnant_model",
    "noise_with_psd",
    "REMNANT_KINDS",
    "TORQUE_BAND_HZ",
    "SENSOR_WHITE_HZ",
    "remnant_inputs",
    "remnant_response",
    "cross_spectrum",
    "torque_remnant_model",
    "simulated_remnant_spectrum",
    "correlated_noise",
    "SimulatedPulseRun",
    "simulated_pulse_run",
    "bicycle_parameters",
    "simulate_run",
    "write_run",
    "read_metadata",
]

#: Bicycle models a synthetic run can use: the parameters stored in run 105's export (Jason on
#: the rigid-rider Davis bicycle; needs the file) or the Meijaard et al. (2007) benchmark.
BICYCLES = ("run105", "benchmark")
#: Pulse length (s); run 105's eight pulses last 0.23-0.31 s (``pulses.pulse_statistics``).
PULSE_WIDTH_S = (0.23, 0.31)
#: Pulse peak force (N, the pulses pull in the negative direction); run 105: 161-272 N.
PULSE_PEAK_N = (160.0, 270.0)
#: Time between pulse onsets (s); run 105: 5.7-10.3 s.
PULSE_SPACING_S = (5.5, 8.0)
#: Force-free time at the start and at the end of the record (s): longer than the 1024 + 1
#: samples (5.1 s at 200 Hz) of the drift windows of ``data.preprocess``, so the drift line
#: is exactly zero and no pulse is truncated.
QUIET_S = 6.0
#: Name of the ``.mat`` variable holding the true gains and settings (a JSON string).
METADATA_VARIABLE = "BikeidSynthetic"
_RUN_105 = 105
#: Remnant kinds of :func:`simulate_run`: noise on the measured angles, or torque noise in the loop.
REMNANT_KINDS = ("output", "torque")
#: Band (Hz) in which the remnant is the rider's torque, fitted to run 105's angle remnant; outside
#: it run 105's measured angle remnant is added at the sensors instead (``S_out`` of
#: :func:`torque_remnant_model`), so a synthetic run has run 105's remnant at every frequency.
#: Below 0.1 Hz the loop's integral action makes the steer channel nearly unobservable from the
#: torque (the inverse blows up: no torque the rider could apply makes that slow wander); above
#: 5 Hz the measured remnant (1.6 % of run 105's roll and 0.1 % of its steer remnant variance) is
#: mostly sensor noise, which mapped back through the loop would ask for large high-frequency
#: torques (RMS roll torque 150 N m with a 10 Hz band instead of 72 N m).
TORQUE_BAND_HZ = (0.1, 5.0)
#: Above this frequency (Hz) the sensors' share of the torque kind is held white at its value here:
#: the measured remnant falls off beyond it (run 105's roll remnant 1e-8 rad^2/Hz at 10 Hz, 1e-13 at
#: 90 Hz) because the export's angles are low-pass filtered, and the synthetic angles are not, so a
#: floor that followed the filter would leave the unfiltered response nearly noise-free there (the
#: Cramér–Rao bound of some runs was then numerically singular, condition number > 1e14).
SENSOR_WHITE_HZ = 30.0


@dataclass(frozen=True)
class SyntheticRun(Run):
    """A :class:`bikeid_core.data.loader.Run` made by :func:`simulate_run`.

    Attributes
    ----------
    metadata : dict
        ``true_gains`` (dict, every name of ``GAIN_NAMES``), ``speed`` (m/s), ``bicycle``,
        ``remnant_scale``, ``remnant_kind`` (``"output"`` or ``"torque"``; with ``"torque"`` also
        ``torque_remnant``: band, reference rider and speed, RMS torques (N m), RMS of the sensor
        noise outside the band (rad)), ``seed``, ``duration`` (s), ``fs`` (Hz), ``H_fw`` (m), ``zeta``,
        ``omega_c`` (rad/s), ``hold``, ``delay``, ``pulses`` (list of ``[start, stop)``
        sample ranges) and ``package_version``. All other attributes as for ``Run``.
    """

    metadata: dict = field(default_factory=dict)


def pulse_train(duration: float = 60.0, fs: float = 200.0, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Lateral pull-force record like run 105's: isolated negative Hann pulses.

    Pulse onsets are :data:`QUIET_S` after the start, then spaced by uniform draws from
    :data:`PULSE_SPACING_S`, as long as the pulse ends :data:`QUIET_S` before the end;
    each pulse lasts a uniform draw from :data:`PULSE_WIDTH_S` and peaks at minus a uniform
    draw from :data:`PULSE_PEAK_N`; the force is exactly zero elsewhere.

    Parameters
    ----------
    duration : float, optional
        Record length (s); at least ``2 * QUIET_S + 1`` so that one pulse fits.
    fs : float, optional
        Sample rate (Hz).
    seed : int, optional
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    w : ndarray, shape (round(duration * fs),)
        Force (N).
    pulses : ndarray of int, shape (n_pulses, 2)
        ``[start, stop)`` sample range of each pulse.

    Examples
    --------
    >>> w, pulses = pulse_train(30.0, seed=1)
    >>> w.shape, len(pulses), bool(w.max() <= 0.0), bool(-w.min() >= PULSE_PEAK_N[0])
    ((6000,), 3, True, True)
    """
    duration = validate.real("duration", duration, 2 * QUIET_S + 1.0, unit="s")
    fs = validate.positive("fs", fs, unit="Hz")
    rng = np.random.default_rng(seed)
    n = int(round(duration * fs))
    w = np.zeros(n)
    pulses = []
    onset = QUIET_S
    while True:
        width = rng.uniform(*PULSE_WIDTH_S)
        peak = rng.uniform(*PULSE_PEAK_N)
        start, m = int(round(onset * fs)), int(round(width * fs))
        if start + m > n - int(round(QUIET_S * fs)):
            break
        w[start:start + m] = -peak * np.hanning(m + 2)[1:-1]
        pulses.append((start, start + m))
        onset += rng.uniform(*PULSE_SPACING_S)
    return w, np.asarray(pulses, dtype=int).reshape(-1, 2)


def remnant_model(run=None, nperseg: int = 2048) -> tuple[np.ndarray, np.ndarray]:
    """Power spectra of the roll and steer remnants of a measured run (run 105 by default).

    The remnant is the part of the measured angles the FIR model does not explain,
    ``v = y - G_hat w`` (eq 4-37, ``fir.identify_run``); its Welch PSD is
    :func:`bikeid_core.ident.metrics.remnant_spectrum`.

    Parameters
    ----------
    run : Run, optional
        A loaded run; default run 105 (``data.loader.load_run(105)``, needs the file).
    nperseg : int, optional
        Welch segment length (samples).

    Returns
    -------
    f : ndarray, shape (n_f,)
        Frequency (Hz).
    psd : ndarray, shape (n_f, 2)
        PSD of the roll and the steer remnant (rad^2/Hz).

    Raises
    ------
    FileNotFoundError
        When run 105 is needed and not available.

    Examples
    --------
    >>> f, psd = remnant_model()                  # doctest: +SKIP
    >>> psd.shape[1]                              # doctest: +SKIP
    2
    """
    run = load_run(_RUN_105) if run is None else run
    res = fir.identify_run(preprocess(run))
    return res.remnant_spectrum(nperseg=nperseg)


def noise_with_psd(f, psd, n: int, fs: float, seed: int = 0) -> np.ndarray:
    """Gaussian noise with a given one-sided power spectrum (random-phase synthesis).

    White Gaussian noise is shaped in the frequency domain by ``sqrt(psd)`` interpolated
    to the FFT grid, so the variance of each column is the integral of its PSD. Columns
    are drawn independently (the roll-steer cross spectrum is not kept).

    Parameters
    ----------
    f : array_like, shape (n_f,)
        Frequencies (Hz), increasing, from 0.
    psd : array_like, shape (n_f,) or (n_f, k)
        One-sided PSD (unit^2/Hz).
    n : int
        Number of samples.
    fs : float
        Sample rate (Hz).
    seed : int, optional
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    ndarray, shape (n,) or (n, k)

    Examples
    --------
    >>> f = np.linspace(0, 100, 101); v = noise_with_psd(f, np.full(101, 0.02), 20000, 200.0)
    >>> round(float(v.std()), 1)       # variance 0.02 * 100 Hz = 2
    1.4
    """
    f = validate.vector("f", f)
    psd = validate.finite_array("psd", psd)
    one = psd.ndim == 1
    P = psd[:, None] if one else psd
    if P.shape[0] != f.size or np.any(P < 0):
        raise ValueError(f"psd must have {f.size} non-negative rows (one per frequency), got {psd.shape}")
    n = validate.integer("n", n, lo=2)
    fs = validate.positive("fs", fs, unit="Hz")
    rng = np.random.default_rng(seed)
    fk = np.fft.rfftfreq(n, 1.0 / fs)
    amp = np.column_stack([np.interp(fk, f, P[:, j]) for j in range(P.shape[1])])
    white = np.fft.rfft(rng.standard_normal((n, P.shape[1])), axis=0)
    # |rfft(white)|^2 has mean n; one-sided PSD S -> variance sum S df, df = fs / n
    v = np.fft.irfft(white * np.sqrt(amp * fs / 2.0), n=n, axis=0)
    return v[:, 0] if one else v


def remnant_inputs(problem: FitProblem, gains) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the rider's torque remnant enters the delay-free closed loop.

    The state is that of ``statespace.closed_loop_continuous`` (delay ``"none"``), the loop
    :func:`simulate_run` simulates. Two remnant inputs (N m):

    * ``n_delta`` -- a steer torque added to the rider's command ``r`` *before* the
      neuromuscular lag ``G_nm`` (column ``OpenLoop.b_r``: ``omega_c^2`` on the ``T_dot`` row);
    * ``n_phi`` -- a roll torque on the bicycle (column ``B_b[:, 0]``, plus its effect on the
      rider signal through the acceleration gains), e.g. the rider leaning the upper body.

    Parameters
    ----------
    problem : FitProblem
        Bicycle, speed, ``H_fw``, neuromuscular lag, delay ``"none"`` or ``"pade"`` (the Pade
        states after the lag, before the bicycle: the steer remnant passes the delay too).
    gains : array_like, shape (8,)
        Rider gains, ``GAIN_NAMES`` order (SI units).

    Returns
    -------
    A : ndarray, shape (n, n)
        Closed-loop state matrix (1/s).
    E : ndarray, shape (n, 2)
        Input columns of ``[n_delta, n_phi]``.
    C : ndarray, shape (3, n)
        Outputs roll angle (rad), steer angle (rad), applied steer torque (N m).

    Examples
    --------
    >>> bike = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], np.zeros(10), np.zeros(10), 200.0)
    >>> A, E, C = remnant_inputs(p, [10, 0, 25, 0, 0, 10, -6, 0])
    >>> A.shape, E.shape, C.shape
    ((7, 7), (7, 2), (3, 7))
    """
    if problem.delay not in ("none", "pade"):
        raise ValueError(f"remnant_inputs needs a delay-free or Pade-delay problem, got delay={problem.delay!r} "
                         "(the torque remnant of an exact delay is not modelled: use delay='pade')")
    k = np.asarray(gains, dtype=float).reshape(-1)
    if k.size != len(GAIN_NAMES) or not np.all(np.isfinite(k)):
        raise ValueError(f"gains must be {len(GAIN_NAMES)} finite numbers, got {k.tolist()}")
    A_b, B_b = problem.bike.A(problem.v), problem.bike.B()
    ol = statespace.open_loop(A_b, B_b, problem.H_fw, k, problem.omega_c, problem.zeta)
    A, _, C, _ = statespace.closed_loop_continuous(ol, problem.delay, problem.tau_d, problem.pade_order)
    e_delta = np.zeros(A.shape[0])       # the Pade states (after the open loop's) get no remnant
    e_delta[:ol.n] = ol.b_r
    e_phi = np.zeros(A.shape[0])
    e_phi[:4] = B_b[:, 0]
    e_phi[ol.iT + 1] += ol.b_r[ol.iT + 1] * (np.array([k[3], k[7]]) @ B_b[:2, 0])
    return A, np.column_stack([e_delta, e_phi]), C


def remnant_response(problem: FitProblem, gains, f) -> np.ndarray:
    """Frequency response of the closed loop from the torque remnant to the angles.

    ``H(f) = C_{1:2} (j 2 pi f I - A)^{-1} E`` with the matrices of :func:`remnant_inputs`.

    Parameters
    ----------
    problem : FitProblem
        As for :func:`remnant_inputs`.
    gains : array_like, shape (8,)
        Rider gains (SI units).
    f : array_like, shape (n_f,)
        Frequencies (Hz).

    Returns
    -------
    ndarray, complex, shape (n_f, 2, 2)
        ``H[:, i, j]``: output ``i`` (roll, steer; rad) per input ``j`` (``n_delta``,
        ``n_phi``; N m).

    Examples
    --------
    >>> bike = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], np.zeros(10), np.zeros(10), 200.0)
    >>> remnant_response(p, [10, 0, 25, 0, 0, 10, -6, 0], [0.5, 1.0]).shape
    (2, 2, 2)
    """
    A, E, C = remnant_inputs(problem, gains)
    s = 2j * np.pi * validate.vector("f", f)
    eye = np.eye(A.shape[0])
    X = np.linalg.solve(s[:, None, None] * eye[None] - A[None], np.broadcast_to(E, (s.size,) + E.shape))
    return C[None, :2] @ X


def cross_spectrum(v, fs: float, nperseg: int = 2048) -> tuple[np.ndarray, np.ndarray]:
    """Welch cross-spectral matrix of two signals (Hann window, 50 % overlap, mean removed).

    The settings of :func:`bikeid_core.ident.metrics.remnant_spectrum`; its diagonal is that PSD.

    Parameters
    ----------
    v : array_like, shape (n, 2)
        Signals (e.g. the roll and steer remnant, rad).
    fs : float
        Sample rate (Hz).
    nperseg : int, optional
        Segment length (samples); clipped to n.

    Returns
    -------
    f : ndarray, shape (n_f,)
        Frequencies (Hz).
    S : ndarray, complex, shape (n_f, 2, 2)
        One-sided ``S[:, i, j] = E[V_i V_j^*]`` (unit^2/Hz), Hermitian per frequency.

    Examples
    --------
    >>> v = np.random.default_rng(1).standard_normal((8192, 2))
    >>> f, S = cross_spectrum(v, 200.0, 512)
    >>> S.shape, bool(np.allclose(S[:, 0, 1], S[:, 1, 0].conj()))
    ((257, 2, 2), True)
    """
    import scipy.signal

    v = validate.finite_array("v", v, ndim=2)
    if v.shape[1] != 2:
        raise ValueError(f"v must have two columns, got shape {v.shape}")
    fs = validate.positive("fs", fs, unit="Hz")
    kw = {"fs": fs, "nperseg": min(int(nperseg), v.shape[0]), "detrend": "constant"}
    f = None
    S = None
    for i in range(2):
        for j in range(2):
            # scipy's csd(x, y) estimates E[X^* Y]: S_ij = E[V_i V_j^*] = csd(v_j, v_i)
            f, p = scipy.signal.csd(v[:, j], v[:, i], **kw)
            if S is None:
                S = np.zeros((f.size, 2, 2), dtype=complex)
            S[:, i, j] = p
    return f, S


def torque_remnant_model(run=None, gains=None, nperseg: int = 2048, band=TORQUE_BAND_HZ) -> dict:
    """The rider's torque remnant fitted to a measured run's angle remnant (run 105 by default).

    Run 105's FIR remnant ``v = y - G_hat w`` (eq 4-37) has the 2x2 cross-spectrum ``S_v(f)``
    (:func:`cross_spectrum`). If it is the closed loop's response to torque noise
    ``n = [n_delta, n_phi]`` (:func:`remnant_inputs`), ``S_v = H S_n H^H`` with ``H`` of
    :func:`remnant_response`; so the torque noise that reproduces the run's angle remnant has

    ``S_n(f) = H(f)^{-1} S_v(f) H(f)^{-H}``  inside ``band``, 0 outside,

    computed through the run's own loop (its bicycle, its speed and ``gains``). Outside ``band``
    the run's angle remnant itself, ``S_out(f) = S_v(f)`` (0 inside; held white above
    :data:`SENSOR_WHITE_HZ`, where the export's low-pass filter shapes it), is kept as sensor noise:
    :func:`simulate_run` adds it to the angles, so a synthetic run with the same gains at the same
    speed has run 105's remnant at every frequency; at other speeds or gains the same torque noise
    gives the remnant that loop produces inside ``band``, and the sensors the same noise outside.

    Parameters
    ----------
    run : Run, optional
        A loaded run; default run 105 (needs the file).
    gains : dict or array_like, optional
        The run's rider (name -> value, or shape (8,) in ``GAIN_NAMES`` order). Default: the
        :data:`~bikeid_core.models.rider.FOUR_GAINS` fitted to the run by the output-error fit of
        the parametric stage (``output_error.fit_gains`` from ``output_error.initial_gains`` with seed 0).
    nperseg : int, optional
        Welch segment length (samples).
    band : (float, float), optional
        Frequency band (Hz) of the torque remnant.

    Returns
    -------
    dict
        ``f`` (Hz, (n_f,)), ``S_n`` (complex (n_f, 2, 2), (N m)^2/Hz), ``S_v`` (complex
        (n_f, 2, 2), rad^2/Hz, the run's angle remnant), ``S_out`` (complex (n_f, 2, 2),
        rad^2/Hz: ``S_v`` outside ``band``, 0 inside, ``S_v(SENSOR_WHITE_HZ)`` above that
        frequency), ``H`` (complex (n_f, 2, 2), rad/(N m)),
        ``gains`` (dict, the reference rider), ``speed`` (m/s), ``band`` (Hz), ``run_id``,
        ``nperseg``, ``fraction_in_band`` (roll, steer: the fraction of the angle remnant's
        variance inside ``band``).

    Raises
    ------
    FileNotFoundError
        When run 105 is needed and not available.

    References
    ----------
    Thesis eq 4-37 (the remnant) and section 5-8 (the remnant as the noise model).

    Examples
    --------
    >>> tm = torque_remnant_model()                # doctest: +SKIP
    >>> tm["S_n"].shape[1:]                        # doctest: +SKIP
    (2, 2)
    """
    run = load_run(_RUN_105) if run is None else run
    band = validate.band("band", band)
    pre = preprocess(run)
    res = fir.identify_run(pre)
    problem = problem_from_fir(res, run.parameters, speed=pre.mean_speed)
    if gains is None:
        g0 = output_error.initial_gains(problem, 0, free=FOUR_GAINS)
        theta = output_error.fit_gains(problem, g0, FOUR_GAINS).gains
    elif isinstance(gains, dict):
        theta = _gain_vector(gains)
    else:
        theta = validate.vector("gains", gains, len(GAIN_NAMES))
    v = np.column_stack([res.remnant_roll, res.remnant_steer])
    f, S_v = cross_spectrum(v, res.fs, nperseg)
    H = remnant_response(problem, theta, f)
    inside = (f >= band[0]) & (f <= band[1])
    Hi = np.zeros_like(H)
    Hi[inside] = np.linalg.inv(H[inside])
    S_n = Hi @ S_v @ np.conj(np.transpose(Hi, (0, 2, 1)))
    S_n = 0.5 * (S_n + np.conj(np.transpose(S_n, (0, 2, 1))))       # exactly Hermitian
    S_out = np.where(inside[:, None, None], 0.0, S_v)                 # the sensors' share
    i_white = int(np.searchsorted(f, SENSOR_WHITE_HZ))
    S_out[i_white:] = S_out[i_white]                                  # unfiltered: white above
    auto = np.real(np.stack([S_v[:, 0, 0], S_v[:, 1, 1]], axis=1))
    frac = auto[inside].sum(axis=0) / auto.sum(axis=0)
    return {"f": f, "S_n": S_n, "S_v": S_v, "S_out": S_out, "H": H,
            "gains": dict(zip(GAIN_NAMES, map(float, theta))), "speed": float(pre.mean_speed),
            "band": band, "run_id": int(run.run_id), "nperseg": int(nperseg),
            "fraction_in_band": [float(x) for x in frac]}


def simulated_remnant_spectrum(speed, gains, torque_model: dict, f=None, *, bicycle: str = "run105",
                               remnant_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The roll and steer remnant's cross-spectrum of a torque-remnant synthetic run.

    What :func:`simulate_run` with ``remnant_kind="torque"`` adds to the angles has the one-sided
    cross-spectral matrix

    ``S_y(f) = s^2 [H(f) S_n(f) H(f)^H + S_out(f)]``

    with ``H`` the loop's response from the torque remnant (:func:`remnant_response`, at this speed
    and these gains), ``S_n`` and ``S_out`` of ``torque_model`` interpolated linearly to ``f`` as
    :func:`correlated_noise` does, and ``s = remnant_scale``: the true remnant of the simulation
    (continuous-time loop; the simulation's first-order hold differs by < 1 % below 20 Hz at 200 Hz).

    Parameters
    ----------
    speed : float
        Forward speed v (m/s).
    gains : dict
        True rider gains by name (missing gains are 0).
    torque_model : dict
        :func:`torque_remnant_model` output (``f``, ``S_n``, ``S_out``).
    f : array_like, shape (n_f,), optional
        Frequencies (Hz); default the model's own grid.
    bicycle : {"run105", "benchmark"}, optional
        Bicycle parameters (:func:`bicycle_parameters`).
    remnant_scale : float, optional
        Remnant amplitude relative to run 105's.

    Returns
    -------
    f : ndarray, shape (n_f,)
        Frequencies (Hz).
    S_y : ndarray, complex, shape (n_f, 2, 2)
        ``S_y[:, i, j] = E[V_i V_j^*]`` of the roll (i = 0) and steer (1) remnant (rad^2/Hz).

    Examples
    --------
    >>> f0 = np.linspace(0, 100, 101); S = np.zeros((101, 2, 2), complex)
    >>> S[:, 0, 0] = S[:, 1, 1] = 1e-6
    >>> tm = {"f": f0, "S_n": S, "S_out": 0.5 * S}
    >>> g = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}
    >>> f, S_y = simulated_remnant_spectrum(3.0, g, tm, [1.0, 10.0], bicycle="benchmark")
    >>> S_y.shape, bool(np.all(S_y[:, 0, 0].real >= 0.5e-6))
    ((2, 2, 2), True)
    """
    theta = _gain_vector(gains)
    speed = validate.real("speed", speed, 0.5, 12.0, unit="m/s")
    remnant_scale = validate.real("remnant_scale", remnant_scale, 0.0, 10.0)
    missing = [k for k in ("f", "S_n", "S_out") if k not in torque_model]
    if missing:
        raise ValueError(f"torque_model lacks {missing}: recompute it with synthetic.torque_remnant_model()")
    f0 = validate.vector("torque_model['f']", torque_model["f"])
    f = f0 if f is None else validate.vector("f", f)
    bike = whipple.WhippleModel.from_parameters(bicycle_parameters(bicycle))
    problem = FitProblem(bike=bike, v=speed, H_fw=printed.H_FW_EQ_3_1, w=np.zeros(10), target=np.zeros(10), fs=200.0)

    def interp(S):
        S = np.asarray(S, dtype=complex)
        out = np.empty((f.size, 2, 2), dtype=complex)
        for i in range(2):
            for j in range(2):
                out[:, i, j] = np.interp(f, f0, S[:, i, j].real) + 1j * np.interp(f, f0, S[:, i, j].imag)
        return out

    H = remnant_response(problem, theta, f)
    S_y = H @ interp(torque_model["S_n"]) @ np.conj(np.transpose(H, (0, 2, 1))) + interp(torque_model["S_out"])
    S_y = 0.5 * (S_y + np.conj(np.transpose(S_y, (0, 2, 1))))
    return f, remnant_scale ** 2 * S_y


def correlated_noise(f, S, n: int, fs: float, seed: int = 0) -> np.ndarray:
    """Two Gaussian signals with a given one-sided cross-spectral matrix (random-phase synthesis).

    Per FFT bin, white complex Gaussian pairs are multiplied by the Cholesky factor ``L`` of
    ``S`` (linearly interpolated to the FFT grid; an interpolation of positive semi-definite
    matrices stays one), so ``E[X X^H] = L L^H = S``; as :func:`remnant`, the variance of each
    column is the integral of its PSD.

    Parameters
    ----------
    f : array_like, shape (n_f,)
        Frequencies (Hz), increasing, from 0.
    S : array_like, complex, shape (n_f, 2, 2)
        One-sided cross-spectral matrix, ``S[:, i, j] = E[X_i X_j^*]`` (unit^2/Hz), Hermitian
        positive semi-definite per frequency.
    n : int
        Number of samples.
    fs : float
        Sample rate (Hz).
    seed : int, optional
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    ndarray, shape (n, 2)

    Examples
    --------
    >>> f = np.linspace(0, 100, 101); S = np.zeros((101, 2, 2), complex)
    >>> S[:, 0, 0] = S[:, 1, 1] = 0.02; S[:, 0, 1] = S[:, 1, 0] = 0.018
    >>> x = correlated_noise(f, S, 40000, 200.0, seed=3)
    >>> round(float(x[:, 0].std()), 1), round(float(np.corrcoef(x.T)[0, 1]), 1)
    (1.4, 0.9)
    """
    f = validate.vector("f", f)
    S = np.asarray(S, dtype=complex)
    if S.shape != (f.size, 2, 2) or not np.all(np.isfinite(S)):
        raise ValueError(f"S must be finite with shape ({f.size}, 2, 2), got {S.shape}")
    n = validate.integer("n", n, lo=2)
    fs = validate.positive("fs", fs, unit="Hz")
    rng = np.random.default_rng(seed)
    fk = np.fft.rfftfreq(n, 1.0 / fs)

    def interp(x):
        return np.interp(fk, f, x.real) + 1j * np.interp(fk, f, x.imag)

    s11 = np.maximum(interp(S[:, 0, 0]).real, 0.0)
    s22 = np.maximum(interp(S[:, 1, 1]).real, 0.0)
    s21 = interp(S[:, 1, 0])
    l11 = np.sqrt(s11)
    l21 = np.divide(s21, l11, out=np.zeros_like(s21), where=l11 > 0)
    l22 = np.sqrt(np.maximum(s22 - np.abs(l21) ** 2, 0.0))
    Z = np.fft.rfft(rng.standard_normal((n, 2)), axis=0)
    X = np.column_stack([l11 * Z[:, 0], l21 * Z[:, 0] + l22 * Z[:, 1]])
    return np.fft.irfft(X * np.sqrt(fs / 2.0), n=n, axis=0)


@dataclass(frozen=True)
class SimulatedPulseRun:
    """A simulated lateral-perturbation run with known impulse response.

    Attributes
    ----------
    fs : float
        Sample rate (Hz).
    w : ndarray, shape (n,)
        Force: Hann-shaped pulls (N, negative = to the left).
    y_true : ndarray, shape (n, 2)
        Noise-free closed-loop roll and steer angle (rad).
    noise : ndarray, shape (n, 2)
        Low-pass coloured output noise (rad).
    t_h : ndarray, shape (m,)
        Lags of the true impulse response (s).
    h_true : ndarray, shape (m, 2)
        True impulse response from ``w`` to ``[phi, delta]`` (rad/(N s)).
    seed : int
        Seed of the random stream.
    """

    fs: float
    w: np.ndarray
    y_true: np.ndarray
    noise: np.ndarray
    t_h: np.ndarray
    h_true: np.ndarray
    seed: int

    @property
    def y_noisy(self) -> np.ndarray:
        """Measured outputs ``y_true + noise``, shape (n, 2) (rad)."""
        return self.y_true + self.noise


def simulated_pulse_run(G, fs: float = 200.0, n: int = 12000, seed: int = 20110224,
                        snr: float = 1.5, noise_cutoff_hz: float = 1.0,
                        h_duration: float = 3.84) -> SimulatedPulseRun:
    """Known-truth FIR record: rope-like pulses through a given closed loop, plus coloured output noise.

    The known truth of the FIR chapter (a ``control.StateSpace`` loop, the true impulse response
    kept); :func:`simulate_run` is the full synthetic run in the export format.

    Pulses start every 1300 samples from sample 1500 (shifted by a uniform integer in
    [-200, 200)), last 20-39 samples (Hann-shaped) and have amplitudes uniform in
    [150, 280) N to the left. The noise is white Gaussian through a 2nd-order Butterworth
    low-pass at ``noise_cutoff_hz``, scaled per output to ``std(y_true) / snr``. All
    draws come from one ``numpy.random.default_rng(seed)`` in this order.

    Parameters
    ----------
    G : control.StateSpace
        Continuous closed loop with input ``w`` and outputs starting ``[phi, delta]``
        (:func:`closed_loop`).
    fs : float, default 200.0
        Sample rate (Hz).
    n : int, default 12000
        Number of samples.
    seed : int, default 20110224
        Seed.
    snr : float, default 1.5
        Signal-to-noise ratio of the standard deviations.
    noise_cutoff_hz : float, default 1.0
        Cut-off of the noise colouring filter (Hz).
    h_duration : float, default 3.84
        Length of the true impulse response (s).

    Returns
    -------
    SimulatedPulseRun

    Raises
    ------
    ValueError
        If ``snr`` is not positive, ``n`` < 2800 or ``fs`` is invalid.

    Examples
    --------
    >>> from bikeid_core.models.rider import RiderGains, RiderModel
    >>> from bikeid_core.models.whipple import thesis_model
    >>> row, _ = printed.selected_row(105)
    >>> G = loop.closed_loop(thesis_model(), 3.2, RiderModel(RiderGains(**printed.free_gains(row))),
    ...                      printed.H_FW_EQ_3_1)
    >>> sim = simulated_pulse_run(G, n=3000)
    >>> sim.w.shape, sim.y_noisy.shape, sim.h_true.shape
    ((3000,), (3000, 2), (769, 2))
    """
    if not (math.isfinite(snr) and snr > 0):
        raise ValueError(f"snr must be finite and > 0, got {snr}")
    if int(n) < 2800:
        raise ValueError(f"n must be >= 2800 samples to hold at least one pulse, got {n}")
    fs = validate.positive("fs", fs, unit="Hz")
    rng = np.random.default_rng(seed)
    w = np.zeros(n)
    for start in range(1500, n - 1200, 1300):
        start += int(rng.integers(-200, 200))
        width = int(rng.integers(20, 40))
        w[start:start + width] = -rng.uniform(150.0, 280.0) * np.hanning(width)
    y_true = loop.simulate(G, w, fs)[:, :2]
    b_noise, a_noise = scipy.signal.butter(2, noise_cutoff_hz / (fs / 2))
    v = scipy.signal.lfilter(b_noise, a_noise, rng.standard_normal((n, 2)), axis=0)
    v *= y_true.std(axis=0) / snr / v.std(axis=0)
    t_h, h = loop.impulse_response(G, fs, h_duration)
    return SimulatedPulseRun(fs=float(fs), w=w, y_true=y_true, noise=v, t_h=t_h, h_true=h[:, :2, 0],
                             seed=int(seed))


def bicycle_parameters(bicycle: str = "run105") -> dict:
    """Benchmark (Meijaard) bicycle+rider parameters of a synthetic run.

    Parameters
    ----------
    bicycle : {"run105", "benchmark"}
        ``"run105"``: the parameters stored in run 105's export (needs the file);
        ``"benchmark"``: ``whipple.benchmark_parameters()``.

    Returns
    -------
    dict
        Parameter name -> value (SI units), the names of ``whipple.PARAMETER_NAMES``.

    Examples
    --------
    >>> round(bicycle_parameters("benchmark")["w"], 2)
    1.02
    """
    validate.choice("bicycle", bicycle, BICYCLES)
    if bicycle == "benchmark":
        return dict(whipple.benchmark_parameters())
    try:
        run = load_run(_RUN_105)
    except FileNotFoundError as exc:
        raise FileNotFoundError(f"bicycle='run105' needs run 105's parameters: {exc} "
                                "(or use bicycle='benchmark')") from None
    return dict(run.parameters)


def simulate_run(speed, gains, *, bicycle: str = "run105", remnant_scale: float = 1.0, seed: int = 0,
                 duration: float = 60.0, fs: float = 200.0, run_id: int = 0, remnant_kind: str = "output",
                 torque_model: dict | None = None, parameters: dict | None = None, f_c: float | None = None,
                 delay: str = "none", tau_d: float | None = None, pade_order: int = 2) -> SyntheticRun:
    """A synthetic run: the book's closed loop with known gains, driven by run-105-like pulses.

    The closed loop of eq 2-34 / 4-38 as the parametric fit models it (``ident.problem.FitProblem``
    with the bicycle's own Whipple matrices, ``H_fw`` of eq 3-1, ``rider.ZETA``,
    ``rider.OMEGA_C``, no delay, first-order hold; ``ident.output_error.loop_response``) is driven from rest by
    :func:`pulse_train`. With ``remnant_kind="output"`` the remnant of :func:`remnant` with run
    105's spectra, times ``remnant_scale``, is added to the roll and steer angles; with
    ``"torque"`` the torque noise of :func:`torque_remnant_model` (:func:`correlated_noise`),
    times ``remnant_scale``, drives the loop at the rider's command (before the neuromuscular
    lag) and at the roll axis (:func:`remnant_inputs`), so the angles, the rates and the applied
    steer torque all carry its closed-loop response inside ``TORQUE_BAND_HZ``, and outside that
    band the model's ``S_out`` (run 105's measured angle remnant) is added to the angles as sensor
    noise, from a third independent stream (0: noise-free). The forward
    speed is constant; the rates are the numerical derivatives of the angles (noise
    included), the steer torque is the rider's applied torque (noise-free for the output kind).

    Parameters
    ----------
    speed : float
        Forward speed v (m/s), in [0.5, 12].
    gains : dict
        Rider gains by name (``GAIN_NAMES``; missing gains are 0), units of
        :class:`bikeid_core.models.rider.RiderGains`.
    bicycle : {"run105", "benchmark"}, optional
        Bicycle parameters (:func:`bicycle_parameters`).
    remnant_scale : float, optional
        Remnant amplitude relative to run 105's (0 to 10); a positive value needs run 105.
    seed : int, optional
        Seed of the pulse train and (independently) of the remnant.
    duration : float, optional
        Record length (s), in [13, 600].
    fs : float, optional
        Sample rate (Hz); the exports (and ``bikeid identify``) use 200 Hz.
    run_id : int, optional
        ``RunID`` stored in the run (0: synthetic).
    remnant_kind : {"output", "torque"}, optional
        Where the remnant enters (module docstring); ``"output"`` is the historical behaviour.
    torque_model : dict, optional
        :func:`torque_remnant_model` output to use for ``"torque"`` (computed from run 105 when
        None; pass it in to simulate many runs without refitting).
    parameters : dict, optional
        Meijaard parameters (SI units) to simulate with instead of ``bicycle``'s (e.g. a bicycle
        drawn from its parameters' uncertainty, ``ident.bicycle_uncertainty.draw_parameters``);
        the run's ``parameters`` are these.
    f_c : float, optional
        The rider's neuromuscular cut-off frequency (Hz, 0.3 to 15); default that of eq 2-17
        (``rider.OMEGA_C / 2 pi``).
    delay : {"none", "pade", "exact"}, optional
        The rider's time delay model (as ``ident.problem.FitProblem``); the torque remnant needs
        ``"none"`` or ``"pade"``.
    tau_d : float, optional
        The delay (s, 0 to 0.5) for ``"pade"`` / ``"exact"``; default eq 2-18's 0.03 s.
    pade_order : int, optional
        Order of the Pade delay.

    Returns
    -------
    SyntheticRun
        ``metadata["true_gains"]`` holds the gains (all eight names).

    Raises
    ------
    ValueError
        Unknown gain name, non-finite gain, out-of-range speed, scale or duration, or gains
        for which the closed loop is unstable.

    References
    ----------
    Thesis eq 2-34, 4-37, 4-38.

    Examples
    --------
    >>> run = simulate_run(3.0, {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0,
    ...                          "k_delta_d": -6.0}, bicycle="benchmark", remnant_scale=0.0,
    ...                    duration=20.0)
    >>> run.fs, run.n_samples, run.metadata["true_gains"]["k_phi_d"]
    (200.0, 4000, 25.0)
    """
    speed = validate.real("speed", speed, 0.5, 12.0, unit="m/s")
    theta = _gain_vector(gains)
    validate.choice("bicycle", bicycle, BICYCLES)
    remnant_scale = validate.real("remnant_scale", remnant_scale, 0.0, 10.0)
    seed = validate.integer("seed", seed, lo=0)
    duration = validate.real("duration", duration, 2 * QUIET_S + 1.0, 600.0, unit="s")
    fs = validate.positive("fs", fs, unit="Hz")
    run_id = validate.integer("run_id", run_id, lo=0)
    validate.choice("remnant_kind", remnant_kind, REMNANT_KINDS)
    omega_c = OMEGA_C if f_c is None else 2.0 * math.pi * validate.real("f_c", f_c, 0.3, 15.0, unit="Hz")
    validate.choice("delay", delay, DELAYS)
    tau_d = TAU_D_PRINTED if tau_d is None else validate.real("tau_d", tau_d, 0.0, 0.5, unit="s")
    if delay == "exact" and remnant_kind == "torque" and remnant_scale > 0:
        raise ValueError("a torque remnant needs delay 'none' or 'pade' (its response through an exact delay "
                         "is not modelled); use delay='pade' or remnant_kind='output'")

    par = bicycle_parameters(bicycle) if parameters is None else whipple.validate_parameters(parameters)
    bike = whipple.WhippleModel.from_parameters(par)
    # the third stream (the sensors' share of the torque kind) leaves the first two as they were
    seed_pulses, seed_remnant, seed_sensor = np.random.SeedSequence(seed).spawn(3)
    w, pulses = pulse_train(duration, fs, seed=np.random.default_rng(seed_pulses).integers(2**63))
    n = w.size
    problem = FitProblem(bike=bike, v=speed, H_fw=printed.H_FW_EQ_3_1, w=w, target=np.zeros(n), fs=fs,
                         omega_c=omega_c, delay=delay, tau_d=tau_d, pade_order=pade_order)
    y, stable, sigma = loop_response(problem, theta)
    if not stable:
        raise ValueError(f"gains {_nonzero(theta)} do not stabilise the closed loop at {speed} m/s "
                         f"(growth rate {sigma:.3g} 1/s): a synthetic run needs a stable rider")
    torque_info = None
    if remnant_kind == "torque" and remnant_scale > 0:
        tm = torque_remnant_model() if torque_model is None else torque_model
        if "S_out" not in tm:
            raise ValueError("torque_model has no 'S_out' (the remnant outside its band): "
                             "recompute it with synthetic.torque_remnant_model()")
        nT = remnant_scale * correlated_noise(tm["f"], tm["S_n"], n, fs,
                                              seed=np.random.default_rng(seed_remnant).integers(2**63))
        v_out = remnant_scale * correlated_noise(tm["f"], tm["S_out"], n, fs,
                                                 seed=np.random.default_rng(seed_sensor).integers(2**63))
        y = y + _torque_response(problem, theta, nT)
        y[:, :2] += v_out
        torque_info = {"band_hz": list(tm["band"]), "reference_gains": tm["gains"],
                       "reference_speed": tm["speed"], "reference_run": tm["run_id"],
                       "rms_torque": [float(x) for x in nT.std(axis=0)],
                       "rms_sensor_outside_band": [float(x) for x in v_out.std(axis=0)]}
    roll, steer = y[:, 0].copy(), y[:, 1].copy()
    if remnant_kind == "output" and remnant_scale > 0:
        f, psd = remnant_model()
        v = noise_with_psd(f, psd, n, fs, seed=np.random.default_rng(seed_remnant).integers(2**63))
        roll += remnant_scale * v[:, 0]
        steer += remnant_scale * v[:, 1]
    metadata = {
        "true_gains": dict(zip(GAIN_NAMES, map(float, theta))),
        "speed": speed, "bicycle": bicycle, "remnant_scale": remnant_scale, "remnant_kind": remnant_kind,
        "seed": seed,
        "duration": n / fs, "fs": fs, "H_fw": [float(h) for h in problem.H_fw],
        "zeta": problem.zeta, "omega_c": problem.omega_c, "f_c": problem.omega_c / (2.0 * math.pi),
        "hold": problem.hold, "delay": problem.delay,
        "tau_d": problem.tau_d if problem.delay != "none" else 0.0, "pade_order": problem.pade_order,
        "pulses": pulses.tolist(), "package_version": __version__,
    }
    if torque_info is not None:
        metadata["torque_remnant"] = torque_info
    return SyntheticRun(
        run_id=run_id, rider="synthetic", bicycle=f"{bicycle} (simulated)",
        maneuver="Synthetic: lateral pull-force pulses", environment="simulation",
        datetime=datetime(2011, 2, 24, 0, 0, 0), fs=fs, t=np.arange(n) / fs,
        roll_angle=roll, steer_angle=steer, pull_force=w, steer_torque=y[:, 2].copy(),
        roll_rate=np.gradient(roll, 1.0 / fs), steer_rate=np.gradient(steer, 1.0 / fs),
        forward_speed=np.full(n, speed), mean_speed=speed, parameters=par,
        path=Path("<synthetic>"), metadata=metadata)


def write_run(run, path, overwrite: bool = False) -> Path:
    """Write a run as a BicycleDataProcessor-style ``.mat`` export (atomically).

    The variables are those :func:`bikeid_core.data.loader.load_file` reads (``RollAngle``,
    ``SteerAngle``, ``PullForce``, ``ForwardSpeed``, ``SteerTorque``, ``RollRate``,
    ``SteerRate`` in rad, N, m/s, N m, rad/s; ``RunID``, ``Rider``, ``Bicycle``,
    ``Maneuver``, ``Environment``, ``DateTime``, ``NISampleRate``, ``Duration`` and the
    benchmark parameters), plus :data:`METADATA_VARIABLE` (JSON of ``run.metadata``) when
    the run has metadata.

    Parameters
    ----------
    run : Run
        E.g. from :func:`simulate_run`.
    path : str or Path
        Destination ``.mat`` file; its folder must exist.
    overwrite : bool, optional
        Replace an existing file (otherwise :class:`FileExistsError`, nothing written).

    Returns
    -------
    Path

    Examples
    --------
    >>> import tempfile, pathlib
    >>> run = simulate_run(3.0, {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0,
    ...                          "k_delta_d": -6.0}, bicycle="benchmark", remnant_scale=0.0,
    ...                    duration=20.0)
    >>> p = write_run(run, pathlib.Path(tempfile.mkdtemp()) / "sim.mat")
    >>> from bikeid_core.data.loader import load_file
    >>> back = load_file(p)
    >>> back.n_samples, read_metadata(p)["true_gains"]["k_delta_d"]
    (4000, -6.0)
    """
    path = Path(path)
    if path.suffix.lower() != ".mat":
        raise ValueError(f"path must end in .mat (a MATLAB export), got {str(path)!r}")
    mdict = {
        "RollAngle": run.roll_angle, "SteerAngle": run.steer_angle, "PullForce": run.pull_force,
        "ForwardSpeed": run.forward_speed,
        "RunID": int(run.run_id), "Rider": run.rider, "Bicycle": run.bicycle, "Maneuver": run.maneuver,
        "Environment": run.environment, "DateTime": run.datetime.strftime("%d-%b-%Y %H:%M:%S"),
        "NISampleRate": float(run.fs), "Duration": float(run.duration),
        "Speed": float(run.mean_speed),
    }
    for var, name in (("SteerTorque", "steer_torque"), ("RollRate", "roll_rate"), ("SteerRate", "steer_rate")):
        if getattr(run, name) is not None:
            mdict[var] = getattr(run, name)
    mdict.update({k: float(v) for k, v in run.parameters.items()})
    meta = getattr(run, "metadata", None)
    if meta:
        mdict[METADATA_VARIABLE] = json.dumps(meta, sort_keys=True)
    buf = io.BytesIO()
    scipy.io.savemat(buf, mdict, do_compression=True, oned_as="column")
    with atomic_path(path, overwrite=overwrite) as tmp:
        tmp.write_bytes(buf.getvalue())
    return path


def read_metadata(path) -> dict | None:
    """The true gains and settings stored in a synthetic run's ``.mat`` file.

    Parameters
    ----------
    path : str or Path
        A ``.mat`` file.

    Returns
    -------
    dict or None
        The ``metadata`` of :func:`simulate_run`, or None for a measured run (no
        :data:`METADATA_VARIABLE`) or a file that cannot be read.

    Examples
    --------
    >>> read_metadata("/nonexistent.mat") is None
    True
    """
    try:
        raw = scipy.io.loadmat(path, variable_names=[METADATA_VARIABLE], squeeze_me=True,
                               chars_as_strings=True)
    except Exception:  # unreadable or missing: not a synthetic run (the loader reports why)
        return None
    if METADATA_VARIABLE not in raw:
        return None
    try:
        return json.loads(str(np.asarray(raw[METADATA_VARIABLE]).item()))
    except (ValueError, TypeError):
        return None


# --------------------------------------------------------------------------- private


def _gain_vector(gains) -> np.ndarray:
    if not isinstance(gains, dict):
        raise TypeError(f"gains must be a dict name -> value (names {', '.join(GAIN_NAMES)}), "
                        f"got {type(gains).__name__}")
    unknown = sorted(set(gains) - set(GAIN_NAMES))
    if unknown:
        raise ValueError(f"gains has unknown name(s) {unknown}; known: {', '.join(GAIN_NAMES)}")
    return np.array([validate.real(f"gains[{n!r}]", gains.get(n, 0.0)) for n in GAIN_NAMES])


def _torque_response(problem, theta, nT) -> np.ndarray:
    """Closed-loop response [phi, delta, T] (N, 3) to the torque remnant ``nT`` (N, 2), from rest."""
    A, E, C = remnant_inputs(problem, theta)
    Phi, G0, G1 = statespace.discretise(A, E, 1.0 / problem.fs, problem.hold)
    D = np.zeros((3, 1))
    y = np.zeros((nT.shape[0], 3))
    for j in range(2):
        out = statespace.filter_response(Phi, G0[:, j], G1[:, j], C, D, nT[:, j], problem.fs)
        y += (statespace.filter_recursive(Phi, G0[:, j], G1[:, j], C, D, nT[:, j], problem.fs)[0]
              if out is None else out[0])
    return y


def _nonzero(theta) -> dict:
    return {n: float(g) for n, g in zip(GAIN_NAMES, theta) if g != 0}


# ----------------------------------------------------------- known-truth problems
# (chapter 4 and Appendix D: the output-error criterion of a loop whose gains are known)

#: Gains of the known-truth problem of chapter 4 and Appendix D (a stabilising
#: delay-free four-gain rider for the benchmark bicycle at 3 m/s), GAIN_NAMES order.
KNOWN_TRUTH_GAINS = np.array([10.0, 0.0, 25.0, 0.0, 0.0, 10.0, -6.0, 0.0])



def hann_pulses(n: int = 4000, seed: int = 7, starts=range(200, 3500, 450), width: int = 30,
                amplitude: float = 250.0) -> np.ndarray:
    """Synthetic lateral-force record: Hann-shaped pulses of random height.

    The force of the known-truth problems of chapter 4 and Appendix D: one pulse of
    ``width`` samples at each index of ``starts``, its height drawn uniformly from
    ``[-amplitude, amplitude]`` N with ``numpy.random.default_rng(seed)``, zero elsewhere.

    Parameters
    ----------
    n : int, optional
        Number of samples (4000 = 20 s at 200 Hz).
    seed : int, optional
        Seed of the pulse heights.
    starts : iterable of int, optional
        First sample of each pulse.
    width : int, optional
        Pulse length (samples).
    amplitude : float, optional
        Largest pulse height (N).

    Returns
    -------
    ndarray, shape (n,)
        Force (N).

    Examples
    --------
    >>> w = hann_pulses()
    >>> w.shape, int(np.count_nonzero(w[:200]))
    ((4000,), 0)
    """
    rng = np.random.default_rng(seed)
    w = np.zeros(int(n))
    for start in starts:
        w[start:start + width] = rng.uniform(-amplitude, amplitude) * np.hanning(width)
    return w



def synthetic_problem(true_gains=KNOWN_TRUTH_GAINS, *, noise_level: float = 0.1, noise: str = "lowpass",
                      noise_seed: int = 11, bike=None, v: float = 3.0, w=None, fs: float = 200.0,
                      H_fw=None, f_noise: float = 2.0) -> FitProblem:
    """A known-truth criterion: the steer response of known gains plus seeded noise.

    The delay-free closed loop (benchmark bicycle by default, ``H_fw`` of eq 3-1) with
    ``true_gains`` is driven by ``w`` (default :func:`hann_pulses`); noise is added to its
    steer response, which becomes both the target and the "measured" signal.

    Parameters
    ----------
    true_gains : array_like, shape (8,), optional
        The known answer (GAIN_NAMES order; units of :class:`bikeid_core.models.rider.RiderGains`).
    noise_level : float, optional
        Noise scale as a fraction of the RMS (std) of the noise-free steer response.
    noise : {"lowpass", "white"}, optional
        ``"lowpass"``: Gaussian noise through a 2nd-order Butterworth low-pass at ``f_noise``
        Hz, normalised to unit std, times ``noise_level * std(clean)`` (coloured, like a
        remnant); ``"white"``: ``noise_level * std(clean)`` times standard-normal draws.
    noise_seed : int, optional
        Seed of ``numpy.random.default_rng`` for the noise.
    bike : WhippleModel, optional
        Default: the Meijaard (2007) benchmark bicycle.
    v : float, optional
        Forward speed (m/s).
    w : array_like, shape (N,), optional
        Force (N); default :func:`hann_pulses`.
    fs : float, optional
        Sample rate (Hz).
    H_fw : array_like, shape (2,), optional
        Force map (m); default ``printed.H_FW_EQ_3_1`` (eq 3-1).
    f_noise : float, optional
        Cut-off of the low-pass noise filter (Hz).

    Returns
    -------
    FitProblem
        With ``target = measured =`` noisy steer response (rad).

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0)
    >>> p.n_samples, bool(np.allclose(p.target, simulate_steer(p, KNOWN_TRUTH_GAINS)))
    (4000, True)
    """
    if noise not in ("lowpass", "white"):
        raise ValueError(f"noise must be 'lowpass' or 'white', got {noise!r}")
    if bike is None:
        bike = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())
    w = hann_pulses() if w is None else np.asarray(w, dtype=float)
    p = FitProblem(bike, v, printed.H_FW_EQ_3_1 if H_fw is None else H_fw, w, np.zeros(w.size), fs)
    clean = simulate_steer(p, true_gains)
    rng = np.random.default_rng(noise_seed)
    if noise == "white":
        noisy = clean + noise_level * clean.std() * rng.standard_normal(clean.size)
    else:
        b_n, a_n = scipy.signal.butter(2, f_noise / (fs / 2))
        v_n = scipy.signal.lfilter(b_n, a_n, rng.standard_normal(clean.size))
        noisy = clean + noise_level * clean.std() * v_n / v_n.std()
    return p.with_(target=noisy, measured=noisy)
