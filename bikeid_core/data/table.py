"""Runs from any instrumented bicycle: a CSV or Parquet table and a TOML description.

A run recorded on another bicycle than the UC Davis one is a table (one column per signal, one
row per sample, any column names, any sample rate of :data:`MIN_RATE`-:data:`MAX_RATE` Hz) and
a description ``ride.toml`` beside ``ride.csv`` (same stem) that says what the columns are::

    [signals]
    sample_rate = 200.0          # Hz; or  time = "t [s]"  (a time column in s)
    pull_force = "F [N]"         # column names of the table (spaces, units in brackets allowed)
    roll_angle = "phi"
    steer_angle = "delta"
    forward_speed = "v"          # m/s; or  speed = 3.2  when there is no speed column
    angle_unit = "rad"           # or "deg" (angles, and rates in angle_unit/s)
    # optional columns: steer_torque (N m), roll_rate, steer_rate

    [bicycle]
    parameters = "ride_bicycle.txt"  # BicycleParameters <Name>Benchmark.txt, relative to this file
    force_point = [0.2868, -0.91]    # (x, z) of the pull force on the rear frame (m, z down)
    # name = "Rigid"                 # optional; default: the parameter file's stem

    [run]                            # optional
    run_id = 105
    rider = "Jason"
    date = 2011-02-24T18:28:23
    maneuver = "Balance With Disturbance"
    environment = "Treadmill"

``parameters`` may also be an inline table of the 26 Meijaard parameters
(``[bicycle.parameters]`` with ``w = 1.02`` ...). :func:`template` returns this text with every
key explained (``bikeid describe --template``).

:func:`load_table` reads and validates both and returns the same :class:`~bikeid_core.data.loader.Run`
a ``.mat`` export gives; :func:`load_any` is the one entry point for any run file (``.mat`` to
:func:`bikeid_core.data.loader.load_file`, ``.csv``/``.parquet`` here); the identification
(``ident.pipeline.identify``), ``bikeid batch`` and ``bikeid validate`` call it.
:func:`export_run` writes a run (e.g. a ``.mat`` export) as a table, its description and its
bicycle file: a working example of the format, and the way to change rate, units and names.

Validation, as strict as the ``.mat`` loader's: an unknown section or key, a missing or
non-numeric column, an angle unit other than rad/deg, a bracketed unit in a column name that
contradicts the description (``"roll [deg]"`` with ``angle_unit = "rad"``), a sample rate that is
not positive or outside 50-2000 Hz, an irregular time column, NaNs in a required signal, angles
beyond 90 degrees, a mean speed outside 0.5-20 m/s, a missing or implausible bicycle parameter, a
force point off the rear frame's plausible region -> one :class:`RunFileError` line naming the
file and the key (``[signals] roll_angle``), raised before anything is computed or written.

Sample rate. The identification runs at the model's rate, :data:`~bikeid_core.data.loader.SAMPLE_RATE`
(200 Hz): the FIR lags (``ident.fir``), the pre-processing windows (``data.preprocess``: 1024-sample
drift windows, the filter design) and the bootstrap blocks (400 samples) are counted in samples at
200 Hz, and the thesis's choices of them were made for that rate. Rather than rescaling every one of
them (and the FIR's number of lags, which changes its variance), a table at another rate is
resampled to 200 Hz with ``scipy.signal.resample_poly`` (a polyphase FIR with a Kaiser window; an
anti-aliasing low-pass at the lower of the two Nyquist frequencies; the bicycle-rider loop lives
below 10 Hz, far under the 100 Hz of a 200 Hz record). The ratio ``200 / fs`` is the fraction
``up / down`` with ``down <= 10000`` nearest to it: exact for the usual rates (50, 100, 250, 256,
500, 1000, 2000 Hz ...), and for any rate (e.g. one measured from a time column) off by less than
5e-5 relative, the time-scale error, which is checked. The original rate is kept in
``Run.source_fs``.

The force point. A ``.mat`` export is fitted with the thesis's printed force map ``H_fw`` (eq 3-1,
``models.printed.H_FW_EQ_3_1``). A table's bicycle is another one, so its description gives the point
``(x, z)`` of the rear frame where the pull force acts and the run carries
``H_fw = external.lateral_force_map(parameters, x, z)`` (eq 2-24) in ``Run.H_fw``, which the fit
uses. :func:`export_run` writes for a ``.mat`` run the point whose eq 2-24 map *is* eq 3-1 for that
bicycle (``z = -0.91`` m and ``x`` from ``external.rope_x_for_steer_entry``), so the exported table
is identified with the same ``H_fw`` and gives the same gains.

Examples
--------
>>> import tempfile, pathlib
>>> from bikeid_core.ident import synthetic
>>> run = synthetic.simulate_run(3.0, {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0,
...     "k_delta_d": -6.0}, bicycle="benchmark", remnant_scale=0.0, duration=20.0)
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> paths = export_run(run, d / "ride.csv", angle_unit="deg", sample_rate=500.0)
>>> sorted(p.name for p in paths.values())
['ride.csv', 'ride.toml', 'ride_bicycle.txt']
>>> back = load_any(d / "ride.csv")
>>> back.fs, back.source_fs, back.n_samples == run.n_samples
(200.0, 500.0, True)
>>> bool(np.max(np.abs(back.steer_angle - run.steer_angle)) < 1e-3 * np.max(np.abs(run.steer_angle)))
True
"""
from __future__ import annotations

import contextlib
import io
import json
import math
import re
import tomllib
from dataclasses import dataclass, replace
from datetime import date as _date, datetime
from fractions import Fraction
from pathlib import Path

import numpy as np

from bikeid_core.data import bicycle_file
from bikeid_core.thesis import printed
from bikeid_core.data.loader import (MAX_SPEED, MIN_SPEED, SAMPLE_RATE, Run, RunFileError,
                                     check_regular_file, load_file)
