"""Chapter "Which method to trust": the method study across the five speeds, tables and numbers.

The science is :mod:`bikeid_core.design.validation` (the study, the FIR window's share of the true
impulse response, the parametric stage fitted to the true and the window-cut response); this
module runs it with the chapter's settings (:func:`run_study`, :func:`cause`), turns it into
tables (:func:`summary_table`), figure arrays (:func:`bias_arrays`, :func:`coverage_arrays`) and
the prose numbers (:func:`conclusion`), and builds ``results/which_method.json``
(:func:`chapter_results`). Every helper that needs run 105 passes a missing run's stand-in through.
"""
from __future__ import annotations

import time

import numpy as np
import pandas as pd

from bikeid_core.data.preprocess import preprocess
from bikeid_core.design import validation
from bikeid_core.ident import fir, synthetic
from bikeid_core.plotting import validation as vplot
from bikeid_core.plotting.identify import figure_png
from bikeid_core.report.missing import is_missing, needs_data
from bikeid_core.report.prose import fmt

__all__ = ["KINDS", "remnant_check", "run_study", "cause", "summary_table", "cause_table", "bias_arrays", "coverage_arrays",
           "window_arrays", "remnant_plot", "bias_plot", "coverage_plot", "window_plot", "conclusion",
           "prose", "chapter_results"]

#: The three studies of the chapter: remnant kind and scale.
KINDS = {"torque": ("torque", 1.0), "output": ("output", 1.0), "noise-free": ("output", 0.0)}


@needs_data
def remnant_check(run, seed: int = 0, duration: float = 120.0, band=(0.2, 4.0)) -> dict:
    """Run 105's angle remnant beside that of a torque-remnant synthetic run of run 105's loop.

    The synthetic run has the reference rider of the torque model (the four gains fitted to run
    105) at run 105's speed; both remnants are the FIR remnants (eq 4-37) of the pipeline's
    pre-processing and FIR stage.

    Parameters
    ----------
    run : Run
        Run 105.
    seed : int, optional
        Seed of the synthetic run.
    duration : float, optional
        Its length (s).
    band : (float, float), optional
        Band (Hz) of the reported ratios.

    Returns
    -------
    dict
        ``f`` (Hz), ``psd_105`` and ``psd_sim`` ((n_f, 2), rad^2/Hz), ``coherence_105`` and
        ``coherence_sim`` (squared roll-steer coherence, (n_f,)), ``ratio`` (roll, steer: ratio
        of the remnant variances in ``band``, simulated / run 105), ``band``.
    """
    tm = synthetic.torque_remnant_model(run)
    gains = {g: v for g, v in tm["gains"].items() if v != 0.0}
    sim = synthetic.simulate_run(tm["speed"], gains, remnant_kind="torque", torque_model=tm, seed=seed,
                                 duration=duration)
    out = {}
    for key, r in (("105", run), ("sim", sim)):
        res = fir.identify_run(preprocess(r))
        f, S = synthetic.cross_spectrum(np.column_stack([res.remnant_roll, res.remnant_steer]), res.fs)
        out[f"psd_{key}"] = np.real(np.stack([S[:, 0, 0], S[:, 1, 1]], axis=1))
        out[f"coherence_{key}"] = np.abs(S[:, 0, 1]) ** 2 / (out[f"psd_{key}"][:, 0] * out[f"psd_{key}"][:, 1])
    inside = (f >= band[0]) & (f <= band[1])
    out.update(f=f, band=list(band), ratio=[float(out["psd_sim"][inside, i].sum() / out["psd_105"][inside, i].sum())
                                            for i in range(2)])
    return out


