"""Loading and validation of BicycleDataProcessor exports (one measured run per ``.mat`` file).

:func:`load_run` reads a run of the registry (:mod:`bikeid_core.data.registry`) into a
:class:`Run`; :func:`load_file` does the same for any path; :func:`load_runs` loads the runs
that are present and lists the others.

Nothing that could make a result silently wrong gets through. Every problem is a
:class:`RunFileError` (a :class:`ValueError`) whose message names the file, the variable, the
value found and what to do, and whose :attr:`RunFileError.variable` names the culprit:

* a path that is not a regular file (a folder, a FIFO, a device: refused before it is opened,
  a FIFO would block) or a dangling symbolic link;
* a checksum mismatch, an unreadable (truncated, corrupt) file, a file that is not a run (a
  required variable missing);
* a MATLAB v7.3 file (HDF5), which scipy cannot read: the message says to save it as v7 or to
  write a table with a description (:mod:`bikeid_core.data.table`), and that the file is truncated
  when it is shorter than its HDF5 superblock declares;
* a :data:`SYNTHETIC_VARIABLE` (``BikeidSynthetic``) that is not a JSON object with a
  ``true_gains`` object of gain names and numbers (caught when the file is loaded, not after the
  identification);
* ``RunID`` or ``NISampleRate`` that is not a single integer / number (text, a vector,
  ``105.9``), a ``RunID`` other than the one asked for;
* a sample rate other than :data:`SAMPLE_RATE` (200 Hz): the loader **refuses** such a file
  rather than resampling it, because the pre-processing windows and the FIR lags are counted
  in samples of the 200 Hz exports; resample the signals yourself (e.g.
  ``scipy.signal.resample_poly``) and store ``NISampleRate = 200``, or export the run as a
  table with a description, which :mod:`bikeid_core.data.table` resamples from any rate of
  50-2000 Hz;
* a sample rate that contradicts the file's own ``NINumSamples`` and ``Duration``, or signals
  much shorter than ``Duration`` (a truncated export);
* a signal that is 2-D, complex, text, of another length than the others, or has a NaN/inf
  (required signals) or more than 1 % of them (the optional rate signals; isolated NaNs there
  are interpolated and recorded in :attr:`Run.repaired`, run 105 has 17 in ``SteerRate``);
* roll or steer angles beyond 90 degrees (degrees stored as radians, or scrambled columns);
* a mean forward speed below :data:`MIN_SPEED` (0.5 m/s: not a riding run) or above
  :data:`MAX_SPEED` (20 m/s: not in m/s);
* a bicycle parameter that is text, a vector, non-finite or non-physical
  (:func:`bikeid_core.models.whipple.validate_parameters`).

Examples
--------
>>> import tempfile, os, scipy.io
>>> from bikeid_core.models.whipple import benchmark_parameters
>>> p = os.path.join(tempfile.mkdtemp(), "00001.mat")
>>> n = 400; sig = {k: np.zeros(n) for k in REQUIRED_SIGNALS}; sig["ForwardSpeed"] += 3.0
>>> meta = dict(RunID=1, Rider="Test", Bicycle="Rigid", Maneuver="None",
...             Environment="Lab", DateTime="24-Feb-2011 18:28:23", NISampleRate=200)
>>> scipy.io.savemat(p, {**sig, **meta, **benchmark_parameters()})
>>> run = load_file(p)
>>> run.fs, run.n_samples, run.mean_speed
(200.0, 400, 3.0)
>>> scipy.io.savemat(p, {**sig, **meta, **benchmark_parameters(), "NISampleRate": "200"})
>>> load_file(p)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
bikeid_core.data.loader.RunFileError: ...00001.mat: NISampleRate must be a number, got str '200' ...
"""
from __future__ import annotations

import math
import os
import stat
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np

from bikeid_core import config, validate
from bikeid_core.data import registry
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.models.whipple import PARAMETER_NAMES, validate_parameters