from bikeid_core.files import atomic_path, check_targets
from bikeid_core.models import external, loop
from bikeid_core.models.whipple import PARAMETER_NAMES, validate_parameters

__all__ = [
    "MIN_RATE",
    "MAX_RATE",
    "TABLE_SUFFIXES",
    "SIGNAL_KEYS",
    "DESCRIPTION_KEYS",
    "ANGLE_UNITS",
    "Description",
    "TableSignals",
    "description_path",
    "read_description",
    "read_table",
    "load_table",
    "load_any",
    "resample",
    "resample_ratio",
    "force_point_for",
    "run_provenance",
    "export_run",
    "template",
]

#: Lowest and highest sample rate (Hz) a table may have; it is resampled to 200 Hz.
MIN_RATE = 50.0
MAX_RATE = 2000.0
#: File suffixes read as tables (lower case).
TABLE_SUFFIXES = (".csv", ".parquet", ".pq")
#: Column keys of ``[signals]``: name on :class:`Run`, SI unit, required.
SIGNAL_KEYS = {
    "pull_force": ("N", True),
    "roll_angle": ("angle", True),
    "steer_angle": ("angle", True),
    "forward_speed": ("m/s", False),
    "steer_torque": ("N m", False),
    "roll_rate": ("angle/s", False),
    "steer_rate": ("angle/s", False),
}
#: Every key a description may hold, per section.
DESCRIPTION_KEYS = {
    "signals": (*SIGNAL_KEYS, "sample_rate", "time", "speed", "angle_unit"),
    "bicycle": ("parameters", "force_point", "name"),
    "run": ("run_id", "rider", "date", "maneuver", "environment"),
}
#: Angle units and their factor to rad.
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
# spellings of a unit in a column name's brackets, per SI unit of a key
_UNIT_SPELLINGS = {
    "rad": {"rad"}, "deg": {"deg", "degree", "degrees", "°"},
    "rad/s": {"rad/s", "rad s^-1", "rad s-1"}, "deg/s": {"deg/s", "°/s", "degree/s", "degrees/s"},
    "N": {"n"}, "m/s": {"m/s", "m s^-1", "m s-1"}, "N m": {"n m", "nm", "n*m", "n·m", "n.m"},
    "s": {"s", "sec"},
}
_UNIT_IN_NAME = re.compile(r"[\[(]([^\])]+)[\])]\s*$")
_MAX_ANGLE = math.pi / 2
_MAX_NAN_FRACTION = 0.01
_MAX_RATIO_ERROR = 1e-4
_MAX_DENOMINATOR = 10000
# plausible force point on the rear frame (m): x from behind the rear wheel to the head tube,
# z (down) from the ground to 2.5 m above it
_X_RANGE = (-1.0, 2.0)
_Z_RANGE = (-2.5, 0.0)
_UNKNOWN_DATE = datetime(1970, 1, 1)


@dataclass(frozen=True)
class Description:
    """A validated TOML description of a table.

    Attributes
    ----------
    path : Path
        The ``.toml`` file.
    columns : dict[str, str]
        Key of :data:`SIGNAL_KEYS` -> column name, for the signals given.
    sample_rate : float or None
        ``[signals] sample_rate`` (Hz), or None when a ``time`` column is given.
    time : str or None
        ``[signals] time``: the time column (s).
    speed : float or None
        ``[signals] speed`` (m/s): constant forward speed when there is no speed column.
    angle_unit : str
        ``"rad"`` or ``"deg"``.
    parameters : dict[str, float]
        The 26 Meijaard parameters (SI units), validated.
    parameters_source : str
        The bicycle file's path, or ``"inline"``.
    uncertainties : dict[str, float]
        Uncertainties the bicycle file states.
    force_point : tuple of float
        ``(x, z)`` (m) of the pull force on the rear frame.
    bicycle : str
        Name of the bicycle.
    run : dict
        ``run_id`` (int), ``rider``, ``maneuver``, ``environment`` (str), ``date`` (datetime).
    bicycle_summary : str
        Which bicycle the parameters describe and how the file's extra keys were used
        (``data.bicycle_file.BicycleFile.summary``).
    """

    path: Path
    columns: dict
    sample_rate: float | None
    time: str | None
    speed: float | None
    angle_unit: str
    parameters: dict
    parameters_source: str
    uncertainties: dict
    force_point: tuple
    bicycle: str
    run: dict
    bicycle_summary: str = ""

    @property
    def H_fw(self) -> np.ndarray:
        """``[T_phi, T_delta]`` per newton of pull force (m), eq 2-24 at the force point."""
        return external.lateral_force_map(self.parameters, *self.force_point)


@dataclass(frozen=True)
class TableSignals:
    """A table's signals at the file's rate, in SI units (rad, rad/s, N, N m, m/s).

    Attributes
    ----------
    fs : float
        Sample rate of the file (Hz).
    signals : dict[str, ndarray]
        Key of :data:`SIGNAL_KEYS` -> samples; ``forward_speed`` is always there (the
        ``speed`` constant repeated when there is no column).
    repaired : dict[str, ndarray]
        Indices of the NaN samples interpolated in optional signals.
    """

    fs: float
    signals: dict
    repaired: dict


def description_path(table, describe=None) -> Path:
    """The description of a table: ``describe``, or the ``.toml`` beside it with the same stem.

    Parameters
    ----------
    table : str or Path
        The table.
    describe : str or Path, optional
        An explicit description (``--describe FILE``).

    Returns
    -------
    Path

    Examples
    --------
    >>> description_path("rides/ride.csv").as_posix()
    'rides/ride.toml'
    """
    return Path(describe) if describe is not None else Path(table).with_suffix(".toml")


