"""Published identification results, read strictly from the package's data.

:func:`read_schwab2013` reads ``schwab2013_identified_gains.csv`` (in
:func:`bikeid_core.config.shipped_data_dir`, package data of the wheel): the final identified
rider gains of Schwab et al. (2013) for fifteen treadmill runs at five speeds, the reduced
four-gain model {k_phi_p, k_phi_d, k_delta_i, k_delta_d} of thesis Table 4-1 (sign convention
``u = +K y``, SI units) and the VAF of each fit. The reader is strict: the header must be
exactly :data:`SCHWAB2013_COLUMNS`, there must be 15 rows with distinct run ids and finite
values, each speed must lie within :data:`GROUP_TOLERANCE` of one of
:data:`SCHWAB2013_SPEEDS` with three runs per speed, and by default the file's sha256 must be
:data:`SCHWAB2013_SHA256` (the transcription documented in the folder's ``README.md``).

References
----------
Schwab, de Lange, Happee & Moore (2013), Proc. IMechE Part K 227(4):390-406 (the table of
identified gains; transcribed from moorepants/RiderID, ``data/ResultsvKFromPeter19dec2012.txt``).

Examples
--------
>>> table = read_schwab2013()
>>> len(table), int(table["run"].iloc[0]), float(table["k_delta_i"].iloc[-1])
(15, 248, 617.1)
>>> sorted(set(table["speed_group"]))
[2.2, 3.2, 4.3, 6.0, 7.4]
"""
from __future__ import annotations

import csv
import hashlib
import math
from pathlib import Path

import numpy as np
import pandas as pd

from bikeid_core import config
from bikeid_core.models.rider import FOUR_GAINS

__all__ = [
    "SCHWAB2013_FILE",
    "SCHWAB2013_COLUMNS",
    "SCHWAB2013_SPEEDS",
    "SCHWAB2013_SHA256",
    "GROUP_TOLERANCE",
    "schwab2013_path",
    "read_schwab2013",
    "speed_group",
]

#: File name of the published gains in :func:`bikeid_core.config.shipped_data_dir`.
SCHWAB2013_FILE = "schwab2013_identified_gains.csv"
#: Exact header of the file.
SCHWAB2013_COLUMNS = ("run", "speed_m_s", *FOUR_GAINS, "vaf_percent")
#: Nominal speeds (m/s) of the five groups of three runs.
SCHWAB2013_SPEEDS = (2.2, 3.2, 4.3, 6.0, 7.4)
#: A run belongs to a group when its speed is within this distance (m/s) of the nominal speed.
GROUP_TOLERANCE = 0.15
#: sha256 of the transcription documented in the shipped folder's ``README.md``.
SCHWAB2013_SHA256 = "4147f7849d3344331b165a45ff2137666da77e2ac25352193e4f9008108d5a77"


def schwab2013_path() -> Path:
    """Path of ``schwab2013_identified_gains.csv`` (package data, :func:`bikeid_core.config.shipped_data_dir`).

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> schwab2013_path().name
    'schwab2013_identified_gains.csv'
    """
    return config.shipped_data_dir() / SCHWAB2013_FILE


def speed_group(speed: float) -> float:
    """Nominal speed (m/s) of the group a run speed belongs to.

    Parameters
    ----------
    speed : float
        Measured mean speed of a run (m/s).

    Returns
    -------
    float
        One of :data:`SCHWAB2013_SPEEDS`.

    Raises
    ------
    ValueError
        When the speed is not within :data:`GROUP_TOLERANCE` of a nominal speed.

    Examples
    --------
    >>> speed_group(4.27)
    4.3
    """
    try:
        v = float(speed)
    except (TypeError, ValueError):
        raise ValueError(f"speed must be a real number (m/s), got {speed!r}") from None
    nominal = np.asarray(SCHWAB2013_SPEEDS)
    d = np.abs(nominal - v)
    if not math.isfinite(v) or d.min() > GROUP_TOLERANCE:
        raise ValueError(f"speed {speed!r} m/s is not within {GROUP_TOLERANCE} m/s of a nominal speed "
                         f"{SCHWAB2013_SPEEDS}")
    return float(nominal[int(np.argmin(d))])


