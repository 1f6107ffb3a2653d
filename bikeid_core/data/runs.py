"""Measured runs of the UC Davis instrumented bicycle: registry, loading, pre-processing.

The thesis (de Lange 2011, chapter 3) analysed four lateral-perturbation runs of the
UC Davis instrumented bicycle, exported by BicycleDataProcessor as MATLAB ``.mat``
files and published on figshare (DOI 10.6084/m9.figshare.659465, CC-BY 3.0).

* :data:`REGISTRY` lists the runs (run id, rider, speed, task, file name, sha256 where
  known); ``data/registry.csv`` holds the same table for readers.
* Files are looked up in one place, :func:`bikeid_core.config.data_dir` (environment
  variable ``BIKEID_DATA_DIR``, default ``<repo>/data/cache``), never relative to a
  notebook.
* :func:`load_run` reads one export into a :class:`Run` (validated: checksum, required
  variables, finite signals); :func:`load_file` does the same for any path.
* :func:`preprocess` applies the pre-processing of the companion code (RiderID,
  ``prefilter.m``): truncation at the pulses, output-mean removal and removal of a
  linear drift of the force.
* ``python -m bikeid_core.data.runs fetch`` downloads the published archive with pooch
  (``make data``); nothing here downloads implicitly.

Bad input gives a clear error: a missing file (:class:`FileNotFoundError` saying where it
was looked for and how to get it), a checksum mismatch, an unreadable (truncated or
corrupt) file, a missing variable or a non-finite value in a used signal
(:class:`ValueError` naming the file and the variable). The secondary rate signals may
contain isolated NaNs (``SteerRate`` has 17 in run 105); those are repaired by linear
interpolation and the repaired sample indices are recorded in :attr:`Run.repaired`.
"""
from __future__ import annotations

import argparse
import hashlib
import shutil
import sys
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np

from bikeid_core import config

__all__ = [
    "RunInfo",
    "REGISTRY",
    "FIGSHARE_DOI",
    "FIGSHARE_LANDING",
    "ARCHIVE_URL",
    "REQUIRED_SIGNALS",
    "OPTIONAL_SIGNALS",
    "PARAMETER_NAMES",
    "Run",
    "Preprocessed",
    "registry_entry",
    "run_path",
    "available_runs",
    "sha256",
    "load_file",
    "load_run",
    "load_runs",
    "preprocess",
    "fetch",
    "main",
    "missing_runs_html",
    "runs_table",
    "run_metadata",
    "preprocessing_table",
]


@dataclass(frozen=True)
class RunInfo:
    """One row of the run registry (thesis Table 3-2).

    Attributes
    ----------
    run_id : int
        UC Davis run number.
    rider : str
        Rider name.
    speed : float
        Mean forward speed printed in thesis Table 3-2 (m/s).
    task : str
        Task description of Table 3-2.
    environment : str
        Where the run was performed.
    datetime : str
        Date and time printed in Table 3-2.
    duration : float
        Run duration printed in Table 3-2 (s).
    filename : str
        File name of the BicycleDataProcessor export.
    sha256 : str or None
        SHA-256 of the file, where known.
    """

    run_id: int
    rider: str
    speed: float
    task: str
    environment: str
    datetime: str
    duration: float
    filename: str
    sha256: str | None = None


#: The four runs of thesis Table 3-2. Only the checksum of 00105.mat is known (the copy
#: this project was developed with); the others are verified once someone records them.
REGISTRY: tuple[RunInfo, ...] = (
    RunInfo(105, "Jason", 3.2, "Line tracking with disturbance", "Horse treadmill",
            "24-Feb-2011 18:28:23", 60.0, "00105.mat",
            "5c8ec39659e72fe96297a16a00289db08b40d2fe4be3f1a45c759764815c205f"),
    RunInfo(280, "Luke", 2.1, "Balance with disturbance", "Horse treadmill",
            "30-Aug-2011 15:38:43", 90.0, "00280.mat", None),
    RunInfo(282, "Luke", 4.3, "Balance with disturbance", "Horse treadmill",
            "30-Aug-2011 16:07:59", 90.0, "00282.mat", None),
    RunInfo(285, "Luke", 7.4, "Balance with disturbance", "Horse treadmill",
            "30-Aug-2011 16:20:52", 90.0, "00285.mat", None),
)