def read_description(path) -> Description:
    """Read and validate a TOML description (the keys are in the module docstring).

    Parameters
    ----------
    path : str or Path
        The ``.toml`` file; a relative ``[bicycle] parameters`` path is relative to its folder.

    Returns
    -------
    Description

    Raises
    ------
    FileNotFoundError
        The description (or the bicycle file it names) does not exist.
    RunFileError
        Every problem of the description, naming the file and the key (``variable`` is
        ``"section.key"``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "ride.toml"
    >>> from bikeid_core.files import write_text
    >>> _ = write_text(p, '[signals]\\nsample_rate = 200.0\\nroll_angle = "phi"\\nangel_unit = "deg"\\n')
    >>> read_description(p)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    bikeid_core.data.loader.RunFileError: ...ride.toml: [signals] angel_unit: unknown key; the keys of [signals] are ...
    """
    path = Path(path)
    check_regular_file(path, "a TOML description of a table")
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise RunFileError(path, None, f"is not a valid TOML description: {exc}") from None
    for section, value in doc.items():
        if section not in DESCRIPTION_KEYS:
            raise RunFileError(path, section, f"[{section}]: unknown section; a description has "
                                              f"{', '.join(f'[{s}]' for s in DESCRIPTION_KEYS)}")
        if not isinstance(value, dict):
            raise RunFileError(path, section, f"{section}: must be a section [{section}], got "
                                              f"{type(value).__name__} {value!r}")
        for key in value:
            if key not in DESCRIPTION_KEYS[section]:
                raise RunFileError(path, f"{section}.{key}",
                                   f"[{section}] {key}: unknown key; the keys of [{section}] are "
                                   f"{', '.join(DESCRIPTION_KEYS[section])} (see bikeid describe --template)")
    sig = doc.get("signals")
    if sig is None:
        raise RunFileError(path, "signals", "has no [signals] section (which columns are the signals)")
    bic = doc.get("bicycle")
    if bic is None:
        raise RunFileError(path, "bicycle", "has no [bicycle] section (the bicycle parameters and "
                                            "the force point)")

    def err(key, msg):
        section, _, k = key.partition(".")
        return RunFileError(path, key, f"[{section}] {k}: {msg}")

    columns = {}
    for key, (_, required) in SIGNAL_KEYS.items():
        if key not in sig:
            if required:
                raise err(f"signals.{key}", "missing: name the table's column of this signal")
            continue
        if not isinstance(sig[key], str) or not sig[key].strip():
            raise err(f"signals.{key}", f"must be a column name (text), got {sig[key]!r}")
        twin = next((k for k, c in columns.items() if c == sig[key]), None)
        if twin is not None:
            raise err(f"signals.{key}", f"column {sig[key]!r} is already {twin}; each signal needs "
                                        "its own column")
        columns[key] = sig[key]
    if "forward_speed" in columns and "speed" in sig:
        raise err("signals.speed", "give either a forward_speed column or a constant speed, not both")
    speed = None
    if "forward_speed" not in columns:
        if "speed" not in sig:
            raise err("signals.forward_speed", "missing: name the speed column (m/s), or give a "
                                               "constant `speed = 3.2` (m/s)")
        speed = _number(sig["speed"], err, "signals.speed", "m/s", MIN_SPEED, MAX_SPEED)
    if "angle_unit" not in sig:
        raise err("signals.angle_unit", 'missing: say "rad" or "deg"')
    unit = sig["angle_unit"]
    if unit not in ANGLE_UNITS:
        raise err("signals.angle_unit", f'must be "rad" or "deg", got {unit!r}')
    if ("sample_rate" in sig) == ("time" in sig):
        raise err("signals.sample_rate", "give exactly one of sample_rate (Hz) and time (a time "
                                         "column, s)" + (", not both" if "time" in sig else ""))
    rate, time_col = None, None
    if "sample_rate" in sig:
        rate = _number(sig["sample_rate"], err, "signals.sample_rate", "Hz", MIN_RATE, MAX_RATE)
    else:
        time_col = sig["time"]
        if not isinstance(time_col, str) or not time_col.strip():
            raise err("signals.time", f"must be a column name (text), got {time_col!r}")
    for key, col in columns.items():
        _check_unit_in_name(col, _si_unit(key, unit), err, f"signals.{key}", unit)
    if time_col is not None:
        _check_unit_in_name(time_col, "s", err, "signals.time", unit)

    if "parameters" not in bic:
        raise err("bicycle.parameters", "missing: the bicycle file (BicycleParameters "
                                        "<Name>Benchmark.txt) or an inline table of the parameters")
    src = bic["parameters"]
    uncertainties = {}
    if isinstance(src, str):
        bpath = Path(src) if Path(src).is_absolute() else path.parent / src
        try:
            bf = bicycle_file.read_bicycle_file(bpath)
            par, uncertainties, summary = bf.parameters, bf.uncertainties, bf.summary()
        except FileNotFoundError:
            raise FileNotFoundError(f"{path}: [bicycle] parameters: bicycle file {bpath} not found") from None
        except bicycle_file.BicycleFileError as exc:
            raise err("bicycle.parameters", f"{exc}") from None
        source = str(bpath)
        default_name = bpath.stem.removesuffix("Benchmark").removesuffix("_bicycle") or bpath.stem
    elif isinstance(src, dict):
        unknown = [k for k in src if k not in PARAMETER_NAMES]
        if unknown:
            raise err("bicycle.parameters", f"unknown parameter {unknown[0]!r}; the Meijaard names "
                                            f"are {', '.join(PARAMETER_NAMES)}")
        try:
            par = validate_parameters({k: v for k, v in src.items()})
        except (TypeError, ValueError) as exc:
            raise err("bicycle.parameters", f"implausible bicycle: {exc}") from None
        source, default_name, summary = "inline", "bicycle", "inline: the 26 Meijaard benchmark parameters"
    else:
        raise err("bicycle.parameters", f"must be a file name or an inline table, got {src!r}")
    if "force_point" not in bic:
        raise err("bicycle.force_point", "missing: [x, z] (m) of the point of the rear frame where "
                                         "the pull force acts (benchmark frame, z down; e.g. "
                                         "[0.3, -0.9])")
    fp = bic["force_point"]
    if not isinstance(fp, list) or len(fp) != 2:
        raise err("bicycle.force_point", f"must be [x, z] (two numbers, m), got {fp!r}")
    x = _number(fp[0], err, "bicycle.force_point", "m", *_X_RANGE, what="x")
    z = _number(fp[1], err, "bicycle.force_point", "m", *_Z_RANGE, what="z (negative: above the ground)")
    name = bic.get("name", default_name)
    if not isinstance(name, str):
        raise err("bicycle.name", f"must be text, got {name!r}")

    run = doc.get("run", {})
    meta = {"run_id": 0, "rider": "", "maneuver": "", "environment": "", "date": _UNKNOWN_DATE}
    for key in ("rider", "maneuver", "environment"):
        if key in run:
            if not isinstance(run[key], str):
                raise err(f"run.{key}", f"must be text, got {run[key]!r}")
            meta[key] = run[key]
    if "run_id" in run:
        rid = run["run_id"]
        if isinstance(rid, bool) or not isinstance(rid, int) or rid < 0:
            raise err("run.run_id", f"must be an integer >= 0, got {rid!r}")
        meta["run_id"] = rid
    if "date" in run:
        meta["date"] = _date_value(run["date"], err)
    return Description(path=path, columns=columns, sample_rate=rate, time=time_col, speed=speed,
                       angle_unit=unit, parameters=par, parameters_source=source,
                       uncertainties=uncertainties, force_point=(x, z), bicycle=name, run=meta,
                       bicycle_summary=summary)


