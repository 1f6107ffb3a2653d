"""Chapter 4 (parametric identification) beside the thesis: tables, checks, the results record.

The chapter runs the identification chain of :mod:`bikeid_core.ident.chain` stage by stage
(:data:`preprocess`, :data:`fir_estimate`, :data:`fit_problem`, :data:`fit`,
:data:`bootstrap`: the package's functions, passing a missing run's stand-in through);
the analyses of a fitted model are :mod:`bikeid_core.ident.analysis`. This module holds
what runs the chapter and records it; its comparison tables (Table 4-1, 4-2...) are
:mod:`bikeid_core.report.parametric_tables`:

* :func:`analyse_run` gathers the chapter's results in a :class:`Chapter`; :func:`bench_fit`
  times the chain on a run;
* the known-truth check (:func:`known_truth_check`), the seeds (:func:`seed_table`), the other
  runs of Table 4-1 (:func:`fit_other_runs`), run 105 by both methods (:func:`identify_both`);
* the prose numbers (:func:`chapter_numbers`), figures and the results record
  (:func:`chapter_results`, :func:`results_record`).

Helpers that take a run's results are decorated with
:func:`bikeid_core.report.missing.needs_data`: handed the stand-in for a missing run,
they return it.
"""
from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from bikeid_core.data.preprocess import preprocess as _preprocess
from bikeid_core.ident import analysis, chain, fir, metrics, pipeline
from bikeid_core.ident.synthetic import KNOWN_TRUTH_GAINS, synthetic_problem
from bikeid_core.ident.output_error import impulse_response, simulate_steer
from bikeid_core.ident.problem import FitProblem, FitResult, problem_from_fir, problem_from_run
from bikeid_core.models import external, rider
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.plotting import fit as fplot
from bikeid_core.report.missing import Unavailable, needs_data
from bikeid_core.report.parametric_tables import (REDUCED_FREE, eigenvalue_table, gain_deviation,
                                                  known_truth_table, observation_checks, reduction_vaf_curves,
                                                  reduction_vaf_table, same_reduction_order, sequence_table,
                                                  step_with)
from bikeid_core.thesis import printed

__all__ = [
    "SEQUENCES", "preprocess", "fir_estimate", "fit_problem", "fit", "bootstrap", "identify_both",
    "Chapter", "analyse_run", "known_truth_check", "seed_table", "fit_other_runs", "chapter_numbers",
    "figure_steer_fit", "figure_impulse", "figure_covariances", "figure_contributions",
    "figure_reduction_vaf", "method_numbers", "method_record", "results_record", "bench_fit", "chapter_results",
]

#: The chapter's names of the three reduction sequences (Table 4-1) -> delay models.
SEQUENCES = {"tau0": "none", "pade": "pade", "exact_delay": "exact"}

# The chain's stages as the notebook calls them (the package's functions; a missing run's
# stand-in passes through).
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


def bench_fit(run_id: int = 105, n_boot: int = 20, print_result: bool = True) -> dict:
    """Time the chapter's chain (:func:`bikeid_core.ident.chain.fit_chain`) on a run.

    Parameters
    ----------
    run_id : int, optional
        Run to fit (needs the measured data).
    n_boot : int, optional
        Bootstrap replicates.
    print_result : bool, optional
        Print the timings.

    Returns
    -------
    dict
        Seconds per stage, ``total`` and ``n_fits``.

    Examples
    --------
    >>> bench_fit()        # doctest: +SKIP
    """
    t = time.perf_counter()
    problem = problem_from_run(run_id)
    t_load = time.perf_counter() - t
    c = chain.fit_chain(problem, method="two-stage", delay="exact", reduce="all", orthogonal=True)
    t = time.perf_counter()
    chain.bootstrap(problem, {"full": c.fits["none"], "selected": c.selected_fit("none")}, n_boot=n_boot)
    timings = dict(c.timings, bootstrap=time.perf_counter() - t, load=t_load)
    n_fits = len(c.seed_fits) + sum(len(s) for s in c.sequences.values())
    if print_result:
        for key, val in timings.items():
            print(f"{key:>16s}: {val:6.2f} s")
        print(f"{'fits':>16s}: {n_fits} (+ {n_boot} x 2 bootstrap refits)")
    timings["n_fits"] = n_fits
    return timings


