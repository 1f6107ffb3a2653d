"""Figures of the FIR-identification chapter (thesis Fig 4-3, 4-6, 4-16, 4-17): arrays in, axes out.

Each takes the arrays of one run, as computed by :mod:`bikeid_core.ident.fir`; handed the
stand-in of a missing run (:class:`bikeid_core.unavailable.Unavailable`) it returns it, which the
book shows as a short "needs run ..." note.

Examples
--------
>>> import numpy as np
>>> tau = np.arange(4) / 200.0
>>> g = np.ones((4, 2))
>>> fir_models(tau, g, g).shape
(2,)
"""
from __future__ import annotations

import numpy as np

from bikeid_core.plotting.data import decomposition, impulse_responses, pulse_detail, remnant_psd, scaling
from bikeid_core.unavailable import needs_data

__all__ = ["fir_models", "steer_decomposition", "remnant_spectra", "pulse", "scaling_by_run"]


@needs_data
def fir_models(tau, g_raw, g, ylim_factor: float = 2.0):
    """Raw and smoothed FIR models (thesis Fig 4-3), y-limits at ``ylim_factor`` x the smoothed peak.

    Parameters
    ----------
    tau : array_like, shape (n,)
        Lags (s).
    g_raw, g : array_like, shape (n, 2)
        Raw and smoothed coefficients, roll and steer (rad/(N s)).
    ylim_factor : float, default 2.0
        Axis limit as a multiple of the largest smoothed coefficient.

    Returns
    -------
    ndarray of matplotlib Axes, shape (2,)
    """
    axes = impulse_responses(tau, g_raw, g)
    g = np.asarray(g)
    for ax, i in zip(axes, (0, 1)):
        lim = ylim_factor * np.max(np.abs(g[:, i]))
        ax.set_ylim(-lim, lim)
    return axes


@needs_data
def steer_decomposition(t, steer, steer_fir, w):
    """Measured steer angle, FIR response and remnant of one run (thesis Fig 4-6).

    Parameters
    ----------
    t : array_like, shape (N,)
        Time (s).
    steer, steer_fir : array_like, shape (N,)
        Measured steer angle and the FIR model's response (rad).
    w : array_like, shape (N,)
        Lateral force (N).

    Returns
    -------
    ndarray of matplotlib Axes
    """
    return decomposition(t, steer, steer_fir, w)


@needs_data
def remnant_spectra(spectrum):
    """Welch PSD of the roll and steer remnants of one run.

    Parameters
    ----------
    spectrum : tuple of ndarray
        ``(f, psd)`` of :meth:`bikeid_core.ident.fir.RunFIR.remnant_spectrum` (Hz, rad^2/Hz).

    Returns
    -------
    matplotlib Axes
    """
    return remnant_psd(*spectrum)


@needs_data
def pulse(t, w, steer, scal: dict, k: int = 0):
    """One pulse of a run with its integrated impulse and first steer peak (thesis Fig 4-16).

    Parameters
    ----------
    t, w, steer : array_like, shape (N,)
        Time (s), lateral force (N), steer angle (rad) of the pre-processed run.
    scal : dict
        Its :func:`~bikeid_core.ident.pulses.linear_scaling` (``pulses``, ``peak_index``,
        ``impulse`` in N s, ``peak`` in rad).
    k : int, default 0
        Pulse index.

    Returns
    -------
    ndarray of matplotlib Axes
    """
    return pulse_detail(t, w, steer, scal["pulses"][k], scal["peak_index"][k], scal["impulse"][k], scal["peak"][k])


def scaling_by_run(scal: dict, ax=None):
    """First steer peak against net impulse for every run, with the trend lines (thesis Fig 4-17).

    Parameters
    ----------
    scal : dict of int to dict
        Run id -> :func:`~bikeid_core.ident.pulses.linear_scaling` (``impulse`` N s, ``peak`` rad,
        ``slope`` rad/(N s), ``intercept`` rad).
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
    """
    import matplotlib.pyplot as plt  # deferred: pyplot only when a figure is drawn

    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 4.0))
    for k, (rid, s) in enumerate(scal.items()):
        scaling(s["impulse"], s["peak"], s["slope"], s["intercept"], ax=ax, label=f"run {rid}", color=f"C{k}")
    if not scal:
        ax.set_title("no run available")
    return ax
