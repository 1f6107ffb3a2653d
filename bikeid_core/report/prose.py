"""Numbers in the prose of a chapter: formatted in the package, glued for ``{glue:text}``.

A notebook computes its numbers with the package, formats them with :func:`fmt` (``n/a`` for a
:class:`~bikeid_core.report.missing.Unavailable` stand-in, so the no-data build renders) and glues
them with :func:`glue_all`; the markdown refers to them as ``{glue:text}`name```.

Examples
--------
>>> fmt(2.5888, ".2f")
'2.59'
"""
from __future__ import annotations

from bikeid_core.report.missing import Unavailable

__all__ = ["glue_all", "fmt", "says"]


def glue_all(values: dict, prefix: str | None = None) -> dict:
    """Glue each entry of ``values`` (myst-nb, not displayed) for ``{glue:text}`` in the prose.

    Parameters
    ----------
    values : dict of str to str
        Name -> formatted value (format in the report helper, so a missing run glues ``n/a``).
    prefix : str, optional
        Glue names become ``<prefix>_<key>``.

    Returns
    -------
    dict
        ``values``, unchanged.
    """
    from myst_nb import glue  # deferred on purpose: the book's tool, only needed in a notebook

    for key, value in values.items():
        glue(f"{prefix}_{key}" if prefix else key, value, display=False)
    return values


def fmt(value, spec: str = "") -> str:
    """Format a number for the prose, ``n/a`` for an :class:`Unavailable` stand-in.

    Glue the result (a string) and reference it without a format spec: myst-nb cannot apply a
    spec such as ``:.2f`` to a stand-in.

    Parameters
    ----------
    value : number or Unavailable
        Value to format (a numpy scalar is converted first).
    spec : str, optional
        Format specification, as for :func:`format` (e.g. ``".2f"``).

    Examples
    --------
    >>> fmt(3.14159, ".2f"), fmt(Unavailable([105]), ".2f")
    ('3.14', 'n/a')
    """
    if isinstance(value, Unavailable):
        return "n/a"
    if hasattr(value, "item"):  # numpy scalar or 0-d array
        value = value.item()
    return format(value, spec)


def says(flag, yes: str, no: str) -> str:
    """The word the prose uses for a check's outcome, ``n/a`` for an :class:`Unavailable` stand-in.

    Parameters
    ----------
    flag : bool or Unavailable
        The outcome.
    yes, no : str
        The words for True and False.

    Returns
    -------
    str

    >>> says(True, "agrees", "does not agree"), says(Unavailable([105])["agree"], "agrees", "does not agree")
    ('agrees', 'n/a')
    """
    if isinstance(flag, Unavailable):
        return "n/a"
    return yes if flag else no
