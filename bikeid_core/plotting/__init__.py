"""Figures: helpers for the book and the command (no computation here: they take arrays, return axes).

:func:`set_style` is called once at the top of each notebook.
"""
from __future__ import annotations

__all__ = ["set_style"]


def set_style() -> None:
    """Set the book-wide matplotlib style (size, grid, fonts).

    >>> set_style()
    """
    import matplotlib as mpl

    mpl.rcParams.update(
        {
            "figure.figsize": (7.0, 4.0),
            "figure.dpi": 100,
            "savefig.dpi": 100,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "axes.spines.top": False,
            "axes.spines.right": False,
            "legend.frameon": False,
            "font.size": 10,
        }
    )
