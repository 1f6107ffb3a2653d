"""Figure helpers for the literature appendices A, C and E (no computation here).

Every function takes precomputed arrays and returns the matplotlib axes it drew on.
"""
from __future__ import annotations

import numpy as np

__all__ = ["bode", "add_phase", "time_histories"]


def bode(omega, responses: dict, axes=None, deg_wrap: bool = False, mag_ylabel="magnitude [dB]"):
    """Magnitude (dB) and phase (deg) against angular frequency.

    Parameters
    ----------
    omega : array_like, shape (n,)
        Angular frequency [rad/s].
    responses : dict[str, array_like]
        Label -> complex frequency response, shape (n,). A dict value that is a
        tuple ``(H, style)`` passes ``style`` (a dict of line keywords) to ``plot``.
    axes : sequence of two Axes, optional
        Magnitude and phase axes; created when omitted.
    deg_wrap : bool
        Wrap the phase to (-180, 180] instead of unwrapping it.
    mag_ylabel : str
        Label of the magnitude axis.

    Returns
    -------
    tuple of two Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> ax = bode(np.logspace(-1, 1, 5), {"1/s": 1 / (1j * np.logspace(-1, 1, 5))})
    >>> len(ax)
    2
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True, figsize=(7.0, 5.5))
    ax_m, ax_p = axes
    for label, H in responses.items():
        style = {}
        if isinstance(H, tuple):
            H, style = H
        H = np.asarray(H, dtype=complex)
        ph = np.angle(H) if deg_wrap else np.unwrap(np.angle(H))
        ax_m.semilogx(omega, 20 * np.log10(np.abs(H)), label=label, **style)
        ax_p.semilogx(omega, np.rad2deg(ph), label=label, **style)
    ax_m.set_ylabel(mag_ylabel)
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("angular frequency $\\omega$ [rad/s]")
    ax_m.legend(fontsize=8)
    return ax_m, ax_p


def add_phase(ax, omega, responses: dict, ylim=None, **style):
    """Add phase curves (deg, unwrapped) to an existing phase axis, restarting its colour cycle.

    Used to overlay the same responses with a delay (dashed) on a :func:`bode` plot.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The phase axis (second axis returned by :func:`bode`).
    omega : array_like, shape (n,)
        Angular frequency [rad/s].
    responses : dict[str, array_like]
        Label -> complex frequency response, shape (n,) (labels are not shown).
    ylim : tuple of float, optional
        Phase limits [deg].
    **style
        Line keywords; default dashed, width 0.8.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> w = np.logspace(-1, 1, 5)
    >>> ax = bode(w, {"1/s": 1 / (1j * w)})
    >>> add_phase(ax[1], w, {"1/s": np.exp(-1j * w) / (1j * w)}, ylim=(-720, 0)) is ax[1]
    True
    """
    style = {"ls": "--", "lw": 0.8, **style}
    ax.set_prop_cycle(None)
    for H in responses.values():
        ax.semilogx(omega, np.rad2deg(np.unwrap(np.angle(np.asarray(H, dtype=complex)))), **style)
    if ylim is not None:
        ax.set_ylim(*ylim)
    return ax


def time_histories(t, top: dict, bottom: dict, top_ylabel: str, bottom_ylabel: str, axes=None):
    """Two stacked time plots sharing the time axis (Fig C-2 style).

    Parameters
    ----------
    t : array_like, shape (n,)
        Time [s].
    top, bottom : dict[str, array_like]
        Label -> signal, shape (n,).
    top_ylabel, bottom_ylabel : str
        Axis labels with units.
    axes : sequence of two Axes, optional

    Returns
    -------
    tuple of two Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> ax = time_histories([0, 1], {"a": [0, 1]}, {"b": [1, 0]}, "a [-]", "b [-]")
    >>> len(ax)
    2
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True, figsize=(7.0, 5.0))
    for label, y in top.items():
        axes[0].plot(t, y, label=label, lw=0.8)
    for label, y in bottom.items():
        axes[1].plot(t, y, label=label, lw=0.8)
    axes[0].set_ylabel(top_ylabel)
    axes[1].set_ylabel(bottom_ylabel)
    axes[1].set_xlabel("time $t$ [s]")
    axes[0].legend(fontsize=8)
    axes[1].legend(fontsize=8)
    return axes[0], axes[1]
