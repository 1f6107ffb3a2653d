"""Validation at the boundary: one small layer for the package's public functions.

Each checker takes the argument's *name* and value and either returns the value in canonical
form (a float, an int, a float array of the right shape) or raises a :class:`ValueError` /
:class:`TypeError` whose message names the argument, the value received and what is expected.
Public functions call these once, on entry; internal code trusts its inputs.

Examples
--------
>>> positive("fs", 200)
200.0
>>> positive("fs", "200")
Traceback (most recent call last):
...
TypeError: fs must be a real number, got str '200'
>>> finite_array("w", [1.0, float("nan")])
Traceback (most recent call last):
...
ValueError: w must be finite; it has 1 NaN/inf value(s) (first at index 1)
"""
from __future__ import annotations

import math
import numbers
from typing import Iterable, Sequence

import numpy as np

__all__ = ["real", "positive", "integer", "choice", "finite_array", "vector", "band", "nonempty", "describe"]


def describe(value) -> str:
    """Type and (shortened) repr of ``value``, for error messages.

    Parameters
    ----------
    value : object
        Any value.

    Examples
    --------
    >>> describe("200")
    "str '200'"
    """
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{type(value).__name__} {text}"


def real(name: str, value, lo: float | None = None, hi: float | None = None, *,
         lo_open: bool = False, hi_open: bool = False, unit: str = "") -> float:
    """Return ``value`` as a finite float in ``[lo, hi]`` (open ends when ``lo_open``/``hi_open``).

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : real number
        Python or numpy real scalar (``bool`` and strings are refused); a 0-d or size-1 array
        is refused too: a vector where a scalar is expected is a mistake to report.
    lo, hi : float, optional
        Allowed range.
    lo_open, hi_open : bool
        Exclude the bound itself.
    unit : str
        Unit for the message (``"m/s"``).

    Returns
    -------
    float

    Examples
    --------
    >>> real("v", 3.2, 0.5, 12.0, unit="m/s")
    3.2
    >>> real("v", 0.1, 0.5, 12.0, unit="m/s")
    Traceback (most recent call last):
    ...
    ValueError: v must be in [0.5, 12.0] m/s, got 0.1
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {describe(value)}")
    x = float(value)
    u = f" {unit}" if unit else ""
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x!r}")
    bad_lo = lo is not None and (x <= lo if lo_open else x < lo)
    bad_hi = hi is not None and (x >= hi if hi_open else x > hi)
    if bad_lo or bad_hi:
        left = "(" if lo_open else "["
        right = ")" if hi_open or hi is None else "]"
        rng = f"{left}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{right}"
        raise ValueError(f"{name} must be in {rng}{u}, got {x!r}")
    return x


def positive(name: str, value, unit: str = "") -> float:
    """Return ``value`` as a finite float > 0 (see :func:`real`).

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : real number
        Value to check (see :func:`real`).
    unit : str, optional
        Unit for the message (``"Hz"``).

    Examples
    --------
    >>> positive("fs", 0.0)
    Traceback (most recent call last):
    ...
    ValueError: fs must be in (0, inf), got 0.0
    """
    return real(name, value, 0, None, lo_open=True, unit=unit)


def integer(name: str, value, lo: int | None = None, hi: int | None = None) -> int:
    """Return ``value`` as an ``int`` in ``[lo, hi]``; a float with a fraction is refused.

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : int or integral float
        Value to check; ``bool`` is refused.
    lo, hi : int, optional
        Allowed range (inclusive).

    Examples
    --------
    >>> integer("seed", 3)
    3
    >>> integer("run_id", 105.9)
    Traceback (most recent call last):
    ...
    TypeError: run_id must be an integer, got float 105.9
    """
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be an integer, got {describe(value)}")
    if isinstance(value, numbers.Integral):
        n = int(value)
    elif isinstance(value, numbers.Real) and math.isfinite(float(value)) and float(value).is_integer():
        n = int(value)
    else:
        raise TypeError(f"{name} must be an integer, got {describe(value)}")
    if (lo is not None and n < lo) or (hi is not None and n > hi):
        raise ValueError(f"{name} must be in [{lo}, {hi}], got {n}")
    return n


def choice(name: str, value, options: Iterable):
    """Return ``value`` if it is one of ``options``.

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : object
        Value to check.
    options : iterable
        Allowed values.

    Examples
    --------
    >>> choice("delay", "pade", ("none", "pade", "exact"))
    'pade'
    >>> choice("delay", "foo", ("none", "pade"))
    Traceback (most recent call last):
    ...
    ValueError: delay must be one of 'none', 'pade', got 'foo'
    """
    opts = tuple(options)
    try:
        ok = value in opts
    except TypeError:
        ok = False
    if not ok:
        raise ValueError(f"{name} must be one of {', '.join(repr(o) for o in opts)}, got {value!r}")
    return value


def finite_array(name: str, value, *, ndim: int | None = None, shape: Sequence[int | None] | None = None,
                 min_len: int | None = None, allow_nonfinite: bool = False) -> np.ndarray:
    """Return ``value`` as a real float array, checking finiteness, dimension and shape.

    Parameters
    ----------
    name : str
        Argument name for the message.
    value : array_like
        Real numbers (complex, object and string arrays are refused).
    ndim : int, optional
        Required number of dimensions (no silent ``ravel``).
    shape : sequence of int or None, optional
        Required shape; ``None`` entries are free.
    min_len : int, optional
        Minimum length of the first axis.
    allow_nonfinite : bool
        Accept NaN/inf (the caller handles them).

    Returns
    -------
    numpy.ndarray of float

    Examples
    --------
    >>> finite_array("y", [[1, 2], [3, 4]], shape=(None, 2)).shape
    (2, 2)
    >>> finite_array("w", [[1.0, 2.0]], ndim=1)
    Traceback (most recent call last):
    ...
    ValueError: w must be 1-D, got shape (1, 2)
    """
    try:
        arr = np.asarray(value)
    except Exception as exc:  # ragged lists and the like
        raise TypeError(f"{name} must be an array of real numbers, got {describe(value)} ({exc})") from None
    if arr.dtype.kind == "c":
        raise TypeError(f"{name} must be real, got a complex array (dtype {arr.dtype})")
    if arr.dtype.kind not in "biuf":
        raise TypeError(f"{name} must be an array of real numbers, got dtype {arr.dtype}")
    arr = arr.astype(float, copy=False)
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-D, got shape {arr.shape}")
    if shape is not None:
        if arr.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, arr.shape)):
            want = "(" + ", ".join("any" if s is None else str(s) for s in shape) + ")"
            raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    if min_len is not None and (arr.ndim == 0 or arr.shape[0] < min_len):
        raise ValueError(f"{name} needs at least {min_len} samples, got shape {arr.shape}")
    if not allow_nonfinite:
        bad = ~np.isfinite(arr)
        if bad.any():
            first = np.unravel_index(int(np.argmax(bad)), arr.shape) if arr.ndim else ()
            where = first[0] if len(first) == 1 else tuple(int(i) for i in first)
            raise ValueError(f"{name} must be finite; it has {int(bad.sum())} NaN/inf value(s) "
                             f"(first at index {where})")
    return arr


def vector(name: str, value, n: int | None = None) -> np.ndarray:
    """Return a finite 1-D float array (of length ``n`` when given).

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : array_like
        Real numbers, 1-D.
    n : int, optional
        Required length.

    Examples
    --------
    >>> vector("gains", [1, 2, 3], n=3)
    array([1., 2., 3.])
    """
    return finite_array(name, value, shape=(n,) if n is not None else None, ndim=1)


def band(name: str, value, lo: float = 0.0, hi: float | None = None, unit: str = "Hz") -> tuple[float, float]:
    """Return a frequency band ``(f_lo, f_hi)`` with ``lo <= f_lo < f_hi <= hi``.

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : (float, float)
        Band ``(low, high)`` in ``unit``.
    lo, hi : float, optional
        Allowed range of both ends, in ``unit`` (``hi`` None: no upper limit).
    unit : str, optional
        Unit for the message.

    Examples
    --------
    >>> band("band", (0.2, 4.0))
    (0.2, 4.0)
    >>> band("band", (4.0, 0.2))
    Traceback (most recent call last):
    ...
    ValueError: band must be (low, high) with low < high Hz, got (4.0, 0.2)
    """
    try:
        a, b = value
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a pair (low, high) in {unit}, got {describe(value)}") from None
    a = real(f"{name}[0]", a, lo, hi, unit=unit)
    b = real(f"{name}[1]", b, lo, hi, unit=unit)
    if not a < b:
        raise ValueError(f"{name} must be (low, high) with low < high {unit}, got {(a, b)}")
    return a, b


def nonempty(name: str, value) -> tuple:
    """Return ``value`` as a non-empty tuple.

    Parameters
    ----------
    name : str
        Argument name used in the message.
    value : iterable
        Values; not empty.

    Examples
    --------
    >>> nonempty("seeds", [0, 1])
    (0, 1)
    >>> nonempty("seeds", ())
    Traceback (most recent call last):
    ...
    ValueError: seeds must not be empty
    """
    try:
        t = tuple(value)
    except TypeError:
        raise TypeError(f"{name} must be a sequence, got {describe(value)}") from None
    if not t:
        raise ValueError(f"{name} must not be empty")
    return t
