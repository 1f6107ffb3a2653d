"""Chapter 4 (parametric identification): its stages, prose numbers, figures and results record.

The chapter runs the chain of :mod:`bikeid_core.ident.chain` stage by stage (:data:`preprocess`,
:data:`fir_estimate`, :data:`fit_problem`, :data:`fit`, :data:`bootstrap`) and reads its fits with
:data:`analyse` (:func:`bikeid_core.ident.analysis.analyse_chain`): the package's functions, passing
a missing run's stand-in through (:func:`bikeid_core.report.missing.needs_data`), as do the helpers
here: the seeds (:func:`seed_table`), the other runs of Table 4-1 (:func:`other_runs`), run 105
by both methods (:func:`identify_both`, :func:`method_numbers`), the prose numbers
(:func:`chapter_numbers`), the figures and the results record (:func:`results_record`). The
comparison tables (Table 4-1, 4-2...) are :mod:`bikeid_core.report.parametric_tables`.
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pandas as pd

from bikeid_core.data.preprocess import preprocess as _preprocess
from bikeid_core.data.table import load_any
from bikeid_core.ident import analysis, chain, fir, metrics, pipeline, reduction, whittle
from bikeid_core.ident.output_error import impulse_response, simulate_steer
from bikeid_core.ident.problem import FitResult, problem_from_fir
from bikeid_core.ident.synthetic import KNOWN_TRUTH_GAINS
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.plotting import fit as fplot
from bikeid_core.report.missing import Unavailable, needs_data
from bikeid_core.report.parametric_tables import sequence_table
from bikeid_core.thesis import printed

__all__ = ["SEQUENCES", "preprocess", "fir_estimate", "fit_problem", "fit", "bootstrap", "analyse",
           "vaf_by_size", "gain_deviation", "identify_both", "seed_table", "other_runs",
           "chapter_numbers", "figure_steer_fit", "figure_impulse", "figure_covariances",
           "figure_contributions", "figure_reduction_vaf", "method_numbers", "method_residuals",
           "figure_method_fits", "results_record"]

#: The chapter's names of the three reduction sequences (Table 4-1) -> delay models.
SEQUENCES = {"tau0": "none", "pade": "pade", "exact_delay": "exact"}

# The chain's stages and readings as the notebook calls them (a missing run's stand-in passes through).
#: ``data.preprocess.preprocess``: RiderID's pre-processing.
preprocess = needs_data(_preprocess)
#: ``ident.fir.identify_run``: the FIR estimate (the thesis's window by default).
fir_estimate = needs_data(fir.identify_run)
#: ``ident.problem.problem_from_fir``: the output-error criterion of eq 4-40.
fit_problem = needs_data(problem_from_fir)
#: ``ident.chain.fit_chain``: seeded starts, the delay cascade, the reductions.
fit = needs_data(chain.fit_chain)
#: ``ident.chain.bootstrap``: the remnant block bootstrap.
bootstrap = needs_data(chain.bootstrap)
#: ``ident.analysis.analyse_chain``: what the delay-free fits say (variants, delays, eigenvalues...).
analyse = needs_data(analysis.analyse_chain)
#: ``ident.reduction.vaf_by_size``: the greedy and the orthogonal reduction side by side.
vaf_by_size = needs_data(reduction.vaf_by_size)
#: ``ident.analysis.gain_deviation``: the largest relative deviation of each fit's gains from a reference.
gain_deviation = needs_data(analysis.gain_deviation)


@needs_data
def identify_both(path, methods=("two-stage",), **kwargs) -> dict:
    """``ident.pipeline.identify`` (the command's chain) on a run file, once per method.

    Parameters
    ----------
    path : str or Path
        The run's file (a missing run's stand-in passes through).
    methods : sequence of str, optional
        Method names (``ident.methods.METHODS``).
    **kwargs
        Passed to ``ident.pipeline.identify`` (e.g. ``n_boot=20``).

    Returns
    -------
    dict of str -> ident.pipeline.Identification
    """
    return {m: pipeline.identify(path, method=m, keep_traces=False, **kwargs) for m in methods}


@needs_data
def seed_table(a: analysis.ChainAnalysis) -> pd.DataFrame:
    """The seeded full fits, one column per seed (transposed to fit the page).

    Parameters
    ----------
    a : ident.analysis.ChainAnalysis
        The chapter's analysed chain (:data:`analyse`).

    Returns
    -------
    pandas.DataFrame
        Index the eight gains, ``VAF (%)``, ``cost (rad²)``, ``nfev``, ``time (s)``; one column per seed.
    """
    rows = {f"seed {i}": list(r.gains) + [r.vaf_fir, r.cost, r.nfev, r.time_s]
            for i, r in enumerate(a.chain.seed_fits)}
    return pd.DataFrame(rows, index=list(GAIN_NAMES) + ["VAF (%)", "cost (rad²)", "nfev", "time (s)"])


def other_runs(identified: dict) -> dict:
    """The other Table 4-1 runs' delay-free sequences beside the thesis rows.

    Parameters
    ----------
    identified : dict of int -> (list of FitResult, int)
        :func:`bikeid_core.ident.analysis.identify_runs` of runs of :data:`printed.TABLE_4_1`.

    Returns
    -------
    dict
        ``tables`` ({run id: :func:`sequence_table` beside Table 4-1}), ``table`` (all of
        them, transposed, stacked by run), ``results``
        ({str(run id): JSON-ready sequences and selected step}) and ``found`` (list of ids).
    """
    tables = {rid: sequence_table(seq, printed.TABLE_4_1[rid]["tau0"]) for rid, (seq, _) in identified.items()}
    results = {str(rid): {"sequences": {"tau0": [s.as_step() for s in seq]}, "selected": selected}
               for rid, (seq, selected) in identified.items()}
    table = (pd.concat({rid: t.T for rid, t in tables.items()}, names=["run"]) if tables
             else pd.DataFrame({"note": ["no other run of Table 4-1 is in the data folder"]}))
    return {"tables": tables, "table": table, "results": results, "found": list(identified)}


_NUMBER_KEYS = ("H_fw_eq_3_1", "H_fw_vp", "vaf_full_eq_4_23", "vaf_full_vafm", "H_fw_vp_diff_pct",
                "vp_gain_dev_pct", "zeta_printed_dev_pct", "zeta_printed_vaf", "zoh_dev_pct",
                "seed_spread_pct", "selected_tau0", "selected_tau0_free", "selected_pade",
                "selected_pade_free", "selected_exact", "same_order", "tau0_3_vaf", "pade_4_text",
                "n_boot", "n_runaway_full", "n_unstable_full", "n_runaway_selected", "se_boot_min",
                "se_boot_max", "se_jac_min", "se_jac_max", "ratio_sel_min", "ratio_sel_max",
                "ratio_full_min", "ratio_full_max", "ortho_better", "ortho_worse", "fit_wall_s")


def chapter_numbers(a) -> dict:
    """The numbers the chapter's prose quotes, formatted, keyed for ``{glue:text}``.

    For the stand-in of a missing run every key is present with the value ``"n/a"``.

    Parameters
    ----------
    a : ident.analysis.ChainAnalysis or Unavailable
        The chapter's analysed chain (:data:`analyse`).

    Returns
    -------
    dict of str -> str
    """
    if isinstance(a, Unavailable):
        return {k: "n/a" for k in _NUMBER_KEYS}
    p, full, c, H_vp = a.problem, a.full, a.chain, a.H_fw_alternative
    y_full = simulate_steer(p, full.gains)
    dev = analysis.gain_deviation(a.variants, printed.TABLE_4_1[105]["tau0"][0][0])
    seeds = seed_table(a).loc[list(GAIN_NAMES)]
    spread = ((seeds.max(axis=1) - seeds.min(axis=1)).abs() / seeds.abs().mean(axis=1)).max()
    pade4 = reduction.step_with(c.sequences["pade"], 4)
    se_sel, ratio = a.se_table.loc["selected"], a.se_table["robust / thesis"]
    rel_boot = se_sel["SE bootstrap (robust)"] / se_sel["gain"].abs() * 100
    rel_jac = se_sel["SE Jacobian (thesis)"] / se_sel["gain"].abs() * 100
    ortho = reduction.vaf_by_size(c.sequences["none"], c.orthogonal).dropna()
    gain = ortho["VAF orthogonal (%)"] - ortho["VAF greedy (%)"]
    vp, zeta, zoh = (a.variants[n] for n in analysis.CHOICE_NAMES[1:])
    free_sets = [printed.free_gains(g) for g, _ in printed.TABLE_4_1[105]["tau0"][:5]]
    boot_full, boot_sel = a.bootstrap["full"], a.bootstrap["selected"]
    out = {
        "H_fw_eq_3_1": str([float(h) for h in printed.H_FW_EQ_3_1]),
        "H_fw_vp": str(np.round(H_vp, 5).tolist()),
        "vaf_full_eq_4_23": f"{metrics.vaf(p.target, y_full):.3f}",
        "vaf_full_vafm": f"{metrics.vaf(p.target, y_full, remove_mean=True):.3f}",
        "H_fw_vp_diff_pct": f"{100 * np.max(np.abs(H_vp / printed.H_FW_EQ_3_1 - 1)):.3f}",
        "vp_gain_dev_pct": f"{np.max(np.abs(vp.gains / full.gains - 1)) * 100:.3f}",
        "zeta_printed_dev_pct": f"{dev[analysis.CHOICE_NAMES[2]]:.0f}",
        "zeta_printed_vaf": f"{zeta.vaf_fir:.2f}",
        "zoh_dev_pct": f"{dev[analysis.CHOICE_NAMES[3]]:.1f}",
        "seed_spread_pct": f"{100 * spread:.2e}",
        "selected_tau0": str(c.selected["none"]), "selected_tau0_free": ", ".join(a.selected.free),
        "selected_pade": str(c.selected["pade"]),
        "selected_pade_free": ", ".join(c.selected_fit("pade").free),
        "selected_exact": str(c.selected["exact"]),
        "same_order": str(reduction.follows(c.sequences["none"], free_sets)),
        "tau0_3_vaf": f"{reduction.step_with(c.sequences['none'], 3).vaf_fir:.1f}",
        "pade_4_text": (f"a stable model with VAF {pade4.vaf_fir:.1f} %" if pade4.stable else "neither "
                        "continuation nor the seeded restarts found a stable model (reported as VAF 0)"),
        "n_boot": str(boot_full["n_boot"]), "n_runaway_full": str(boot_full["n_runaway"]),
        "n_unstable_full": str(boot_full["n_unstable"]), "n_runaway_selected": str(boot_sel["n_runaway"]),
        "se_boot_min": f"{rel_boot.min():.1f}", "se_boot_max": f"{rel_boot.max():.1f}",
        "se_jac_min": f"{rel_jac.min():.2f}", "se_jac_max": f"{rel_jac.max():.2f}",
        "ratio_sel_min": f"{ratio.loc['selected'].min():.0f}",
        "ratio_sel_max": f"{ratio.loc['selected'].max():.0f}",
        "ratio_full_min": f"{ratio.loc['full'].min():.0f}",
        "ratio_full_max": f"{ratio.loc['full'].max():.0f}",
        "ortho_better": str(ortho[gain > 0]["n"].tolist() or "none"),
        "ortho_worse": str(ortho[gain < 0]["n"].tolist() or "none"),
        "fit_wall_s": f"{c.timings['total']:.1f}",
    }
    assert set(out) == set(_NUMBER_KEYS)
    return out


# ---------------------------------------------------------------------------- figures
def _placeholder_figure(func):
    """Like ``needs_data``, but draw an empty panel saying which run is missing (a captioned
    figure cell must show a figure in the no-data build too)."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        for x in args:
            if isinstance(x, Unavailable):
                return fplot.missing_panel(x.missing)
        return func(*args, **kwargs)
    return wrapper