__all__ = [
    "SAMPLE_RATE",
    "MIN_SPEED",
    "MAX_SPEED",
    "REQUIRED_SIGNALS",
    "OPTIONAL_SIGNALS",
    "SYNTHETIC_VARIABLE",
    "RunFileError",
    "Run",
    "check_regular_file",
    "load_file",
    "load_run",
    "load_runs",
]

#: The sample rate (Hz) of the UC Davis exports; the only one the analysis accepts.
SAMPLE_RATE = 200.0
#: Lowest mean forward speed (m/s) of a run the linear bicycle model is used for.
MIN_SPEED = 0.5
#: Highest plausible mean forward speed (m/s) of a treadmill bicycle run (units check).
MAX_SPEED = 20.0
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
_TEXT_METADATA = ("Rider", "Bicycle", "Maneuver", "Environment", "DateTime")
_METADATA = ("RunID", *_TEXT_METADATA, "NISampleRate")
_MAX_NAN_FRACTION = 0.01
_MAX_ANGLE = math.pi / 2  # rad: beyond this a bicycle is not riding upright
_REDO = "re-export the run with BicycleDataProcessor or correct the variable (see data/README.md)"
_SYNTH_REDO = ("write the run again with `bikeid simulate` (ident.synthetic.write_run), or delete "
               "the variable to treat the file as a measured run")
#: Variable of a synthetic run's ``.mat`` file holding its true gains and settings (a JSON text;
#: the same name as ``ident.synthetic.METADATA_VARIABLE``, checked here when a file is loaded).
SYNTHETIC_VARIABLE = "BikeidSynthetic"