def chapter_results(problem: FitProblem, chapter: dict, *, variants: dict, H_fw_virtual_power, eigenvalues,
                    delays: dict, known_truth: dict | None = None, timings: dict | None = None) -> dict:
    """JSON-ready headline numbers of the parametric-fitting chapter for one run.

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion of the run.
    chapter : dict
        ``Chapter.fits`` (with its bootstrap).
    variants : dict of str -> FitResult
        Output of ``analysis.fit_modelling_choices``.
    H_fw_virtual_power : array_like, shape (2,)
        The eq 2-24 force map of the run (m).
    eigenvalues : array_like, complex
        Closed-loop eigenvalues (1/s) of the selected model (:func:`eigenvalue_table`).
    delays : dict
        Output of ``analysis.delay_analysis``.
    known_truth : dict, optional
        ``{"true": ..., "fitted": ...}`` of the known-truth check.
    timings : dict, optional
        Extra timings (s) merged into ``chapter["timings"]``.

    Returns
    -------
    dict
        Keys ``sequences``, ``selected``, ``selected_pade``, ``selected_exact_delay``,
        ``eigenvalues`` ([re, im] pairs), ``seed_fits``, ``variants``, ``H_fw_used``,
        ``H_fw_virtual_power``, ``zeta``, ``hold``, ``std_errors``
        (``analysis.standard_error_summary``), ``settings`` (the fitted problem's H_fw, zeta, delay, hold...), ``delay_margin_s``,
        ``orthogonal``, ``timings_s`` and ``known_truth``.

    Examples
    --------
    >>> r = chapter_results(problem, chapter, variants=var_fits, H_fw_virtual_power=H_vp,
    ...                     eigenvalues=lam_sel, delays=delays)   # doctest: +SKIP
    """
    seqs, sel = chapter["sequences"], chapter["selected"]
    full, r_sel = seqs["tau0"][0], seqs["tau0"][sel["tau0"]]
    return {
        "sequences": {k: [s.as_step() for s in v] for k, v in seqs.items()},
        "selected": int(sel["tau0"]),
        "selected_pade": int(sel["pade"]),
        "selected_exact_delay": int(sel["exact_delay"]),
        "eigenvalues": [[float(z.real), float(z.imag)] for z in eigenvalues],
        "seed_fits": [r.as_step() for r in chapter["seed_fits"]],
        "variants": {k: v.as_step() for k, v in variants.items()},
        "H_fw_used": [float(h) for h in problem.H_fw], "H_fw_virtual_power": H_fw_virtual_power,
        "zeta": float(problem.zeta), "hold": problem.hold, "settings": problem.settings(),
        "std_errors": analysis.standard_error_summary({"full": full, "selected": r_sel}, chapter["bootstrap"]),
        "delay_margin_s": {"full": delays["delay_margin_full"]["delay_margin_s"],
                           "selected": delays["delay_margin_selected"]["delay_margin_s"]},
        "orthogonal": [{"n_params": s["n_params"], "vaf_fir": s["vaf_fir"], "stable": s["stable"]}
                       for s in chapter["orthogonal"]],
        "timings_s": dict(chapter["timings"], **(timings or {})),
        "known_truth": known_truth,
    }


# ---------------------------------------------------------------------------- the chapter
def _placeholder_figure(func):
    """Like ``needs_data``, but draw an empty panel saying which run is missing (a captioned
    figure cell must show a figure in the no-data build too)."""
    @functools.wraps(func)
    def wrapper(ch, *args, **kwargs):
        if isinstance(ch, Unavailable):
            return fplot.missing_panel(ch.missing)
        return func(ch, *args, **kwargs)
    return wrapper