@_placeholder_figure
def figure_steer_fit(identified, a):
    """Fig 4-9: measured, FIR and selected-model steer angle, a 20 s window (axes).

    Parameters
    ----------
    identified : ident.fir.RunFIR
        The run's FIR estimate (:data:`fir_estimate`).
    a : ident.analysis.ChainAnalysis
        The chapter's analysed chain (:data:`analyse`).
    """
    y_sel = simulate_steer(a.problem, a.selected.gains)
    return fplot.plot_steer_fit(identified.t, identified.steer, identified.steer_fir, y_sel, window=(10, 30))


@_placeholder_figure
def figure_impulse(identified, a):
    """Fig 4-10: FIR impulse response beside the full and selected models (axes).

    Parameters
    ----------
    identified : ident.fir.RunFIR
        The run's FIR estimate (:data:`fir_estimate`).
    a : ident.analysis.ChainAnalysis
        The chapter's analysed chain (:data:`analyse`).
    """
    model = identified.model
    causal = model.lags >= 0
    n_imp = int(causal.sum())
    resp = {"8 gains": impulse_response(a.problem, a.full.gains, n_imp)[:, :2],
            "4 gains (selected)": impulse_response(a.problem, a.selected.gains, n_imp)[:, :2]}
    return fplot.plot_impulse(model.lags[causal] / model.fs, model.g[causal], resp)