def read_table(path, description: Description) -> TableSignals:
    """Read a table's signals at the file's rate, converted to SI units and checked.

    Parameters
    ----------
    path : str or Path
        The ``.csv`` or ``.parquet`` table.
    description : Description
        Its description (:func:`read_description`).

    Returns
    -------
    TableSignals

    Raises
    ------
    RunFileError
        An unreadable table, a missing or non-numeric column, NaNs in a required signal (or more
        than 1 % in an optional one), an irregular time column or a rate outside 50-2000 Hz,
        angles beyond 90 degrees, a mean speed outside 0.5-20 m/s.

    Examples
    --------
    >>> read_table("/nonexistent/ride.csv", None)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    FileNotFoundError: /nonexistent/ride.csv not found
    """
    path = Path(path)
    check_regular_file(path, "a CSV or Parquet table")
    frame = _read_frame(path)
    d = description
    dpath = d.path

    def column(key, col):
        if col not in frame.columns:
            near = [c for c in frame.columns if str(c).strip().lower() == col.strip().lower()]
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise RunFileError(dpath, f"signals.{key}",
                               f"[signals] {key}: column {col!r} is not in {path.name}{hint}; its "
                               f"columns are {', '.join(map(repr, map(str, frame.columns)))}")
        x = frame[col].to_numpy()
        if x.dtype.kind not in "iuf":
            raise RunFileError(path, f"signals.{key}", f"column {col!r} ([signals] {key}) must hold "
                                                       f"numbers, got {x.dtype} values such as "
                                                       f"{next((v for v in x if not _is_num(v)), x[0])!r}")
        return x.astype(float)

    n = len(frame)
    if n < 2:
        raise RunFileError(path, None, f"has {n} row(s); a run needs many samples")
    if d.time is not None:
        t = column("time", d.time)
        if not np.all(np.isfinite(t)):
            raise RunFileError(path, "signals.time", f"time column {d.time!r} has NaN/inf values")
        dt = np.diff(t)
        if not np.all(dt > 0):
            i = int(np.flatnonzero(dt <= 0)[0])
            raise RunFileError(path, "signals.time", f"time column {d.time!r} is not increasing "
                                                     f"(row {i + 1}: {float(t[i]):.9g} s -> {float(t[i + 1]):.9g} s)")
        fs = (n - 1) / (t[-1] - t[0])
        jitter = float(np.max(np.abs(dt * fs - 1.0)))
        if jitter > 0.01:
            raise RunFileError(path, "signals.time",
                               f"time column {d.time!r} is not uniformly sampled (a step differs by "
                               f"{jitter:.1%} from the mean step 1/{fs:.6g} s); resample the table "
                               "to a constant rate first")
        if not MIN_RATE <= fs <= MAX_RATE:
            raise RunFileError(dpath, "signals.time",
                               f"[signals] time: column {d.time!r} gives a sample rate of {fs:.6g} Hz, "
                               f"outside {MIN_RATE:g}-{MAX_RATE:g} Hz (is the time in s?)")
    else:
        fs = d.sample_rate
    factor = ANGLE_UNITS[d.angle_unit]
    signals, repaired = {}, {}
    for key, col in d.columns.items():
        kind, required = SIGNAL_KEYS[key]
        x = column(key, col) * (factor if kind.startswith("angle") else 1.0)
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size and (required or key == "forward_speed"):
            raise RunFileError(path, f"signals.{key}",
                               f"column {col!r} ([signals] {key}) has {bad.size} NaN/inf value(s) "
                               f"(first in data row {bad[:5].tolist()}); the identification needs "
                               "every sample: repair or cut the record")
        if bad.size > _MAX_NAN_FRACTION * n:
            raise RunFileError(path, f"signals.{key}",
                               f"column {col!r} ([signals] {key}) has {bad.size} NaN/inf values "
                               f"(more than {_MAX_NAN_FRACTION:.0%}); refusing to interpolate")
        if bad.size:
            k = np.arange(n)
            good = np.isfinite(x)
            x = np.interp(k, k[good], x[good])
            repaired[key] = bad
        signals[key] = x
    if "forward_speed" not in signals:
        signals["forward_speed"] = np.full(n, d.speed)
    for key in ("roll_angle", "steer_angle"):
        peak = float(np.max(np.abs(signals[key])))
        if peak > _MAX_ANGLE:
            hint = (' (the column looks like degrees: angle_unit = "deg"?)' if d.angle_unit == "rad"
                    and peak < 180 else "")
            raise RunFileError(path, f"signals.{key}",
                               f"column {d.columns[key]!r} ([signals] {key}) reaches "
                               f"{peak / factor:.4g} {d.angle_unit} (> 90 degrees): not an upright "
                               f"riding run, or a wrong unit or column{hint}")
    v = float(np.mean(signals["forward_speed"]))
    if not MIN_SPEED <= v <= MAX_SPEED:
        raise RunFileError(path, "signals.forward_speed",
                           f"mean forward speed {v:.4g} m/s ({d.columns.get('forward_speed', 'speed')!r}) "
                           f"is outside {MIN_SPEED}-{MAX_SPEED:g} m/s: not a riding run, or not in m/s")
    return TableSignals(fs=float(fs), signals=signals, repaired=repaired)


