"""Synthetic runs with known rider gains, in the file format of a measured run.

A synthetic run is what the UC Davis instrumented bicycle would have recorded if the rider
were exactly the book's model: the closed loop of the bicycle, the force map ``H_fw`` and the
rider with given gains (the same discrete-time model the parametric fit uses,
:func:`bikeid_core.ident.output_error.simulate`: neuromuscular lag, no delay, first-order hold), driven
by a train of lateral pull-force pulses like those of run 105, with, optionally, a remnant
added to the measured roll and steer angles (the output noise ``v`` of thesis eq 4-37).

* :func:`pulse_train` -- the force: Hann-shaped pulses of run-105 size, sign and spacing;
* :func:`remnant` -- Gaussian noise with the power spectrum of run 105's FIR remnant
  (:func:`bikeid_core.ident.fir.remnant_spectrum` of ``RunFIR.remnant_roll/steer``), scaled;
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
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np
import scipy.io

from bikeid_core import __version__, validate
from bikeid_core.data.loader import Run, load_run
from bikeid_core.data.preprocess import preprocess
from bikeid_core.files import atomic_path
from bikeid_core.ident import fir
from bikeid_core.ident.output_error import simulate
from bikeid_core.ident.problem import FitProblem
from bikeid_core.models import whipple
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.thesis import printed  # eq 3-1 H_fw: a printed model input

__all__ = [
    "BICYCLES",
    "PULSE_WIDTH_S",
    "PULSE_PEAK_N",
    "PULSE_SPACING_S",
    "QUIET_S",
    "METADATA_VARIABLE",
    "SyntheticRun",
    "pulse_train",
    "remnant_model",
    "remnant",
    "bicycle_parameters",
    "simulate_run",
    "write_run",
    "read_metadata",
]

#: Bicycle models a synthetic run can use: the parameters stored in run 105's export (Jason on
#: the rigid-rider Davis bicycle; needs the file) or the Meijaard et al. (2007) benchmark.
BICYCLES = ("run105", "benchmark")
#: Pulse length (s); run 105's eight pulses last 0.23-0.31 s (``fir.pulse_statistics``).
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


@dataclass(frozen=True)
class SyntheticRun(Run):
    """A :class:`bikeid_core.data.loader.Run` made by :func:`simulate_run`.

    Attributes
    ----------
    metadata : dict
        ``true_gains`` (dict, every name of ``GAIN_NAMES``), ``speed`` (m/s), ``bicycle``,
        ``remnant_scale``, ``seed``, ``duration`` (s), ``fs`` (Hz), ``H_fw`` (m), ``zeta``,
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
    :func:`bikeid_core.ident.fir.remnant_spectrum`.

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


def remnant(f, psd, n: int, fs: float, seed: int = 0) -> np.ndarray:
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
    >>> f = np.linspace(0, 100, 101); v = remnant(f, np.full(101, 0.02), 20000, 200.0)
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
                 duration: float = 60.0, fs: float = 200.0, run_id: int = 0) -> SyntheticRun:
    """A synthetic run: the book's closed loop with known gains, driven by run-105-like pulses.

    The closed loop of eq 2-34 / 4-38 as the parametric fit models it (``ident.problem.FitProblem``
    with the bicycle's own Whipple matrices, ``H_fw`` of eq 3-1, ``rider.ZETA``,
    ``rider.OMEGA_C``, no delay, first-order hold; ``ident.output_error.simulate``) is driven from rest by
    :func:`pulse_train`. The remnant of :func:`remnant` with run 105's spectra, times
    ``remnant_scale``, is added to the roll and steer angles (0: noise-free). The forward
    speed is constant; the rates are the numerical derivatives of the angles (noise
    included), the steer torque is the rider's applied torque (noise-free).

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

    par = bicycle_parameters(bicycle)
    bike = whipple.WhippleModel.from_parameters(par)
    seed_pulses, seed_remnant = np.random.SeedSequence(seed).spawn(2)
    w, pulses = pulse_train(duration, fs, seed=np.random.default_rng(seed_pulses).integers(2**63))
    n = w.size
    problem = FitProblem(bike=bike, v=speed, H_fw=printed.H_FW_EQ_3_1, w=w, target=np.zeros(n), fs=fs)
    y, stable, sigma = simulate(problem, theta)
    if not stable:
        raise ValueError(f"gains {_nonzero(theta)} do not stabilise the closed loop at {speed} m/s "
                         f"(growth rate {sigma:.3g} 1/s): a synthetic run needs a stable rider")
    roll, steer = y[:, 0].copy(), y[:, 1].copy()
    if remnant_scale > 0:
        f, psd = remnant_model()
        v = remnant(f, psd, n, fs, seed=np.random.default_rng(seed_remnant).integers(2**63))
        roll += remnant_scale * v[:, 0]
        steer += remnant_scale * v[:, 1]
    metadata = {
        "true_gains": dict(zip(GAIN_NAMES, map(float, theta))),
        "speed": speed, "bicycle": bicycle, "remnant_scale": remnant_scale, "seed": seed,
        "duration": n / fs, "fs": fs, "H_fw": [float(h) for h in problem.H_fw],
        "zeta": problem.zeta, "omega_c": problem.omega_c, "hold": problem.hold, "delay": problem.delay,
        "pulses": pulses.tolist(), "package_version": __version__,
    }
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


def _nonzero(theta) -> dict:
    return {n: float(g) for n, g in zip(GAIN_NAMES, theta) if g != 0}