@_placeholder_figure
def figure_covariances(sequence):
    """Figs 4-11, 4-12: normalised covariances along a reduction sequence (axes).

    Parameters
    ----------
    sequence : list of FitResult
        A reduction sequence of the chain (e.g. ``fitted.sequences["none"]``).
    """
    return fplot.plot_covariances(*analysis.normalised_covariances(sequence))


@_placeholder_figure
def figure_contributions(a):
    """Fig 4-15: impulse response and per-gain torque contributions of the selected model (axes).

    Parameters
    ----------
    a : ident.analysis.ChainAnalysis
        The chapter's analysed chain (:data:`analyse`).
    """
    c = a.contributions
    return fplot.plot_contributions(c["t"], c["roll"], c["steer"], c["contributions"])


@_placeholder_figure
def figure_reduction_vaf(fitted):
    """VAF versus number of parameters, greedy and orthogonal reduction (axes).

    Parameters
    ----------
    fitted : ident.chain.ChainFit
        The chain, with its delay-free and orthogonal reductions.
    """
    seq, ortho = fitted.sequences["none"], fitted.orthogonal
    return fplot.plot_reduction_vaf({
        "greedy (Table 4-1)": ([len(s.free) for s in seq], [s.vaf_fir for s in seq]),
        "eigenvector basis": ([s["n_params"] for s in ortho], [s["vaf_fir"] for s in ortho])})