@needs_data
def run_study(run, truth: dict, *, n_runs: int = 10, jobs: int = 2, seed: int = 0, n_starts: int = 1,
              methods=validation.METHODS) -> dict:
    """Both methods, both remnant kinds and noise-free runs at every speed, on one executor.

    Parameters
    ----------
    run : Run
        Run 105 (its presence: the torque remnant is fitted to it, the bicycle is its).
    truth : dict
        :func:`bikeid_core.design.validation.truth_by_speed`.
    n_runs : int, optional
        Runs per speed, method and remnant kind (one noise-free run per speed and method).
    jobs : int, optional
        Worker processes (``ident.batch.map_tasks``).
    seed : int, optional
        First seed.
    n_starts : int, optional
        Seeded starts per identification.
    methods : sequence of str, optional
        Methods.

    Returns
    -------
    dict
        ``summary`` (kind -> :func:`bikeid_core.design.validation.summarise`), ``settings``,
        ``time_s`` (wall), ``fit_time_s`` and ``fit_cpu_s`` (method -> median wall and CPU time
        of one identification, s), ``cpu_s`` (CPU time of all identifications, s).
    """
    t0 = time.perf_counter()
    tasks, label = [], []
    for kind, (rk, scale) in KINDS.items():
        t = validation.study_tasks(truth, methods=methods, n_runs=1 if scale == 0 else n_runs, seed=seed,
                                   remnant_kind=rk, remnant_scale=scale, n_starts=n_starts)
        tasks += t
        label += [kind] * len(t)
    rows = validation.map_rows(tasks, jobs=jobs)
    summary = {kind: validation.summarise({"runs": [r for r, k in zip(rows, label) if k == kind]})
               for kind in KINDS}
    times = {m: float(np.median([r["time_s"] for r in rows if r["method"] == m and r["time_s"] is not None]))
             for m in methods}
    cpu = {m: float(np.median([r["cpu_s"] for r in rows if r["method"] == m and r.get("cpu_s") is not None]))
           for m in methods}
    return {"summary": summary, "time_s": time.perf_counter() - t0, "fit_time_s": times, "fit_cpu_s": cpu,
            "cpu_s": float(sum(r["cpu_s"] for r in rows if r.get("cpu_s") is not None)),
            "settings": {"n_runs": n_runs, "n_noise_free": 1, "jobs": jobs, "seed": seed, "n_starts": n_starts,
                         "methods": list(methods), "kinds": {k: {"remnant_kind": a, "remnant_scale": b}
                                                             for k, (a, b) in KINDS.items()},
                         "n_fits": len(tasks), "model": list(validation.STUDY_GAINS),
                         "truth": {str(k): v for k, v in truth.items()}}}


@needs_data
def cause(run, truth: dict) -> dict:
    """The FIR window's share of the true impulse response and the bias it causes, per speed.

    Parameters
    ----------
    run : Run
        Run 105 (its bicycle).
    truth : dict
        :func:`bikeid_core.design.validation.truth_by_speed`.

    Returns
    -------
    dict
        Speed key ``"%.1f"`` -> ``energy`` (:func:`bikeid_core.design.validation.window_energy`) and
        ``fit`` (:func:`bikeid_core.design.validation.window_fit`, one start).
    """
    return {f"{k:.1f}": {"energy": validation.window_energy(v["speed"], v["gains"]),
                         "fit": validation.window_fit(v["speed"], v["gains"], seeds=(0,))}
            for k, v in sorted(truth.items())}


def _label(method, kind):
    return f"{method} {kind}"