def load_table(path, describe=None) -> Run:
    """Read a table and its description into a :class:`Run` at 200 Hz.

    Parameters
    ----------
    path : str or Path
        The ``.csv`` or ``.parquet`` table.
    describe : str or Path, optional
        The TOML description; default the ``.toml`` beside the table (:func:`description_path`).

    Returns
    -------
    Run
        Signals resampled to :data:`~bikeid_core.data.loader.SAMPLE_RATE` (:func:`resample`)
        when the table has another rate (``source_fs`` then holds it), in rad, N, m/s; ``H_fw``
        from the force point; ``path`` the table, ``description`` the ``.toml``.

    Raises
    ------
    FileNotFoundError
        The table or its description does not exist.
    RunFileError
        See :func:`read_description` and :func:`read_table`.

    Examples
    --------
    >>> load_table("/nonexistent/ride.csv")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    FileNotFoundError: /nonexistent/ride.csv not found
    """
    path = Path(path)
    check_regular_file(path, "a CSV or Parquet table")
    dpath = description_path(path, describe)
    if not dpath.exists() and not dpath.is_symlink() and describe is None:
        raise FileNotFoundError(f"{path} needs a description of its columns: {dpath} not found; "
                                f"write one (bikeid describe --template > {dpath.name}) or pass "
                                "--describe FILE")
    d = read_description(dpath)
    tab = read_table(path, d)
    fs = tab.fs
    sig = tab.signals
    source_fs = None
    if not math.isclose(fs, SAMPLE_RATE, rel_tol=1e-12):
        sig = {k: resample(x, fs) for k, x in sig.items()}
        source_fs = fs
    n = sig["roll_angle"].size
    v = sig["forward_speed"]
    return Run(run_id=d.run["run_id"], rider=d.run["rider"], bicycle=d.bicycle,
               maneuver=d.run["maneuver"], environment=d.run["environment"],
               datetime=d.run["date"], fs=SAMPLE_RATE, t=np.arange(n) / SAMPLE_RATE,
               roll_angle=sig["roll_angle"], steer_angle=sig["steer_angle"],
               pull_force=sig["pull_force"], steer_torque=sig.get("steer_torque"),
               roll_rate=sig.get("roll_rate"), steer_rate=sig.get("steer_rate"), forward_speed=v,
               mean_speed=float(np.mean(v)), parameters=dict(d.parameters), path=path,
               repaired={d.columns[k]: i for k, i in tab.repaired.items()}, H_fw=d.H_fw,
               force_point=d.force_point, source_fs=source_fs, description=d.path)


def load_any(path, describe=None) -> Run:
    """Load any run file: a ``.mat`` export or a ``.csv``/``.parquet`` table with its description.

    Parameters
    ----------
    path : str or Path
        The run file; the kind is chosen by the suffix (``.mat``; ``.csv``, ``.parquet``, ``.pq``).
    describe : str or Path, optional
        The TOML description of a table (default: beside it, same stem); not for a ``.mat``.

    Returns
    -------
    Run

    Raises
    ------
    TypeError
        ``path`` is not a str or Path.
    FileNotFoundError
        Nothing is at ``path`` (or the table's description is missing).
    RunFileError
        A file that is not a regular file, of an unknown kind, or invalid
        (:func:`bikeid_core.data.loader.load_file`, :func:`load_table`).

    Examples
    --------
    >>> from bikeid_core import config
    >>> load_any(config.run105_dir() / "00105.mat").fs
    200.0
    >>> load_any(config.shipped_data_dir() / "README.md")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    bikeid_core.data.loader.RunFileError: ...README.md: is not a run file: bikeid reads .mat exports ...
    """
    if not isinstance(path, (str, Path)):
        raise TypeError(f"path must be a str or pathlib.Path, got {type(path).__name__} {path!r}")
    path = Path(path)
    suffix = path.suffix.lower()
    check_regular_file(path, "a run file (.mat export, or .csv/.parquet table)")
    if suffix == ".mat":
        if describe is not None:
            raise RunFileError(path, None, "is a .mat export, which describes itself: --describe "
                                           "is for .csv/.parquet tables")
        return load_file(path)
    if suffix in TABLE_SUFFIXES:
        return load_table(path, describe)
    raise RunFileError(path, None, f"is not a run file: bikeid reads .mat exports (BicycleDataProcessor) "
                                   f"and {'/'.join(TABLE_SUFFIXES)} tables with a TOML description, "
                                   f"not {suffix or 'files without a suffix'}")