@_placeholder_figure
def figure_method_fits(res):
    """Each method's steer fit, residual spectra and the residuals' coherence (axes).

    Parameters
    ----------
    res : dict
        :func:`method_residuals`.
    """
    return fplot.plot_method_fits(res["t"], res["steer"], res["models"], res["f"], res["psd"], res["coherence"])


# ---------------------------------------------------------------------------- two methods, record
def method_numbers(identified) -> dict:
    """The prose numbers of the methods' comparison: largest absolute difference from Table 4-1 per method,
    the quality verdicts, the wall times and the VAF, formatted (``"n/a"`` for a missing run); with the
    direct and Whittle methods, the largest difference of their gains (%) and the range of the ratio
    of their 95 % interval widths (direct / Whittle).

    Parameters
    ----------
    identified : dict of str -> ident.pipeline.Identification, or Unavailable
        :func:`identify_both`.

    Returns
    -------
    dict of str -> str
        ``<key>_max_diff`` (%), ``<key>_inside`` (Table 4-1 values inside the method's ``ci95``),
        ``<key>_quality``, ``<key>_time`` (s), ``<key>_vaf`` (%, steer, against the measurement),
        ``<key>`` the method name with ``-`` as ``_``; ``whittle_vs_direct_max_pct``,
        ``width_ratio_min``, ``width_ratio_max``.
    """
    keys = ("max_diff", "inside", "quality", "time", "vaf")
    if isinstance(identified, Unavailable):
        out = {f"{m.replace('-', '_')}_{k}": "n/a" for m in ("two-stage", "direct", "whittle") for k in keys}
        out.update({"whittle_vs_direct_max_pct": "n/a", "width_ratio_min": "n/a", "width_ratio_max": "n/a"})
        return out
    row, _ = printed.selected_row(105)
    out = {}
    for m, r in identified.items():
        key = m.replace("-", "_")
        diffs = [abs(r.gains[n] / row[n] - 1) * 100 for n in r.gains if row.get(n)]
        out[f"{key}_max_diff"] = f"{max(diffs):.2f}"
        inside = [n for n in r.gains if row.get(n) is not None and r.ci95[n][0] is not None
                  and r.ci95[n][0] <= row[n] <= r.ci95[n][1]]
        out[f"{key}_inside"] = f"{len(inside)} of {sum(row.get(n) is not None for n in r.gains)}"
        out[f"{key}_quality"] = ("clean" if r.quality["ok"] else
                                 "flagged: " + "; ".join(f["message"] for f in r.quality["flags"]))
        out[f"{key}_time"] = f"{r.timings['total']:.0f}"
        out[f"{key}_vaf"] = f"{r.vaf_measured:.1f}"
    if "whittle" in identified and "direct" in identified:
        w, d = identified["whittle"], identified["direct"]
        common = [n for n in w.gains if n in d.gains]
        out["whittle_vs_direct_max_pct"] = f"{max(abs(w.gains[n] / d.gains[n] - 1) * 100 for n in common):.0f}"
        ratio = [(d.ci95[n][1] - d.ci95[n][0]) / (w.ci95[n][1] - w.ci95[n][0]) for n in common]
        out["width_ratio_min"], out["width_ratio_max"] = f"{min(ratio):.1f}", f"{max(ratio):.1f}"
    return out