@needs_data
def summary_table(study: dict, kind: str) -> pd.DataFrame:
    """Bias, spread and coverage per speed and gain, the methods side by side.

    Parameters
    ----------
    study : dict
        :func:`run_study`.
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
        for g in validation.STUDY_GAINS:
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
        :func:`cause`.
    study : dict
        :func:`run_study` (its noise-free two-stage biases).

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
def bias_arrays(study: dict, kinds=("torque", "noise-free")) -> dict:
    """Arrays for :func:`bikeid_core.plotting.validation.bias_figure`.

    Parameters
    ----------
    study : dict
        :func:`run_study`.
    kinds : sequence of str, optional
        Studies shown.

    Returns
    -------
    dict
        ``speeds`` (m/s), ``bias`` and ``bias_se`` (label -> gain -> array, percent).
    """
    bias, se, speeds = {}, {}, None
    for kind in kinds:
        for m, sm in study["summary"][kind]["methods"].items():
            keys = list(sm["by_speed"])
            speeds = np.array([float(k) for k in keys])
            lab = _label(m, kind)
            bias[lab] = {g: _arr([sm["by_speed"][k]["gains"][g]["bias_pct"] for k in keys]) for g in validation.STUDY_GAINS}
            se[lab] = {g: np.nan_to_num(_arr([sm["by_speed"][k]["gains"][g]["bias_se_pct"] for k in keys]))
                       for g in validation.STUDY_GAINS}
    return {"speeds": speeds, "bias": bias, "bias_se": se}


@needs_data
def coverage_arrays(study: dict, kinds=("torque", "output")) -> dict:
    """Arrays for :func:`bikeid_core.plotting.validation.coverage_figure`: all four gains pooled per speed.

    Parameters
    ----------
    study : dict
        :func:`run_study`.
    kinds : sequence of str, optional
        Studies shown.

    Returns
    -------
    dict
        ``speeds`` (m/s), ``coverage`` (label -> array), ``band`` (label -> (n_v, 2)).
    """
    cov, band, speeds = {}, {}, None
    for kind in kinds:
        for m, sm in study["summary"][kind]["methods"].items():
            keys = list(sm["by_speed"])
            speeds = np.array([float(k) for k in keys])
            k_hit, n = [], []
            for k in keys:
                gs = sm["by_speed"][k]["gains"].values()
                k_hit.append(sum(e.get("n_covered", 0) for e in gs))
                n.append(sum(e["n_intervals"] for e in gs))
            lab = _label(m, kind)
            cov[lab] = np.array([a / b if b else np.nan for a, b in zip(k_hit, n)])
            band[lab] = np.array([validation.coverage_interval(a, b) if b else (np.nan, np.nan) for a, b in zip(k_hit, n)])
    return {"speeds": speeds, "coverage": cov, "band": band}


@needs_data
def window_arrays(c: dict, study: dict, gains=("k_phi_p", "k_delta_i", "k_delta_d")) -> dict:
    """Arrays for :func:`bikeid_core.plotting.validation.window_figure`.

    Parameters
    ----------
    c : dict
        :func:`cause`.
    study : dict
        :func:`run_study`.
    gains : sequence of str, optional
        Gains shown.

    Returns
    -------
    dict
        Keyword arguments of ``window_figure``.
    """
    keys = list(c)
    nf = study["summary"]["noise-free"]["methods"]["two-stage"]["by_speed"]
    return {"speeds": np.array([float(k) for k in keys]),
            "outside": {ch: _arr([c[k]["energy"][f"outside_{ch}"] for k in keys]) for ch in ("roll", "steer")},
            "bias_true": {g: _arr([c[k]["fit"]["true"][g] for k in keys]) for g in gains},
            "bias_cut": {g: _arr([c[k]["fit"]["cut"][g] for k in keys]) for g in gains},
            "bias_pipeline": {g: _arr([nf[k]["gains"][g]["bias_pct"] for k in keys]) for g in gains},
            "gains": list(gains)}


@needs_data
def remnant_plot(check: dict):
    """:func:`bikeid_core.plotting.validation.remnant_figure` of :func:`remnant_check`.

    Parameters
    ----------
    check : dict
        :func:`remnant_check`: frequencies (Hz), run 105's and the synthetic run's remnant
        spectra and coherences.

    Returns
    -------
    IPython.display.Image
    """
    return _image(vplot.remnant_figure(check["f"], check["psd_105"], check["psd_sim"], check["coherence_105"],
                                       check["coherence_sim"], labels=("run 105", "synthetic, torque remnant")))


@needs_data
def bias_plot(study: dict, kinds=("torque", "noise-free")):
    """:func:`bikeid_core.plotting.validation.bias_figure` of :func:`bias_arrays`.

    Parameters
    ----------
    study : dict
        :func:`run_study`.
    kinds : sequence of str, optional
        Remnant kinds shown (``"torque"``, ``"output"``, ``"noise-free"``).

    Returns
    -------
    IPython.display.Image
    """
    a = bias_arrays(study, kinds)
    return _image(vplot.bias_figure(validation.STUDY_GAINS, a["speeds"], a["bias"], a["bias_se"]))


@needs_data
def coverage_plot(study: dict, kinds=("torque", "output")):
    """:func:`bikeid_core.plotting.validation.coverage_figure` of :func:`coverage_arrays`.

    Parameters
    ----------
    study : dict
        :func:`run_study`.
    kinds : sequence of str, optional
        Remnant kinds shown (``"torque"``, ``"output"``).

    Returns
    -------
    IPython.display.Image
    """
    a = coverage_arrays(study, kinds)
    return _image(vplot.coverage_figure(a["speeds"], a["coverage"], a["band"]))


@needs_data
def window_plot(c: dict, study: dict):
    """:func:`bikeid_core.plotting.validation.window_figure` of :func:`window_arrays`.

    Parameters
    ----------
    c : dict
        :func:`cause`: the FIR window's share of the two-stage bias per speed.
    study : dict
        :func:`run_study`.

    Returns
    -------
    IPython.display.Image
    """
    return _image(vplot.window_figure(**window_arrays(c, study)))


@needs_data
def conclusion(study: dict, c: dict) -> dict:
    """The chapter's numbers and the verdict on the issue's targets, formatted for the prose.

    Targets: the direct method's noise-free bias below 0.5 % at every speed; its pooled 95 %
    coverage between 90 and 98 % with the torque remnant; its spread no worse than the two-stage
    method's at any speed (every gain, torque remnant).

    Parameters
    ----------
    study : dict
        :func:`run_study`.
    c : dict
        :func:`cause`.

    Returns
    -------
    dict
        ``numbers`` (raw values) and ``text`` (name -> formatted string for glue).
    """
    S = study["summary"]
    G = validation.STUDY_GAINS

    def max_abs_bias(kind, m):
        return max(abs(e["bias_pct"]) for s in S[kind]["methods"][m]["by_speed"].values()
                   for e in s["gains"].values() if e["bias_pct"] is not None)

    def pooled(kind, m):
        p = S[kind]["methods"][m]["pooled"]["all"]
        return p["coverage"], p["coverage_ci95"], p["n"]

    ratio = {}
    for v, s in S["torque"]["methods"]["direct"]["by_speed"].items():
        t = S["torque"]["methods"]["two-stage"]["by_speed"][v]["gains"]
        ratio[v] = {g: s["gains"][g]["spread_pct"] / t[g]["spread_pct"] for g in G
                    if s["gains"][g]["spread_pct"] is not None and t[g]["spread_pct"]}
    worst = max(((v, g, r) for v, d in ratio.items() for g, r in d.items()), key=lambda x: x[2])
    rmse = {m: max(e["rmse_pct"] for s in S["torque"]["methods"][m]["by_speed"].values()
                   for e in s["gains"].values() if e["rmse_pct"] is not None) for m in S["torque"]["methods"]}
    cov_d, ci_d, n_d = pooled("torque", "direct")
    cov_t, ci_t, n_t = pooled("torque", "two-stage")
    cov_do, ci_do, _ = pooled("output", "direct")
    nf_d, nf_t = max_abs_bias("noise-free", "direct"), max_abs_bias("noise-free", "two-stage")
    out22 = c["2.2"]["energy"]
    targets = {"noise_free_bias": nf_d < 0.5, "coverage": 0.90 <= cov_d <= 0.98,
               "spread": worst[2] <= 1.0}
    n_failed = {kind: {m: S[kind]["methods"][m]["n_failed"] for m in S[kind]["methods"]} for kind in S}
    kinds = {m: sorted({k for s in S["torque"]["methods"][m]["by_speed"].values() for k in s["ci95_kinds"]})
             for m in S["torque"]["methods"]}
    numbers = {"noise_free_max_bias_pct": {"direct": nf_d, "two-stage": nf_t},
               "pooled_coverage_torque": {"direct": [cov_d, ci_d, n_d], "two-stage": [cov_t, ci_t, n_t]},
               "pooled_coverage_output_direct": [cov_do, ci_do],
               "spread_ratio_direct_over_two_stage": ratio, "worst_spread_ratio": list(worst),
               "max_rmse_pct_torque": rmse, "targets_met": targets, "n_failed": n_failed, "ci95_kinds": kinds,
               "outside_window_2_2": [out22["outside_roll"], out22["outside_steer"]]}
    text = {"nf_direct": fmt(nf_d, ".2f"), "nf_two_stage": fmt(nf_t, ".1f"),
            "cov_direct": fmt(100 * cov_d, ".0f"), "cov_direct_lo": fmt(100 * ci_d[0], ".0f"),
            "cov_direct_hi": fmt(100 * ci_d[1], ".0f"), "cov_direct_n": str(n_d),
            "cov_two_stage": fmt(100 * cov_t, ".0f"), "cov_two_stage_lo": fmt(100 * ci_t[0], ".0f"),
            "cov_two_stage_hi": fmt(100 * ci_t[1], ".0f"),
            "cov_direct_output": fmt(100 * cov_do, ".0f"),
            "worst_ratio": fmt(worst[2], ".2f"), "worst_ratio_speed": worst[0], "worst_ratio_gain": worst[1],
            "rmse_direct": fmt(rmse["direct"], ".1f"), "rmse_two_stage": fmt(rmse["two-stage"], ".1f"),
            "out22_roll": fmt(100 * out22["outside_roll"], ".0f"), "out22_steer": fmt(100 * out22["outside_steer"], ".0f"),
            "decay22": fmt(out22["decay_1pct_s"], ".0f"),
            "cut22_kdi": fmt(c["2.2"]["fit"]["cut"]["k_delta_i"], ".0f"),
            "true22_kdi": fmt(abs(c["2.2"]["fit"]["true"]["k_delta_i"]), ".1e"),
            "target_bias": "met" if targets["noise_free_bias"] else "not met",
            "target_coverage": "met" if targets["coverage"] else "not met",
            "target_spread": "met" if targets["spread"] else "not met",
            "n_failed": str(sum(sum(d.values()) for d in n_failed.values())),
            "kinds_direct": ", ".join(kinds["direct"]), "kinds_two_stage": ", ".join(kinds["two-stage"])}
    return {"numbers": numbers, "text": text}


def _image(fig):
    """A figure as a PNG image for the notebook (the plotting layer's figures are made without pyplot)."""
    from IPython.display import Image  # deferred on purpose: only a notebook displays the figure

    return Image(data=figure_png(fig))


def prose(concl) -> dict:
    """The prose numbers of :func:`conclusion` for ``glue_all``: ``n/a`` for each when run 105 is missing.

    Parameters
    ----------
    concl : dict or Unavailable
        :func:`conclusion`.

    Returns
    -------
    dict
        Name -> formatted string.
    """
    if is_missing(concl):
        return dict.fromkeys(_TEXT_KEYS, "n/a")
    return dict(concl["text"])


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
        :func:`run_study`.
    c : dict or Unavailable
        :func:`cause`.
    concl : dict or Unavailable
        :func:`conclusion`.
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
            "cause": c, "conclusion": part(concl, "numbers"), "settings": settings}
