"""Chapter "Does the model fit the rider?": run 105's adequacy checks, candidate structures, figures.

The science is :mod:`bikeid_core.ident.adequacy` (the checks, the candidate structures) and
:mod:`bikeid_core.ident.rider_parameters` (f_c and tau_d fitted with the gains). :func:`analyse`
runs them on one run (the direct method, the paper's four gains); the other helpers turn the
result into tables, figures, prose numbers and ``results/model_adequacy.json``
(:func:`chapter_results`). Every helper passes a missing run's stand-in through.
"""
from __future__ import annotations

import time

import numpy as np
import pandas as pd

from bikeid_core.data.preprocess import preprocess
from bikeid_core.ident import adequacy, direct, pipeline, synthetic
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES
from bikeid_core.plotting import adequacy as aplot
from bikeid_core.report.missing import is_missing, needs_data
from bikeid_core.report.prose import fmt
from bikeid_core.thesis import printed

__all__ = ["analyse", "checks_table", "structure_frame", "gains_table", "compare_fig", "correlation_fig",
           "spectrum_fig", "PROSE_KEYS", "prose", "chapter_results"]


@needs_data
def analyse(run) -> dict:
    """Identify the run (direct, four gains), its adequacy checks and the candidate structures.

    Parameters
    ----------
    run : Run
        A measured run (run 105).

    Returns
    -------
    dict
        ``res`` (the :class:`~bikeid_core.ident.pipeline.Identification`), ``problem``, ``fit``,
        ``structures`` (:func:`bikeid_core.ident.adequacy.structure_table`), ``residual`` (N, 2),
        ``parts`` (the model of each part's fit over its part, (N, 2)), ``psd`` (f, roll, steer),
        ``time_s``.
    """
    t0 = time.perf_counter()
    res = pipeline.identify(run, model=FOUR_GAINS, n_boot=0, keep_traces=False)
    pre = preprocess(run)
    p = direct.problem_from_preprocessed(pre, run.parameters, speed=pre.mean_speed)
    fit = direct.fit_gains(p, np.array([res.all_gains[n] for n in GAIN_NAMES]), FOUR_GAINS)
    structures = adequacy.structure_table(p, fit)
    E = adequacy.model_residual(p, fit.gains)
    halves = res.quality["checks"]["halves"]
    parts = np.full_like(E, np.nan)
    cut = int(round(halves["split_s"] * p.fs))
    for seg, g in zip((slice(0, cut), slice(cut, p.n_samples)), halves["gains"]):
        pp = p.with_(w=p.w[seg], roll=p.roll[seg], steer=p.steer[seg])
        parts[seg] = direct.simulate_angles(pp, np.array([g.get(n, 0.0) for n in GAIN_NAMES]))
    f, S = synthetic.cross_spectrum(E, p.fs)
    return {"res": res, "problem": p, "fit": fit, "structures": structures, "residual": E, "parts": parts,
            "psd": (f, S[:, 0, 0].real, S[:, 1, 1].real), "time_s": time.perf_counter() - t0}


@needs_data
def checks_table(a: dict) -> pd.DataFrame:
    """The adequacy checks: statistic, threshold, verdict.

    Parameters
    ----------
    a : dict
        :func:`analyse`.

    Returns
    -------
    pandas.DataFrame
    """
    rows = [{"check": n, "statistic": c["statistic"], "threshold": c["threshold"],
             "verdict": "passed" if c["passed"] else "not computed" if c["passed"] is None else "FAILED"}
            for n, c in a["res"].quality["checks"].items()]
    return pd.DataFrame(rows).set_index("check").round(2)


@needs_data
def structure_frame(a: dict) -> pd.DataFrame:
    """The candidate structures: parameters, VAF, AIC, BIC, cross-validated VAF, f_c and tau_d.

    Parameters
    ----------
    a : dict
        :func:`analyse`.

    Returns
    -------
    pandas.DataFrame
        AIC and BIC relative to the fixed rider's.
    """
    c = a["structures"]["candidates"]
    base = next(iter(c.values()))
    rows = [{"structure": n, "k": r["k"], "VAF roll (%)": r["vaf_roll"], "VAF steer (%)": r["vaf_steer"],
             "AIC - AIC_0": r["aic"] - base["aic"], "BIC - BIC_0": r["bic"] - base["bic"],
             "cross-validated VAF (%)": r["cv_vaf"], "f_c (Hz)": r["values"].get("f_c"),
             "tau_d (ms)": None if "tau_d" not in r["values"] else 1e3 * r["values"]["tau_d"]}
            for n, r in c.items()]
    return pd.DataFrame(rows).set_index("structure").round(2)