FIGSHARE_DOI = "10.6084/m9.figshare.659465"
FIGSHARE_LANDING = f"https://doi.org/{FIGSHARE_DOI}"
#: Archive URL printed in the README of the companion code (moorepants/RiderID, 2013).
#: It could not be tested from the development machine (no internet); override it with
#: the environment variable ``BIKEID_DATA_URL`` or ``fetch --url``.
ARCHIVE_URL = "http://files.figshare.com/1017793/rider_id_measurements.tar.gz"

#: Variables every export must hold, with the name used on :class:`Run`.
REQUIRED_SIGNALS = {
    "RollAngle": "roll_angle",
    "SteerAngle": "steer_angle",
    "PullForce": "pull_force",
    "ForwardSpeed": "forward_speed",
}
#: Variables that are loaded when present; isolated NaNs are interpolated.
OPTIONAL_SIGNALS = {
    "SteerTorque": "steer_torque",
    "RollRate": "roll_rate",
    "SteerRate": "steer_rate",
}
#: Benchmark (Meijaard 2007) parameters stored in each export.
PARAMETER_NAMES = (
    "w", "c", "lam", "g", "rR", "rF", "mR", "mB", "mH", "mF", "xB", "zB", "xH", "zH",
    "IRxx", "IRyy", "IBxx", "IByy", "IBzz", "IBxz", "IFxx", "IFyy", "IHxx", "IHyy",
    "IHzz", "IHxz",
)
_METADATA = ("RunID", "Rider", "Bicycle", "Maneuver", "Environment", "DateTime",
             "NISampleRate")
_MAX_NAN_FRACTION = 0.01


@dataclass(frozen=True)
class Run:
    """One measured run (a BicycleDataProcessor export), validated.

    Attributes
    ----------
    run_id : int
        UC Davis run number.
    rider, bicycle, maneuver, environment : str
        Metadata stored in the file.
    datetime : datetime.datetime
        Start of the run.
    fs : float
        Sample rate (Hz), ``NISampleRate``.
    t : ndarray, shape (n,)
        Time from the first sample (s).
    roll_angle, steer_angle : ndarray, shape (n,)
        Roll angle phi and steer angle delta (rad).
    pull_force : ndarray, shape (n,)
        Lateral pull force, the input w (N).
    steer_torque : ndarray, shape (n,) or None
        Measured steer torque (N m); the thesis notes it "still contains some errors".
    roll_rate, steer_rate : ndarray, shape (n,) or None
        Roll and steer rates (rad/s).
    forward_speed : ndarray, shape (n,)
        Forward speed (m/s).
    mean_speed : float
        Mean of ``forward_speed`` (m/s).
    parameters : dict[str, float]
        Benchmark bicycle+rider parameters (Meijaard names, SI units) stored in the file.
    path : pathlib.Path
        File the run was read from.
    repaired : dict[str, ndarray]
        Sample indices of non-finite values that were interpolated, per variable.
    """

    run_id: int
    rider: str
    bicycle: str
    maneuver: str
    environment: str
    datetime: datetime
    fs: float
    t: np.ndarray
    roll_angle: np.ndarray
    steer_angle: np.ndarray
    pull_force: np.ndarray
    steer_torque: np.ndarray | None
    roll_rate: np.ndarray | None
    steer_rate: np.ndarray | None
    forward_speed: np.ndarray
    mean_speed: float
    parameters: dict
    path: Path
    repaired: dict = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        """Number of samples n."""
        return int(self.t.size)

    @property
    def duration(self) -> float:
        """Record length n / fs (s)."""
        return self.n_samples / self.fs


@dataclass(frozen=True)
class Preprocessed:
    """A run after the RiderID pre-processing (:func:`preprocess`).

    Attributes
    ----------
    run_id : int
        UC Davis run number.
    fs : float
        Sample rate (Hz).
    t : ndarray, shape (n,)
        Time from the first kept sample (s).
    w : ndarray, shape (n,)
        Pull force with its linear drift removed (N).
    roll, steer : ndarray, shape (n,)
        Roll and steer angle with their means removed (rad).
    i_start, i_stop : int
        Kept samples of the raw record, ``raw[i_start:i_stop]`` (0-based, stop exclusive).
    roll_mean, steer_mean : float
        Removed output means (rad).
    drift : tuple of float
        Removed force line ``w1 + (w2 - w1) * (k - 1) / (n - 1)``, k = 1..n, as
        ``(w1, w2)`` (N): the means of the first and of the last force samples.
    mean_speed : float
        Mean forward speed over the kept samples (m/s).
    pulse_threshold : float
        ``|w|`` threshold used to find the pulses (N).
    """

    run_id: int
    fs: float
    t: np.ndarray
    w: np.ndarray
    roll: np.ndarray
    steer: np.ndarray
    i_start: int
    i_stop: int
    roll_mean: float
    steer_mean: float
    drift: tuple
    mean_speed: float
    pulse_threshold: float

    @property
    def n_samples(self) -> int:
        """Number of kept samples n."""
        return int(self.t.size)

    @property
    def y(self) -> np.ndarray:
        """Outputs ``[roll, steer]`` as an array of shape (n, 2) (rad)."""
        return np.column_stack([self.roll, self.steer])