def resample_ratio(fs: float, fs_to: float = SAMPLE_RATE) -> tuple[int, int]:
    """``(up, down)``: the fraction nearest ``fs_to / fs`` with ``down <= 10000``.

    Parameters
    ----------
    fs : float
        Rate of the signal (Hz), 50-2000.
    fs_to : float, optional
        Target rate (Hz), default 200.

    Returns
    -------
    tuple of int

    Raises
    ------
    ValueError
        When the fraction misses the ratio by more than 1e-4 (relative; it is below 5e-5 for
        every rate of 50-2000 Hz).

    Examples
    --------
    >>> resample_ratio(1000.0), resample_ratio(256.0), resample_ratio(200.0)
    ((1, 5), (25, 32), (1, 1))
    """
    ratio = Fraction(fs_to / fs).limit_denominator(_MAX_DENOMINATOR)
    err = abs(float(ratio) * fs / fs_to - 1.0)
    if err > _MAX_RATIO_ERROR:
        raise ValueError(f"sample rate {fs!r} Hz: no fraction up/down (down <= {_MAX_DENOMINATOR}) gives "
                         f"{fs_to:g} Hz within {_MAX_RATIO_ERROR:g} (best {ratio}, error {err:.2g})")
    return ratio.numerator, ratio.denominator


def resample(x, fs: float, fs_to: float = SAMPLE_RATE) -> np.ndarray:
    """Resample a signal from ``fs`` to ``fs_to`` with ``scipy.signal.resample_poly``.

    Parameters
    ----------
    x : array_like, shape (n,)
        Samples at ``fs``.
    fs : float
        Its rate (Hz).
    fs_to : float, optional
        The new rate (Hz), default 200.

    Returns
    -------
    ndarray, shape (ceil(n up / down),)
        The polyphase-filtered signal (Kaiser-window anti-aliasing FIR, the edges padded by a
        straight-line extension, ``padtype="line"``, so a drifting signal gets no edge transient).

    Examples
    --------
    >>> t = np.arange(1000) / 1000.0
    >>> y = resample(np.sin(2 * np.pi * t), 1000.0)
    >>> err = np.abs(y - np.sin(2 * np.pi * np.arange(200) / 200.0))
    >>> y.size, round(float(err.max()), 3), bool(err[20:-20].max() < 1e-4)   # edges, interior
    (200, 0.003, True)
    """
    from scipy.signal import resample_poly  # deferred: only when a table is at another rate

    up, down = resample_ratio(fs, fs_to)
    x = np.asarray(x, dtype=float)
    if up == down:
        return x.copy()
    return resample_poly(x, up, down, padtype="line")


def force_point_for(parameters: dict, H_fw) -> tuple[float, float]:
    """The force point ``(x, z)`` whose eq 2-24 map is ``H_fw`` on this bicycle.

    Parameters
    ----------
    parameters : dict
        Meijaard parameters (``w``, ``c``, ``lam`` are used).
    H_fw : array_like, shape (2,)
        ``[T_phi, T_delta]`` per newton (m), e.g. eq 3-1 (``models.printed.H_FW_EQ_3_1``).

    Returns
    -------
    tuple of float
        ``x = H_delta w / (c cos lam)`` and ``z = -H_phi`` (m).

    Examples
    --------
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> par = benchmark_parameters()
    >>> x, z = force_point_for(par, [0.91, 0.014408])
    >>> external.lateral_force_map(par, x, z).round(6).tolist()
    [0.91, 0.014408]
    """
    H = np.asarray(H_fw, dtype=float).reshape(2)
    return float(external.rope_x_for_steer_entry(parameters, H[1])), float(-H[0])


def run_provenance(run) -> dict:
    """What an identification records about where a run's model inputs came from.

    Parameters
    ----------
    run : Run

    Returns
    -------
    dict
        ``bicycle_parameters`` (the 26 used, SI units), ``H_fw_source`` (``"eq 3-1"`` for a
        ``.mat`` export, ``"force point"`` for a table), ``force_point`` (m) or None,
        ``source_fs`` (Hz, the file's rate) and ``description`` (path or None).

    Examples
    --------
    >>> r = Run.from_arrays(np.zeros(10))
    >>> run_provenance(r)["H_fw_source"]
    'eq 3-1'
    """
    H = getattr(run, "H_fw", None)
    fp = getattr(run, "force_point", None)
    src = getattr(run, "source_fs", None)
    desc = getattr(run, "description", None)
    return {"bicycle_parameters": {k: float(v) for k, v in run.parameters.items()},
            "H_fw_source": "eq 3-1" if H is None else "force point",
            "force_point": None if fp is None else [float(fp[0]), float(fp[1])],
            "source_fs": float(run.fs if src is None else src),
            "description": None if desc is None else str(desc)}


