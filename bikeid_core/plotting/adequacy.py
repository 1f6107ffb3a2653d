"""Figures of the chapter "Does the model fit the rider?": arrays in, axes out, no computation.

* :func:`compare_plot` -- measured and model roll and steer angle, each part of the run in its
  own colour (MATLAB ``compare``);
* :func:`correlation_plot` -- input-residual cross-correlations with their Bartlett bands
  (MATLAB ``resid``);
* :func:`spectrum_plot` -- residual power spectra of roll and steer.
"""
from __future__ import annotations

import numpy as np

__all__ = ["compare_plot", "correlation_plot", "spectrum_plot"]


def compare_plot(t, measured, models: dict, split_s=None, axes=None):
    """Measured and model angles against time, roll above steer.

    Parameters
    ----------
    t : array_like, shape (N,)
        Time (s).
    measured : array_like, shape (N, 2)
        Measured roll and steer angle (rad).
    models : dict of str -> array_like, shape (N, 2)
        Model responses (rad) by label.
    split_s : float, optional
        Where the run is cut in two parts (s): a vertical line.
    axes : sequence of two matplotlib Axes, optional

    Returns
    -------
    list of matplotlib Axes

    Examples
    --------
    >>> ax = compare_plot(np.arange(3.0), np.zeros((3, 2)), {"model": np.zeros((3, 2))}, split_s=1.0)
    >>> len(ax)
    2
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    t = np.asarray(t)
    M = np.degrees(np.asarray(measured))
    for c, (ax, lab) in enumerate(zip(axes, (r"roll $\phi$ (deg)", r"steer $\delta$ (deg)"))):
        ax.plot(t, M[:, c], color="0.7", lw=0.8, label="measured")
        for i, (name, y) in enumerate(models.items()):
            ax.plot(t, np.degrees(np.asarray(y)[:, c]), color=f"C{i}", lw=1.0, ls="--" if i else "-", label=name)
        if split_s is not None:
            ax.axvline(split_s, color="k", lw=0.8, ls=":")
        ax.set_ylabel(lab)
    axes[0].legend(loc="upper right", ncol=1 + len(models), fontsize=8)
    axes[-1].set_xlabel("time (s)")
    return list(axes)


def correlation_plot(lags_s, r: dict, band: dict, axes=None):
    """Cross-correlation of the pull force and each channel's residual, with the 95 % band.

    Parameters
    ----------
    lags_s : array_like, shape (L,)
        Lags (s), the force leading.
    r : dict of str -> array_like, shape (L,)
        Correlations per channel (``"roll"``, ``"steer"``).
    band : dict of str -> float
        Half-width of the 95 % band per channel (``1.96`` Bartlett standard deviations).
    axes : sequence of matplotlib Axes, optional

    Returns
    -------
    list of matplotlib Axes

    Examples
    --------
    >>> ax = correlation_plot([0.0, 0.05], {"roll": [0.1, 0.0]}, {"roll": 0.2})
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, len(r), figsize=(8, 3), sharey=True, squeeze=False)
        axes = axes[0]
    lags_s = np.asarray(lags_s)
    for ax, (name, rc) in zip(axes, r.items()):
        ax.fill_between(lags_s, -band[name], band[name], color="C0", alpha=0.15, label="95 % band (Bartlett)")
        ax.stem(lags_s, rc, basefmt=" ", markerfmt="k.", linefmt="k-")
        ax.set_title(f"pull force -> {name} residual")
        ax.set_xlabel("lag (s)")
    axes[0].set_ylabel("cross-correlation (-)")
    axes[0].legend(loc="upper right", fontsize=8)
    return list(axes)


def spectrum_plot(f, psd: dict, ax=None):
    """Residual power spectral densities.

    Parameters
    ----------
    f : array_like, shape (F,)
        Frequency (Hz).
    psd : dict of str -> array_like, shape (F,)
        PSD per label (rad^2/Hz).
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> ax = spectrum_plot([0.1, 1.0], {"roll": [1e-4, 1e-5]})
    """
    import matplotlib.pyplot as plt

    ax = ax or plt.subplots(figsize=(7, 3.2))[1]
    f = np.asarray(f)
    for name, p in psd.items():
        ax.loglog(f[1:], np.asarray(p)[1:], label=name)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(r"PSD (rad$^2$/Hz)")
    ax.legend(fontsize=8)
    return ax
