"""Experiment-design chapter: the tables that set it beside the thesis, its prose numbers and results.

The ``*_table`` helpers put our Fisher information, standard errors, simulation study and designs
beside thesis Tables 4-1, 5-1, 5-2 and eq 5-10; :func:`chapter_results` is the results JSON and
:func:`prose_numbers` reads the prose's numbers from it. The science, including what the chapter
takes from the earlier ones (:func:`bikeid_core.design.inputs.design_inputs`), is in
:mod:`bikeid_core.design`; the printed values are in :mod:`bikeid_core.thesis.printed`.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core.design.inputs import DesignInputs
from bikeid_core.design.noise import NoiseModel
from bikeid_core.design.reduced import ReducedModel, published_gains, reduced_models  # reduced_models: the examples
from bikeid_core.design.signals import Multisine
from bikeid_core.design.simulation import SimulationResult, line_noise
from bikeid_core.models.whipple import thesis_model  # the examples
from bikeid_core.report.tables import side_by_side
from bikeid_core.thesis import printed

#: Thesis Table 5-1 (normalised SEM per gain, dimensionless) keyed by speed (m/s), the design chapter's key.
_TABLE_5_1 = {printed.SPEED[run]: dict(row) for run, row in printed.TABLE_5_1.items()}

__all__ = [
    "gains_table",
    "band_table",
    "frequency_table",
    "sem_table",
    "line_noise_table",
    "table_5_2",
    "thesis_error_ratio",
    "monte_carlo_table",
    "design_table",
    "chapter_results",
    "sources_table",
    "settings_table",
    "check_table",
    "simulation_summary",
    "prose_numbers",
]


def gains_table(models: dict, thesis: dict | None = None) -> "pd.DataFrame":
    """The gains of the reduced models used, beside their Table 4-1 rows.

    Parameters
    ----------
    models : dict of float -> ReducedModel
        Models by speed (m/s), e.g. :func:`reduced_models` or ``design_inputs(run).models``.
    thesis : dict of float -> dict, optional
        Reference gains by speed (m/s); default the selected Table 4-1 rows
        (:func:`bikeid_core.design.reduced.published_gains` of the runs of
        :data:`bikeid_core.thesis.printed.SPEED`; removed gains left out).

    Returns
    -------
    pandas.DataFrame
        Index (``model``, ``gain``); columns ``used``, ``thesis Table 4-1``, ``difference``
        (gain units), built with :func:`bikeid_core.report.tables.side_by_side`.

    Examples
    --------
    >>> float(gains_table(reduced_models()).loc[("3.2 m/s", "k_phi_p"), "difference"])
    0.0
    """
    thesis = {printed.SPEED[run]: published_gains(run) for run in printed.SPEED} if thesis is None else thesis
    parts = {f"{v} m/s": side_by_side(dict(zip(m.free, m.theta)), thesis[v],
                                      labels=("used", "thesis Table 4-1"), relative=False)
             for v, m in models.items()}
    return pd.concat(parts, names=["model", "gain"])


def band_table(sens: dict, models: dict) -> "pd.DataFrame":
    """Where the sensitivities lie (section 5-5-3, eq 5-9): one row per model and gain.

    Parameters
    ----------
    sens : dict
        Output of :func:`sensitivity_curves`.
    models : dict of float -> ReducedModel
        The same models.

    Returns
    -------
    pandas.DataFrame
        Index (``model``, ``gain``); columns ``peak (Hz)``, ``share in 0.2-4 Hz``,
        ``above 1 % of peak from (Hz)``, ``to (Hz)``.

    Examples
    --------
    >>> from bikeid_core.design.fisher import sensitivity_curves
    >>> m = reduced_models()
    >>> band_table(sensitivity_curves(thesis_model(), m, np.linspace(0.1, 10, 50)), m).shape
    (14, 4)
    """
    rows = []
    for v, m in models.items():
        b = sens[v]["band"]
        for j, name in enumerate(m.free):
            rows.append({"model": f"{v} m/s", "gain": name, "peak (Hz)": b["f_peak"][j],
                         "share in 0.2-4 Hz": b["fraction"][j], "above 1 % of peak from (Hz)": b["f_low"][j],
                         "to (Hz)": b["f_high"][j]})
    return pd.DataFrame(rows).set_index(["model", "gain"])


def frequency_table(ms: Multisine, eq_5_10=None) -> "pd.DataFrame":
    """The excited frequencies beside eq 5-10 as printed and times ten.

    Parameters
    ----------
    ms : Multisine
        The design.
    eq_5_10 : array_like, shape (n_sines,), optional
        Eq 5-10 as printed (Hz); default :data:`bikeid_core.thesis.printed.EQ_5_10`.

    Returns
    -------
    pandas.DataFrame
        Columns ``line k``, ``ours f = k/T (Hz)``, ``eq 5-10 printed (Hz)``,
        ``printed x 10 (Hz)``, ``ours - printed x 10 (Hz)``.

    Examples
    --------
    >>> from bikeid_core.design.signals import design_multisine
    >>> frequency_table(design_multisine(N=2**12, fs=25.0, n_starts=1)).shape
    (10, 5)
    """
    printed_hz = np.asarray(printed.EQ_5_10 if eq_5_10 is None else eq_5_10, dtype=float)
    return pd.DataFrame({"line k": ms.lines, "ours f = k/T (Hz)": ms.frequencies_hz,
                         "eq 5-10 printed (Hz)": printed_hz, "printed x 10 (Hz)": 10 * printed_hz,
                         "ours - printed x 10 (Hz)": ms.frequencies_hz - 10 * printed_hz})


def sem_table(info: dict, models: dict, thesis: dict | None = None) -> "pd.DataFrame":
    """Normalised SEM of every gain: ours, eq 5-5 as printed, Table 5-1, and the off-diagonal test.

    Parameters
    ----------
    info : dict of float -> dict
        :func:`bikeid_core.design.fisher.design_information` per speed.
    models : dict of float -> ReducedModel
        The models.
    thesis : dict of float -> dict, optional
        Default thesis Table 5-1 (:data:`bikeid_core.thesis.printed.TABLE_5_1`) keyed by speed.

    Returns
    -------
    pandas.DataFrame
        Index (``model``, ``gain``); columns ``ours`` (the marginal SEM, diag of F^-1),
        ``eq 5-5 as printed``, ``thesis Table 5-1``, ``printed formula / thesis``, and for
        section 5-7 ``1/sqrt(F_ii) (off-diagonal ignored)`` and ``largest |correlation| with
        another gain`` (all dimensionless).

    Examples
    --------
    >>> info = {3.2: {"sem_normalized": np.ones(4), "sem_normalized_thesis": np.ones(4) / 2,
    ...               "sem_normalized_conditional": np.ones(4) / 3, "corr": np.eye(4)}}
    >>> sem_table(info, {3.2: reduced_models()[3.2]}).shape
    (4, 6)
    """
    thesis = _TABLE_5_1 if thesis is None else thesis
    rows = []
    for v, m in models.items():
        i, corr = info[v], np.abs(info[v]["corr"] - np.eye(len(m.free)))
        for j, name in enumerate(m.free):
            rows.append({"model": f"{v} m/s", "gain": name, "ours": i["sem_normalized"][j],
                         "eq 5-5 as printed": i["sem_normalized_thesis"][j],
                         "thesis Table 5-1": thesis[v].get(name, np.nan),
                         "printed formula / thesis": i["sem_normalized_thesis"][j] / thesis[v].get(name, np.nan),
                         "1/sqrt(F_ii) (off-diagonal ignored)": i["sem_normalized_conditional"][j],
                         "largest |correlation| with another gain": np.max(corr[j])})
    return pd.DataFrame(rows).set_index(["model", "gain"])

def line_noise_table(sim: "SimulationResult", noise: NoiseModel) -> "pd.DataFrame":
    """:func:`bikeid_core.design.simulation.line_noise` per excited line, with the neighbours' estimate.

    Parameters
    ----------
    sim : SimulationResult
        A simulated experiment (:func:`bikeid_core.design.simulation.simulation_study`).
    noise : NoiseModel
        Its noise model.

    Returns
    -------
    pandas.DataFrame
        Per excited line: ``f (Hz)``, ``SNR |G W|^2 / E|V|^2``, ``E|V|^2 model (rad^2)``,
        ``estimate from neighbours (rad^2)``, ``eq 5-2 at the line (rad^2 per N)``.
    """
    r = line_noise(sim, noise)
    return pd.DataFrame({"f (Hz)": sim.ms.frequencies_hz, "SNR |G W|^2 / E|V|^2": r["snr"],
                         "E|V|^2 model (rad^2)": r["var_model"],
                         "estimate from neighbours (rad^2)": sim.var_V_hat[1],
                         "eq 5-2 at the line (rad^2 per N)": r["eq_5_2"]})

def table_5_2(sim: "SimulationResult", thesis: dict | None = None) -> "pd.DataFrame":
    """Table 5-2: true and estimated gains of the simulation study, ours and the thesis's.

    Parameters
    ----------
    sim : SimulationResult
        Output of :func:`simulation_study`.
    thesis : dict, optional
        Default ``bikeid_core.thesis.printed.TABLE_5_2[105]``.

    Returns
    -------
    pandas.DataFrame
        Index: the free gains; columns ``theta_0``, ``theta_hat``,
        ``(theta_0 - theta_hat)/theta_0`` and the thesis's three.
    """
    t52 = printed.TABLE_5_2[105] if thesis is None else thesis
    return pd.DataFrame({
        "theta_0": sim.theta_true, "theta_hat": sim.theta_hat, "(theta_0 - theta_hat)/theta_0": sim.relative_error,
        "thesis theta_0": [t52["true"].get(k, np.nan) for k in sim.free],
        "thesis theta_hat": [t52["estimated"].get(k, np.nan) for k in sim.free],
        "thesis error": [t52["relative_error"].get(k, np.nan) for k in sim.free],
    }, index=list(sim.free))


def thesis_error_ratio(free, v: float = 3.2) -> list:
    """The thesis's own ``|Table 5-2 error|`` / Table 5-1 SEM, per gain (NaN where missing).

    Parameters
    ----------
    free : sequence of str
        Gain names.
    v : float, optional
        Speed (m/s) whose Table 5-1 SEM column is used.

    Examples
    --------
    >>> [round(x) for x in thesis_error_ratio(("k_phi_p", "k_delta_d"))]
    [21, 63]
    """
    t51 = _TABLE_5_1
    return [abs(printed.TABLE_5_2[105]["relative_error"].get(k, np.nan)) / t51[v].get(k, np.nan)
            for k in free]


def monte_carlo_table(mc: dict, model: ReducedModel) -> "pd.DataFrame":
    """Monte Carlo spread of the estimates beside the predicted SEMs (section 5-8).

    Parameters
    ----------
    mc : dict
        Output of :func:`monte_carlo`.
    model : ReducedModel
        The simulated model.

    Returns
    -------
    pandas.DataFrame
        Index: the free gains; columns ``theta_0``, ``MC std``, ``predicted SEM (eq
        fisher)``, ``MC std / SEM``, ``SEM, eq 5-5 as printed``, ``MC std / printed``,
        ``thesis: |Table 5-2 error| / Table 5-1`` (gain units, ratios dimensionless).
    """
    return pd.DataFrame({
        "theta_0": model.theta, "MC std": mc["std"], "predicted SEM (eq fisher)": mc["predicted_sem"],
        "MC std / SEM": mc["std"] / mc["predicted_sem"], "SEM, eq 5-5 as printed": mc["predicted_sem_thesis"],
        "MC std / printed": mc["std"] / mc["predicted_sem_thesis"],
        "thesis: |Table 5-2 error| / Table 5-1": thesis_error_ratio(model.free),
    }, index=list(model.free))


def design_table(designs: dict, free) -> "pd.DataFrame":
    """The input designs of :func:`compare_designs`, one row each.

    Parameters
    ----------
    designs : dict
        Output of :func:`compare_designs`.
    free : sequence of str
        Free gains of the model the designs are for.

    Returns
    -------
    pandas.DataFrame
        Columns ``sines``, ``crest factor``, ``det F / det F_equal``, ``efficiency
        det^(1/p)``, ``SEM factor det^(1/2p)``, ``SEM <gain>`` per gain and
        ``frequencies (Hz)``.

    Examples
    --------
    >>> d = {"equal": {"n_sines": 10, "crest_factor": 1.6, "det_ratio": 1.0, "efficiency": 1.0,
    ...      "sem_factor": 1.0, "sem_normalized": [0.01], "frequencies_hz": []}}
    >>> design_table(d, ("k_phi_p",)).loc["equal", "frequencies (Hz)"]
    'the ten lines'
    """
    return pd.DataFrame({
        name: {"sines": d["n_sines"], "crest factor": d["crest_factor"], "det F / det F_equal": d["det_ratio"],
               "efficiency det^(1/p)": d["efficiency"], "SEM factor det^(1/2p)": d["sem_factor"],
               **{f"SEM {k}": s for k, s in zip(free, d["sem_normalized"])},
               "frequencies (Hz)": ", ".join(f"{f:.2f}" for f in d["frequencies_hz"]) if d["n_sines"] < 10 else "the ten lines"}
        for name, d in designs.items()}).T


def chapter_results(*, ms: Multisine, tb: dict, tb20: dict, models: dict, info: dict, sim: "SimulationResult",
                    sim_seed: int, mc: dict, mc_settings: dict, checks: dict, band: dict, designs: dict,
                    bench_s: float, ci: DesignInputs, errata: list) -> dict:
    """The headline numbers of the experiment-design chapter, for ``results/experiment_design.json``.

    Parameters
    ----------
    ms : Multisine
        The designed input.
    tb, tb20 : dict
        :func:`bikeid_core.design.signals.table_b_1` at 200 Hz and in the 20 Hz setting.
    models : dict of float -> ReducedModel
        The reduced models by speed.
    info : dict of float -> dict
        :func:`bikeid_core.design.fisher.design_information` per speed.
    sim : SimulationResult
        The 3.2 m/s simulation study; ``sim_seed`` its seed.
    sim_seed : int
        Seed of the simulation study.
    mc : dict
        :func:`monte_carlo` output.
    mc_settings : dict
        ``{"n_runs", "master_seed", "fraction_within_3_percent"}``.
    checks : dict
        :func:`check_sensitivities` per ``"<v> m/s"``.
    band : dict
        :func:`bikeid_core.design.fisher.band_summary`.
    designs : dict
        :func:`compare_designs` output.
    bench_s : float
        :func:`bikeid_core.design.fisher.time_sensitivities` (s).
    ci : DesignInputs
        Sources of the bicycle and noise model.
    errata : list of dict
        The chapter's errata.

    Returns
    -------
    dict
        Gains keyed by name; numpy values, made JSON by :func:`bikeid_core.results.write_results`.
    """
    free = models[3.2].free
    return {
        "fs": ms.fs, "N": ms.N, "T": ms.T, "frequencies_hz": ms.frequencies_hz, "lines": ms.lines,
        "max_abs_w": float(np.abs(ms.w).max()), "crest_factor": ms.crest_factor, "rms_w": ms.rms,
        "table_b_1": tb["properties"],
        "table_b_1_20hz": tb20["properties"],
        "thesis_table_b_1": {k: {"spectral_density": d["spectral_density"], "crest_factor": d["crest_factor"]}
                             for k, d in printed.TABLE_B_1.items()},
        "sem_normalized": {str(v): dict(zip(m.free, info[v]["sem_normalized"])) for v, m in models.items()},
        "sem_normalized_printed_eq_5_5": {str(v): dict(zip(m.free, info[v]["sem_normalized_thesis"]))
                                          for v, m in models.items()},
        "thesis_table_5_1": {str(v): d for v, d in _TABLE_5_1.items()},
        "simulation": {"true": dict(zip(free, sim.theta_true)), "estimated": dict(zip(free, sim.theta_hat)),
                       "relative_error": dict(zip(free, sim.relative_error)), "seed": sim_seed},
        "monte_carlo": {"n_runs": mc_settings["n_runs"], "master_seed": mc_settings["master_seed"],
                        "std": dict(zip(free, mc["std"])), "predicted_sem": dict(zip(free, mc["predicted_sem"])),
                        "predicted_sem_printed_eq_5_5": dict(zip(free, mc["predicted_sem_thesis"])),
                        "bias": dict(zip(free, mc["bias"])),
                        "fraction_within_3_percent": mc_settings["fraction_within_3_percent"],
                        "all_converged": bool(mc["converged"].all()), "elapsed_s": mc["elapsed"]},
        "sensitivity_check": {f"{v}": checks[f"{v} m/s"] for v in models},
        "band_check": band,
        "optimal_design": {name: {"n_sines": d["n_sines"], "crest_factor": d["crest_factor"],
                                  "det_ratio": d["det_ratio"], "efficiency": d["efficiency"],
                                  "sem_factor": d["sem_factor"],
                                  "sem_normalized": dict(zip(free, d["sem_normalized"])),
                                  "frequencies_hz": d["frequencies_hz"]} for name, d in designs.items()},
        "bench_design_s": bench_s,
        "models": {str(v): {"v": m.v, "source": m.source, "gains": dict(zip(m.free, m.theta))}
                   for v, m in models.items()},
        "sources": {"bicycle": ci.bike_source, "noise": ci.noise.source, "data_available": ci.data_available},
        "errata": errata,
    }


def sources_table(ci: DesignInputs) -> pd.DataFrame:
    """Where the bicycle, the three riders and the noise model of the chapter come from.

    Parameters
    ----------
    ci : DesignInputs

    Returns
    -------
    pandas.DataFrame
        Column ``source``; one row per input.
    """
    m = ci.models
    return pd.DataFrame({"source": [ci.bike_source, m[3.2].source, m[4.3].source, m[7.4].source, ci.noise.source]},
                        index=["bicycle + rider matrices", "rider, 3.2 m/s", "rider, 4.3 m/s", "rider, 7.4 m/s",
                               "noise model"])


def settings_table(ms: Multisine) -> pd.DataFrame:
    """Measurement settings of the designed experiment beside those printed in sections 5-4 and 5-9.

    Parameters
    ----------
    ms : Multisine
        The design.

    Returns
    -------
    pandas.DataFrame
        Columns ``ours``, ``thesis`` (NaN where the thesis prints none).

    Examples
    --------
    >>> from bikeid_core.design.signals import design_multisine
    >>> settings_table(design_multisine(N=2**12, fs=25.0, n_starts=1)).shape
    (6, 2)
    """
    p = printed.SETTINGS_5_9
    return pd.DataFrame(
        {"ours": [ms.fs, ms.N, ms.T, 1 / ms.fs, 1 / ms.T, ms.fs / 2],
         "thesis": [p["fs"], p["N"], p["T"], p["dt"], np.nan, np.nan]},
        index=["f_s (Hz)", "N", "T = N / f_s (s)", "Delta t = 1 / f_s (s)", "Delta f = 1 / T (Hz)",
               "f_n = f_s / 2 (Hz)"])


def check_table(checks: dict) -> pd.DataFrame:
    """The sensitivity checks as a table of formatted relative differences.

    Parameters
    ----------
    checks : dict
        :func:`bikeid_core.design.fisher.sensitivity_checks`.

    Returns
    -------
    pandas.DataFrame
        One row per model; ``G (rel.)`` and ``dG/d<gain> (rel.)`` (blank where a gain is not free).
    """
    t = pd.DataFrame(checks).T
    t.columns = ["G (rel.)"] + [f"dG/d{c} (rel.)" for c in t.columns[1:]]
    return t.map(lambda x: f"{x:.1e}" if np.isfinite(x) else "")


def simulation_summary(sim: SimulationResult) -> pd.DataFrame:
    """Size of the simulated angles beside section 5-8's printed maxima.

    Parameters
    ----------
    sim : SimulationResult

    Returns
    -------
    pandas.DataFrame
        Rows roll, steer; columns max with noise, max noise-free, rms noise, thesis max (rad).
    """
    th = printed.MAX_ANGLES_5_8
    return pd.DataFrame({"max |y| with noise (rad)": np.abs(sim.y).max(axis=1),
                         "max |y| noise-free (rad)": np.abs(sim.y_det).max(axis=1),
                         "rms noise (rad)": sim.v_noise.std(axis=1),
                         "thesis (max, rad)": [th["phi"], th["delta"]]}, index=["roll phi", "steer delta"])


def prose_numbers(results: dict) -> dict:
    """Numbers the chapter's prose quotes, formatted for glue, read from :func:`chapter_results`.

    Parameters
    ----------
    results : dict
        :func:`chapter_results`.

    Returns
    -------
    dict of str to str
    """
    r, mc, band, designs = results, results["monte_carlo"], results["band_check"], results["optimal_design"]
    cf_thesis = printed.TABLE_B_1["crested multisine"]["crest_factor"]
    ratio = [x / r["thesis_table_5_1"][v].get(k, np.nan)
             for v, sems in r["sem_normalized_printed_eq_5_5"].items() for k, x in sems.items()]
    err = np.abs(list(r["simulation"]["relative_error"].values()))
    thesis_ratio = thesis_error_ratio(list(r["simulation"]["true"]))
    best = max(designs, key=lambda k: designs[k]["det_ratio"])
    d = designs[best]
    return {
        "bench_s": f"{r['bench_design_s']:.2f}",
        "band_ok": str(band["all_peaks_in_band"]), "band_min_share": f"{band['min_share_in_band']:.4f}",
        "band_f_low": f"{band['f_low']:.2f}", "band_f_high": f"{band['f_high']:.2f}",
        "power_gain": f"{(cf_thesis / r['crest_factor']) ** 2:.2f}", "crest_ours": f"{r['crest_factor']:.3f}",
        "crest_thesis": f"{cf_thesis:.3f}",
        "sem_ratio_min": f"{np.nanmin(ratio):.2f}", "sem_ratio_max": f"{np.nanmax(ratio):.2f}",
        "sqrt_N": f"{np.sqrt(r['N']):.1f}",
        "sim_ok": str(bool(np.all(err < 0.03))), "sim_max_err": f"{err.max():.2%}",
        "mc_n": str(mc["n_runs"]), "mc_elapsed": f"{mc['elapsed_s']:.2f}",
        "mc_converged": str(mc["all_converged"]),
        "mc_within": f"{mc['fraction_within_3_percent']:.0%}",
        "thesis_ratio_gm": f"{float(np.exp(np.mean(np.log(thesis_ratio)))):.0f}",
        "best_design": best, "best_n_sines": str(d["n_sines"]), "best_crest": f"{d['crest_factor']:.2f}",
        "best_det_ratio": f"{d['det_ratio']:.1f}", "best_efficiency": f"{d['efficiency']:.2f}",
        "best_sem_factor": f"{d['sem_factor']:.2f}",
    }