def registry_entry(run_id: int) -> RunInfo:
    """Return the :data:`REGISTRY` row of ``run_id``.

    Parameters
    ----------
    run_id : int
        UC Davis run number.

    Returns
    -------
    RunInfo

    Raises
    ------
    ValueError
        If the run is not in the registry.

    >>> registry_entry(105).rider
    'Jason'
    """
    for info in REGISTRY:
        if info.run_id == int(run_id):
            return info
    known = ", ".join(str(i.run_id) for i in REGISTRY)
    raise ValueError(f"run {run_id} is not in the registry (known runs: {known}); "
                     "add it to bikeid_core.data.runs.REGISTRY and data/registry.csv")


def run_path(run_id: int, data_dir: str | Path | None = None) -> Path:
    """Path where run ``run_id`` is looked up (it need not exist).

    Parameters
    ----------
    run_id : int
        UC Davis run number.
    data_dir : str or Path, optional
        Folder; default :func:`bikeid_core.config.data_dir`.

    Returns
    -------
    pathlib.Path

    >>> run_path(105, "/tmp").name
    '00105.mat'
    """
    folder = Path(data_dir) if data_dir is not None else config.data_dir()
    return folder / registry_entry(run_id).filename


def available_runs(data_dir: str | Path | None = None) -> list[int]:
    """Run ids of the registry whose file is present in ``data_dir``.

    Only existence is checked here; :func:`load_run` validates the contents.

    Parameters
    ----------
    data_dir : str or Path, optional
        Folder; default :func:`bikeid_core.config.data_dir`.

    Returns
    -------
    list of int

    >>> available_runs("/nonexistent-folder")
    []
    """
    return [i.run_id for i in REGISTRY if run_path(i.run_id, data_dir).is_file()]


