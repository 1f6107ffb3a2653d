"""Figures drawn by python-control of the systems in :mod:`bikeid_core.models.systems` (no computation)."""
from __future__ import annotations

import numpy as np

__all__ = ["bode_figure"]


def bode_figure(G, *marks, omega=None, title: str = "identified closed loop: pull force w (N) to phi, delta (rad)"):
    """Bode plot of a closed loop (python-control's ``bode_plot``), with frequencies marked.

    Parameters
    ----------
    G : control.StateSpace
        E.g. ``Identification.closed_loop()`` (input ``w``, outputs ``phi``, ``delta``).
    *marks : sequence of float
        Frequencies (rad/s) marked with a dotted line in every panel, e.g. the crossings of
        :func:`bikeid_core.ident.stability.loop_margins`.
    omega : array_like, optional
        Frequencies (rad/s); default ``logspace(-1, 2, 400)``.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import control
    >>> fig = bode_figure(control.ss(-1.0, 1.0, 1.0, 0.0), [1.0])   # doctest: +SKIP
    >>> len(fig.axes)                                                # doctest: +SKIP
    2
    """
    import control  # deferred: python-control is a heavy import

    omega = np.logspace(-1, 2, 400) if omega is None else np.asarray(omega, dtype=float)
    fig = control.bode_plot(G, omega, title=title).figure
    for ax in fig.axes:
        for w in (w for m in marks for w in m):
            ax.axvline(w, color="0.6", lw=0.8, ls=":")
    fig.set_size_inches(8, 5)
    return fig
