"""Chapter "Which method to trust": the method study across the five speeds, tables and numbers.

The science is :mod:`bikeid_core.design.validation`: the study (``method_study``), the FIR
window's share of the true impulse response (``window_cause``), the remnant check
(``remnant_check``) and the conclusion's numbers (``study_verdict``). This module turns them into
tables (:func:`summary_table`, :func:`cause_table`), figures and the prose numbers (:func:`prose`),
and builds ``results/which_method.json`` (:func:`chapter_results`). Every helper that needs run 105
passes a missing run's stand-in through.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core.design import validation
from bikeid_core.plotting import validation as vplot
from bikeid_core.plotting.identify import figure_png
from bikeid_core.report.missing import is_missing, needs_data
from bikeid_core.report.prose import fmt
from bikeid_core.models.rider import FOUR_GAINS

__all__ = ["summary_table", "cause_table", "remnant_plot", "bias_plot", "coverage_plot", "window_plot",
           "prose", "chapter_results"]


@needs_data
def summary_table(study: dict, kind: str) -> pd.DataFrame:
    """Bias, spread and coverage per speed and gain, the methods side by side.

    Parameters
    ----------
    study : dict
        :func:`bikeid_core.design.validation.method_study`.
    kind : {"torque", "output", "noise-free"}
        Which study.

    Returns
    -------
    pandas.DataFrame
        Index (speed, gain); columns per method: bias (%), spread (%), coverage (and, for the
        noise-free study, the bias only).
    """
    s = study["summary"][kind]["methods"]
    rows = []
    for v in next(iter(s.values()))["by_speed"]:
        for g in FOUR_GAINS:
            row = {"v (m/s)": v, "gain": g}
            for m, sm in s.items():
                e = sm["by_speed"][v]["gains"][g]
                row[f"{m}: bias (%)"] = e["bias_pct"]
                if kind != "noise-free":
                    row[f"{m}: spread (%)"] = e["spread_pct"]
                    row[f"{m}: coverage"] = e["coverage"]
            rows.append(row)
    return pd.DataFrame(rows).set_index(["v (m/s)", "gain"]).round(2)


@needs_data
def cause_table(c: dict, study: dict) -> pd.DataFrame:
    """Energy outside the FIR window and noise-free biases of the two-stage chain per speed.

    Parameters
    ----------
    c : dict
        :func:`bikeid_core.design.validation.window_cause`.
    study : dict
        :func:`bikeid_core.design.validation.method_study` (its noise-free two-stage biases).

    Returns
    -------
    pandas.DataFrame
    """
    nf = study["summary"]["noise-free"]["methods"]["two-stage"]["by_speed"]
    rows = []
    for v, e in c.items():
        row = {"v (m/s)": v, "slowest pole (1/s)": f"{e['energy']['slowest_pole'][0]:.2f} ± {e['energy']['slowest_pole'][1]:.2f}j",
               "1 % decay (s)": e["energy"]["decay_1pct_s"],
               "outside window, roll (%)": 100 * e["energy"]["outside_roll"],
               "outside window, steer (%)": 100 * e["energy"]["outside_steer"]}
        for g in ("k_phi_p", "k_delta_i", "k_delta_d"):
            row[f"{g}: true h (%)"] = e["fit"]["true"][g]
            row[f"{g}: cut h (%)"] = e["fit"]["cut"][g]
            row[f"{g}: two-stage (%)"] = nf[v]["gains"][g]["bias_pct"]
        rows.append(row)
    return pd.DataFrame(rows).set_index("v (m/s)").round(2)


def _arr(values):
    return np.array([np.nan if x is None else x for x in values], dtype=float)


@needs_data
def remnant_plot(check: dict):
    """:func:`bikeid_core.plotting.validation.remnant_figure` of a remnant check.

    Parameters
    ----------
    check : dict
        :func:`bikeid_core.design.validation.remnant_check`: frequencies (Hz), run 105's and the
        synthetic run's remnant spectra and coherences.

    Returns
    -------
    IPython.display.Image
    """
    return _image(vplot.remnant_figure(check["f"], check["psd_105"], check["psd_sim"], check["coherence_105"],
                                       check["coherence_sim"], labels=("run 105", "synthetic, torque remnant")))


@needs_data
def bias_plot(study: dict, kinds=("torque", "noise-free")):
    """:func:`bikeid_core.plotting.validation.bias_figure`: bias (%) and its standard error per speed.

    Parameters
    ----------
    study : dict
        :func:`bikeid_core.design.validation.method_study`.
    kinds : sequence of str, optional
        Remnant kinds shown (``"torque"``, ``"output"``, ``"noise-free"``).

    Returns
    -------
    IPython.display.Image
    """
    bias, se, speeds = {}, {}, None
    for kind in kinds:
        for m, sm in study["summary"][kind]["methods"].items():
            keys = list(sm["by_speed"])
            speeds = np.array([float(k) for k in keys])
            lab = f"{m} {kind}"
            bias[lab] = {g: _arr([sm["by_speed"][k]["gains"][g]["bias_pct"] for k in keys]) for g in FOUR_GAINS}
            se[lab] = {g: np.nan_to_num(_arr([sm["by_speed"][k]["gains"][g]["bias_se_pct"] for k in keys]))
                       for g in FOUR_GAINS}
    return _image(vplot.bias_figure(FOUR_GAINS, speeds, bias, se))


@needs_data
def coverage_plot(study: dict, kinds=("torque", "output")):
    """:func:`bikeid_core.plotting.validation.coverage_figure`: all four gains pooled per speed.

    Parameters
    ----------
    study : dict
        :func:`bikeid_core.design.validation.method_study`.
    kinds : sequence of str, optional
        Remnant kinds shown (``"torque"``, ``"output"``).

    Returns
    -------
    IPython.display.Image
    """
    cov, band, speeds = {}, {}, None
    for kind in kinds:
        for m, sm in study["summary"][kind]["methods"].items():
            keys = list(sm["by_speed"])
            speeds = np.array([float(k) for k in keys])
            k_hit = [sum(e.get("n_covered", 0) for e in sm["by_speed"][k]["gains"].values()) for k in keys]
            n = [sum(e["n_intervals"] for e in sm["by_speed"][k]["gains"].values()) for k in keys]
            lab = f"{m} {kind}"
            cov[lab] = np.array([a / b if b else np.nan for a, b in zip(k_hit, n)])
            band[lab] = np.array([validation.coverage_interval(a, b) if b else (np.nan, np.nan) for a, b in zip(k_hit, n)])
    return _image(vplot.coverage_figure(speeds, cov, band))


@needs_data
def window_plot(c: dict, study: dict, gains=("k_phi_p", "k_delta_i", "k_delta_d")):
    """:func:`bikeid_core.plotting.validation.window_figure`: the FIR window's share of the two-stage bias.

    Parameters
    ----------
    c : dict
        :func:`bikeid_core.design.validation.window_cause`.
    study : dict
        :func:`bikeid_core.design.validation.method_study` (its noise-free two-stage biases).
    gains : sequence of str, optional
        Gains shown.

    Returns
    -------
    IPython.display.Image
    """
    keys = list(c)
    nf = study["summary"]["noise-free"]["methods"]["two-stage"]["by_speed"]
    return _image(vplot.window_figure(
        speeds=np.array([float(k) for k in keys]),
        outside={ch: _arr([c[k]["energy"][f"outside_{ch}"] for k in keys]) for ch in ("roll", "steer")},
        bias_true={g: _arr([c[k]["fit"]["true"][g] for k in keys]) for g in gains},
        bias_cut={g: _arr([c[k]["fit"]["cut"][g] for k in keys]) for g in gains},
        bias_pipeline={g: _arr([nf[k]["gains"][g]["bias_pct"] for k in keys]) for g in gains}, gains=list(gains)))


def _image(fig):
    """A figure as a PNG image for the notebook (the plotting layer's figures are made without pyplot)."""
    from IPython.display import Image  # deferred on purpose: only a notebook displays the figure

    return Image(data=figure_png(fig))


def prose(verdict, c) -> dict:
    """The conclusion's numbers formatted for ``glue_all``: ``n/a`` for each when run 105 is missing.

    Parameters
    ----------
    verdict : dict or Unavailable
        :func:`bikeid_core.design.validation.study_verdict`.
    c : dict or Unavailable
        :func:`bikeid_core.design.validation.window_cause` (its 2.2 m/s entry).

    Returns
    -------
    dict
        Name -> formatted string.
    """
    if is_missing(verdict) or is_missing(c):
        return dict.fromkeys(_TEXT_KEYS, "n/a")
    n, e22, f22 = verdict, c["2.2"]["energy"], c["2.2"]["fit"]
    (cov_d, ci_d, n_d), (cov_t, ci_t, _) = (n["pooled_coverage_torque"][m] for m in ("direct", "two-stage"))
    worst, rmse, met = n["worst_spread_ratio"], n["max_rmse_pct_torque"], n["targets_met"]
    values = (fmt(n["noise_free_max_bias_pct"]["direct"], ".2f"), fmt(n["noise_free_max_bias_pct"]["two-stage"], ".1f"),
              fmt(100 * cov_d, ".0f"), fmt(100 * ci_d[0], ".0f"), fmt(100 * ci_d[1], ".0f"), str(n_d),
              fmt(100 * cov_t, ".0f"), fmt(100 * ci_t[0], ".0f"), fmt(100 * ci_t[1], ".0f"),
              fmt(100 * n["pooled_coverage_output_direct"][0], ".0f"), fmt(worst[2], ".2f"), worst[0], worst[1],
              fmt(rmse["direct"], ".1f"), fmt(rmse["two-stage"], ".1f"), fmt(100 * e22["outside_roll"], ".0f"),
              fmt(100 * e22["outside_steer"], ".0f"), fmt(e22["decay_1pct_s"], ".0f"),
              fmt(f22["cut"]["k_delta_i"], ".0f"), fmt(abs(f22["true"]["k_delta_i"]), ".1e"),
              *("met" if met[t] else "not met" for t in ("noise_free_bias", "coverage", "spread")),
              str(sum(sum(d.values()) for d in n["n_failed"].values())),
              ", ".join(n["ci95_kinds"]["direct"]), ", ".join(n["ci95_kinds"]["two-stage"]))
    return dict(zip(_TEXT_KEYS, values))


_TEXT_KEYS = ("nf_direct", "nf_two_stage", "cov_direct", "cov_direct_lo", "cov_direct_hi", "cov_direct_n",
              "cov_two_stage", "cov_two_stage_lo", "cov_two_stage_hi", "cov_direct_output", "worst_ratio",
              "worst_ratio_speed", "worst_ratio_gain", "rmse_direct", "rmse_two_stage", "out22_roll",
              "out22_steer", "decay22", "cut22_kdi", "true22_kdi", "target_bias", "target_coverage",
              "target_spread", "n_failed", "kinds_direct", "kinds_two_stage")


def chapter_results(study, c, concl, settings: dict) -> dict:
    """The record ``results/which_method.json``.

    Parameters
    ----------
    study : dict or Unavailable
        :func:`bikeid_core.design.validation.method_study`.
    c : dict or Unavailable
        :func:`bikeid_core.design.validation.window_cause`.
    concl : dict or Unavailable
        :func:`bikeid_core.design.validation.study_verdict`.
    settings : dict
        Chapter settings (and its execution time).

    Returns
    -------
    dict
    """
    def part(x, key):
        return x if not isinstance(x, dict) else x[key]

    return {"study": part(study, "summary"), "study_settings": part(study, "settings"),
            "study_time_s": part(study, "time_s"), "fit_time_s": part(study, "fit_time_s"),
            "fit_cpu_s": part(study, "fit_cpu_s"), "study_cpu_s": part(study, "cpu_s"),
            "cause": c, "conclusion": concl, "settings": settings}