@needs_data
def gains_table(a: dict, structure: str) -> pd.DataFrame:
    """Gains (and rider parameters) of one structure with 95 % intervals, beside Table 4-1.

    Parameters
    ----------
    a : dict
        :func:`analyse`.
    structure : str
        A candidate's name.

    Returns
    -------
    pandas.DataFrame
    """
    r = a["structures"]["candidates"][structure]
    row, _ = printed.selected_row(105)
    t41 = printed.free_gains(row)
    rows = [{"parameter": n, "value": v, "ci95 low": r["ci95"][n][0], "ci95 high": r["ci95"][n][1],
             "Table 4-1": t41.get(n)} for n, v in r["values"].items()]
    return pd.DataFrame(rows).set_index("parameter").round(3)


@needs_data
def compare_fig(a: dict):
    """Measured and model angles (whole-run fit, each part's own fit).

    Parameters
    ----------
    a : dict
        :func:`analyse`.

    Returns
    -------
    list of matplotlib Axes or matplotlib Axes
    """
    p = a["problem"]
    t = np.arange(p.n_samples) / p.fs
    model = p.measured - a["residual"]
    return aplot.compare_plot(t, p.measured, {"whole-run fit": model, "each part's own fit": a["parts"]},
                              split_s=a["res"].quality["checks"]["halves"]["split_s"])


@needs_data
def correlation_fig(a: dict):
    """Input-residual cross-correlations with their Bartlett bands.

    Parameters
    ----------
    a : dict
        :func:`analyse`.

    Returns
    -------
    list of matplotlib Axes or matplotlib Axes
    """
    ch = a["res"].quality["checks"]
    roll, steer = ch["input_residual_roll"], ch["input_residual_steer"]
    return aplot.correlation_plot(roll["lags_s"], {"roll": roll["r"], "steer": steer["r"]},
                                  {"roll": roll["band95"], "steer": steer["band95"]})


@needs_data
def spectrum_fig(a: dict):
    """Residual power spectra of roll and steer.

    Parameters
    ----------
    a : dict
        :func:`analyse`.

    Returns
    -------
    list of matplotlib Axes or matplotlib Axes
    """
    f, s_roll, s_steer = a["psd"]
    return aplot.spectrum_plot(f, {"roll residual": s_roll, "steer residual": s_steer})


#: The keys of :func:`prose` (the chapter's glued numbers).
PROSE_KEYS = ("halves_stat", "halves_thr", "split_s", "halves_worst", "kpp_1", "kpp_2", "kdi_1",
              "kdi_2", "rider_stat", "rider_thr", "rider_verdict", "halves_verdict",
              "contrast_verdict", "contrast_stat", "contrast_thr", "roll_verdict", "steer_verdict",
              "fc_z", "tau_z", "fc_tau", "tau_fc", "roll_stat", "steer_stat", "cross_thr",
              "roll_out", "steer_out", "n_lags", "fc_free", "fc_lo", "fc_hi", "sel_aic", "sel_bic",
              "sel_cv", "time_s")


