"""Machine-checkable chapter results: ``results/<chapter>.json``.

Each chapter notebook ends with :func:`write_results`; tests and readers load
the numbers back with :func:`read_results`. Numpy arrays and scalars, complex
numbers (as ``[re, im]``) and nested dicts/lists are converted to plain JSON.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from bikeid_core.config import results_dir
from bikeid_core.files import write_text

__all__ = ["to_jsonable", "write_results", "read_results"]


def to_jsonable(obj: Any) -> Any:
    """Convert numpy / complex / nested containers to JSON-serialisable objects.

    Complex numbers become ``[re, im]``; non-finite floats raise ``ValueError``
    (JSON has no NaN and a NaN result is a bug to be fixed, not stored). Dict keys become
    strings; two keys that become the same string (``1`` and ``"1"``) raise ``ValueError``
    instead of one silently replacing the other.

    Parameters
    ----------
    obj : object
        Scalar, array or nested dict/list/tuple of them (or an object with ``__results__``).

    Examples
    --------
    >>> to_jsonable({"a": np.array([1.0, 2.0]), "z": 1 + 2j})
    {'a': [1.0, 2.0], 'z': [1.0, 2.0]}
    >>> to_jsonable({1: "a", "1": "b"})
    Traceback (most recent call last):
    ...
    ValueError: results keys '1' and '1' both become the JSON key '1'; one would be dropped silently: use one key type (e.g. str(run_id))
    """
    if hasattr(type(obj), "__results__"):  # e.g. report.missing.Unavailable
        return to_jsonable(obj.__results__())
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            key = str(k)
            if key in out:
                raise ValueError(f"results keys {k!r} and {key!r} both become the JSON key {key!r}; "
                                 "one would be dropped silently: use one key type (e.g. str(run_id))")
            out[key] = to_jsonable(v)
        return out
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (complex, np.complexfloating)):
        return [to_jsonable(float(obj.real)), to_jsonable(float(obj.imag))]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        value = float(obj)
        if not math.isfinite(value):
            raise ValueError(f"non-finite value {value!r} cannot be written to results")
        return value
    if obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot convert {type(obj).__name__} to JSON")


def write_results(chapter: str, data: dict) -> Path:
    """Write ``data`` to ``results/<chapter>.json`` and return the path.

    Parameters
    ----------
    chapter : str
        File stem, e.g. ``"system_description"``.
    data : dict
        Headline numbers of the chapter (see :func:`to_jsonable`).

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    TypeError
        ``chapter`` is not a str or ``data`` not a dict.
    ValueError
        An empty chapter name or one with a path separator; a value JSON cannot hold
        (:func:`to_jsonable`).

    >>> p = write_results("_doctest", {"x": 1.5})
    >>> read_results("_doctest")["x"]
    1.5
    >>> p.unlink()
    >>> write_results(5, {"x": 1.5})
    Traceback (most recent call last):
    ...
    TypeError: chapter must be the chapter's name (a str such as 'system_description'), got int 5
    """
    _check_chapter(chapter)
    if not isinstance(data, dict):
        raise TypeError(f"data must be a dict of the chapter's results, got {type(data).__name__}")
    path = results_dir() / f"{chapter}.json"
    # atomic: a killed process or a racing reader never sees a truncated file
    return write_text(path, json.dumps(to_jsonable(data), indent=2, sort_keys=True) + "\n", overwrite=True)


def read_results(chapter: str) -> dict:
    """Read ``results/<chapter>.json``; a missing file says which notebook writes it.

    Reading never creates the results folder (a mistyped ``BIKEID_RESULTS_DIR`` stays absent).

    Parameters
    ----------
    chapter : str
        File stem, e.g. ``"system_description"``.

    Returns
    -------
    dict

    Raises
    ------
    TypeError
        ``chapter`` is not a str.
    FileNotFoundError
        No such file (the message says which notebook writes it).
    ValueError
        The file is not valid JSON (e.g. half-written by a tool that does not write
        atomically); the message names the file.

    >>> read_results("_no_such_chapter")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    FileNotFoundError: .../_no_such_chapter.json does not exist: execute the '_no_such_chapter' notebook first ...
    """
    _check_chapter(chapter)
    path = results_dir(create=False) / f"{chapter}.json"
    if not path.exists():
        raise FileNotFoundError(
            f"{path} does not exist: execute the '{chapter}' notebook first "
            "(make test or make book writes it)"
        )
    text = path.read_text()
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path} is not valid JSON ({exc.msg} at line {exc.lineno}, column "
                         f"{exc.colno}; {len(text)} characters): the file is truncated or was "
                         f"edited; execute the '{chapter}' notebook again to rewrite it") from None
    return data


def _check_chapter(chapter) -> None:
    if not isinstance(chapter, str):
        raise TypeError(f"chapter must be the chapter's name (a str such as 'system_description'), "
                        f"got {type(chapter).__name__} {chapter!r}")
    if not chapter or "/" in chapter or "\\" in chapter or chapter in (".", ".."):
        raise ValueError(f"invalid chapter name {chapter!r}")