def sha256(path: str | Path) -> str:
    """Hex SHA-256 digest of a file.

    Parameters
    ----------
    path : str or Path
        File to hash.

    Returns
    -------
    str
        64 hexadecimal characters.

    >>> import tempfile, os
    >>> with tempfile.NamedTemporaryFile(delete=False) as f:
    ...     _ = f.write(b"abc")
    >>> sha256(f.name)[:12]
    'ba7816bf8f01'
    >>> os.unlink(f.name)
    """
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def load_file(path: str | Path, expected_sha256: str | None = None,
              run_id: int | None = None) -> Run:
    """Read and validate one BicycleDataProcessor ``.mat`` export.

    Parameters
    ----------
    path : str or Path
        The ``.mat`` file.
    expected_sha256 : str, optional
        Checksum to verify before reading; ``None`` skips the check.
    run_id : int, optional
        Expected ``RunID`` stored in the file; ``None`` accepts any.

    Returns
    -------
    Run

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        On a checksum mismatch, an unreadable (truncated/corrupt) file, a missing
        required variable or parameter, a non-finite value in a required signal, too
        many non-finite values in an optional one, signals of unequal length, or a
        ``RunID`` different from ``run_id``.

    Examples
    --------
    >>> import tempfile, os, scipy.io
    >>> d = tempfile.mkdtemp(); p = os.path.join(d, "00001.mat")
    >>> n = 400; sig = {k: np.zeros(n) for k in REQUIRED_SIGNALS}
    >>> meta = dict(RunID=1, Rider="Test", Bicycle="Rigid", Maneuver="None",
    ...             Environment="Lab", DateTime="24-Feb-2011 18:28:23", NISampleRate=200)
    >>> par = {k: 1.0 for k in PARAMETER_NAMES}
    >>> scipy.io.savemat(p, {**sig, **meta, **par})
    >>> run = load_file(p)
    >>> run.fs, run.n_samples
    (200.0, 400)
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(_missing_message(path))
    if expected_sha256 is not None:
        actual = sha256(path)
        if actual != expected_sha256.lower():
            raise ValueError(
                f"checksum mismatch for {path}: sha256 is {actual}, the registry expects "
                f"{expected_sha256}. The file is corrupt, truncated or a different "
                "version: delete it and run `python -m bikeid_core.data.runs fetch` "
                "(make data), or load it with verify=False if you trust it.")
    raw = _read_mat(path)
    missing = [k for k in (*_METADATA, *REQUIRED_SIGNALS) if k not in raw]
    missing_par = [k for k in PARAMETER_NAMES if k not in raw]
    if missing or missing_par:
        raise ValueError(
            f"{path} lacks required variable(s) {missing + missing_par}: it is not a "
            "complete BicycleDataProcessor export of a run (see data/README.md).")

    stored_id = int(np.asarray(raw["RunID"]).item())
    if run_id is not None and stored_id != int(run_id):
        raise ValueError(f"{path} holds RunID {stored_id}, expected {run_id}")
    fs = float(np.asarray(raw["NISampleRate"]).item())
    if not np.isfinite(fs) or fs <= 0:
        raise ValueError(f"{path}: NISampleRate must be a positive number, got {fs}")

    signals: dict[str, np.ndarray | None] = {}
    n = None
    for var, name in REQUIRED_SIGNALS.items():
        x = _signal(raw, var, path)
        n = x.size if n is None else n
        if x.size != n:
            raise ValueError(f"{path}: {var} has {x.size} samples, RollAngle has {n}")
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise ValueError(
                f"{path}: required signal {var} has {bad.size} non-finite sample(s) "
                f"(first at index {bad[:5].tolist()}); the analysis cannot use this "
                "run as is.")
        signals[name] = x
    if n < 2:
        raise ValueError(f"{path}: signals have {n} sample(s); a run needs at least 2")
    repaired = {}
    for var, name in OPTIONAL_SIGNALS.items():
        if var not in raw:
            signals[name] = None
            continue
        x = _signal(raw, var, path)
        if x.size != n:
            raise ValueError(f"{path}: {var} has {x.size} samples, RollAngle has {n}")
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size > _MAX_NAN_FRACTION * n:
            raise ValueError(
                f"{path}: {var} has {bad.size} non-finite samples (more than "
                f"{_MAX_NAN_FRACTION:.0%}); refusing to interpolate.")
        if bad.size:
            x = _interpolate_gaps(x)
            repaired[var] = bad
        signals[name] = x

    parameters = {k: float(np.asarray(raw[k]).item()) for k in PARAMETER_NAMES}
    return Run(
        run_id=stored_id,
        rider=_text(raw["Rider"]),
        bicycle=_text(raw["Bicycle"]),
        maneuver=_text(raw["Maneuver"]),
        environment=_text(raw["Environment"]),
        datetime=_parse_datetime(_text(raw["DateTime"]), path),
        fs=fs,
        t=np.arange(n) / fs,
        mean_speed=float(np.mean(signals["forward_speed"])),
        parameters=parameters,
        path=path,
        repaired=repaired,
        **signals,
    )


def load_run(run_id: int, data_dir: str | Path | None = None, verify: bool = True) -> Run:
    """Load run ``run_id`` of the registry from ``data_dir``.

    Parameters
    ----------
    run_id : int
        UC Davis run number (e.g. 105).
    data_dir : str or Path, optional
        Folder holding the ``.mat`` files; default :func:`bikeid_core.config.data_dir`
        (environment variable ``BIKEID_DATA_DIR``).
    verify : bool, default True
        Verify the registry checksum when one is known.

    Returns
    -------
    Run

    Raises
    ------
    FileNotFoundError
        If the file is not there (the message says where it was looked for and how to
        get it).
    ValueError
        See :func:`load_file`.

    Examples
    --------
    >>> run = load_run(105)                      # doctest: +SKIP
    >>> run.rider, run.fs, round(run.mean_speed, 2)  # doctest: +SKIP
    ('Jason', 200.0, 3.17)
    """
    info = registry_entry(run_id)
    path = run_path(run_id, data_dir)
    if not path.is_file():
        raise FileNotFoundError(_missing_message(path, info))
    return load_file(path, expected_sha256=info.sha256 if verify else None,
                     run_id=info.run_id)


def load_runs(run_ids=None, data_dir: str | Path | None = None,
              required: tuple = (105,)) -> tuple[dict, list]:
    """Load the runs that are present; list the ones that are not.

    Parameters
    ----------
    run_ids : iterable of int, optional
        Runs to try; default all of :data:`REGISTRY`.
    data_dir : str or Path, optional
        Folder; default :func:`bikeid_core.config.data_dir`.
    required : tuple of int, default (105,)
        Runs whose absence is an error when :func:`bikeid_core.config.require_data`
        is true (``BIKEID_REQUIRE_DATA=1``).

    Returns
    -------
    runs : dict[int, Run]
        The runs found, by run id.
    missing : list of int
        The runs not found.

    Raises
    ------
    FileNotFoundError
        If a ``required`` run is missing and ``BIKEID_REQUIRE_DATA`` is set.
    ValueError
        If a present file is invalid (see :func:`load_file`).

    >>> runs, missing = load_runs([280], data_dir="/nonexistent-folder", required=())
    >>> runs, missing
    ({}, [280])
    """
    ids = [i.run_id for i in REGISTRY] if run_ids is None else [int(r) for r in run_ids]
    runs, missing = {}, []
    for rid in ids:
        try:
            runs[rid] = load_run(rid, data_dir)
        except FileNotFoundError:
            if config.require_data() and rid in required:
                raise
            missing.append(rid)
    return runs, missing


def preprocess(run: Run, threshold: float = 50.0, margin: int = 100,
               n_drift: int = 1024) -> Preprocessed:
    """Pre-process a run as the companion code did (RiderID ``prefilter.m``).

    1. Pulses are the samples with ``|w| > threshold``. If the first pulse lies within
       ``n_drift`` samples of the record start, the record starts ``margin`` samples
       after it; if the last pulse lies within ``n_drift`` samples of the record end,
       the record stops ``margin`` samples before it (in run 105 this drops the last,
       incomplete pulse response).
    2. The means of roll and steer angle over the kept samples are removed.
    3. A linear drift is removed from w: the line through the mean of the first
       ``n_drift`` samples (at the first sample) and the mean of the last
       ``n_drift + 1`` samples (at the last sample). The ``+ 1`` reproduces MATLAB's
       ``w(end-m:end)``; the mean of w itself is not removed.

    The thesis text (section 4-2-1) mentions none of these steps.

    Parameters
    ----------
    run : Run
        A loaded run.
    threshold : float, default 50.0
        Pulse detection threshold on ``|w|`` (N).
    margin : int, default 100
        Samples kept clear of the first/last pulse.
    n_drift : int, default 1024
        Window for the drift line and for the edge test (samples).

    Returns
    -------
    Preprocessed

    Raises
    ------
    ValueError
        If no sample exceeds the threshold, or fewer than ``2 * n_drift + 2`` samples
        remain.

    References
    ----------
    RiderID (Moore & de Lange 2011), ``functions/prefilter.m``; thesis section 4-2-1.

    Examples
    --------
    >>> n = 6000; w = np.zeros(n); w[3000:3030] = -200.0; w += 0.001 * np.arange(n)
    >>> pre = preprocess(_synthetic_run(w, fs=200.0))
    >>> pre.n_samples, round(float(pre.w[0]), 4)  # the line starts at a window mean
    (6000, -0.5115)
    """
    w = np.asarray(run.pull_force, dtype=float)
    n = w.size
    pulses = np.flatnonzero(np.abs(w) > threshold)
    if pulses.size == 0:
        raise ValueError(f"run {run.run_id}: no sample with |w| > {threshold} N; "
                         "is this a perturbation run?")
    first, last = int(pulses[0]), int(pulses[-1])
    # MATLAB (1-based): if min(ii) - m <= 1 -> i1 = min(ii) + 100, else i1 = 1
    i_start = first + margin if first + 1 - n_drift <= 1 else 0
    # if max(ii) + m >= N -> i2 = max(ii) - 100 (inclusive), else i2 = N
    i_stop = (last - margin + 1) if last + 1 + n_drift >= n else n
    n_kept = i_stop - i_start
    if n_kept < 2 * n_drift + 2:
        raise ValueError(f"run {run.run_id}: only {n_kept} samples remain after "
                         f"truncation; need at least {2 * n_drift + 2}")
    sl = slice(i_start, i_stop)
    roll = np.asarray(run.roll_angle[sl], dtype=float)
    steer = np.asarray(run.steer_angle[sl], dtype=float)
    roll_mean, steer_mean = float(roll.mean()), float(steer.mean())
    wk = w[sl]
    w1 = float(wk[:n_drift].mean())
    w2 = float(wk[-(n_drift + 1):].mean())
    line = w1 + (w2 - w1) * np.arange(n_kept) / (n_kept - 1)
    return Preprocessed(
        run_id=run.run_id,
        fs=run.fs,
        t=np.arange(n_kept) / run.fs,
        w=wk - line,
        roll=roll - roll_mean,
        steer=steer - steer_mean,
        i_start=i_start,
        i_stop=i_stop,
        roll_mean=roll_mean,
        steer_mean=steer_mean,
        drift=(w1, w2),
        mean_speed=float(np.mean(run.forward_speed[sl])),
        pulse_threshold=float(threshold),
    )


def fetch(data_dir: str | Path | None = None, url: str | None = None,
          known_hash: str | None = None) -> list[Path]:
    """Download the published measurement archive and place the registry runs.

    Uses :func:`pooch.retrieve` (cached in ``<data_dir>/download``), extracts the
    archive, copies every registry file found in it to ``data_dir`` and verifies the
    checksums that are known. Never called by the book build or the tests.

    Parameters
    ----------
    data_dir : str or Path, optional
        Destination; default :func:`bikeid_core.config.data_dir`.
    url : str, optional
        Archive URL; default environment variable ``BIKEID_DATA_URL``, else
        :data:`ARCHIVE_URL` (from the RiderID README; untested here).
    known_hash : str, optional
        ``"sha256:<hex>"`` of the archive, if known (default: environment variable
        ``BIKEID_DATA_SHA256``; unknown otherwise, so the archive itself is not
        verified, only the run files with a registry checksum).

    Returns
    -------
    list of pathlib.Path
        The run files placed in ``data_dir``.

    Raises
    ------
    RuntimeError
        If the download fails (the message says how to place the files by hand).
    ValueError
        If a placed file fails its registry checksum.

    Examples
    --------
    >>> fetch("data/cache")  # doctest: +SKIP
    [PosixPath('data/cache/00105.mat'), ...]
    """
    import os

    import pooch

    dest = Path(data_dir) if data_dir is not None else config.data_dir()
    dest.mkdir(parents=True, exist_ok=True)
    url = url or os.environ.get("BIKEID_DATA_URL") or ARCHIVE_URL
    known_hash = known_hash or os.environ.get("BIKEID_DATA_SHA256") or None
    try:
        members = pooch.retrieve(url, known_hash=known_hash, path=dest / "download",
                                 processor=pooch.Untar(), progressbar=False)
    except Exception as exc:  # network, HTTP or archive errors: say what to do
        raise RuntimeError(
            f"could not download {url}: {exc}\nDownload the measurement files by hand "
            f"from {FIGSHARE_LANDING} and put "
            f"{', '.join(i.filename for i in REGISTRY)} in {dest} (or point "
            "BIKEID_DATA_DIR at the folder holding them); see data/README.md.") from exc
    by_name = {Path(m).name: Path(m) for m in members}
    placed = []
    for info in REGISTRY:
        src = by_name.get(info.filename)
        if src is None:
            continue
        target = dest / info.filename
        shutil.copyfile(src, target)
        if info.sha256 is not None and sha256(target) != info.sha256:
            raise ValueError(f"{target} from {url} fails its registry checksum "
                             f"(expected {info.sha256})")
        placed.append(target)
    return placed


def main(argv=None) -> int:
    """Command line: ``python -m bikeid_core.data.runs {fetch,status}``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status.

    Examples
    --------
    >>> main(["status", "--dest", "/nonexistent-folder"])  # doctest: +ELLIPSIS
    data folder: /nonexistent-folder
        105  00105.mat  missing
    ...
    0
    """
    parser = argparse.ArgumentParser(prog="python -m bikeid_core.data.runs",
                                     description="Measured runs of the bikeid book.")
    sub = parser.add_subparsers(dest="command", required=True)
    p_fetch = sub.add_parser("fetch", help="download the published runs (pooch)")
    p_fetch.add_argument("--url", default=None, help="archive URL (BIKEID_DATA_URL)")
    p_fetch.add_argument("--dest", default=None, help="folder (BIKEID_DATA_DIR)")
    p_fetch.add_argument("--sha256", default=None, help="'sha256:<hex>' of the archive")
    p_status = sub.add_parser("status", help="list the registry runs found in the data folder")
    p_status.add_argument("--dest", default=None, help="folder (BIKEID_DATA_DIR)")
    args = parser.parse_args(argv)
    if args.command == "fetch":
        try:
            placed = fetch(args.dest, url=args.url, known_hash=args.sha256)
        except (RuntimeError, ValueError) as exc:
            print(exc, file=sys.stderr)
            return 1
        print(f"placed {len(placed)} run file(s): " + ", ".join(p.name for p in placed))
        missing = [i.filename for i in REGISTRY
                   if i.filename not in {p.name for p in placed}]
        if missing:
            print("not in the archive: " + ", ".join(missing), file=sys.stderr)
        return 0
    folder = Path(args.dest) if args.dest else config.data_dir()
    found = set(available_runs(folder))
    print(f"data folder: {folder}")
    for info in REGISTRY:
        print(f"  {info.run_id:5d}  {info.filename}  "
              f"{'found' if info.run_id in found else 'missing'}")
    return 0


def missing_runs_html(found, missing, consequence: str, data_dir: str | Path | None = None) -> str:
    """HTML admonition for the runs that are not available, and how to add them.

    Notebooks show it (``IPython.display.HTML``) in place of the sections that need
    measured data.

    Parameters
    ----------
    found : iterable of int
        Run ids that were found.
    missing : iterable of int
        Run ids that were not found.
    consequence : str
        One sentence saying what the page does without them.
    data_dir : str or Path, optional
        Folder searched; default :func:`bikeid_core.config.data_dir`.

    Returns
    -------
    str
        A ``<div class="admonition warning">`` block.

    Examples
    --------
    >>> html = missing_runs_html([], [105], "Skipped.", data_dir="/nowhere")
    >>> "Not found: 105" in html and "BIKEID_DATA_DIR" in html
    True
    """
    data_dir = config.data_dir() if data_dir is None else data_dir
    found_txt = ", ".join(str(r) for r in found) or "none"
    return ('<div class="admonition warning"><p class="admonition-title">Measured runs missing</p>'
            f"<p>Runs found in <code>{data_dir}</code>: {found_txt}. Not found: "
            f"{', '.join(str(r) for r in missing)}. {consequence} To add the runs, run "
            "<code>make data</code> (<code>python -m bikeid_core.data.runs fetch</code>) or download them "
            f"from <a href='{FIGSHARE_LANDING}'>figshare</a> and point <code>BIKEID_DATA_DIR</code> at "
            "their folder (see <code>data/README.md</code>).</p></div>")


def runs_table(runs: dict):
    """Thesis Table 3-2 next to the metadata of the run files found.

    Parameters
    ----------
    runs : dict of int to Run
        Loaded runs (:func:`load_runs`); runs of :data:`REGISTRY` not in it get empty cells.

    Returns
    -------
    pandas.DataFrame
        Index ``run``; thesis columns (rider, task, speed m/s, duration s, date/time) and,
        from the file, mean speed (m/s, 3 decimals), duration (s, 2 decimals), date/time,
        maneuver, environment and ``found``.

    References
    ----------
    de Lange (2011), Table 3-2.

    Examples
    --------
    >>> t = runs_table({})
    >>> t.index.tolist(), bool(t["found"].any())
    ([105, 280, 282, 285], False)
    """
    import pandas as pd

    rows = []
    for info in REGISTRY:
        run = runs.get(info.run_id)
        rows.append({
            "run": info.run_id, "rider": info.rider, "task (Table 3-2)": info.task,
            "v thesis (m/s)": info.speed,
            "mean v (m/s)": round(run.mean_speed, 3) if run else None,
            "T thesis (s)": info.duration,
            "T (s)": round(run.duration, 2) if run else None,
            "date/time (file)": run.datetime.strftime("%d-%b-%Y %H:%M:%S") if run else None,
            "date/time (thesis)": info.datetime,
            "maneuver (file)": run.maneuver if run else None,
            "environment (file)": run.environment if run else None,
            "found": run is not None,
        })
    return pd.DataFrame(rows).set_index("run")


def run_metadata(run: Run) -> dict:
    """Size, rate, speed and metadata of a run, JSON-ready.

    Parameters
    ----------
    run : Run

    Returns
    -------
    dict
        ``n_samples``, ``fs`` (Hz), ``duration`` (s), ``mean_speed`` (m/s), ``rider``,
        ``maneuver``, ``environment``, ``datetime`` (ISO 8601) and ``nan_repaired``
        (number of interpolated NaN samples per signal).

    Examples
    --------
    >>> run_metadata(_synthetic_run(np.zeros(400)))["n_samples"]
    400
    """
    return {"n_samples": run.n_samples, "fs": run.fs, "duration": run.duration,
            "mean_speed": run.mean_speed, "rider": run.rider, "maneuver": run.maneuver,
            "environment": run.environment, "datetime": run.datetime.isoformat(),
            "nan_repaired": {k: int(v.size) for k, v in run.repaired.items()}}


def preprocessing_table(pre: dict, runs: dict):
    """What the pre-processing kept and removed, per run.

    Parameters
    ----------
    pre : dict of int to Preprocessed
        Pre-processed runs (:func:`preprocess`).
    runs : dict of int to Run
        The raw runs (for the raw length).

    Returns
    -------
    pandas.DataFrame
        Index ``run``; columns ``v (m/s)``, ``raw samples``, ``kept from``, ``kept to``,
        ``n after pre-processing``, removed means (rad) and force drift line ends (N);
        an empty frame if ``pre`` is empty.

    Examples
    --------
    >>> preprocessing_table({}, {}).empty
    True
    """
    import pandas as pd

    rows = [{"run": rid, "v (m/s)": p.mean_speed, "raw samples": runs[rid].n_samples,
             "kept from": p.i_start, "kept to": p.i_stop, "n after pre-processing": p.n_samples,
             "roll mean (rad)": p.roll_mean, "steer mean (rad)": p.steer_mean,
             "w drift start (N)": p.drift[0], "w drift end (N)": p.drift[1]} for rid, p in pre.items()]
    return pd.DataFrame(rows).set_index("run") if rows else pd.DataFrame()


# --------------------------------------------------------------------------- private


def _missing_message(path: Path, info: RunInfo | None = None) -> str:
    what = f"run {info.run_id} ({info.filename})" if info else str(path.name)
    return (f"{what} not found: looked for {path}. Set BIKEID_DATA_DIR to the folder "
            f"that holds the BicycleDataProcessor .mat exports, or run `make data` "
            f"(python -m bikeid_core.data.runs fetch) to download them from figshare "
            f"({FIGSHARE_LANDING}, CC-BY 3.0); see data/README.md.")


def _read_mat(path: Path) -> dict:
    import scipy.io

    try:
        raw = scipy.io.loadmat(path, squeeze_me=True, chars_as_strings=True)
    except Exception as exc:  # scipy raises ValueError, TypeError, OSError, MatReadError
        raise ValueError(
            f"{path} is not a readable MATLAB file (truncated or corrupt?): "
            f"{type(exc).__name__}: {exc}. Delete it and download it again "
            "(python -m bikeid_core.data.runs fetch).") from exc
    return {k: v for k, v in raw.items() if not k.startswith("__")}


def _signal(raw: dict, var: str, path: Path) -> np.ndarray:
    try:
        x = np.asarray(raw[var], dtype=float).ravel()
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: {var} is not numeric ({exc})") from exc
    return x


def _text(value) -> str:
    a = np.asarray(value)
    if a.size == 0:
        return ""
    return str(a.item() if a.size == 1 else " ".join(map(str, a.ravel()))).strip()


def _parse_datetime(text: str, path: Path) -> datetime:
    for fmt in ("%d-%b-%Y %H:%M:%S", "%Y-%m-%d %H:%M:%S", "%Y-%m-%dT%H:%M:%S"):
        try:
            return datetime.strptime(text, fmt)
        except ValueError:
            continue
    raise ValueError(f"{path}: DateTime {text!r} is not of the form 24-Feb-2011 18:28:23")


def _interpolate_gaps(x: np.ndarray) -> np.ndarray:
    good = np.isfinite(x)
    if not good.any():
        raise ValueError("signal has no finite sample")
    k = np.arange(x.size)
    return np.interp(k, k[good], x[good])


def _synthetic_run(w, fs=200.0, roll=None, steer=None, run_id=0, parameters=None) -> Run:
    """A :class:`Run` built from arrays (tests and doctests)."""
    w = np.asarray(w, dtype=float)
    n = w.size
    zeros = np.zeros(n)
    return Run(run_id=run_id, rider="synthetic", bicycle="synthetic", maneuver="synthetic",
               environment="simulation", datetime=datetime(2011, 1, 1), fs=float(fs),
               t=np.arange(n) / fs,
               roll_angle=zeros if roll is None else np.asarray(roll, float),
               steer_angle=zeros if steer is None else np.asarray(steer, float),
               pull_force=w, steer_torque=None, roll_rate=None, steer_rate=None,
               forward_speed=zeros, mean_speed=0.0, parameters=dict(parameters or {}),
               path=Path("<synthetic>"))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