def prose(a: dict) -> dict:
    """The numbers of the prose, formatted.

    Parameters
    ----------
    a : dict
        :func:`analyse`.

    Returns
    -------
    dict of str -> str
        One entry per key of :data:`PROSE_KEYS`; ``"n/a"`` each without run 105.
    """
    if is_missing(a):
        return dict.fromkeys(PROSE_KEYS, "n/a")
    ch = a["res"].quality["checks"]
    h, rp = ch["halves"], ch["rider_parameters"]
    st = a["structures"]
    c = st["candidates"]
    worst = max(h["z"], key=lambda n: abs(h["z"][n]))
    out = {"halves_stat": fmt(h["statistic"], ".2f"), "halves_thr": fmt(h["threshold"], ".1f"),
           "split_s": fmt(h["split_s"], ".1f"), "halves_worst": worst.replace("_", "\\_"),
           "kpp_1": fmt(h["gains"][0]["k_phi_p"], ".1f"), "kpp_2": fmt(h["gains"][1]["k_phi_p"], ".1f"),
           "kdi_1": fmt(h["gains"][0]["k_delta_i"], ".1f"), "kdi_2": fmt(h["gains"][1]["k_delta_i"], ".1f"),
           "rider_stat": fmt(rp["statistic"], ".2f"), "rider_thr": fmt(rp["threshold"], ".1f"),
           "rider_verdict": "passes" if rp["passed"] else "fails",
           "halves_verdict": "passes" if h["passed"] else "fails",
           "contrast_verdict": {True: "passes", False: "fails", None: "was not computed"}[ch["estimator_contrast"]["passed"]],
           "contrast_stat": fmt(ch["estimator_contrast"]["statistic"], ".2f"),
           "contrast_thr": fmt(ch["estimator_contrast"]["threshold"], ".1f"),
           "roll_verdict": "passes" if ch["input_residual_roll"]["passed"] else "fails",
           "steer_verdict": "passes" if ch["input_residual_steer"]["passed"] else "fails",
           "fc_z": fmt(rp["z"]["f_c"], ".2f"), "tau_z": fmt(rp["z"]["tau_d"], ".2f"),
           "fc_tau": fmt(c["f_c and tau_d free"]["values"]["f_c"], ".2f"),
           "tau_fc": fmt(1e3 * c["f_c and tau_d free"]["values"]["tau_d"], ".0f"),
           "roll_stat": fmt(ch["input_residual_roll"]["statistic"], ".2f"),
           "steer_stat": fmt(ch["input_residual_steer"]["statistic"], ".2f"),
           "cross_thr": fmt(ch["input_residual_roll"]["threshold"], ".1f"),
           "roll_out": fmt(ch["input_residual_roll"]["n_outside95"]),
           "steer_out": fmt(ch["input_residual_steer"]["n_outside95"]),
           "n_lags": fmt(len(ch["input_residual_roll"]["lags_s"])),
           "fc_free": fmt(c["f_c free"]["values"]["f_c"], ".2f"),
           "fc_lo": fmt(c["f_c free"]["ci95"]["f_c"][0], ".2f"), "fc_hi": fmt(c["f_c free"]["ci95"]["f_c"][1], ".2f"),
           "sel_aic": st["selected_aic"], "sel_bic": st["selected_bic"], "sel_cv": str(st["selected_cv"]),
           "time_s": fmt(a["time_s"], ".0f")}
    return out


def chapter_results(a: dict) -> dict:
    """The record of ``results/model_adequacy.json``: the checks and the candidate structures.

    Parameters
    ----------
    a : dict
        :func:`analyse`.

    Returns
    -------
    dict
        ``checks`` (name -> statistic, threshold, passed), ``flags``, ``gains`` (four-gain fit),
        ``structures`` (name -> k, aic, bic, cv_vaf, vaf_roll, vaf_steer, values, ci95),
        ``selected`` (by aic, bic, cross-validation), ``settings``, ``time_s``; without run 105
        (the no-data build) ``missing_runs`` only.
    """
    if is_missing(a):   # the no-data build records which run it needed
        return {"missing_runs": list(a.missing)}
    res = a["res"]
    checks = {n: {k: c.get(k) for k in ("statistic", "threshold", "passed")} | {"z": c.get("z")}
              for n, c in res.quality["checks"].items()}
    st = a["structures"]
    return {"run": res.run_id, "checks": checks, "flags": [f["code"] for f in res.quality["flags"]],
            "gains": res.gains, "ci95": res.ci95,
            "structures": st["candidates"],
            "selected": {"aic": st["selected_aic"], "bic": st["selected_bic"], "cv": st["selected_cv"]},
            "halves": {"split_s": res.quality["checks"]["halves"]["split_s"],
                       "gains": res.quality["checks"]["halves"]["gains"]},
            "settings": {"method": res.method, "model": list(FOUR_GAINS), "thresholds": {
                "halves": adequacy.HALVES_MAX_Z, "rider_parameters": adequacy.RIDER_MAX_WALD,
                "estimator_contrast": adequacy.CONTRAST_MAX_Z,
                "input_residual": adequacy.CROSS_MAX_Z}, "cross_lags_s": [0.0, adequacy.CROSS_LAG_S],
                "cross_step_s": adequacy.CROSS_STEP_S},
            "time_s": a["time_s"]}