@dataclass(frozen=True, eq=False)
class Chapter:
    """Everything the parametric-fitting chapter shows for one measured run.

    Attributes
    ----------
    run_id : int
    problem : FitProblem
        The delay-free criterion.
    identified : fir.RunFIR
        The FIR identification it was built from.
    fits : dict
        The chain's fits in the chapter's names: ``seed_fits``, ``sequences`` and ``selected``
        (keys ``tau0``, ``pade``, ``exact_delay``), ``orthogonal``, ``bootstrap``, ``timings``.
    variants : dict of str -> FitResult
        ``analysis.fit_modelling_choices``.
    H_fw_virtual_power : ndarray, shape (2,)
        Eq 2-24 for the run's geometry (m).
    delays : dict
        ``analysis.delay_analysis``.
    eigenvalues : ndarray, complex
        Of the selected model (1/s).
    eigenvalue_table : pandas.DataFrame
    contributions : dict
        ``analysis.contribution_analysis`` of the selected model.
    observations : pandas.DataFrame
    se_table : pandas.DataFrame
        ``analysis.standard_error_table``.
    fit_wall_s : float
        Wall time of the chain's fits (s).
    """

    run_id: int
    problem: FitProblem
    identified: object
    fits: dict
    variants: dict
    H_fw_virtual_power: np.ndarray
    delays: dict
    eigenvalues: np.ndarray
    eigenvalue_table: pd.DataFrame
    contributions: dict
    observations: pd.DataFrame
    se_table: pd.DataFrame
    fit_wall_s: float

    def sequence(self, name: str) -> list:
        """Reduction sequence ``"tau0"``, ``"pade"`` or ``"exact_delay"``.

        Parameters
        ----------
        name : str
            ``"tau0"``, ``"pade"`` or ``"exact_delay"``.
        """
        return self.fits["sequences"][name]

    def selected_step(self, name: str = "tau0") -> FitResult:
        """The selected model of a sequence (:func:`bikeid_core.ident.reduction.select_step`).

        Parameters
        ----------
        name : str, optional
            Sequence: ``"tau0"``, ``"pade"`` or ``"exact_delay"``.
        """
        return self.sequence(name)[self.fits["selected"][name]]

    @property
    def full(self) -> FitResult:
        """The delay-free full (eight-gain) fit."""
        return self.sequence("tau0")[0]

    @property
    def selected(self) -> FitResult:
        """The selected delay-free reduced fit."""
        return self.selected_step("tau0")

    @property
    def bootstrap(self) -> dict:
        """The block bootstrap of the full and selected fits."""
        return self.fits["bootstrap"]