def read_schwab2013(path: str | Path | None = None, verify: bool = True) -> pd.DataFrame:
    """Read the published gains of the fifteen runs, refusing anything unexpected.

    Parameters
    ----------
    path : str or Path, optional
        The CSV file; default :func:`schwab2013_path`.
    verify : bool, optional
        Check the file's sha256 against :data:`SCHWAB2013_SHA256` (default True).

    Returns
    -------
    pandas.DataFrame, shape (15, 8)
        Columns :data:`SCHWAB2013_COLUMNS` in file order (``run`` int; speed m/s; gains
        in N m/rad, N m s/rad, N m/(rad s), N m s/rad; VAF %) and ``speed_group``
        (nominal speed, m/s), in file order.

    Raises
    ------
    FileNotFoundError
        When the file does not exist.
    ValueError
        With the file name and the problem: checksum mismatch, wrong header, wrong number
        of rows or fields, non-numeric or non-finite values, duplicate runs, speeds outside
        the groups or groups without three runs, VAF outside [0, 100] %.

    Examples
    --------
    >>> t = read_schwab2013()
    >>> t.loc[t["run"] == 251, ["speed_m_s", "k_delta_i"]].values.tolist()
    [[4.27, 211.79]]
    """
    path = schwab2013_path() if path is None else Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"published gains file not found: {path}")
    raw = path.read_bytes()
    if verify:
        digest = hashlib.sha256(raw).hexdigest()
        if digest != SCHWAB2013_SHA256:
            raise ValueError(f"{path}: sha256 {digest} differs from the documented transcription "
                             f"{SCHWAB2013_SHA256} (verify=False to read it anyway)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not UTF-8 text ({exc})") from None
    rows = list(csv.reader(text.splitlines()))
    if not rows or tuple(rows[0]) != SCHWAB2013_COLUMNS:
        raise ValueError(f"{path}: header must be {','.join(SCHWAB2013_COLUMNS)}, got "
                         f"{','.join(rows[0]) if rows else '(empty file)'}")
    body = rows[1:]
    if len(body) != 15:
        raise ValueError(f"{path}: expected 15 data rows, got {len(body)}")
    records = []
    for i, row in enumerate(body, start=2):
        if len(row) != len(SCHWAB2013_COLUMNS):
            raise ValueError(f"{path}, line {i}: expected {len(SCHWAB2013_COLUMNS)} fields, got {len(row)}")
        try:
            run = int(row[0])
            values = [float(x) for x in row[1:]]
        except ValueError:
            raise ValueError(f"{path}, line {i}: non-numeric field in {row}") from None
        if not all(math.isfinite(x) for x in values):
            raise ValueError(f"{path}, line {i}: non-finite value in {row}")
        if not 0.0 <= values[-1] <= 100.0:
            raise ValueError(f"{path}, line {i}: vaf_percent must be in [0, 100] %, got {values[-1]}")
        try:
            group = speed_group(values[0])
        except ValueError as exc:
            raise ValueError(f"{path}, line {i}: {exc}") from None
        records.append([run, *values, group])
    table = pd.DataFrame(records, columns=[*SCHWAB2013_COLUMNS, "speed_group"])
    dup = table["run"][table["run"].duplicated()].tolist()
    if dup:
        raise ValueError(f"{path}: duplicate run id(s) {dup}")
    counts = table["speed_group"].value_counts()
    bad = {float(k): int(n) for k, n in counts.items() if n != 3}
    if bad or len(counts) != len(SCHWAB2013_SPEEDS):
        raise ValueError(f"{path}: each of the speeds {SCHWAB2013_SPEEDS} m/s must have three runs, "
                         f"got {dict(sorted((float(k), int(n)) for k, n in counts.items()))}")
    return table
