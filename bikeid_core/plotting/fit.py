"""Figures of the parametric-fitting chapter (no computation: arrays in, axes out)."""
from __future__ import annotations

import numpy as np

__all__ = ["plot_steer_fit", "plot_impulse", "plot_covariances", "plot_contributions",
           "plot_reduction_vaf", "plot_method_fits", "missing_panel"]

_LABELS = {
    "k_phi_p": r"$k_{\phi p}$", "k_phi_i": r"$k_{\phi i}$", "k_phi_d": r"$k_{\phi d}$",
    "k_phi_dd": r"$k_{\phi dd}$", "k_delta_p": r"$k_{\delta p}$", "k_delta_i": r"$k_{\delta i}$",
    "k_delta_d": r"$k_{\delta d}$", "k_delta_dd": r"$k_{\delta dd}$",
}


def plot_steer_fit(t, measured, fir_response, model, ax=None, window=None):
    """Measured, FIR and parametric steer angle against time (Fig 4-9).

    Parameters
    ----------
    t : array_like, shape (N,)
        Time (s).
    measured, fir_response, model : array_like, shape (N,)
        Steer angles (rad).
    ax : matplotlib Axes, optional
    window : (float, float), optional
        Time window to show (s).

    Returns
    -------
    matplotlib Axes

    >>> ax = plot_steer_fit(np.arange(3.0), np.zeros(3), np.zeros(3), np.zeros(3))
    """
    import matplotlib.pyplot as plt

    ax = ax or plt.subplots(figsize=(8, 3.2))[1]
    t = np.asarray(t)
    sel = slice(None) if window is None else (t >= window[0]) & (t <= window[1])
    ax.plot(t[sel], np.degrees(np.asarray(measured)[sel]), color="0.75", lw=0.8, label="measured")
    ax.plot(t[sel], np.degrees(np.asarray(fir_response)[sel]), "k", lw=1.2, label="FIR model")
    ax.plot(t[sel], np.degrees(np.asarray(model)[sel]), "C3--", lw=1.2, label="parametric model")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(r"steer angle $\delta$ (deg)")
    ax.legend(loc="upper right", ncol=3)
    return ax


def plot_impulse(tau, g_fir, responses, axes=None, labels=("roll", "steer")):
    """FIR and parametric impulse responses of roll and steer (Fig 4-10).

    Parameters
    ----------
    tau : array_like, shape (M,)
        Lag (s).
    g_fir : array_like, shape (M, 2)
        FIR impulse responses of roll and steer (rad/(N s)).
    responses : dict of str -> ndarray (M, 2)
        Parametric model impulse responses (rad/(N s)), by label.
    axes : two matplotlib Axes, optional
    labels : (str, str), optional

    Returns
    -------
    ndarray of Axes

    >>> axs = plot_impulse(np.arange(3.0), np.zeros((3, 2)), {"m": np.zeros((3, 2))})
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 1, figsize=(7, 4.8), sharex=True)
    g_fir = np.asarray(g_fir)
    for i, ax in enumerate(axes):
        ax.plot(tau, g_fir[:, i], "k", lw=1.2, label="FIR model")
        for j, (name, y) in enumerate(responses.items()):
            ax.plot(tau, np.asarray(y)[:, i], f"C{j + 3}--", lw=1.2, label=name)
        ax.set_ylabel(f"{labels[i]} (rad/(N s))")
    axes[-1].set_xlabel("time (s)")
    axes[0].legend(loc="upper right")
    return axes


def plot_covariances(matrices, names_list, titles, axes=None):
    """Normalised covariance matrices of a reduction sequence (Figs 4-11..4-14).

    Each panel has its own symmetric colour scale, ``[-m, m]`` with ``m`` the
    largest ``|entry|`` of that matrix (printed in the panel title), so that the
    structure of every step is visible.

    Parameters
    ----------
    matrices : list of ndarray (p_i, p_i)
        Normalised covariances (eq 4-43, dimensionless).
    names_list : list of sequence of str
        Gain names per matrix.
    titles : list of str
    axes : sequence of Axes, optional

    Returns
    -------
    list of Axes

    >>> axs = plot_covariances([np.eye(2)], [("k_phi_p", "k_phi_d")], ["a"])
    """
    import matplotlib.pyplot as plt

    n = len(matrices)
    if axes is None:
        ncol = min(n, 4)
        nrow = -(-n // ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(2.6 * ncol, 2.7 * nrow), squeeze=False,
                                 layout="constrained")
        axes = list(axes.ravel())
        for ax in axes[n:]:
            ax.set_visible(False)
    for ax, P, names, title in zip(axes, matrices, names_list, titles):
        m = float(np.abs(P).max()) or 1.0
        im = ax.imshow(np.asarray(P) / m, cmap="RdBu_r", vmin=-1, vmax=1)
        lab = [_LABELS.get(k, k) for k in names]
        ax.set_xticks(range(len(names)), lab, rotation=90, fontsize=8)
        ax.set_yticks(range(len(names)), lab, fontsize=8)
        ax.set_title(f"{title}\nmax |entry| {m:.1e}", fontsize=8)
        ax.grid(False)
    plt.colorbar(im, ax=axes[:n], shrink=0.8, label="normalised covariance / panel max (-)")
    return axes[:n]


def plot_contributions(t, roll, steer, contributions, axes=None):
    """Impulse response of roll, steer and the steer torque split by gain (Fig 4-15).

    Parameters
    ----------
    t : array_like, shape (M,)
        Time (s).
    roll, steer : array_like, shape (M,)
        Roll and steer response (rad/(N s)).
    contributions : dict of str -> ndarray (M,)
        Torque contribution per gain and ``"total"`` (N m/(N s)).
    axes : three Axes, optional

    Returns
    -------
    ndarray of Axes

    >>> axs = plot_contributions(np.arange(3.0), np.zeros(3), np.zeros(3), {"total": np.zeros(3)})
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(3, 1, figsize=(7, 6.5), sharex=True)
    axes[0].plot(t, roll, "k")
    axes[0].set_ylabel(r"$\phi$ (rad/(N s))")
    axes[1].plot(t, steer, "k")
    axes[1].set_ylabel(r"$\delta$ (rad/(N s))")
    for name, y in contributions.items():
        if name == "total":
            axes[2].plot(t, y, "k", lw=2, label="total")
        else:
            axes[2].plot(t, y, lw=1.2, label=_LABELS.get(name, name))
    axes[2].set_ylabel(r"$T_{\delta,u}$ (N m/(N s))")
    axes[2].set_xlabel("time (s)")
    axes[2].legend(ncol=3, fontsize=8)
    return axes