def export_run(run, path, *, overwrite: bool = False, angle_unit: str = "rad",
               sample_rate: float | None = None, columns: dict | None = None,
               time_column: str | None = None, bicycle_path=None) -> dict:
    """Write a run as a table, its TOML description and its bicycle file.

    Parameters
    ----------
    run : Run or str or Path
        The run, or a run file (:func:`load_any`).
    path : str or Path
        The table to write, ``.csv`` or ``.parquet``; the description is written beside it
        (``<stem>.toml``) and the bicycle file as ``<stem>_bicycle.txt`` (BicycleParameters'
        benchmark format), unless ``bicycle_path`` is given.
    overwrite : bool, optional
        Replace existing files (otherwise nothing is written when any of the three exists).
    angle_unit : {"rad", "deg"}, optional
        Unit of the angle (and rate) columns.
    sample_rate : float, optional
        Rate of the table (Hz, 50-2000); default the run's. Another rate is made with
        :func:`resample` (``up / down`` polyphase filtering).
    columns : dict, optional
        Key of :data:`SIGNAL_KEYS` -> column name (default ``"roll angle [rad]"`` etc.).
    time_column : str, optional
        Write a time column of this name (s) and ``time = ...`` instead of ``sample_rate``.
    bicycle_path : str or Path, optional
        Where to write the bicycle file.

    Returns
    -------
    dict
        ``{"table": Path, "description": Path, "bicycle": Path}``.

    Raises
    ------
    FileExistsError
        A file exists and ``overwrite`` is False (nothing written).
    ValueError
        A bad suffix, unit, rate or column name.

    Examples
    --------
    >>> export_run(Run.from_arrays(np.zeros(3)), "ride.xlsx")
    Traceback (most recent call last):
    ...
    ValueError: the table must be a .csv or .parquet file, got 'ride.xlsx'
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in TABLE_SUFFIXES:
        raise ValueError(f"the table must be a .csv or .parquet file, got {str(path)!r}")
    if angle_unit not in ANGLE_UNITS:
        raise ValueError(f'angle_unit must be "rad" or "deg", got {angle_unit!r}')
    if not isinstance(run, Run):
        run = load_any(run)
    fs = float(run.fs if sample_rate is None else sample_rate)
    if not MIN_RATE <= fs <= MAX_RATE:
        raise ValueError(f"sample_rate must be in {MIN_RATE:g}-{MAX_RATE:g} Hz, got {fs!r}")
    desc_path = path.with_suffix(".toml")
    bike_path = Path(bicycle_path) if bicycle_path is not None else path.with_name(f"{path.stem}_bicycle.txt")
    check_targets([path, desc_path, bike_path], overwrite)

    u = angle_unit
    names = {"pull_force": "pull force [N]", "roll_angle": f"roll angle [{u}]",
             "steer_angle": f"steer angle [{u}]", "forward_speed": "forward speed [m/s]",
             "steer_torque": "steer torque [N m]", "roll_rate": f"roll rate [{u}/s]",
             "steer_rate": f"steer rate [{u}/s]"}
    unknown = sorted(set(columns or {}) - set(SIGNAL_KEYS))
    if unknown:
        raise ValueError(f"columns has unknown key(s) {unknown}; keys: {', '.join(SIGNAL_KEYS)}")
    names.update(columns or {})
    import pandas as pd  # deferred: only when a table is written

    used = [k for k in SIGNAL_KEYS if getattr(run, k) is not None]
    chosen = [names[k] for k in used] + ([time_column] if time_column is not None else [])
    if len(set(chosen)) != len(chosen) or not all(isinstance(c, str) and c.strip() for c in chosen):
        raise ValueError(f"column names must be distinct, non-empty texts, got {chosen}")
    data = {}
    if time_column is not None:
        data[time_column] = None
    factor = ANGLE_UNITS[u]
    for key, (kind, _) in SIGNAL_KEYS.items():
        x = getattr(run, key)
        if x is None:
            continue
        x = np.asarray(x, dtype=float)
        if not math.isclose(fs, run.fs, rel_tol=1e-12):
            x = resample(x, run.fs, fs)
        data[names[key]] = x / factor if kind.startswith("angle") else x
    n = len(data[names["roll_angle"]])
    if time_column is not None:
        data[time_column] = np.arange(n) / fs
    frame = pd.DataFrame(data)

    H = printed.H_FW_EQ_3_1 if run.H_fw is None else run.H_fw
    x, z = run.force_point if run.force_point is not None else force_point_for(run.parameters, H)
    text = _description_text(run, names, used, fs, u, time_column,
                             _relative(bike_path, desc_path.parent), (x, z),
                             from_thesis=run.H_fw is None)
    bike_text = bicycle_file.format_benchmark_file(
        run.parameters, header=f"Meijaard benchmark parameters of bicycle '{run.bicycle}' with rider "
                               f"'{run.rider}' (run {run.run_id}), SI units (m, kg, kg m^2, rad, m/s^2)")
    buf = io.BytesIO()
    if suffix == ".csv":
        buf.write(frame.to_csv(index=False).encode())
    else:
        frame.to_parquet(buf, engine="pyarrow", index=False)
    written = []
    try:
        for target, content in ((bike_path, bike_text.encode()), (desc_path, text.encode()),
                                (path, buf.getvalue())):
            existed = target.exists()
            with atomic_path(target, overwrite=overwrite) as tmp:
                tmp.write_bytes(content)
            if not existed:
                written.append(target)
    except BaseException:
        for p in written:
            with contextlib.suppress(OSError):
                p.unlink()
        raise
    return {"table": path, "description": desc_path, "bicycle": bike_path}


def template() -> str:
    """A commented TOML description to start from (``bikeid describe --template``).

    Returns
    -------
    str
        Every key of :data:`DESCRIPTION_KEYS`, explained; a valid description once the column
        names and the bicycle file are filled in.

    Examples
    --------
    >>> tomllib.loads(template())["signals"]["angle_unit"]
    'rad'
    """
    return _TEMPLATE


# --------------------------------------------------------------------------- private

_TEMPLATE = """\
# Description of a run table for bikeid (bikeid identify ride.csv reads ride.toml beside it,
# or the file given with --describe). Units: SI, angles in angle_unit.

[signals]
# the sample rate (Hz, 50-2000; resampled to 200 Hz for the identification) ...
sample_rate = 200.0
# ... or a time column in seconds (uniformly sampled) instead of sample_rate:
# time = "t [s]"

# column names of the table (spaces and a unit in brackets are fine; a bracketed unit must
# agree with angle_unit, N, N m or m/s)
pull_force = "pull force [N]"        # lateral pull force on the rear frame, N (required)
roll_angle = "roll angle [rad]"      # rad or deg (required)
steer_angle = "steer angle [rad]"    # rad or deg (required)
forward_speed = "forward speed [m/s]"  # m/s; or, without a speed column:  speed = 3.2
# steer_torque = "steer torque [N m]"  # optional, N m
# roll_rate = "roll rate [rad/s]"      # optional, angle_unit per second
# steer_rate = "steer rate [rad/s]"    # optional, angle_unit per second
angle_unit = "rad"                   # "rad" or "deg"

