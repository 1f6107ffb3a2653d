"""Side-by-side tables: our numbers next to the thesis's, with the difference; and readable digits.

The book shows every reproduced number beside its reference. These helpers build those
tables (pandas DataFrames) so that notebooks do not repeat the bookkeeping. They compute
only differences; the numbers themselves come from the modelling modules. A table is shown
with :func:`readable`: significant digits (``11.92``, not ``11.915929``), whole numbers as
such, a dash for a missing entry; the DataFrame itself (and the results JSON) keeps every digit.
"""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pandas as pd

__all__ = ["side_by_side", "matrix_side_by_side", "significant", "readable"]


def side_by_side(ours: Mapping[str, float], reference: Mapping[str, float], *,
                 labels: Sequence[str] = ("ours", "thesis"), relative: bool = True,
                 unit: str | None = None) -> pd.DataFrame:
    """One row per quantity: ours, the reference, the difference and the relative difference.

    Parameters
    ----------
    ours : mapping of str to float
        Our values, keyed by quantity name.
    reference : mapping of str to float
        Reference values (e.g. printed in the thesis); keys missing here give NaN.
    labels : pair of str, optional
        Column names of the two value columns.
    relative : bool, optional
        Add ``relative`` = (ours - reference) / ``|reference|`` (NaN where the reference is 0).
    unit : str, optional
        Appended to the value column names, e.g. ``"m/s"``.

    Returns
    -------
    pandas.DataFrame
        Index: the keys of ``ours``; columns: the two labels, ``difference`` and, if asked,
        ``relative``.

    Examples
    --------
    >>> t = side_by_side({"v_w": 4.29238}, {"v_w": 4.292382}, unit="m/s")
    >>> list(t.columns)
    ['ours (m/s)', 'thesis (m/s)', 'difference', 'relative']
    >>> bool(abs(t.loc["v_w", "difference"]) < 1e-5)
    True
    """
    a, b = (f"{lab} ({unit})" if unit else lab for lab in labels)
    rows = {}
    for key, value in ours.items():
        ref = reference.get(key, np.nan)
        row = {a: float(value), b: float(ref), "difference": float(value) - float(ref)}
        if relative:
            row["relative"] = (float(value) - float(ref)) / abs(float(ref)) if ref not in (0, 0.0) else np.nan
        rows[key] = row
    return pd.DataFrame.from_dict(rows, orient="index")


def matrix_side_by_side(ours: Mapping[str, np.ndarray], reference: Mapping[str, np.ndarray], *,
                        row_names: Sequence[str] = ("phi", "delta"),
                        col_names: Sequence[str] = ("phi", "delta")) -> pd.DataFrame:
    """Entries of several matrices, ours vs reference, in long form.

    Parameters
    ----------
    ours, reference : mapping of str to array_like, shape (n, m)
        Matrices keyed by name (e.g. ``"M"``, ``"C1"``); the shapes must agree.
    row_names, col_names : sequence of str, optional
        Labels of the matrix rows and columns.

    Returns
    -------
    pandas.DataFrame
        One row per entry (index ``"M[phi,delta]"`` etc.) with columns ``ours``,
        ``thesis``, ``difference``, ``relative``.

    Examples
    --------
    >>> t = matrix_side_by_side({"M": [[1.0, 2.0], [2.0, 4.0]]}, {"M": [[1.0, 2.1], [2.1, 4.0]]})
    >>> t.shape
    (4, 4)
    """
    flat_ours, flat_ref = {}, {}
    for name, A in ours.items():
        A = np.asarray(A, dtype=float)
        R = np.asarray(reference[name], dtype=float)
        if A.shape != R.shape:
            raise ValueError(f"matrix {name}: shape {A.shape} differs from the reference's {R.shape}")
        for i, r in enumerate(row_names[: A.shape[0]]):
            for j, c in enumerate(col_names[: A.shape[1]]):
                flat_ours[f"{name}[{r},{c}]"] = A[i, j]
                flat_ref[f"{name}[{r},{c}]"] = R[i, j]
    return side_by_side(flat_ours, flat_ref)


def significant(x, digits: int = 4) -> str:
    """A number with ``digits`` significant digits, for a table cell.

    Whole numbers print as such (``32768``, not ``3.277e+04``), numbers at or beyond
    ``10**digits`` are rounded to whole numbers up to ``1e9`` (``12345.6`` -> ``12346``), very small or
    very large ones use an exponent; NaN and None print as an em dash; anything that is not a
    number is printed as is.

    Parameters
    ----------
    x : object
        The cell.
    digits : int, default 4
        Significant digits, >= 1.

    Returns
    -------
    str

    Examples
    --------
    >>> [significant(v) for v in (11.915929, 0.000103129, 32768.0, 123456.7, 1.260528e-09, float("nan"), "tau0")]
    ['11.92', '0.0001031', '32768', '123457', '1.261e-09', '—', 'tau0']
    >>> significant(True), significant(-4.275055, 3)
    ('True', '-4.28')
    """
    if x is None:
        return "—"
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
        return str(x)
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    x = float(x)
    if not np.isfinite(x):
        return "—" if np.isnan(x) else str(x)
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    if 10.0 ** digits <= abs(x) < 1e9:
        return f"{x:.0f}"
    return f"{x:.{int(digits)}g}"


def readable(table: pd.DataFrame, digits: int = 4, percent: Sequence[str] = ()):
    """A table for the page: every number with ``digits`` significant digits (:func:`significant`).

    Parameters
    ----------
    table : pandas.DataFrame
        Any table; its values are not changed, only their display.
    digits : int, default 4
        Significant digits, >= 1.
    percent : sequence of str, optional
        Columns holding fractions to show as percentages with one decimal (``0.037`` -> ``3.7%``).

    Returns
    -------
    pandas.io.formats.style.Styler

    Examples
    --------
    >>> t = readable(pd.DataFrame({"b": [11.915929], "err": [0.0370023]}), percent=["err"])
    >>> "11.92" in t.to_html() and "3.7%" in t.to_html()
    True
    """
    if not isinstance(table, pd.DataFrame):  # e.g. the stand-in of a missing run: shown as it is
        return table
    digits = int(digits)
    if digits < 1:
        raise ValueError(f"digits must be >= 1, got {digits}")
    fmt = {c: (lambda x, d=digits: significant(x, d)) for c in table.columns}
    for c in percent:
        if c not in table.columns:
            raise ValueError(f"percent column {c!r} is not in the table; columns: {list(table.columns)}")
        fmt[c] = lambda x: "—" if x is None or (isinstance(x, float) and np.isnan(x)) else f"{100 * x:.1f}%"
    return table.style.format(fmt)