@needs_data
def analyse_run(run, identified, problem, fitted, boot) -> Chapter:
    """Every table of the chapter from the chain's stages (computed once, in the notebook's cells).

    Parameters
    ----------
    run : Run
        The loaded run (its bicycle parameters), or the stand-in for a missing run.
    identified : fir.RunFIR
        Its FIR estimate (:data:`fir_estimate`).
    problem : FitProblem
        The delay-free criterion (:data:`fit_problem`).
    fitted : ident.chain.ChainFit
        :data:`fit` with ``delay="exact"``, ``reduce="all"``, ``orthogonal=True``.
    boot : dict
        :data:`bootstrap` of ``{"full": ..., "selected": ...}``.

    Returns
    -------
    Chapter
    """
    fits = {"seed_fits": fitted.seed_fits,
            "sequences": {k: fitted.sequences[d] for k, d in SEQUENCES.items()},
            "selected": {k: fitted.selected[d] for k, d in SEQUENCES.items()},
            "orthogonal": fitted.orthogonal, "bootstrap": boot, "timings": fitted.timings}
    seqs = fits["sequences"]
    full, sel = fitted.fits["none"], fitted.selected_fit("none")
    H_vp = external.lateral_force_map(run.parameters)
    variants = analysis.fit_modelling_choices(problem, full, H_vp)
    delays = analysis.delay_analysis(problem, full, sel, seqs["exact_delay"][0], tau_tiny=1e-6, tau_preview=rider.TAU_D_PRINTED)
    lam, eig = eigenvalue_table(problem, sel.gains, printed.TABLE_4_2[105])
    contrib = analysis.contribution_analysis(problem, sel.gains, duration=3.0, early=0.1)
    obs = observation_checks(problem, sel, full, seqs["tau0"], run.parameters, contrib)
    se = analysis.standard_error_table(problem, {"full": full, "selected": sel}, boot)
    return Chapter(run_id=int(run.run_id), problem=problem, identified=identified, fits=fits, variants=variants,
                   H_fw_virtual_power=H_vp, delays=delays, eigenvalues=lam, eigenvalue_table=eig,
                   contributions=contrib, observations=obs, se_table=se, fit_wall_s=fitted.timings["total"])


def known_truth_check(seeds=(0, 1, 2)) -> dict:
    """The chapter's known-truth check: low-pass noise at 10 %, best of seeded fits.

    Parameters
    ----------
    seeds : sequence of int, optional
        Seeds of the random starts.

    Returns
    -------
    dict
        ``problem``, ``best`` (FitResult), ``fits`` (one per seed), ``table``
        (:func:`known_truth_table`) and ``vafs`` (str, the seeds' VAFs).
    """
    p = synthetic_problem(KNOWN_TRUTH_GAINS, noise="lowpass", noise_level=0.1, noise_seed=11)
    best, fits = chain.best_of_starts(p, seeds, REDUCED_FREE, n_candidates=1000, n_evaluate=10)
    return {"problem": p, "best": best, "fits": fits, "table": known_truth_table(best, KNOWN_TRUTH_GAINS),
            "vafs": ", ".join(f"{f.vaf_fir:.2f} %" for f in fits)}


@needs_data
def seed_table(ch: Chapter) -> pd.DataFrame:
    """The seeded full fits, one column per seed (transposed to fit the page).

    Parameters
    ----------
    ch : Chapter
        The chapter's fits of one run (:class:`Chapter`).

    Returns
    -------
    pandas.DataFrame
        Index the eight gains, ``VAF (%)``, ``cost (rad²)``, ``nfev``, ``time (s)``; one column per seed.
    """
    rows = {f"seed {i}": list(r.gains) + [r.vaf_fir, r.cost, r.nfev, r.time_s]
            for i, r in enumerate(ch.fits["seed_fits"])}
    return pd.DataFrame(rows, index=list(GAIN_NAMES) + ["VAF (%)", "cost (rad²)", "nfev", "time (s)"])


def fit_other_runs(runs: dict) -> dict:
    """Delay-free identification of the other Table 4-1 runs found in the data folder.

    Parameters
    ----------
    runs : dict of int -> Run
        The loaded runs.

    Returns
    -------
    dict
        ``tables`` ({run id: :func:`sequence_table` beside Table 4-1}), ``table`` (all of
        them, transposed, stacked by run), ``results``
        ({str(run id): JSON-ready sequences and selected step}) and ``found`` (list of ids).
    """
    found = [rid for rid in sorted(runs) if rid != 105 and rid in printed.TABLE_4_1]
    tables, results = {}, {}
    for rid in found:
        pre = _preprocess(runs[rid])
        p = problem_from_fir(fir.identify_run(pre), runs[rid].parameters, speed=pre.mean_speed)
        seq, selected = chain.identify_reduced(p, seeds=(0, 1, 2), method="two-stage")
        tables[rid] = sequence_table(seq, printed.TABLE_4_1[rid]["tau0"])
        results[str(rid)] = {"sequences": {"tau0": [s.as_step() for s in seq]}, "selected": selected}
    table = (pd.concat({rid: t.T for rid, t in tables.items()}, names=["run"]) if tables
             else pd.DataFrame({"note": ["no other run of Table 4-1 is in the data folder"]}))
    return {"tables": tables, "table": table, "results": results, "found": found}