@needs_data
def method_residuals(path, identified: dict, methods=("direct", "whittle")) -> dict:
    """Each method's steer fit and residual spectra on run ``path``, for :func:`figure_method_fits`.

    The residual ``y - y_bar(theta)`` of each method's gains on the direct criterion's data (the
    pre-processed roll and steer), its Tukey-tapered, Daniell-smoothed cross-spectrum
    (``ident.whittle.residual_spectrum``: the Whittle method's weighting, the same taper and
    smoothing for both methods), as one-sided PSDs and the squared coherence of roll and steer.

    Parameters
    ----------
    path : str, Path or Run
        The run or its file (a missing run's stand-in passes through).
    identified : dict of str -> ident.pipeline.Identification
        :func:`identify_both` (with the methods named in ``methods``).
    methods : sequence of str, optional
        Methods whose residuals are shown (they model both angles).

    Returns
    -------
    dict
        ``t`` (s), ``steer`` (rad), ``models`` (method -> model steer, rad), ``f`` (Hz),
        ``psd`` (method -> (n_f, 2) rad^2/Hz, roll and steer), ``coherence`` (method -> (n_f,)),
        ``coherence_max`` (method -> (largest squared coherence, its frequency in Hz) below 5 Hz).
    """
    run = load_any(path) if isinstance(path, (str, Path)) else path
    pre = _preprocess(run)
    p = whittle.problem_from_preprocessed(pre, run.parameters, speed=pre.mean_speed)
    f = np.fft.rfftfreq(p.n_samples, 1.0 / p.fs)
    out = {"t": np.arange(p.n_samples) / p.fs, "steer": p.steer, "f": f, "models": {}, "psd": {},
           "coherence": {}, "coherence_max": {}}
    for m in methods:
        g = np.array([identified[m].all_gains[n] for n in GAIN_NAMES])
        out["models"][m] = whittle.simulate_angles(p, g)[:, 1]
        S = whittle.residual_spectrum(p, g)
        out["psd"][m] = np.column_stack([S[:, 0, 0].real, S[:, 1, 1].real]) * 2.0 / p.fs
        coh = np.abs(S[:, 0, 1]) ** 2 / np.maximum(S[:, 0, 0].real * S[:, 1, 1].real, 1e-300)
        out["coherence"][m] = coh
        band = (f > 0.1) & (f < 5.0)
        k = int(np.argmax(np.where(band, coh, -1.0)))
        out["coherence_max"][m] = (float(coh[k]), float(f[k]))
    return out


