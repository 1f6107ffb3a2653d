"""FIR identification chapter, last section: the window-length trade, as a table, figure and prose numbers.

The study is :func:`bikeid_core.design.fir_window.window_trade` (synthetic runs of known
gains); the figure is :func:`bikeid_core.plotting.fir_window.plot_window_trade`. The
synthetic runs use run 105's bicycle and remnant, so every helper here is decorated with
:func:`bikeid_core.report.missing.needs_data` and passes a missing run 105 through.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core.data.published import read_schwab2013
from bikeid_core.design import fir_window as study
from bikeid_core.design.validation import truth_by_speed
from bikeid_core.models.rider import FOUR_GAINS
from bikeid_core.ident import fir
from bikeid_core.report.missing import is_missing, needs_data
from bikeid_core.plotting.fir_window import plot_window_trade
from bikeid_core.report.prose import fmt

__all__ = ["window_trade", "trade_table", "trade_panels", "plot_trade", "trade_numbers"]


@needs_data
def window_trade(run105, speeds=(2.2, 7.4), seeds=(1, 2, 3, 4, 5), windows=study.WINDOWS) -> dict:
    """Run the window-length study at the chapter's speeds (the truth: the 2013 paper's group means).

    Parameters
    ----------
    run105 : bikeid_core.data.loader.Run or Unavailable
        Run 105 (only checked for presence: the synthetic runs use its bicycle and remnant).
    speeds : sequence of float, default (2.2, 7.4)
        Speed groups (m/s) of :func:`bikeid_core.design.validation.truth_by_speed`.
    seeds : sequence of int, default (1, 2, 3, 4, 5)
        Seeds of the runs with remnant.
    windows : sequence, default :data:`bikeid_core.design.fir_window.WINDOWS`
        FIR windows.

    Returns
    -------
    dict
        :func:`bikeid_core.design.fir_window.window_trade`.
    """
    return study.window_trade(truth_by_speed(read_schwab2013()), speeds=speeds, windows=windows, seeds=seeds)


@needs_data
def trade_table(trade: dict) -> pd.DataFrame:
    """Noise-free bias, bias and spread over seeds per speed, window and gain (percent of the truth).

    Parameters
    ----------
    trade : dict
        :func:`window_trade`.

    Returns
    -------
    pandas.DataFrame
        Index (speed, window); columns the window length (s), the identified loop's decay time
        (s) and, per gain, ``bias noise-free``, ``bias`` and ``spread`` (%).
    """
    rows = []
    for v, row in trade["by_speed"].items():
        for label, e in row["windows"].items():
            r = {"v (m/s)": v, "window": label, "last lag (s)": e["length_s"],
                 "identified decay to 1 % (s)": e["identified_decay_s"]}
            for g in FOUR_GAINS:
                r[(g, "bias noise-free (%)")] = e[g]["bias_noise_free_pct"]
                r[(g, "bias (%)")] = e[g]["bias_pct"]
                r[(g, "spread (%)")] = e[g]["spread_pct"]
            rows.append(r)
    t = pd.DataFrame(rows).set_index(["v (m/s)", "window"])
    t.columns = pd.MultiIndex.from_tuples([c if isinstance(c, tuple) else (c, "") for c in t.columns])
    return t


@needs_data
def trade_panels(trade: dict) -> dict:
    """The arrays of :func:`bikeid_core.plotting.fir_window.plot_window_trade`.

    Parameters
    ----------
    trade : dict
        :func:`window_trade`.

    Returns
    -------
    dict
        Row title -> ``length``, ``bias`` (noise-free), ``spread`` and ``auto``.
    """
    out = {}
    for v, row in trade["by_speed"].items():
        fixed = {k: e for k, e in row["windows"].items() if k != "auto"}
        order = sorted(fixed, key=lambda k: fixed[k]["length_s"])
        auto = row["windows"].get("auto")
        out[f"{v} m/s"] = {
            "length": [fixed[k]["length_s"] for k in order],
            "bias": {g: [fixed[k][g]["bias_noise_free_pct"] for k in order] for g in FOUR_GAINS},
            "spread": {g: [fixed[k][g]["spread_pct"] for k in order] for g in FOUR_GAINS},
            "auto": None if auto is None else {
                "length": auto["length_s"], "bias": {g: auto[g]["bias_noise_free_pct"] for g in FOUR_GAINS},
                "spread": {g: auto[g]["spread_pct"] for g in FOUR_GAINS}}}
    return out


@needs_data
def plot_trade(trade: dict):
    """The window-length figure (:func:`bikeid_core.plotting.fir_window.plot_window_trade`).

    Parameters
    ----------
    trade : dict
        :func:`window_trade`.

    Returns
    -------
    ndarray of matplotlib Axes, shape (n_speeds, 2)
    """
    return plot_window_trade(trade_panels(trade))


def trade_numbers(trade) -> dict:
    """Numbers of the window-length section, formatted for glue (``n/a`` without run 105).

    Parameters
    ----------
    trade : dict or Unavailable
        :func:`window_trade`.

    Returns
    -------
    dict of str to str
        ``fw_<speed>_<window>_<gain>_{nf,bias,spread}`` (%, speed "22"/"74", window
        "thesis"/"6s"/"10s"/"auto"), ``fw_<speed>_true_decay`` (s),
        ``fw_<speed>_true_beyond`` (% of the true loop's energy beyond the thesis window),
        ``fw_<speed>_<window>_decay`` (s, identified loop), ``fw_<speed>_<window>_beyond``
        (% of the identified loop's energy beyond the window), ``fw_<speed>_<window>_len`` (s),
        ``fw_<speed>_max_nf`` (largest noise-free bias over windows and gains, %),
        ``fw_n_seeds``, ``fw_seeds``, ``fw_duration`` (s), ``fw_sd_rel_se`` (relative
        standard error of a spread from that many seeds, %), ``fw_thesis_end`` (end of the
        thesis's taper at 200 Hz, s), ``fw_auto_tol`` (stopping tolerance of the automatic
        window, :data:`bikeid_core.ident.fir.ADAPT_REL_CHANGE`, %), ``fw_time`` (wall) and
        ``fw_cpu`` (processor time), s.
    """
    missing = is_missing(trade)
    out = {}
    for v in ("2.2", "7.4"):
        s = v.replace(".", "")
        row = trade["by_speed"][v]  # a stand-in indexes to itself
        out[f"fw_{s}_true_decay"] = fmt(row["true_decay_s"], ".1f")
        out[f"fw_{s}_true_beyond"] = "n/a" if missing else fmt(100.0 * row["true_energy_beyond_thesis"], ".0f")
        for label, key in (("thesis", "thesis"), ("6 s", "6s"), ("10 s", "10s"), ("auto", "auto")):
            e = row["windows"][label]
            out[f"fw_{s}_{key}_decay"] = fmt(e["identified_decay_s"], ".1f")
            out[f"fw_{s}_{key}_beyond"] = ("n/a" if missing else
                                           fmt(100.0 * e["identified_energy_beyond"], ".1f"))
            out[f"fw_{s}_{key}_len"] = fmt(e["length_s"], ".1f")
            for g in FOUR_GAINS:
                out[f"fw_{s}_{key}_{g}_nf"] = fmt(e[g]["bias_noise_free_pct"], "+.1f")
                out[f"fw_{s}_{key}_{g}_bias"] = fmt(e[g]["bias_pct"], "+.1f")
                out[f"fw_{s}_{key}_{g}_spread"] = fmt(e[g]["spread_pct"], ".1f")
        out[f"fw_{s}_max_nf"] = ("n/a" if missing else fmt(max(
            abs(e[g]["bias_noise_free_pct"]) for e in row["windows"].values() for g in FOUR_GAINS), ".1f"))
    out["fw_n_seeds"] = "n/a" if missing else str(len(trade["settings"]["seeds"]))
    out["fw_seeds"] = "n/a" if missing else ", ".join(str(x) for x in trade["settings"]["seeds"])
    out["fw_duration"] = fmt(trade["settings"]["duration_s"], ".0f")
    # relative standard error of a standard deviation from n normal draws, 1 / sqrt(2 (n - 1))
    out["fw_sd_rel_se"] = ("n/a" if missing else
                           fmt(100.0 / np.sqrt(2.0 * (len(trade["settings"]["seeds"]) - 1)), ".0f"))
    out["fw_thesis_end"] = fmt(fir.TAPER[1] / 200.0, ".2f")
    out["fw_auto_tol"] = fmt(100.0 * fir.ADAPT_REL_CHANGE, ".0f")
    out["fw_time"] = fmt(trade["time_s"], ".0f")
    out["fw_cpu"] = fmt(trade["cpu_s"], ".0f")
    return out