_NUMBER_KEYS = ("H_fw_eq_3_1", "H_fw_vp", "vaf_full_eq_4_23", "vaf_full_vafm", "H_fw_vp_diff_pct",
                "vp_gain_dev_pct", "zeta_printed_dev_pct", "zeta_printed_vaf", "zoh_dev_pct",
                "seed_spread_pct", "selected_tau0", "selected_tau0_free", "selected_pade",
                "selected_pade_free", "selected_exact", "same_order", "tau0_3_vaf", "pade_4_text",
                "n_boot", "n_runaway_full", "n_unstable_full", "n_runaway_selected", "se_boot_min",
                "se_boot_max", "se_jac_min", "se_jac_max", "ratio_sel_min", "ratio_sel_max",
                "ratio_full_min", "ratio_full_max", "ortho_better", "ortho_worse", "fit_wall_s")


def chapter_numbers(ch) -> dict:
    """The numbers the chapter's prose quotes, formatted, keyed for ``{glue:text}``.

    For the stand-in of a missing run every key is present with the value ``"n/a"``.

    Parameters
    ----------
    ch : Chapter or Unavailable

    Returns
    -------
    dict of str -> str
    """
    if isinstance(ch, Unavailable):
        return {k: "n/a" for k in _NUMBER_KEYS}
    p, full = ch.problem, ch.full
    y_full = simulate_steer(p, full.gains)
    dev = gain_deviation(ch.variants, printed.TABLE_4_1[105]["tau0"][0][0])
    vp = ch.variants[analysis.CHOICE_NAMES[1]]
    seeds = seed_table(ch).loc[list(GAIN_NAMES)]
    spread = ((seeds.max(axis=1) - seeds.min(axis=1)).abs() / seeds.abs().mean(axis=1)).max()
    sel = ch.fits["selected"]
    pade4 = step_with(ch.sequence("pade"), 4)
    boot = ch.bootstrap
    se_sel = ch.se_table.loc["selected"]
    rel_boot = se_sel["SE bootstrap (robust)"] / se_sel["gain"].abs() * 100
    rel_jac = se_sel["SE Jacobian (thesis)"] / se_sel["gain"].abs() * 100
    ratio = ch.se_table["robust / thesis"]
    ortho = reduction_vaf_table(reduction_vaf_curves(ch.sequence("tau0"), ch.fits["orthogonal"])).dropna()
    better = ortho[ortho["VAF orthogonal (%)"] > ortho["VAF greedy (%)"]]["n"].tolist()
    worse = ortho[ortho["VAF orthogonal (%)"] < ortho["VAF greedy (%)"]]["n"].tolist()
    out = {
        "H_fw_eq_3_1": str([float(h) for h in printed.H_FW_EQ_3_1]),
        "H_fw_vp": str(np.round(ch.H_fw_virtual_power, 5).tolist()),
        "vaf_full_eq_4_23": f"{metrics.vaf(p.target, y_full):.3f}",
        "vaf_full_vafm": f"{metrics.vaf(p.target, y_full, remove_mean=True):.3f}",
        "H_fw_vp_diff_pct": f"{100 * np.max(np.abs(ch.H_fw_virtual_power / printed.H_FW_EQ_3_1 - 1)):.3f}",
        "vp_gain_dev_pct": f"{np.max(np.abs(vp.gains / full.gains - 1)) * 100:.3f}",
        "zeta_printed_dev_pct": f"{dev[analysis.CHOICE_NAMES[2]]:.0f}",
        "zeta_printed_vaf": f"{ch.variants[analysis.CHOICE_NAMES[2]].vaf_fir:.2f}",
        "zoh_dev_pct": f"{dev[analysis.CHOICE_NAMES[3]]:.1f}",
        "seed_spread_pct": f"{100 * spread:.2e}",
        "selected_tau0": str(sel["tau0"]),
        "selected_tau0_free": ", ".join(ch.selected.free),
        "selected_pade": str(sel["pade"]),
        "selected_pade_free": ", ".join(ch.selected_step("pade").free),
        "selected_exact": str(sel["exact_delay"]),
        "same_order": str(same_reduction_order(ch.sequence("tau0"), printed.TABLE_4_1[105]["tau0"], n_steps=5)),
        "tau0_3_vaf": f"{step_with(ch.sequence('tau0'), 3).vaf_fir:.1f}",
        "pade_4_text": (f"a stable model with VAF {pade4.vaf_fir:.1f} %" if pade4.stable else
                        "neither continuation nor the seeded restarts found a stable model (reported as VAF 0)"),
        "n_boot": str(boot["full"]["n_boot"]),
        "n_runaway_full": str(boot["full"]["n_runaway"]),
        "n_unstable_full": str(boot["full"]["n_unstable"]),
        "n_runaway_selected": str(boot["selected"]["n_runaway"]),
        "se_boot_min": f"{rel_boot.min():.1f}", "se_boot_max": f"{rel_boot.max():.1f}",
        "se_jac_min": f"{rel_jac.min():.2f}", "se_jac_max": f"{rel_jac.max():.2f}",
        "ratio_sel_min": f"{ratio.loc['selected'].min():.0f}", "ratio_sel_max": f"{ratio.loc['selected'].max():.0f}",
        "ratio_full_min": f"{ratio.loc['full'].min():.0f}", "ratio_full_max": f"{ratio.loc['full'].max():.0f}",
        "ortho_better": str(better or "none"), "ortho_worse": str(worse or "none"),
        "fit_wall_s": f"{ch.fit_wall_s:.1f}",
    }
    assert set(out) == set(_NUMBER_KEYS)
    return out


