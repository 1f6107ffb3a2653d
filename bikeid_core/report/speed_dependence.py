"""What the speed-dependence chapter shows: the 2013 paper's fifteen runs beside the thesis.

Each helper takes the published table (:func:`bikeid_core.data.published.read_schwab2013`)
and, where a bicycle is needed, the **stand-in** of run 105 (:func:`bikeid_core.ident.stability.stand_in`: run 105's
bicycle and rider, ``H_fw`` of eq 3-1, the neuromuscular lag of ``models.rider``): the
measured runs behind the published gains are not in this repository. The science is
:mod:`bikeid_core.ident.trends` (power laws, the inverse LQR per run) and
:mod:`bikeid_core.ident.stability` (closed loops, delay margins); this module formats it.
Helpers that need run 105 are decorated with :func:`bikeid_core.report.missing.needs_data`.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core.data import published
from bikeid_core.mechanics import literature as lit
from bikeid_core.models import optimal
from bikeid_core.plotting import speed as splot
from bikeid_core.models.rider import FOUR_GAINS
from bikeid_core.report.missing import is_missing, needs_data
from bikeid_core import errata
from bikeid_core.errata.speed_dependence import selected_rows

__all__ = ["STAND_IN_NOTE", "gains_table", "trend_table", "closed_loop_table",
           "lqr_table", "appendix_a_lqr", "prose", "chapter_results", "gain_markers",
           "closed_loop_figure", "lqr_weights_figure"]

#: Said on every table and figure that uses a bicycle.
STAND_IN_NOTE = "stand-in bicycle: run 105's bicycle and rider (the paper's runs are not here)"


@needs_data
def gains_table(table, run105=None) -> pd.DataFrame:
    """The fifteen published runs, with run 105 (ours) and the thesis rows at their speed.

    Parameters
    ----------
    table : pandas.DataFrame
        Published gains.
    run105 : dict, optional
        :func:`bikeid_core.ident.analysis.identify_selected` (omitted when None or unavailable).

    Returns
    -------
    pandas.DataFrame
        Index ``source`` / ``run``; columns speed (m/s), the four gains, VAF (%), group.
    """
    rows = [{"source": "Schwab 2013", "run": int(r["run"]), "v (m/s)": r["speed_m_s"], **{g: r[g] for g in FOUR_GAINS},
             "VAF (%)": r["vaf_percent"], "group (m/s)": r["speed_group"]} for _, r in table.iterrows()]
    for run, t in selected_rows().items():
        rows.append({"source": f"thesis Table 4-1 ({t['n_gains']} gains)", "run": run, "v (m/s)": t["speed"],
                     **{g: t["gains"].get(g, np.nan) for g in FOUR_GAINS}, "VAF (%)": t["vaf"],
                     "group (m/s)": published.speed_group(t["speed"])})
    if run105 is not None and isinstance(run105, dict):
        rows.append({"source": "run 105, this book", "run": 105, "v (m/s)": run105["speed"],
                     **{g: run105["gains"].get(g, 0.0) for g in FOUR_GAINS}, "VAF (%)": run105["vaf"],
                     "group (m/s)": published.speed_group(run105["speed"])})
    return pd.DataFrame(rows).sort_values(["group (m/s)", "source", "run"]).set_index(["source", "run"])


def trend_table(tr: dict) -> pd.DataFrame:
    """One row per gain: power-law exponent with 95 % interval, tests, ANOVA, chosen model.

    Parameters
    ----------
    tr : dict
        :func:`bikeid_core.ident.trends.gain_trends`.

    Returns
    -------
    pandas.DataFrame
    """
    rows = {}
    for g, d in tr.items():
        pl = d["power_law"]
        rows[g] = {"a (at 1 m/s)": pl["a"], "b": pl["b"], "b 95 % lo": pl["ci95_b"][0], "b 95 % hi": pl["ci95_b"][1],
                   "R²": pl["r2"], "p (b = 0)": d["test_b0"]["p"], "p (b = 2)": d["test_heading"]["p"],
                   "ANOVA p": d["anova"]["p"], "model": d["model"]}
    return pd.DataFrame(rows).T


@needs_data
def closed_loop_table(cl: list) -> pd.DataFrame:
    """Display form of :func:`bikeid_core.ident.stability.closed_loops`.

    Parameters
    ----------
    cl : list of dict
        :func:`bikeid_core.ident.stability.closed_loops`, one dict per run.
    """
    return pd.DataFrame([{"run": c["run"], "v (m/s)": c["speed"], "stable": c["stable"],
                          "dominant pole (1/s)": f"{c['dominant'].real:.2f} {c['dominant'].imag:+.2f}j",
                          "ω_n (rad/s)": c["omega_n"], "ζ (-)": c["zeta"],
                          "delay margin (ms)": 1e3 * c["delay_margin_s"]} for c in cl]).set_index("run")


@needs_data
def lqr_table(fits: list, part: str = "gains") -> pd.DataFrame:
    """Display form of :func:`bikeid_core.ident.trends.inverse_lqr`, in two narrow parts.

    Parameters
    ----------
    fits : list of dict
        :func:`bikeid_core.ident.trends.inverse_lqr`.
    part : {"gains", "weights"}, optional
        ``"gains"``: relative errors (%) of the four gains, the LQR's implied ``k_delta_p``
        (N m/rad) and Kalman's minimum return difference; ``"weights"``: log10 q per state
        ("n.d." when not determined).

    Returns
    -------
    pandas.DataFrame
    """
    if part not in ("gains", "weights"):
        raise ValueError(f"part must be 'gains' or 'weights', got {part!r}")
    rows = []
    for f in fits:
        row = {"run": f["run"], "v (m/s)": f["speed"]}
        if part == "gains":
            row.update({f"err {g} (%)": 100 * f["rel_error"][g] for g in FOUR_GAINS})
            row["LQR k_delta_p"] = f["lqr_gains"]["k_delta_p"]
            row["Kalman min|1+L|"] = f["kalman"]["min"]
        else:
            row.update({f"log10 q_{s}": (f"{f['log10_q'][s]:.1f}" + ("" if f["determined"][s] else " (n.d.)"))
                        for s in optimal.STATE_NAMES})
        rows.append(row)
    return pd.DataFrame(rows).set_index("run").round(2)


def appendix_a_lqr(speeds) -> pd.DataFrame:
    """The LQR of Appendix A (Stratos with leaning rider, eq A-18..A-22) as steer-torque gains.

    Parameters
    ----------
    speeds : sequence of float
        Speeds (m/s).

    Returns
    -------
    pandas.DataFrame
        Per speed: ``k_phi_p, k_phi_d, k_delta_p, k_delta_d`` of the T_delta row in the
        rider sign convention (:func:`bikeid_core.mechanics.literature.lqr_pid_gains`), N m/rad
        and N m s/rad.
    """
    return pd.DataFrame({float(v): lit.lqr_pid_gains(float(v)) for v in speeds}).T.rename_axis("v (m/s)")


def prose(cl_summary, lqr_sum) -> dict:
    """The chapter's prose numbers of the closed loops and the inverse LQR, formatted for glue.

    Parameters
    ----------
    cl_summary : dict or Unavailable
        :func:`bikeid_core.ident.stability.stability_summary`.
    lqr_sum : dict or Unavailable
        :func:`bikeid_core.ident.trends.lqr_summary`.

    Returns
    -------
    dict
        Name -> text (``n/a`` for each without run 105).
    """
    keys = ("n_stable", "dm_range", "lqr_median_abs_error_pct", "lqr_max_abs_error_pct", "lqr_n_kalman_optimal",
            "lqr_kalman_speeds", "lqr_kdp_range", "q_delta_dot", "q_psi")
    if is_missing(cl_summary) or is_missing(lqr_sum):
        return dict.fromkeys(keys, "n/a")
    dm, kal, kdp = cl_summary["delay_margin_ms"], lqr_sum["kalman_speeds"], lqr_sum["k_delta_p_range"]

    def weights(state):
        w = lqr_sum["log10_q_by_speed"][state]
        return ", ".join(f"{q:.1f} at {v:.1f} m/s" for v, q in w.items()) if w else "not determined at any speed"

    return dict(zip(keys, (str(cl_summary["n_stable"]), f"{dm[0]:.0f} to {dm[1]:.0f} ms" if dm else "none stable",
                           f"{lqr_sum['median_abs_error_pct']:.0f}", f"{lqr_sum['max_abs_error_pct']:.0f}",
                           str(lqr_sum["n_kalman_optimal"]),
                           (", ".join(f"{v:.1f}" for v in kal) + " m/s") if kal else "no speed",
                           f"{kdp[0]:.0f} to {kdp[1]:.0f}", weights("delta_dot"), weights("psi"))))


def chapter_results(table, tr: dict, cl, dm_check, lqr, appendix_a, run105, settings: dict) -> dict:
    """The record ``results/speed_dependence.json``.

    Parameters
    ----------
    table : pandas.DataFrame
        Published gains (as read).
    tr : dict
        :func:`bikeid_core.ident.trends.gain_trends`.
    cl : list or Unavailable
        :func:`bikeid_core.ident.stability.closed_loops`.
    dm_check : dict or Unavailable
        :func:`bikeid_core.ident.stability.delay_margin_check`.
    lqr : list or Unavailable
        :func:`bikeid_core.ident.trends.inverse_lqr`.
    appendix_a : pandas.DataFrame
        :func:`appendix_a_lqr`.
    run105 : dict or Unavailable
        :func:`bikeid_core.ident.analysis.identify_selected`.
    settings : dict
        Chapter settings.

    Returns
    -------
    dict
        The method study across speeds is chapter 8's (``validation`` points to its record).
    """
    def lqr_rec(f):
        return {"run": f["run"], "speed": f["speed"], "log10_q": f["log10_q"], "se_log10_q": f["se_log10_q"],
                "determined": f["determined"], "lqr_gains": f["lqr_gains"], "rel_error": f["rel_error"],
                "kalman_min_return_difference": f["kalman"]["min"], "kalman_optimal": f["kalman"]["optimal"],
                "passive_steer_stiffness": f["passive_steer_stiffness"]}

    return {
        "published": [{c: (int(r[c]) if c == "run" else float(r[c])) for c in published.SCHWAB2013_COLUMNS}
                      for _, r in table.iterrows()],
        "trend": {g: {"model": d["model"], "parameters": {"a": d["power_law"]["a"], "b": d["power_law"]["b"]},
                      "uncertainty": {"ci95_b": d["power_law"]["ci95_b"], "se_b": d["power_law"]["se_b"],
                                      "ci95_a": d["power_law"]["ci95_a"], "s_ln": d["power_law"]["s_ln"]},
                      "p_b0": d["test_b0"]["p"], "p_b2": d["test_heading"]["p"], "anova_p": d["anova"]["p"],
                      "constant": d["constant"]} for g, d in tr.items()},
        "closed_loop": cl if not isinstance(cl, list) else
        [{"run": c["run"], "speed": c["speed"], "poles": c["poles"], "stable": c["stable"],
          "delay_margin_s": c["delay_margin_s"], "omega_n": c["omega_n"], "zeta": c["zeta"]} for c in cl],
        "delay_margin_check": dm_check,
        "lqr": lqr if not isinstance(lqr, list) else [lqr_rec(f) for f in lqr],
        "appendix_a_lqr": {str(v): row.to_dict() for v, row in appendix_a.iterrows()},
        "validation": {"see": "results/which_method.json"},
        "validation_settings": None,
        "run105": run105,
        "settings": settings,
        "errata": errata.for_chapter("speed_dependence"),
    }


def gain_markers(ours) -> dict:
    """The thesis's Table 4-1 models and run 105 (this book) as plot markers.

    Parameters
    ----------
    ours : dict or Unavailable
        :func:`bikeid_core.ident.analysis.identify_selected` (``speed`` in m/s and ``gains``); a gain the model removed is NaN.

    Returns
    -------
    dict
        Label -> ``{"v": [...], gain: [...]}`` (m/s and the gains' units).
    """
    rows = list(selected_rows().values())
    pts = {"v": [r["speed"] for r in rows], **{g: [r["gains"].get(g, np.nan) for r in rows] for g in FOUR_GAINS}}
    run105 = ours if is_missing(ours) else {"v": [ours["speed"]], **{g: [ours["gains"].get(g, np.nan)] for g in FOUR_GAINS}}
    return {"thesis Table 4-1": pts, "run 105 (this book)": run105}


@needs_data
def closed_loop_figure(cl: list, si: dict, v_open):
    """Figure of the closed-loop real parts and delay margins against speed (open loop in grey).

    Parameters
    ----------
    cl : list of dict
        :func:`bikeid_core.ident.stability.closed_loops`, one dict per run.
    si : dict
        :func:`stand_in` (its ``bike`` is used).
    v_open : array_like
        Speeds (m/s) of the open-loop curve.

    Returns
    -------
    tuple of matplotlib Axes (or the ``Unavailable`` stand-in without run 105)
    """
    v_open = np.asarray(v_open, dtype=float)
    return splot.plot_closed_loop_vs_speed(np.array([c["speed"] for c in cl]), [c["poles"] for c in cl],
                                           np.array([c["delay_margin_s"] for c in cl]), v_open,
                                           si["bike"].eigenvalues(v_open))


@needs_data
def lqr_weights_figure(fits: list):
    """Figure of the fitted LQR weights against speed (open markers: not determined).

    Parameters
    ----------
    fits : list of dict
        :func:`bikeid_core.ident.trends.inverse_lqr`, one dict per run.
    """
    return splot.plot_lqr_weights(np.array([f["speed"] for f in fits]),
                                  {s: np.array([f["log10_q"][s] for f in fits]) for s in optimal.STATE_NAMES},
                                  {s: np.array([f["determined"][s] for f in fits]) for s in optimal.STATE_NAMES})
