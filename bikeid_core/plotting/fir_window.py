"""Figure of the FIR window-length trade (no computation: arrays in, axes out)."""
from __future__ import annotations

import numpy as np

__all__ = ["plot_window_trade"]

_LABELS = {"k_phi_p": r"$k_{\phi p}$", "k_phi_d": r"$k_{\phi d}$", "k_delta_i": r"$k_{\delta i}$",
           "k_delta_d": r"$k_{\delta d}$"}


def plot_window_trade(panels: dict, axes=None):
    """Noise-free bias and spread over seeds of each gain against the FIR window length.

    One row per speed: left the noise-free bias (%), right the spread over the seeded runs
    with remnant (%), one line per gain against the last lag of the window (s); the
    automatic window is drawn as a star at its length.

    Parameters
    ----------
    panels : dict
        Row title -> ``{"length": array (n_w,) of window lengths (s), "bias": {gain: array
        (n_w,)}, "spread": {gain: array (n_w,)}, "auto": None or {"length": float, "bias":
        {gain: float}, "spread": {gain: float}}}`` (percent of the true gain).
    axes : array of Axes, shape (n_rows, 2), optional
        Axes to draw in.

    Returns
    -------
    ndarray of matplotlib Axes, shape (n_rows, 2)

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> p = {"2.2 m/s": {"length": [3.84, 10.0], "bias": {"k_delta_i": [36.0, 5.0]},
    ...                  "spread": {"k_delta_i": [3.0, 5.0]}, "auto": None}}
    >>> plot_window_trade(p).shape
    (1, 2)
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(len(panels), 2, figsize=(8.0, 2.8 * len(panels)), sharex=True, squeeze=False)
    axes = np.asarray(axes).reshape(len(panels), 2)
    for row, (title, p) in zip(axes, panels.items()):
        x = np.asarray(p["length"], dtype=float)
        for j, key in enumerate(("bias", "spread")):
            ax = row[j]
            for k, (gain, y) in enumerate(p[key].items()):
                line, = ax.plot(x, np.asarray(y, dtype=float), marker="o", label=_LABELS.get(gain, gain))
                if p.get("auto"):
                    ax.plot([p["auto"]["length"]], [p["auto"][key][gain]], marker="*", markersize=11,
                            linestyle="none", color=line.get_color(),
                            label="auto window" if k == 0 else None)
            ax.axhline(0.0, color="0.6", linewidth=0.8)
            ax.set_title(f"{title}: {'noise-free bias' if key == 'bias' else 'spread over seeds'}")
            ax.set_ylabel("% of true gain")
    for ax in axes[-1]:
        ax.set_xlabel("FIR window, last lag (s)")
    axes[0, 0].legend(fontsize="small")
    return axes