@_placeholder_figure
def figure_steer_fit(ch: Chapter):
    """Fig 4-9: measured, FIR and selected-model steer angle, a 20 s window (axes).

    Parameters
    ----------
    ch : Chapter
        The chapter's fits of one run (:class:`Chapter`).
    """
    y_sel = simulate_steer(ch.problem, ch.selected.gains)
    return fplot.plot_steer_fit(ch.identified.t, ch.identified.steer, ch.identified.steer_fir, y_sel,
                                window=(10, 30))


@_placeholder_figure
def figure_impulse(ch: Chapter):
    """Fig 4-10: FIR impulse response beside the full and selected models (axes).

    Parameters
    ----------
    ch : Chapter
        The chapter's fits of one run (:class:`Chapter`).
    """
    model = ch.identified.model
    causal = model.lags >= 0
    n_imp = int(causal.sum())
    resp = {"8 gains": impulse_response(ch.problem, ch.full.gains, n_imp)[:, :2],
            "4 gains (selected)": impulse_response(ch.problem, ch.selected.gains, n_imp)[:, :2]}
    return fplot.plot_impulse(model.lags[causal] / model.fs, model.g[causal], resp)


@_placeholder_figure
def figure_covariances(ch: Chapter, name: str = "tau0"):
    """Figs 4-11, 4-12: normalised covariances along a reduction sequence (axes).

    Parameters
    ----------
    ch : Chapter
        The chapter's fits of one run (:class:`Chapter`).
    name : str, optional
        Reduction sequence: ``"tau0"``, ``"pade"`` or ``"exact_delay"``.
    """
    return fplot.plot_covariances(*analysis.normalised_covariances(ch.sequence(name)))


