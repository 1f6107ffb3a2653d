"""Chapter "Which method to trust": the method study across the five speeds, tables and numbers.

The science is :mod:`bikeid_core.design.validation`: the study (``method_study``), the FIR
window's share of the true impulse response (``window_cause``), the remnant check
(``remnant_check``) and the conclusion's numbers (``study_verdict``). This module turns them into
tables (:func:`summary_table`, :func:`cause_table`, the bound and efficiency per speed
:func:`efficiency_table`, the per-speed coverage :func:`coverage_table`), figures (the standard
deviations against the bound: :func:`bound_plot`) and the prose numbers (:func:`prose`,
:func:`efficiency_prose`),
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
           "efficiency_table", "coverage_table", "bound_plot", "efficiency_prose", "study_prose", "prose",
           "chapter_results"]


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


@needs_data
def efficiency_table(study: dict, kind: str = "torque") -> pd.DataFrame:
    """The bound's standard deviation and each method's standard deviation and efficiency per speed and gain.

    Parameters
    ----------
    study : dict
        :func:`bikeid_core.design.validation.method_study` (with bounds).
    kind : str, optional
        Which study (``"torque"`` or ``"output"``).

    Returns
    -------
    pandas.DataFrame
        Index (speed, gain); columns ``bound sd (%)`` (the first method's runs) and per method
        ``sd (%)`` and ``efficiency`` (bound variance / mean squared error).
    """
    s = study["summary"][kind]["methods"]
    first = next(iter(s.values()))
    rows = []
    for v in first["by_speed"]:
        for g in FOUR_GAINS:
            row = {"v (m/s)": v, "gain": g, "bound sd (%)": first["by_speed"][v]["gains"][g]["crb_sd_pct"]}
            for m, sm in s.items():
                e = sm["by_speed"][v]["gains"][g]
                row[f"{m}: sd (%)"] = e["spread_pct"]
                row[f"{m}: efficiency"] = e["efficiency"]
            rows.append(row)
    return pd.DataFrame(rows).set_index(["v (m/s)", "gain"]).astype(float).round(2)


@needs_data
def coverage_table(study: dict, kind: str = "torque") -> pd.DataFrame:
    """Coverage per speed group (every gain pooled) with its Clopper-Pearson 95 % band, per method.

    Parameters
    ----------
    study : dict
        :func:`bikeid_core.design.validation.method_study`.
    kind : str, optional
        Which study (``"torque"`` or ``"output"``).

    Returns
    -------
    pandas.DataFrame
        Index speed (m/s); per method ``coverage (%)`` and ``band (%)`` (``low-high``); a last
        row ``pooled`` over the speeds.
    """
    s = study["summary"][kind]["methods"]
    rows = {}
    for m, sm in s.items():
        cells = [(v, b["coverage_all_gains"]) for v, b in sm["by_speed"].items()] + [("pooled", sm["pooled"]["all"])]
        for v, c in cells:
            row = rows.setdefault(v, {})
            row[f"{m}: coverage (%)"] = None if c["coverage"] is None else round(100 * c["coverage"], 1)
            row[f"{m}: band (%)"] = (None if c["coverage_ci95"] is None else
                                     f"{100 * c['coverage_ci95'][0]:.0f}–{100 * c['coverage_ci95'][1]:.0f}")
            row[f"{m}: n"] = c["n"]
    out = pd.DataFrame.from_dict(rows, orient="index")
    out.index.name = "v (m/s)"
    return out


@needs_data
def bound_plot(study: dict, kind: str = "torque"):
    """:func:`bikeid_core.plotting.validation.bound_figure`: each method's standard deviation and the bound.

    Parameters
    ----------
    study : dict
        :func:`bikeid_core.design.validation.method_study` (with bounds).
    kind : str, optional
        Which study.

    Returns
    -------
    IPython.display.Image
    """
    s = study["summary"][kind]["methods"]
    keys = list(next(iter(s.values()))["by_speed"])
    first = next(iter(s.values()))
    sd = {m: {g: _arr([sm["by_speed"][k]["gains"][g]["spread_pct"] for k in keys]) for g in FOUR_GAINS}
          for m, sm in s.items()}
    bound = {g: _arr([first["by_speed"][k]["gains"][g]["crb_sd_pct"] for k in keys]) for g in FOUR_GAINS}
    return _image(vplot.bound_figure(FOUR_GAINS, np.array([float(k) for k in keys]), sd, bound))


_EFF_METHODS = validation.METHODS


def study_prose(study, n_runs: int, jobs: int) -> dict:
    """The study's size and cost for ``glue_all`` (``n/a`` for what the study lacks or run 105 is missing).

    Parameters
    ----------
    study : dict or Unavailable
        :func:`bikeid_core.design.validation.method_study`.
    n_runs : int
        Runs per speed, method and remnant kind.
    jobs : int
        Worker processes.

    Returns
    -------
    dict
        ``n_fits``, ``study_time``, ``study_cpu``, ``n_runs``, ``jobs``, ``fit_<m>`` (median CPU s of
        one fit per method of ``validation.METHODS``, ``-`` as ``_``), ``eff_rel_error`` (the relative
        sampling error of an efficiency from ``n_runs`` runs, ``100 sqrt(2 / (n_runs - 1))`` %).
    """
    out = {"n_runs": fmt(n_runs), "jobs": fmt(jobs),
           "eff_rel_error": fmt(100 * np.sqrt(2.0 / (n_runs - 1)), ".0f") if n_runs > 1 else "n/a"}
    if is_missing(study):
        out.update({"n_fits": "n/a", "study_time": "n/a", "study_cpu": "n/a"})
        out.update({f"fit_{m.replace('-', '_')}": "n/a" for m in _EFF_METHODS})
        return out
    out.update({"n_fits": fmt(study["settings"]["n_fits"]), "study_time": fmt(study["time_s"], ".0f"),
                "study_cpu": fmt(study["cpu_s"], ".0f")})
    for m in _EFF_METHODS:
        t = study["fit_cpu_s"].get(m)
        out[f"fit_{m.replace('-', '_')}"] = "n/a" if t is None else fmt(t, ".2f")
    return out


def efficiency_prose(ev) -> dict:
    """Per method (every name of ``validation.METHODS``; ``n/a`` for one not in the study) the
    efficiency range, the speeds whose coverage band holds 95 %, and the largest MSE ratio to direct.

    Parameters
    ----------
    ev : dict or Unavailable
        :func:`bikeid_core.design.validation.efficiency_verdict`.

    Returns
    -------
    dict
        ``eff_min_<m>``, ``eff_max_<m>``, ``eff_worst_speed_<m>``, ``cov_holds_<m>`` ("k of n"),
        ``mse_ratio_max_<m>``, ``mse_ratio_speed_<m>`` with ``<m>`` the method's name, ``-`` as ``_``.
    """
    keys = ("eff_min", "eff_max", "eff_worst_speed", "cov_holds", "mse_ratio_max", "mse_ratio_speed")
    out = {}
    for m in _EFF_METHODS:
        tag = m.replace("-", "_")
        e = None if is_missing(ev) else ev["methods"].get(m)
        if e is None:
            out.update({f"{k}_{tag}": "n/a" for k in keys})
            continue
        by = e["by_speed"]
        effs = {v: b["min_efficiency"] for v, b in by.items() if b["min_efficiency"] is not None}
        maxe = [b["max_efficiency"] for b in by.values() if b.get("max_efficiency") is not None]
        holds = [b["coverage_holds_95"] for b in by.values() if b["coverage_holds_95"] is not None]
        ratios = {v: b["max_mse_ratio"] for v, b in by.items() if b["max_mse_ratio"] is not None}
        worst = min(effs, key=effs.get) if effs else None
        rv = max(ratios, key=ratios.get) if ratios else None
        out.update({f"eff_min_{tag}": fmt(effs[worst], ".2f") if worst else "n/a",
                    f"eff_max_{tag}": fmt(max(maxe), ".2f") if maxe else "n/a",
                    f"eff_worst_speed_{tag}": worst or "n/a",
                    f"cov_holds_{tag}": f"{sum(holds)} of {len(holds)}",
                    f"mse_ratio_max_{tag}": fmt(ratios[rv], ".2f") if rv else "n/a",
                    f"mse_ratio_speed_{tag}": rv or "n/a"})
    return out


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


def chapter_results(study, c, concl, settings: dict, efficiency=None) -> dict:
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
    efficiency : dict or Unavailable, optional
        :func:`bikeid_core.design.validation.efficiency_verdict` of the torque study.

    Returns
    -------
    dict
    """
    def part(x, key):
        return x if not isinstance(x, dict) else x[key]

    return {"study": part(study, "summary"), "study_settings": part(study, "settings"),
            "study_time_s": part(study, "time_s"), "fit_time_s": part(study, "fit_time_s"),
            "fit_cpu_s": part(study, "fit_cpu_s"), "study_cpu_s": part(study, "cpu_s"),
            "bound_time_s": part(study, "bound_time_s"),
            "cause": c, "conclusion": concl, "efficiency": efficiency, "settings": settings}