_METHOD_KEYS = ("free", "gains", "ci95", "ci95_kind", "stderr_jacobian", "stderr_bootstrap", "vaf",
                "vaf_measured", "quality", "settings")


def results_record(a, known: FitResult, errata: list, runs, other: dict, methods=None) -> dict:
    """``results/parametric_fitting.json``: run 105's headline numbers, errata, runs found, other runs.

    Parameters
    ----------
    a : ident.analysis.ChainAnalysis or Unavailable
        The chapter's analysed chain (:data:`analyse`).
    known : FitResult
        The best fit of the known-truth check (its true gains are ``synthetic.KNOWN_TRUTH_GAINS``).
    errata : list of dict
        ``errata.for_chapter("parametric_fitting")``.
    runs : iterable of int
        Runs found.
    other : dict
        :func:`other_runs`.
    methods : dict or Unavailable, optional
        :func:`identify_both`, recorded under ``"methods"``: per method ``free``, ``gains``,
        ``ci95``, ``ci95_kind``, ``stderr_jacobian``, ``stderr_bootstrap``, ``vaf``,
        ``vaf_measured``, ``quality``, ``settings``.

    Returns
    -------
    dict
        ``errata``, ``runs``, ``methods``, the other runs by id and, under ``"105"``: ``sequences``
        (``tau0``, ``pade``, ``exact_delay``), ``selected``, ``selected_pade``,
        ``selected_exact_delay``, ``eigenvalues`` ([re, im] pairs), ``seed_fits``, ``variants``,
        ``H_fw_used``, ``H_fw_virtual_power``, ``zeta``, ``hold``, ``settings``, ``std_errors``
        (``analysis.standard_error_summary``), ``delay_margin_s``, ``orthogonal``, ``timings_s``,
        ``known_truth``.
    """
    out = {"errata": errata, "runs": sorted(runs)}
    if methods is not None:
        out["methods"] = methods if isinstance(methods, Unavailable) else {
            m: {k: v for k, v in r.to_dict().items() if k in _METHOD_KEYS} for m, r in methods.items()}
    if not isinstance(a, Unavailable):
        p, c, dm = a.problem, a.chain, a.delays
        fits = {"full": a.full, "selected": a.selected}
        out["105"] = {
            "sequences": {k: [s.as_step() for s in c.sequences[d]] for k, d in SEQUENCES.items()},
            "selected": int(c.selected["none"]), "selected_pade": int(c.selected["pade"]),
            "selected_exact_delay": int(c.selected["exact"]),
            "eigenvalues": [[float(z.real), float(z.imag)] for z in a.eigenvalues],
            "seed_fits": [r.as_step() for r in c.seed_fits],
            "variants": {k: v.as_step() for k, v in a.variants.items()},
            "H_fw_used": [float(h) for h in p.H_fw], "H_fw_virtual_power": a.H_fw_alternative,
            "zeta": float(p.zeta), "hold": p.hold, "settings": p.settings(),
            "std_errors": analysis.standard_error_summary(fits, a.bootstrap),
            "delay_margin_s": {k: dm[f"delay_margin_{k}"]["delay_margin_s"] for k in ("full", "selected")},
            "orthogonal": [{"n_params": s["n_params"], "vaf_fir": s["vaf_fir"], "stable": s["stable"]}
                           for s in c.orthogonal],
            "timings_s": dict(c.timings, chapter_fit_wall=c.timings["total"]),
            "known_truth": {"true": KNOWN_TRUTH_GAINS, "fitted": known.gains},
        }
    out.update(other["results"])
    return out