@_placeholder_figure
def figure_contributions(ch: Chapter):
    """Fig 4-15: impulse response and per-gain torque contributions of the selected model (axes).

    Parameters
    ----------
    ch : Chapter
        The chapter's fits of one run (:class:`Chapter`).
    """
    c = ch.contributions
    return fplot.plot_contributions(c["t"], c["roll"], c["steer"], c["contributions"])


@_placeholder_figure
def figure_reduction_vaf(ch: Chapter):
    """VAF versus number of parameters, greedy and orthogonal reduction (axes).

    Parameters
    ----------
    ch : Chapter
        The chapter's fits of one run (:class:`Chapter`).
    """
    return fplot.plot_reduction_vaf(reduction_vaf_curves(ch.sequence("tau0"), ch.fits["orthogonal"]))


def method_numbers(identified) -> dict:
    """The prose numbers of the two-method comparison: largest absolute difference from Table 4-1 per method,
    the quality verdicts and the wall times, formatted (``"n/a"`` for a missing run).

    Parameters
    ----------
    identified : dict of str -> ident.pipeline.Identification, or Unavailable
        :func:`identify_both`.

    Returns
    -------
    dict of str -> str
        ``<key>_max_diff`` (%), ``<key>_inside`` (Table 4-1 values inside the method's ``ci95``),
        ``<key>_quality``, ``<key>_time`` (s), ``<key>`` the method name with ``-`` as ``_``.
    """
    keys = ("max_diff", "inside", "quality", "time")
    if isinstance(identified, Unavailable):
        return {f"{m.replace('-', '_')}_{k}": "n/a" for m in ("two-stage", "direct") for k in keys}
    t41 = printed.TABLE_4_1[105]
    row, _ = t41["tau0"][t41["selected"]["tau0"]]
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
    return out


def method_record(identified) -> dict:
    """JSON-ready record of :func:`identify_both`: per method the gains, intervals and verdict.

    Parameters
    ----------
    identified : dict of str -> ident.pipeline.Identification, or Unavailable

    Returns
    -------
    dict
        ``{method: {"free", "gains", "ci95", "ci95_kind", "stderr_jacobian", "stderr_bootstrap",
        "vaf", "vaf_measured", "quality", "settings"}}`` (the stand-in for a missing run).
    """
    if isinstance(identified, Unavailable):
        return identified
    keys = ("free", "gains", "ci95", "ci95_kind", "stderr_jacobian", "stderr_bootstrap", "vaf", "vaf_measured",
            "quality", "settings")
    return {m: {k: v for k, v in r.to_dict().items() if k in keys} for m, r in identified.items()}


def results_record(ch, known: dict, errata: list, runs, other: dict, methods=None) -> dict:
    """``results/parametric_fitting.json``: the run's headline numbers, errata, runs found, other runs.

    Parameters
    ----------
    ch : Chapter or Unavailable
    known : dict
        :func:`known_truth_check`.
    errata : list of dict
        ``errata.for_chapter("parametric_fitting")``.
    runs : iterable of int
        Runs found.
    other : dict
        :func:`fit_other_runs`.
    methods : dict or Unavailable, optional
        :func:`identify_both`, recorded under ``"methods"`` (:func:`method_record`).

    Returns
    -------
    dict
    """
    out = {"errata": errata, "runs": sorted(runs)}
    if methods is not None:
        out["methods"] = method_record(methods)
    if not isinstance(ch, Unavailable):
        out["105"] = chapter_results(ch.problem, ch.fits, variants=ch.variants,
                                     H_fw_virtual_power=ch.H_fw_virtual_power, eigenvalues=ch.eigenvalues,
                                     delays=ch.delays, known_truth={"true": KNOWN_TRUTH_GAINS,
                                                                    "fitted": known["best"].gains},
                                     timings={"chapter_fit_wall": ch.fit_wall_s})
    out.update(other["results"])
    return out

