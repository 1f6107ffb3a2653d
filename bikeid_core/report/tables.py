"""Side-by-side tables: our numbers next to the thesis's, with the difference.

The book shows every reproduced number beside its reference. These helpers build those
tables (pandas DataFrames) so that notebooks do not repeat the bookkeeping. They compute
only differences; the numbers themselves come from the modelling modules.
"""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pandas as pd

__all__ = ["side_by_side", "matrix_side_by_side"]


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
