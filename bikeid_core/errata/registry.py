"""Errata of the thesis: a registry of checks, each computing its own evidence.

Every inconsistency found in de Lange (2011) -- a typo in an equation, a number
that cannot be reproduced, a caption that names the wrong variable -- is an
:class:`Erratum` (where it is, what is printed, what the book uses) with a
zero-argument check function that returns :class:`Evidence`. The checks call
the package functions that produced the chapter's numbers (``rider``, ``loop``,
``design``, ``signals``, ``perturbators``, ``literature`` ...), so the page of
errata is re-computed at every build.

A candidate that turns out not to be an error stays in the registry with
``confirmed=False`` ("dismissed"). Checks that need measured data are
registered with ``needs_data=True``; when the run is missing and
:func:`bikeid_core.config.require_data` is False they are reported as
"not checked" instead of failing.

The ids are the ones the chapters use in the ``"errata"`` lists of their
``results/<chapter>.json``.

Examples
--------
>>> check("eq-5-6-N-T-fs").confirmed
True
>>> ERRATA["eq-5-6-N-T-fs"].location
'eq 5-6'
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from bikeid_core import config
from bikeid_core.results import to_jsonable

__all__ = [
    "Erratum",
    "Evidence",
    "ERRATA",
    "erratum",
    "check",
    "check_all",
    "status",
    "to_records",
    "key_numbers",
    "for_chapter",
]



@dataclass(frozen=True)
class Erratum:
    """One registered erratum (or candidate) of the thesis.

    Parameters
    ----------
    id : str
        Short slug, the same as in the chapter's results ``"errata"`` list.
    location : str
        Where in the thesis (equation, table, figure, section).
    printed : str
        What the thesis prints.
    used : str
        What the book uses instead (or "as printed" for a dismissed candidate).
    chapter : str
        Results name of the book chapter that deals with it (e.g. ``"experiment_design"``).
    func : callable
        Zero-argument check returning :class:`Evidence`.
    needs_data : bool
        True when the check needs a measured run.
    """

    id: str
    location: str
    printed: str
    used: str
    chapter: str
    func: Callable[[], "Evidence"] = field(repr=False, compare=False)
    needs_data: bool = False


@dataclass
class Evidence:
    """Outcome of one check.

    Parameters
    ----------
    confirmed : bool or None
        True: the inconsistency is real; False: the candidate is dismissed;
        None: not checked (measured data missing).
    summary : str
        One sentence with the computed numbers.
    numbers : dict
        The key computed numbers (JSON-serialisable after :func:`to_jsonable`).
    """

    confirmed: bool | None
    summary: str
    numbers: dict = field(default_factory=dict)

    @property
    def status(self) -> str:
        """``"confirmed"``, ``"dismissed"`` or ``"not checked"``."""
        if self.confirmed is None:
            return "not checked"
        return "confirmed" if self.confirmed else "dismissed"


class _Registry(dict):
    """Ordered dict id -> Erratum with a short repr (the API page shows it)."""

    def __repr__(self):
        return f"<errata registry: {len(self)} items>"


#: Ordered registry id -> :class:`Erratum` (order of registration = order on the page).
ERRATA: dict[str, Erratum] = _Registry()


def erratum(*, id: str, location: str, printed: str, used: str, chapter: str, needs_data: bool = False):
    """Decorator registering a zero-argument check function in :data:`ERRATA`.

    Parameters
    ----------
    id, location, printed, used, chapter : str
        See :class:`Erratum`.
    needs_data : bool
        The check loads a measured run (reported "not checked" when it is missing).

    Returns
    -------
    callable
        The decorator; it returns the function unchanged.

    Examples
    --------
    >>> @erratum(id="_doctest", location="nowhere", printed="1 + 1 = 3", used="2", chapter="none")
    ... def _c():
    ...     return Evidence(1 + 1 != 3, f"1 + 1 = {1 + 1}", {"sum": 2})
    >>> check("_doctest").status
    'confirmed'
    >>> _ = ERRATA.pop("_doctest")
    """
    if not id or not isinstance(id, str):
        raise ValueError(f"erratum id must be a non-empty string, got {id!r}")

    def register(func):
        if id in ERRATA:
            raise ValueError(f"erratum id {id!r} is already registered (by {ERRATA[id].func.__name__}); "
                             "choose another id")
        if not callable(func):
            raise ValueError(f"erratum {id!r}: the check must be a function, got {type(func).__name__}")
        ERRATA[id] = Erratum(id=id, location=location, printed=printed, used=used, chapter=chapter,
                             func=func, needs_data=needs_data)
        return func

    return register


def check(id: str, include_data: bool = True) -> Evidence:
    """Run the check of one erratum.

    Parameters
    ----------
    id : str
        A key of :data:`ERRATA`.
    include_data : bool
        False: report checks that need measured data as "not checked" without loading it.

    Returns
    -------
    Evidence
        ``numbers`` converted to plain JSON types.

    Raises
    ------
    ValueError
        Unknown id.
    FileNotFoundError
        Measured data missing while ``BIKEID_REQUIRE_DATA`` is set.

    Examples
    --------
    >>> check("sec-5-9-delta-t").numbers["dt_from_fs_s"]
    0.005
    """
    if id not in ERRATA:
        raise ValueError(f"unknown erratum id {id!r}; registered ids: {', '.join(ERRATA)}")
    e = ERRATA[id]
    if e.needs_data and not include_data:
        return Evidence(None, "not checked: measured data excluded (include_data=False)", {})
    try:
        ev = e.func()
    except FileNotFoundError as exc:
        if not e.needs_data or config.require_data():
            raise
        # the file's name, not the folder of the machine that built the page (the book shows it)
        name = Path(exc.filename).name if getattr(exc, "filename", None) else "00105.mat"
        return Evidence(None, f"not checked: run 105 missing ({name} not found where runs are looked up; "
                              "set BIKEID_DATA_DIR to its folder)", {})
    if not isinstance(ev, Evidence):
        raise TypeError(f"check of {id!r} returned {type(ev).__name__}, expected Evidence")
    if ev.confirmed is not None:
        ev.confirmed = bool(ev.confirmed)
    ev.numbers = to_jsonable(ev.numbers)
    return ev


def check_all(include_data: bool = True):
    """Run every registered check.

    Parameters
    ----------
    include_data : bool
        False: skip the checks that need measured data (reported "not checked").

    Returns
    -------
    pandas.DataFrame
        One row per erratum in registry order; columns ``id, chapter, location,
        printed, used, confirmed, status, evidence, numbers``.
    """
    import pandas as pd

    rows = []
    for eid, e in ERRATA.items():
        ev = check(eid, include_data=include_data)
        rows.append({"id": eid, "chapter": e.chapter, "location": e.location, "printed": e.printed,
                     "used": e.used, "confirmed": ev.confirmed, "status": ev.status,
                     "evidence": ev.summary, "numbers": ev.numbers})
    return pd.DataFrame(rows, columns=["id", "chapter", "location", "printed", "used", "confirmed",
                                       "status", "evidence", "numbers"])


def status(table) -> dict:
    """Counts of ``confirmed``, ``dismissed`` and ``not checked`` in a :func:`check_all` table.

    Parameters
    ----------
    table : pandas.DataFrame
        Output of :func:`check_all`.

    Returns
    -------
    dict[str, int]
    """
    counts = table["status"].value_counts()
    return {k: int(counts.get(k, 0)) for k in ("confirmed", "dismissed", "not checked")}


def to_records(table) -> list[dict]:
    """The ``results/errata.json`` entries of a :func:`check_all` table.

    Parameters
    ----------
    table : pandas.DataFrame
        Output of :func:`check_all`.

    Returns
    -------
    list of dict
        Keys ``id, location, printed, used, confirmed, status, evidence, numbers, chapter``.
    """
    cols = ["id", "location", "printed", "used", "confirmed", "status", "evidence", "numbers", "chapter"]
    return [{c: to_jsonable(r[c]) for c in cols} for r in table.to_dict(orient="records")]


def key_numbers(numbers: dict, max_items: int = 6) -> str:
    """Short text of the scalar (and short list) entries of ``Evidence.numbers``, for tables.

    Parameters
    ----------
    numbers : dict
        ``Evidence.numbers`` (nested dicts are flattened one level, ``outer.inner``).
    max_items : int
        Keep at most this many entries.

    Returns
    -------
    str

    Examples
    --------
    >>> key_numbers({"N": 32768, "T": 163.84, "f": [0.2, 0.62], "d": {"a": 1.23456}})
    'N = 32768; T = 163.8; f = [0.2, 0.62]; d.a = 1.235'
    """
    def fmt(v):
        if isinstance(v, bool) or isinstance(v, str):
            return str(v)
        if isinstance(v, (int, np.integer)):
            return str(int(v))
        if isinstance(v, (float, np.floating)):
            return f"{float(v):.4g}"
        if isinstance(v, (list, tuple)) and len(v) <= 4 and all(isinstance(x, (int, float)) for x in v):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        return None

    items = []
    for k, v in numbers.items():
        if isinstance(v, dict):
            items += [(f"{k}.{k2}", fmt(v2)) for k2, v2 in v.items()]
        else:
            items.append((k, fmt(v)))
    kept = [(k, v) for k, v in items if v is not None][:max_items]
    return "; ".join(f"{k} = {v}" for k, v in kept)


def for_chapter(chapter: str, include_data: bool = True) -> list[dict]:
    """Check and return the errata of one chapter, as records for ``results/<chapter>.json``.

    This is how a chapter shows its errata: the registry is the only place an erratum is
    written, the notebook asks for its chapter's items.

    Parameters
    ----------
    chapter : str
        Results name of the chapter (``"parametric_fitting"``, the ``chapter`` of :class:`Erratum`).
    include_data : bool
        False: checks that need measured data are reported "not checked".

    Returns
    -------
    list of dict
        One record per erratum in registry order, keys ``id, location, printed, used,
        confirmed, status, evidence, numbers, chapter``.

    Raises
    ------
    ValueError
        No erratum is registered for ``chapter``.

    Examples
    --------
    >>> [r["id"] for r in for_chapter("input_signals")][:1]
    ['app-b-sampling-rate']
    """
    ids = [eid for eid, e in ERRATA.items() if e.chapter == chapter]
    if not ids:
        known = sorted({e.chapter for e in ERRATA.values()})
        raise ValueError(f"no errata registered for chapter {chapter!r}; chapters: {', '.join(known)}")
    out = []
    for eid in ids:
        e, ev = ERRATA[eid], check(eid, include_data=include_data)
        out.append({"id": eid, "location": e.location, "printed": e.printed, "used": e.used,
                    "confirmed": ev.confirmed, "status": ev.status, "evidence": ev.summary,
                    "numbers": ev.numbers, "chapter": e.chapter})
    return out
