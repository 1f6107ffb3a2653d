"""Figure of one identified run (``bikeid identify``): arrays in, figure out, no computation.

The roll and the steer angle against time (measured, FIR model, parametric model) above the
impulse responses of roll and steer (FIR model and parametric model), the layout of thesis
Figs 4-9 and 4-10 in one figure (the roll panel when the roll traces are given: the direct
method fits both angles). The figure is a :class:`matplotlib.figure.Figure` made
without pyplot, so a command-line run or a batch worker needs no display and keeps no
global figure state.
"""
from __future__ import annotations

import io

import numpy as np

from bikeid_core.plotting.fit import plot_impulse, plot_steer_fit

__all__ = ["identification_figure", "figure_png"]


def identification_figure(t, steer, steer_fir, steer_model, tau, g_fir, g_model, title: str = "",
                          model_label: str = "parametric model", roll=None, roll_fir=None, roll_model=None):
    """Roll and steer fit and impulse responses of one run.

    Parameters
    ----------
    t : array_like, shape (N,)
        Time (s).
    steer, steer_fir, steer_model : array_like, shape (N,)
        Measured steer angle, FIR model response and parametric model response (rad).
    tau : array_like, shape (M,)
        Lag (s) of the impulse responses.
    g_fir, g_model : array_like, shape (M, 2)
        Impulse responses of roll and steer, FIR and parametric (rad/(N s)).
    title : str, optional
        Figure title.
    model_label : str, optional
        Legend label of the parametric model in the impulse-response panels.
    roll, roll_fir, roll_model : array_like, shape (N,), optional
        Measured roll angle, FIR model and parametric model response (rad): a roll panel above
        the steer panel (all three or none).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = identification_figure(np.arange(3.0), np.zeros(3), np.zeros(3), np.zeros(3),
    ...                             np.arange(2.0), np.zeros((2, 2)), np.zeros((2, 2)), "run")
    >>> len(fig.axes)
    3
    >>> z = np.zeros(3)
    >>> len(identification_figure(np.arange(3.0), z, z, z, np.arange(2.0), np.zeros((2, 2)),
    ...                           np.zeros((2, 2)), roll=z, roll_fir=z, roll_model=z).axes)
    4
    """
    from matplotlib.figure import Figure

    with_roll = roll is not None
    if with_roll and (roll_fir is None or roll_model is None):
        raise ValueError("roll, roll_fir and roll_model go together: give all three or none")
    fig = Figure(figsize=(8.0, 10.0 if with_roll else 7.5), layout="constrained")
    ratios = [1.2, 1.2, 1, 1] if with_roll else [1.2, 1, 1]
    axes = fig.subplots(len(ratios), 1, gridspec_kw={"height_ratios": ratios})
    if with_roll:
        plot_steer_fit(t, roll, roll_fir, roll_model, ax=axes[0])
        axes[0].set_ylabel(r"roll angle $\phi$ (deg)")
        axes[0].sharex(axes[1])
        axes = axes[1:]
    plot_steer_fit(t, steer, steer_fir, steer_model, ax=axes[0])
    plot_impulse(tau, g_fir, {model_label: g_model}, axes=axes[1:])
    axes[1].sharex(axes[2])
    if title:
        fig.suptitle(title)
    return fig


def figure_png(fig, dpi: int = 100) -> bytes:
    """The figure rendered as PNG bytes (written by the caller through ``bikeid_core.files``).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    dpi : int, optional
        Resolution (dots per inch).

    Returns
    -------
    bytes

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> figure_png(Figure(figsize=(1, 1)))[:4]
    b'\\x89PNG'
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()