class RunFileError(ValueError):
    """A run file that cannot be used as it is.

    Parameters
    ----------
    path : Path
        The file.
    variable : str or None
        The variable at fault (``None``: the file as a whole).
    message : str
        What is wrong and what to do.

    Attributes
    ----------
    path : Path
    variable : str or None
    message : str

    Examples
    --------
    >>> import pickle
    >>> e = pickle.loads(pickle.dumps(RunFileError("a.mat", "RunID", "RunID must be an integer")))
    >>> e.variable, str(e)
    ('RunID', 'a.mat: RunID must be an integer')
    """

    def __init__(self, path, variable, message):
        self.path = Path(path)
        self.variable = variable
        self.message = message
        super().__init__(f"{path}: {message}")

    def __reduce__(self):  # picklable, e.g. back from a worker process of a batch run
        return (type(self), (self.path, self.variable, self.message))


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
    H_fw : ndarray, shape (2,), or None
        Map from the pull force to the generalised forces ``[T_phi, T_delta]`` (m, eq 2-24) of
        this bicycle, from the force point of a table's description
        (:mod:`bikeid_core.data.table`); ``None`` for a ``.mat`` export, whose fit uses the
        thesis's eq 3-1.
    force_point : tuple of float or None
        ``(x, z)`` (m, benchmark frame) where the pull force acts, when the description gives it.
    source_fs : float or None
        Sample rate of the file (Hz) when the signals were resampled to :data:`SAMPLE_RATE`;
        ``None`` when the file was at 200 Hz.
    description : pathlib.Path or None
        The TOML description of a table run.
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
    H_fw: np.ndarray | None = None
    force_point: tuple | None = None
    source_fs: float | None = None
    description: Path | None = None

    @property
    def n_samples(self) -> int:
        """Number of samples n."""
        return int(self.t.size)

    @property
    def duration(self) -> float:
        """Record length n / fs (s)."""
        return self.n_samples / self.fs

    @classmethod
    def from_arrays(cls, w, fs=SAMPLE_RATE, roll=None, steer=None, run_id=0, parameters=None,
                    forward_speed=None) -> "Run":
        """A :class:`Run` built from arrays (tests, doctests, known-truth examples).

        Parameters
        ----------
        w : array_like, shape (n,)
            Pull force (N).
        fs : float, default 200.0
            Sample rate (Hz).
        roll, steer : array_like, shape (n,), optional
            Roll and steer angle (rad); default zeros.
        run_id : int, default 0
        parameters : dict, optional
            Benchmark parameters (not checked).
        forward_speed : array_like, shape (n,), optional
            Forward speed (m/s); default zeros.

        Returns
        -------
        Run

        >>> Run.from_arrays(np.zeros(400)).duration
        2.0
        """
        w = validate.finite_array("w", w, ndim=1)
        n = w.size
        fs = validate.positive("fs", fs, unit="Hz")

        def sig(name, x):
            return np.zeros(n) if x is None else validate.finite_array(name, x, shape=(n,))

        v = sig("forward_speed", forward_speed)
        return cls(run_id=validate.integer("run_id", run_id), rider="synthetic",
                   bicycle="synthetic", maneuver="synthetic", environment="simulation",
                   datetime=datetime(2011, 1, 1), fs=fs, t=np.arange(n) / fs,
                   roll_angle=sig("roll", roll), steer_angle=sig("steer", steer), pull_force=w,
                   steer_torque=None, roll_rate=None, steer_rate=None, forward_speed=v,
                   mean_speed=float(v.mean()) if n else 0.0, parameters=dict(parameters or {}),
                   path=Path("<synthetic>"))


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
        If ``path`` does not exist (or is a dangling symbolic link).
    TypeError
        If ``path`` is not a str or Path.
    RunFileError
        For every problem listed in the module docstring (a :class:`ValueError`).

    Examples
    --------
    >>> load_file("/nonexistent/00105.mat")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    FileNotFoundError: 00105.mat not found: looked for /nonexistent/00105.mat. ...
    """
    if not isinstance(path, (str, Path)):
        raise TypeError(f"path must be a str or pathlib.Path, got {type(path).__name__} {path!r}")
    path = Path(path)
    check_regular_file(path, "a BicycleDataProcessor .mat export")
    if expected_sha256 is not None:
        actual = registry.sha256(path)
        if actual != expected_sha256.lower():
            raise RunFileError(
                path, None,
                f"checksum mismatch: sha256 is {actual}, the registry expects {expected_sha256}. "
                "The file is corrupt, truncated, edited or a different version: restore it "
                f"(run 105: {registry.RESTORE_SHIPPED}) or download it again with "
                "`python -m bikeid_core.data.fetch --force` (make data), or load it with "
                "verify=False if you trust it.")
    raw = _read_mat(path)
    missing = [k for k in (*_METADATA, *REQUIRED_SIGNALS, *PARAMETER_NAMES) if k not in raw]
    if missing:
        raise RunFileError(
            path, missing[0],
            f"is not a BicycleDataProcessor export of a run: it lacks the required variable(s) "
            f"{missing} (see data/README.md for what an export holds).")

    if SYNTHETIC_VARIABLE in raw:
        _check_synthetic(raw[SYNTHETIC_VARIABLE], path)
    stored_id = _integer(raw, "RunID", path)
    if run_id is not None and stored_id != validate.integer("run_id", run_id):
        raise RunFileError(path, "RunID", f"holds RunID {stored_id}, expected {run_id}: the "
                                          "file is misnamed or belongs to another run")
    fs = _number(raw, "NISampleRate", path)
    if fs != SAMPLE_RATE:
        raise RunFileError(
            path, "NISampleRate",
            f"NISampleRate is {fs:g} Hz; the analysis accepts {SAMPLE_RATE:g} Hz exports only "
            "and refuses (does not resample) others, because its pre-processing windows and "
            "FIR lags are counted in samples. Resample the signals to 200 Hz (e.g. "
            "scipy.signal.resample_poly) and store NISampleRate = 200, or write the run as a "
            "CSV/Parquet table with a TOML description (bikeid describe --template), which is "
            "resampled from any rate of 50-2000 Hz.")

    signals: dict[str, np.ndarray | None] = {}
    n = None
    for var, name in REQUIRED_SIGNALS.items():
        x = _signal(raw, var, path)
        n = x.size if n is None else n
        if x.size != n:
            raise RunFileError(path, var, f"{var} has {x.size} samples, RollAngle has {n}: "
                                          f"the signals must have equal length; {_REDO}")
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise RunFileError(
                path, var,
                f"required signal {var} has {bad.size} non-finite (NaN/inf) sample(s) (first "
                f"at index {bad[:5].tolist()}); the analysis cannot use this run as is: {_REDO}.")
        signals[name] = x
    if n < 2:
        raise RunFileError(path, "RollAngle", f"signals have {n} sample(s); a run needs at least 2")
    _check_record_length(raw, path, fs, n)
    for var in ("RollAngle", "SteerAngle"):
        peak = float(np.max(np.abs(signals[REQUIRED_SIGNALS[var]])))
        if peak > _MAX_ANGLE:
            raise RunFileError(
                path, var,
                f"{var} reaches {peak:.4g} rad (> pi/2): not an upright riding run, or the "
                f"angle is in degrees or the columns are mixed up; {_REDO}")
    mean_speed = float(np.mean(signals["forward_speed"]))
    if not mean_speed >= MIN_SPEED:
        raise RunFileError(
            path, "ForwardSpeed",
            f"mean ForwardSpeed is {mean_speed:.4g} m/s, below {MIN_SPEED} m/s: the linear "
            "bicycle model and the identification need a moving bicycle; this is not a "
            "riding run (or ForwardSpeed is not in m/s).")
    if mean_speed > MAX_SPEED:
        raise RunFileError(
            path, "ForwardSpeed",
            f"mean ForwardSpeed is {mean_speed:.4g} m/s, above {MAX_SPEED:g} m/s: not a bicycle "
            f"run, or ForwardSpeed is not in m/s (km/h? wheel rate?); {_REDO}")
    repaired = {}
    for var, name in OPTIONAL_SIGNALS.items():
        if var not in raw:
            signals[name] = None
            continue
        x = _signal(raw, var, path)
        if x.size != n:
            raise RunFileError(path, var, f"{var} has {x.size} samples, RollAngle has {n}: "
                                          f"the signals must have equal length; {_REDO}")
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size > _MAX_NAN_FRACTION * n:
            raise RunFileError(
                path, var,
                f"{var} has {bad.size} non-finite samples (more than {_MAX_NAN_FRACTION:.0%}); "
                f"refusing to interpolate: {_REDO}.")
        if bad.size:
            x = _interpolate_gaps(x)
            repaired[var] = bad
        signals[name] = x

    parameters = {k: _number(raw, k, path) for k in PARAMETER_NAMES}
    try:
        parameters = validate_parameters(parameters)
    except ValueError as exc:
        culprit = next((k for k in PARAMETER_NAMES if repr(k) in str(exc)), None)
        raise RunFileError(path, culprit or "parameters", f"{exc}; {_REDO}") from None
    text = {k: _text(raw, k, path) for k in _TEXT_METADATA}
    return Run(
        run_id=stored_id,
        rider=text["Rider"],
        bicycle=text["Bicycle"],
        maneuver=text["Maneuver"],
        environment=text["Environment"],
        datetime=_parse_datetime(text["DateTime"], path),
        fs=fs,
        t=np.arange(n) / fs,
        mean_speed=mean_speed,
        parameters=parameters,
        path=path,
        repaired=repaired,
        **signals,
    )


def check_regular_file(path: Path, what: str = "a run file") -> None:
    """Refuse a path that is not an existing regular file, before anything opens it.

    Parameters
    ----------
    path : Path
        The path given.
    what : str, optional
        What the file should be, for the message.

    Raises
    ------
    FileNotFoundError
        Nothing is there (for a ``.mat``, the message says where runs are looked up and how to
        get them).
    RunFileError
        A folder, or a FIFO, socket or device (opening a FIFO would wait for a writer forever).

    Examples
    --------
    >>> import os, tempfile
    >>> fifo = os.path.join(tempfile.mkdtemp(), "00105.mat"); os.mkfifo(fifo)
    >>> check_regular_file(Path(fifo))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    bikeid_core.data.loader.RunFileError: ...00105.mat: is a FIFO (named pipe), not a regular file: ...
    """
    if path.is_dir():
        raise RunFileError(path, None, f"is a folder, not {what}")
    if not path.exists():
        if path.is_symlink():
            raise FileNotFoundError(f"{path} is a symbolic link to {os.readlink(path)}, which does "
                                    "not exist")
        if path.suffix.lower() != ".mat":  # a table or a description: not a registry run
            raise FileNotFoundError(f"{path} not found")
        raise FileNotFoundError(registry.missing_message(path))
    if not path.is_file():
        mode = path.stat().st_mode
        kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode)
                else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "not a file")
        raise RunFileError(path, None, f"is {kind}, not a regular file: give the path of {what} "
                                       "(a file on disk), not a pipe or device")


def load_run(run_id: int, data_dir: str | Path | None = None, verify: bool = True) -> Run:
    """Load run ``run_id`` of the registry.

    Parameters
    ----------
    run_id : int
        UC Davis run number (e.g. 105).
    data_dir : str or Path, optional
        Folder holding the ``.mat`` files; default
        :func:`bikeid_core.data.registry.run_path` (``BIKEID_DATA_DIR`` when set, else
        ``data/`` for run 105 and ``data/cache/`` for the others).
    verify : bool, default True
        Verify the registry checksum when one is known.

    Returns
    -------
    Run

    Raises
    ------
    TypeError
        If ``run_id`` is not an integer.
    FileNotFoundError
        If the file is not there (the message says where it was looked for and how to
        get it).
    RunFileError
        See :func:`load_file`.

    Examples
    --------
    >>> run = load_run(105, data_dir=config.run105_dir())  # data/ of the repository
    >>> run.rider, run.fs, round(run.mean_speed, 2)
    ('Jason', 200.0, 3.17)
    """
    info = registry.registry_entry(run_id)
    path = registry.run_path(info.run_id, data_dir)
    if not path.is_file():
        raise FileNotFoundError(registry.missing_message(path, info))
    return load_file(path, expected_sha256=info.sha256 if verify else None, run_id=info.run_id)


def load_runs(run_ids=None, data_dir: str | Path | None = None,
              required: tuple = (105,)) -> tuple[dict, list]:
    """Load the runs that are present; list the ones that are not.

    Parameters
    ----------
    run_ids : iterable of int, optional
        Runs to try; default all of :data:`bikeid_core.data.registry.REGISTRY`.
    data_dir : str or Path, optional
        Folder; default as in :func:`bikeid_core.data.registry.run_path`.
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
    RunFileError
        If a present file is invalid (see :func:`load_file`).

    >>> runs, missing = load_runs([280], data_dir="/nonexistent-folder", required=())
    >>> runs, missing
    ({}, [280])
    """
    ids = ([i.run_id for i in registry.REGISTRY] if run_ids is None
           else [validate.integer("run_ids[]", r) for r in run_ids])
    runs, missing = {}, []
    for rid in ids:
        try:
            runs[rid] = load_run(rid, data_dir)
        except FileNotFoundError:
            if config.require_data() and rid in required:
                raise
            missing.append(rid)
    return runs, missing


# --------------------------------------------------------------------------- private


def _read_mat(path: Path) -> dict:
    import scipy.io  # deferred on purpose: scipy.io is only needed when a file is read

    with open(path, "rb") as fh:
        head = fh.read(512 + 64)
    if head[:19] == b"MATLAB 7.3 MAT-file" or head[512:520] == b"\x89HDF\r\n\x1a\n":
        size, expected = path.stat().st_size, _hdf5_size(head)
        state = (f"It is also truncated: its HDF5 header says {expected} bytes, the file has {size}; "
                 "copy or download it again, then s" if expected is not None and size < expected else "S")
        raise RunFileError(
            path, None,
            "is a MATLAB v7.3 MAT-file (an HDF5 container), which the loader does not read. "
            f"{state}ave it as a v7 MAT-file (in MATLAB: "
            "s = load('RUN.mat'); save('RUN.mat', '-struct', 's', '-v7')), or write its signals "
            "to a CSV or Parquet table with a TOML description (bikeid describe --template) "
            "and identify that.")
    try:
        raw = scipy.io.loadmat(path, squeeze_me=True, chars_as_strings=True)
    except Exception as exc:  # scipy raises ValueError, TypeError, OSError, MatReadError...
        raise RunFileError(
            path, None,
            f"is not a readable MATLAB file (truncated, corrupt or not a run export): "
            f"{type(exc).__name__}: {exc}. Download it again (python -m bikeid_core.data.fetch) "
            f"or restore it (run 105: {registry.RESTORE_SHIPPED}).") from exc
    return {k: v for k, v in raw.items() if not k.startswith("__")}


def _hdf5_size(head: bytes) -> int | None:
    """The file size (bytes) the HDF5 superblock of a v7.3 MAT-file declares, or None when the
    superblock (at byte 512, after MATLAB's header) cannot be read. Versions 0-3 of the HDF5
    file format: the end-of-file address, relative to the base address (the superblock)."""
    sb = head[512:]
    if sb[:8] != b"\x89HDF\r\n\x1a\n" or len(sb) < 12:
        return None
    version = sb[8]
    if version in (0, 1):
        n_off, at = sb[13], 24 if version == 0 else 28
    elif version in (2, 3):
        n_off, at = sb[9], 12
    else:
        return None
    if n_off not in (2, 4, 8) or len(sb) < at + 3 * n_off:
        return None
    base, _, eof = (int.from_bytes(sb[at + k * n_off: at + (k + 1) * n_off], "little") for k in range(3))
    return max(base, 512) + eof


def _scalar(raw: dict, var: str, path: Path):
    """The single real number stored in ``var`` (text, vectors, complex refused)."""
    value = raw[var]
    a = np.asarray(value)
    if a.dtype.kind not in "biuf":
        kind = "text" if a.dtype.kind in "US" else f"dtype {a.dtype}"
        raise RunFileError(path, var, f"{var} must be a number, got {validate.describe(value)} "
                                      f"({kind}); {_REDO}")
    if a.size != 1:
        raise RunFileError(path, var, f"{var} must be a single number, got an array of shape "
                                      f"{a.shape}; {_REDO}")
    return a.reshape(()).item()


def _number(raw: dict, var: str, path: Path) -> float:
    x = float(_scalar(raw, var, path))
    if not math.isfinite(x):
        raise RunFileError(path, var, f"{var} must be finite, got {x!r}; {_REDO}")
    return x


def _integer(raw: dict, var: str, path: Path) -> int:
    value = _scalar(raw, var, path)
    try:
        return validate.integer(var, value, lo=0)
    except (TypeError, ValueError) as exc:
        raise RunFileError(path, var, f"{exc}; {_REDO}") from None


def _signal(raw: dict, var: str, path: Path) -> np.ndarray:
    try:
        return validate.finite_array(var, raw[var], ndim=1, allow_nonfinite=True)
    except (TypeError, ValueError) as exc:
        raise RunFileError(path, var, f"{exc} (a signal is a real 1-D array of samples); "
                                      f"{_REDO}") from None


def _check_record_length(raw: dict, path: Path, fs: float, n: int) -> None:
    """The sample rate must agree with ``NINumSamples`` and ``Duration`` when they are stored."""
    n_ni = _integer(raw, "NINumSamples", path) if "NINumSamples" in raw else None
    duration = _number(raw, "Duration", path) if "Duration" in raw else None
    if n_ni is not None and duration is not None and abs(n_ni / fs - duration) > max(1.0 / fs, 0.01 * duration):
        raise RunFileError(
            path, "NISampleRate",
            f"NISampleRate {fs:g} Hz contradicts NINumSamples {n_ni} and Duration {duration:g} s "
            f"({n_ni} samples at {fs:g} Hz last {n_ni / fs:g} s); {_REDO}")
    if n_ni is not None and n > n_ni:
        raise RunFileError(path, "NINumSamples", f"signals have {n} samples, more than "
                                                 f"NINumSamples = {n_ni}; {_REDO}")
    if duration is not None:
        slack = max(2.0, 0.03 * duration)
        if not duration - slack <= n / fs <= duration + 1.0 / fs:
            raise RunFileError(
                path, "Duration",
                f"the signals last {n / fs:g} s ({n} samples at {fs:g} Hz) but Duration is "
                f"{duration:g} s: the export is truncated or its sample rate is wrong; {_REDO}")


def _text(raw: dict, var: str, path: Path) -> str:
    a = np.asarray(raw[var])
    if a.size == 0:
        return ""
    if a.dtype.kind not in "US" or a.size != 1:
        raise RunFileError(path, var, f"{var} must be a single text, got "
                                      f"{validate.describe(raw[var])}; {_REDO}")
    return str(a.item()).strip()


def _parse_datetime(text: str, path: Path) -> datetime:
    for fmt in ("%d-%b-%Y %H:%M:%S", "%Y-%m-%d %H:%M:%S", "%Y-%m-%dT%H:%M:%S"):
        try:
            return datetime.strptime(text, fmt)
        except ValueError:
            continue
    raise RunFileError(path, "DateTime",
                       f"DateTime {text!r} is not of the form 24-Feb-2011 18:28:23; {_REDO}")


def _interpolate_gaps(x: np.ndarray) -> np.ndarray:
    good = np.isfinite(x)
    k = np.arange(x.size)
    return np.interp(k, k[good], x[good])


def _check_synthetic(value, path: Path) -> None:
    """``BikeidSynthetic`` must be a JSON object whose ``true_gains`` maps gain names to numbers."""
    import json

    a = np.asarray(value)
    if a.dtype.kind not in "US" or a.size != 1:
        raise RunFileError(path, SYNTHETIC_VARIABLE,
                           f"{SYNTHETIC_VARIABLE} must be one JSON text (the true gains and settings "
                           f"of a synthetic run), got {validate.describe(value)}; {_SYNTH_REDO}")
    try:
        meta = json.loads(str(a.item()))
    except ValueError as exc:
        raise RunFileError(path, SYNTHETIC_VARIABLE, f"{SYNTHETIC_VARIABLE} is not valid JSON ({exc}); "
                                                     f"{_SYNTH_REDO}") from None
    gains = meta.get("true_gains") if isinstance(meta, dict) else None
    if not isinstance(gains, dict):
        raise RunFileError(path, SYNTHETIC_VARIABLE,
                           f"{SYNTHETIC_VARIABLE} must be a JSON object with a 'true_gains' object "
                           f"(gain name -> number), got {validate.describe(meta)}; {_SYNTH_REDO}")
    for name, g in gains.items():
        if name not in GAIN_NAMES or isinstance(g, bool) or not isinstance(g, (int, float)) \
                or not math.isfinite(g):
            raise RunFileError(path, SYNTHETIC_VARIABLE,
                               f"{SYNTHETIC_VARIABLE} true_gains has {name!r}: {g!r}; expected gain "
                               f"names of {', '.join(GAIN_NAMES)} with finite numbers; {_SYNTH_REDO}")