[bicycle]
# Meijaard benchmark parameters of bicycle + rigid rider: a BicycleParameters
# <Name>Benchmark.txt file (name = value or value+/-uncertainty lines), relative to this file ...
parameters = "ride_bicycle.txt"
# ... or inline:  [bicycle.parameters]  w = 1.02  c = 0.08  lam = 0.314159 ...
# where the pull force acts on the rear frame: [x, z] in m, benchmark frame (x forward from the
# rear contact point, z down: a point above the ground has z < 0); gives H_fw by eq 2-24
force_point = [0.3, -0.9]
# name = "MyBicycle"                 # optional; default from the file name

[run]                                # optional metadata
# run_id = 1
# rider = "Rider"
# date = 2011-02-24T18:28:23
# maneuver = "Balance With Disturbance"
# environment = "Treadmill"
"""


def _si_unit(key: str, angle_unit: str) -> str:
    kind = SIGNAL_KEYS[key][0]
    return kind.replace("angle", angle_unit)


def _check_unit_in_name(col: str, si: str, err, key: str, angle_unit: str) -> None:
    m = _UNIT_IN_NAME.search(col)
    if not m:
        return
    stated = m.group(1).strip()
    known = {u: sp for u, sp in _UNIT_SPELLINGS.items()}
    if stated.lower() in known.get(si, set()) or stated in known.get(si, set()):
        return
    # a recognised unit of the same kind that is not the one described, or a scaled one
    hint = ""
    if si in ("rad", "deg", "rad/s", "deg/s"):
        hint = f" (angle_unit = {angle_unit!r})"
    recognised = any(stated.lower() in sp for sp in known.values())
    scaled = stated.lower() in {"kn", "km/h", "kmh", "mm", "ms", "n mm", "kph", "mph"}
    if recognised or scaled:
        raise err(key, f"column {col!r} says its unit is {stated}, but this signal must be in {si}{hint}")


def _number(value, err, key, unit, lo, hi, what=None):
    label = f"{what} " if what else ""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise err(key, f"{label}must be a number ({unit}), got {value!r}")
    x = float(value)
    if not math.isfinite(x) or not lo <= x <= hi:
        raise err(key, f"{label}{x!r} {unit} is outside the plausible range {lo:g}-{hi:g} {unit}")
    return x


def _date_value(value, err) -> datetime:
    if isinstance(value, datetime):
        return value.replace(tzinfo=None)
    if isinstance(value, _date):
        return datetime(value.year, value.month, value.day)
    if isinstance(value, str):
        for parse in (datetime.fromisoformat, lambda s: datetime.strptime(s, "%d-%b-%Y %H:%M:%S")):
            with contextlib.suppress(ValueError):
                return parse(value.strip()).replace(tzinfo=None)
    raise err("run.date", f"must be a date such as 2011-02-24T18:28:23, got {value!r}")


def _read_frame(path: Path):
    import pandas as pd  # deferred: only when a table is read

    suffix = path.suffix.lower()
    try:
        if suffix == ".csv":
            # exact float parsing: pandas >= 3 by default, older versions when asked
            exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
            return pd.read_csv(path, **exact)
        return pd.read_parquet(path, engine="pyarrow")
    except ImportError as exc:
        raise RunFileError(path, None, f"reading Parquet needs pyarrow ({exc}); install it or "
                                       "write the table as CSV") from None
    except Exception as exc:  # pandas/pyarrow raise many kinds for a damaged file
        kind = "CSV" if suffix == ".csv" else "Parquet"
        raise RunFileError(path, None, f"is not a readable {kind} table: {type(exc).__name__}: "
                                       f"{' '.join(str(exc).split())}") from None


def _is_num(v) -> bool:
    return isinstance(v, (int, float, np.number)) and not isinstance(v, bool)


def _relative(target: Path, folder: Path) -> str:
    try:
        return target.resolve().relative_to(folder.resolve()).as_posix()
    except ValueError:
        return str(target.resolve())


def _toml_str(s: str) -> str:
    return json.dumps(s)  # a JSON string is a TOML basic string


def _description_text(run, names, used, fs, unit, time_column, bike_ref, point, from_thesis) -> str:
    lines = [f"# Description of {run.path.name if run.path else 'a run'} as a table, written by "
             "bikeid export (see bikeid describe --template for every key).", "", "[signals]"]
    if time_column is not None:
        lines.append(f"time = {_toml_str(time_column)}                # s")
    else:
        lines.append(f"sample_rate = {fs!r}                # Hz")
    for key in SIGNAL_KEYS:
        if key in used:
            lines.append(f"{key} = {_toml_str(names[key])}")
    lines += [f"angle_unit = {_toml_str(unit)}", "", "[bicycle]",
              f"parameters = {_toml_str(bike_ref)}"]
    if from_thesis:
        H = [float(h) for h in printed.H_FW_EQ_3_1]
        lines.append(f"# the point whose force map (eq 2-24) on this bicycle is the thesis's eq 3-1,\n"
                     f"# H_fw = [{H[0]!r}, {H[1]!r}] m (what the fit of the .mat export uses)")
    lines += [f"force_point = [{point[0]!r}, {point[1]!r}]   # [x, z] m, benchmark frame (z down)",
              f"name = {_toml_str(run.bicycle)}", "", "[run]", f"run_id = {int(run.run_id)}",
              f"rider = {_toml_str(run.rider)}",
              f"date = {run.datetime.replace(microsecond=0).isoformat()}",
              f"maneuver = {_toml_str(run.maneuver)}", f"environment = {_toml_str(run.environment)}"]
    return "\n".join(lines) + "\n"