def plot_reduction_vaf(sequences, ax=None):
    """VAF against number of parameters for several reduction sequences.

    Parameters
    ----------
    sequences : dict of str -> (n_params list, vaf list)
    ax : Axes, optional

    Returns
    -------
    Axes

    >>> ax = plot_reduction_vaf({"greedy": ([8, 7], [97.0, 96.0])})
    """
    import matplotlib.pyplot as plt

    ax = ax or plt.subplots(figsize=(6, 3.2))[1]
    for i, (name, (n, v)) in enumerate(sequences.items()):
        ax.plot(n, v, "o-", color=f"C{i}", label=name)
    ax.set_xlabel("number of free parameters")
    ax.set_ylabel("VAF vs FIR response (%)")
    ax.invert_xaxis()
    ax.legend()
    return ax


def plot_method_fits(t, steer, models, f, psd, coherence, axes=None, window=(10.0, 30.0), f_max=20.0):
    """Each method's steer fit beside its residual spectra and the residuals' coherence.

    Parameters
    ----------
    t : array_like, shape (N,)
        Time (s).
    steer : array_like, shape (N,)
        Measured steer angle (rad).
    models : dict of str -> array_like, shape (N,)
        Model steer angle (rad) per method.
    f : array_like, shape (n_f,)
        Frequencies (Hz).
    psd : dict of str -> array_like, shape (n_f, 2)
        One-sided PSD of each method's roll and steer residual (rad^2/Hz).
    coherence : dict of str -> array_like, shape (n_f,)
        Squared coherence of each method's roll and steer residual (-).
    axes : sequence of 3 matplotlib Axes, optional
    window : (float, float), optional
        Time window of the fit panel (s).
    f_max : float, optional
        Upper frequency shown (Hz).

    Returns
    -------
    ndarray of matplotlib Axes, shape (3,)

    Examples
    --------
    >>> t = np.arange(100) / 10; f = np.linspace(0.1, 5, 50)
    >>> ax = plot_method_fits(t, np.zeros(100), {"a": np.zeros(100)}, f, {"a": np.ones((50, 2))},
    ...                       {"a": np.zeros(50)})
    >>> len(ax)
    3
    """
    import matplotlib.pyplot as plt  # deferred on purpose: the package imports without a display

    if axes is None:
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.4), gridspec_kw={"width_ratios": [1.6, 1, 1]})
    axes = np.asarray(axes)
    t = np.asarray(t)
    sel = (t >= window[0]) & (t <= window[1])
    axes[0].plot(t[sel], np.degrees(np.asarray(steer)[sel]), color="0.7", lw=0.8, label="measured")
    f = np.asarray(f)
    fs = (f > 0) & (f <= f_max)
    for i, (name, y) in enumerate(models.items()):
        axes[0].plot(t[sel], np.degrees(np.asarray(y)[sel]), f"C{i}", lw=1.1, label=name)
        P = np.asarray(psd[name])
        axes[1].semilogy(f[fs], P[fs, 0], f"C{i}-", lw=1.0, label=f"{name}: roll")
        axes[1].semilogy(f[fs], P[fs, 1], f"C{i}--", lw=1.0, label=f"{name}: steer")
        axes[2].plot(f[fs], np.asarray(coherence[name])[fs], f"C{i}", lw=1.0, label=name)
    axes[0].set_xlabel("time (s)")
    axes[0].set_ylabel(r"steer angle $\delta$ (deg)")
    axes[0].legend(loc="upper right", fontsize="small")
    axes[1].set_xlabel("frequency (Hz)")
    axes[1].set_ylabel(r"residual PSD (rad$^2$/Hz)")
    axes[1].legend(fontsize="x-small")
    axes[2].set_xlabel("frequency (Hz)")
    axes[2].set_ylabel("squared coherence roll-steer")
    axes[2].set_ylim(0, 1)
    axes[2].legend(fontsize="small")
    return axes


def missing_panel(missing, ax=None):
    """An empty panel saying which measured runs a figure needs (the no-data build's figure).

    Parameters
    ----------
    missing : sequence of int
        Run ids that are missing.
    ax : matplotlib Axes, optional
        Axes to draw into (a new 6 x 1.5 in figure by default).

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> missing_panel([105]).texts[0].get_text()
    'needs run 105'
    """
    import matplotlib.pyplot as plt  # deferred on purpose: the package imports without a display

    ax = ax or plt.subplots(figsize=(6, 1.5))[1]
    ax.text(0.5, 0.5, f"needs run {', '.join(str(r) for r in missing)}", ha="center", va="center")
    ax.set_axis_off()
    return ax
