"""Chapter 4 (parametric identification) beside the thesis: tables, checks, the results record.

Everything here exists to orchestrate the chapter or to compare it with the printed
thesis; the science it calls is in :mod:`bikeid_core.ident` (``problem``,
``output_error``, ``reduction``, ``uncertainty``, ``known_truth``).

* :func:`fit_chapter` -- seeded full fits, the three reduction sequences (tau_d = 0, Pade,
  exact delay), the orthogonal reduction and the bootstrap; :func:`bench_fit` times it;
* the known-truth check (:func:`known_truth_table`), the modelling-choice variants
  (:func:`modelling_choices`, :func:`fit_modelling_choices`, :func:`choice_table`,
  :func:`gain_deviation`);
* Table 4-1 (:func:`sequence_table`, :func:`same_reduction_order`,
  :func:`thesis_row_stable`, :func:`failing_step_check`, :class:`Sequence`), Table 4-2
  (:func:`eigenvalue_table`), the delay checks (:func:`delay_analysis`), Fig 4-15 and the
  observations of section 4-3-2 (:func:`contribution_analysis`,
  :func:`heading_integral_error`, :func:`observation_checks`), the reduction curves
  (:func:`reduction_vaf_curves`, :func:`reduction_vaf_table`), the standard errors
  (:func:`normalised_covariances`, :func:`standard_error_table`,
  :func:`standard_error_summary`) and the results record (:func:`chapter_results`).

Helpers that take a run's results are decorated with
:func:`bikeid_core.report.missing.needs_data`: handed the stand-in for a missing run,
they return it.
"""
from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import scipy.signal

from bikeid_core.ident.known_truth import KNOWN_TRUTH_GAINS, pulse_train, synthetic_problem  # noqa: F401 (examples)
from bikeid_core.ident.output_error import (closed_loop_poles, delay_margin, fit_gains, gain_contributions,
                                            impulse_response, initial_gains, simulate_steer)
from bikeid_core.ident.problem import GAIN_INDEX, FitProblem, FitResult, check_gains, problem_from_run
from bikeid_core.ident.reduction import orthogonal_reduction, reduction_sequence, seeded_full_fits, select_step
from bikeid_core.ident.uncertainty import (block_bootstrap, covariance_jacobian, noise_variance,
                                           normalised_covariance, standard_errors)
from bikeid_core.models import heading, rider
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.data.preprocess import preprocess
from bikeid_core.ident import fir
from bikeid_core.ident.known_truth import best_of_seeds
from bikeid_core.ident.problem import problem_from_fir
from bikeid_core.ident.reduction import identify_reduced
from bikeid_core.models import external
from bikeid_core.plotting import fit as fplot
from bikeid_core.report.missing import Unavailable, needs_data
from bikeid_core.thesis import printed

__all__ = [
    "REDUCED_FREE",
    "step_with",
    "Chapter",
    "analyse_run",
    "known_truth_check",
    "seed_table",
    "fit_other_runs",
    "chapter_numbers",
    "figure_steer_fit",
    "figure_impulse",
    "figure_covariances",
    "figure_contributions",
    "figure_reduction_vaf",
    "results_record",
    "errata_table",
    "CHOICE_NAMES",
    "fit_chapter",
    "bench_fit",
    "known_truth_table",
    "modelling_choices",
    "fit_modelling_choices",
    "choice_table",
    "gain_deviation",
    "sequence_table",
    "same_reduction_order",
    "thesis_row_stable",
    "failing_step_check",
    "delay_analysis",
    "eigenvalue_table",
    "contribution_analysis",
    "heading_integral_error",
    "observation_checks",
    "reduction_vaf_curves",
    "reduction_vaf_table",
    "normalised_covariances",
    "standard_error_table",
    "standard_error_summary",
    "chapter_results",
]

#: The four gains of the thesis's selected delay-free model (Table 4-1, run 105, step 4).
REDUCED_FREE = tuple(n for n in GAIN_NAMES if printed.TABLE_4_1[105]["tau0"][4][0][n] is not None)


#: Names of the modelling-choice variants of :func:`fit_modelling_choices` (the first is the
#: choice the book uses).
CHOICE_NAMES = ("H_fw eq 3-1, ζ = 1/√2, FOH (used)", "H_fw virtual power (eq 2-24)",
                "ζ = √2 (printed eq 2-17)", "zero-order hold")



def fit_chapter(problem: FitProblem, *, seeds=(0, 1, 2), n_boot: int = 20,
                block_length: int = 400, boot_seed: int = 2011) -> dict:
    """Everything the parametric-fitting chapter shows for one run.

    1. Delay-free full fits from the seeded random starts of
       :func:`initial_gains` (one per seed); the best starts the sequence.
    2. Greedy reduction sequences (:func:`reduction_sequence`) for the
       delay-free model, the Pade model (eq 4-42) and the exact delay; the
       Pade full fit starts from the delay-free optimum, the exact-delay fits
       from the Pade fits with the same free gains.
    3. The orthogonalised reduction (:func:`orthogonal_reduction`) of the
       delay-free full model.
    4. Remnant block bootstrap (:func:`bikeid_core.ident.uncertainty.block_bootstrap`)
       of the full and the selected delay-free models.

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion (``delay="none"``); the other delay models are
        derived with ``problem.with_``.
    seeds : sequence of int, optional
        Seeds of the random initialisation.
    n_boot : int, optional
        Bootstrap replicates (0 to skip).
    block_length : int, optional
        Bootstrap block length (samples).
    boot_seed : int, optional
        Seed of the bootstrap.

    Returns
    -------
    dict
        ``seed_fits`` (list of FitResult), ``sequences`` (dict of lists of
        FitResult: ``tau0``, ``pade``, ``exact_delay``), ``selected`` (dict of
        indices), ``orthogonal`` (list of dict), ``bootstrap`` (dict or None),
        ``timings`` (dict of seconds).

    Examples
    --------
    >>> out = fit_chapter(problem_from_run(105))   # doctest: +SKIP
    """
    if problem.delay != "none":
        raise ValueError("fit_chapter expects the delay-free problem (delay='none')")
    timings = {}
    t = time.perf_counter()
    seed_fits = seeded_full_fits(problem, seeds)
    timings["seed_fits"] = time.perf_counter() - t
    best = min(seed_fits, key=lambda r: r.cost)
    seqs = {}
    t = time.perf_counter()
    seqs["tau0"] = reduction_sequence(problem, best)
    timings["tau0"] = time.perf_counter() - t
    prev, warm = best, None
    for key, delay in (("pade", "pade"), ("exact_delay", "exact")):
        t = time.perf_counter()
        p_delay = problem.with_(delay=delay)
        try:
            full = fit_gains(p_delay, prev.gains)
        except ValueError:
            full = fit_gains(p_delay, initial_gains(p_delay, seeds[0]))
        seqs[key] = reduction_sequence(p_delay, full, warm=warm)
        prev, warm = full, seqs[key]
        timings[key] = time.perf_counter() - t
    selected = {k: select_step(v) for k, v in seqs.items()}
    t = time.perf_counter()
    ortho = orthogonal_reduction(problem, best, min_params=max(1, len(seqs["tau0"][-1].free)))
    timings["orthogonal"] = time.perf_counter() - t
    boot = None
    if n_boot:
        t = time.perf_counter()
        v = problem.measured - problem.target
        boot = block_bootstrap(problem, {"full": best, "selected": seqs["tau0"][selected["tau0"]]},
                               v, n_boot=n_boot, block_length=block_length, seed=boot_seed)
        timings["bootstrap"] = time.perf_counter() - t
    timings["total"] = float(sum(timings.values()))
    return {"seed_fits": seed_fits, "sequences": seqs, "selected": selected,
            "orthogonal": ortho, "bootstrap": boot, "timings": timings}



def bench_fit(run_id: int = 105, n_boot: int = 20, print_result: bool = True) -> dict:
    """Time the whole chapter computation for a run and print the fit times.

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
        Seconds per stage and ``total``.

    Examples
    --------
    >>> bench_fit()        # doctest: +SKIP
    """
    t = time.perf_counter()
    problem = problem_from_run(run_id)
    t_load = time.perf_counter() - t
    out = fit_chapter(problem, n_boot=n_boot)
    timings = dict(out["timings"], load=t_load)
    n_fits = len(out["seed_fits"]) + sum(len(s) for s in out["sequences"].values())
    if print_result:
        for key, val in timings.items():
            print(f"{key:>12s}: {val:6.2f} s")
        print(f"{'fits':>12s}: {n_fits} (+ {n_boot} x 2 bootstrap refits)")
    timings["n_fits"] = n_fits
    return timings



def known_truth_table(result: FitResult, true_gains=KNOWN_TRUTH_GAINS) -> pd.DataFrame:
    """Fitted versus true gains of a known-truth problem, with errors in Jacobian SE.

    Parameters
    ----------
    result : FitResult
        The fit (its free gains are tabulated).
    true_gains : array_like, shape (8,), optional
        The known answer.

    Returns
    -------
    pandas.DataFrame
        Index: the free gains; columns ``true``, ``fitted``, ``rel. error (%)`` and
        ``error / Jacobian SE`` (error over the standard error of eq 4-24 / D-20, from
        :func:`bikeid_core.ident.covariance_jacobian`).

    Examples
    --------
    >>> p = synthetic_problem(w=pulse_train(600, starts=(10,)))
    >>> r = fit_gains(p, KNOWN_TRUTH_GAINS, REDUCED_FREE)
    >>> list(known_truth_table(r).columns)
    ['true', 'fitted', 'rel. error (%)', 'error / Jacobian SE']
    """
    true_gains = check_gains(true_gains)
    idx = [GAIN_INDEX[n] for n in result.free]
    P = covariance_jacobian(result.residual, result.jacobian)
    return pd.DataFrame({"true": true_gains[idx], "fitted": result.gains[idx],
                         "rel. error (%)": 100 * (result.gains[idx] / true_gains[idx] - 1),
                         "error / Jacobian SE": (result.gains[idx] - true_gains[idx])
                         / standard_errors(P)},
                        index=result.free)



def modelling_choices(problem: FitProblem, H_fw_alternative) -> dict:
    """The modelling-choice variants of the chapter-4 criterion, keyed by :data:`CHOICE_NAMES`.

    Three choices the thesis text leaves open: ``H_fw`` (eq 3-1 or eq 2-24), ``zeta``
    (``1/sqrt 2`` of the code or ``sqrt 2`` printed in eq 2-17) and the hold (first- or
    zero-order). The first variant is ``problem`` itself.

    Parameters
    ----------
    problem : FitProblem
        The criterion as used (eq 3-1, ``rider.ZETA``, first-order hold).
    H_fw_alternative : array_like, shape (2,)
        The alternative force map (m), e.g. ``external.lateral_force_map(run.parameters)``.

    Returns
    -------
    dict of str -> FitProblem

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0, w=pulse_train(100, starts=(10,)))
    >>> v = modelling_choices(p, [0.9, 0.02])
    >>> v[CHOICE_NAMES[0]] is p, v[CHOICE_NAMES[3]].hold
    (True, 'zoh')
    """
    return {CHOICE_NAMES[0]: problem,
            CHOICE_NAMES[1]: problem.with_(H_fw=np.asarray(H_fw_alternative, dtype=float)),
            CHOICE_NAMES[2]: problem.with_(zeta=printed.NEUROMUSCULAR_EQ_2_17["zeta"]),
            CHOICE_NAMES[3]: problem.with_(hold="zoh")}



def fit_modelling_choices(problem: FitProblem, full: FitResult, H_fw_alternative) -> dict:
    """Full eight-gain fits of every variant of :func:`modelling_choices`.

    Each variant is warm-started from ``full`` (the optimum of ``problem``, which is
    returned unchanged for the first variant); when that start is unstable for a
    variant, from the seed-0 random start of :func:`initial_gains`.

    Parameters
    ----------
    problem : FitProblem
        The criterion as used.
    full : FitResult
        Its full eight-gain optimum.
    H_fw_alternative : array_like, shape (2,)
        The alternative force map (m).

    Returns
    -------
    dict of str -> FitResult
        Keyed by :data:`CHOICE_NAMES`.

    Examples
    --------
    >>> fits = fit_modelling_choices(problem, full, H_vp)   # doctest: +SKIP
    """
    out = {}
    for name, pv in modelling_choices(problem, H_fw_alternative).items():
        try:
            out[name] = full if pv is problem else fit_gains(pv, full.gains)
        except ValueError:
            out[name] = fit_gains(pv, initial_gains(pv, 0))
    return out



@needs_data
def choice_table(fits: dict, thesis=None) -> pd.DataFrame:
    """Table 4-1's full model beside the full fits of the modelling-choice variants.

    Parameters
    ----------
    fits : dict of str -> FitResult
        E.g. the output of :func:`fit_modelling_choices`.
    thesis : (dict, float), optional
        Reference row ``(gains, VAF %)``; default Table 4-1, run 105, tau_d = 0, full model.

    Returns
    -------
    pandas.DataFrame
        One row for ``"Table 4-1"`` and one per fit; columns the eight gains and ``VAF (%)``.

    Examples
    --------
    >>> r = fit_gains(synthetic_problem(w=pulse_train(600, starts=(10,))), KNOWN_TRUTH_GAINS, REDUCED_FREE)
    >>> choice_table({"known truth": r}).shape
    (2, 9)
    """
    thesis_gains, thesis_vaf = printed.TABLE_4_1[105]["tau0"][0] if thesis is None else thesis
    rows = {"Table 4-1": [thesis_gains[n] for n in GAIN_NAMES] + [thesis_vaf]}
    for name, r in fits.items():
        rows[name] = list(r.gains) + [r.vaf_fir]
    return pd.DataFrame(rows, index=list(GAIN_NAMES) + ["VAF (%)"]).T



@needs_data
def gain_deviation(fits: dict, reference=None) -> pd.Series:
    """Largest relative gain deviation (%) of each fit from a reference gain vector.

    Parameters
    ----------
    fits : dict of str -> FitResult
        Full eight-gain fits.
    reference : dict or array_like, shape (8,), optional
        Reference gains (no zeros); default Table 4-1, run 105, tau_d = 0, full model.

    Returns
    -------
    pandas.Series
        ``max_i |k_i / k_ref,i - 1| * 100`` per fit, named
        ``"max |gain deviation| from Table 4-1 (%)"``.

    Examples
    --------
    >>> r = FitResult(np.ones(8), GAIN_NAMES, 0.0, 100.0, 100.0, True, np.zeros(1), np.zeros((1, 8)), 0, 0.0, "none")
    >>> float(gain_deviation({"a": r}, np.full(8, 2.0))["a"])
    50.0
    """
    if reference is None:
        reference = printed.TABLE_4_1[105]["tau0"][0][0]
    if isinstance(reference, dict):
        reference = [reference[n] for n in GAIN_NAMES]
    ref = np.array(reference, dtype=float)
    return pd.Series({name: float(np.max(np.abs(r.gains / ref - 1)) * 100) for name, r in fits.items()},
                     name="max |gain deviation| from Table 4-1 (%)")



@needs_data
def sequence_table(seq, thesis=None) -> pd.DataFrame:
    """A reduction sequence as in Table 4-1, optionally beside the thesis's rows.

    Parameters
    ----------
    seq : list of FitResult
        A reduction sequence (:func:`reduction_sequence`), full model first.
    thesis : list of (dict, float), optional
        The thesis's rows ``(gains or None for removed gains, VAF %)``, e.g.
        ``printed.TABLE_4_1[105]["tau0"]``.

    Returns
    -------
    pandas.DataFrame
        Index (``step``, ``source``) with sources ``ours``, ``Table 4-1`` and
        ``difference (%)`` (relative gain difference in %, VAF difference in points);
        columns ``n``, the eight gains (NaN when removed), ``VAF (%)``, ``VAF meas. (%)``,
        ``stable``.

    Examples
    --------
    >>> r = FitResult(np.ones(8), GAIN_NAMES, 0.0, 97.0, 90.0, True, np.zeros(1), np.zeros((1, 8)), 0, 0.0, "none")
    >>> sequence_table([r], printed.TABLE_4_1[105]["tau0"]).shape
    (3, 12)
    """
    rows = []
    for i, s in enumerate(seq):
        row = {"step": i, "source": "ours", "n": len(s.free)}
        for n in GAIN_NAMES:
            row[n] = s.gains[GAIN_NAMES.index(n)] if n in s.free else np.nan
        row["VAF (%)"] = s.vaf_fir
        row["VAF meas. (%)"] = s.vaf_measured
        row["stable"] = s.stable
        rows.append(row)
        if thesis is not None and i < len(thesis):
            tg, tv = thesis[i]
            trow = {"step": i, "source": "Table 4-1", "n": sum(v is not None for v in tg.values())}
            trow.update({n: (np.nan if tg[n] is None else tg[n]) for n in GAIN_NAMES})
            trow["VAF (%)"] = tv
            diff = {"step": i, "source": "difference (%)"}
            for n in GAIN_NAMES:
                diff[n] = 100 * (row[n] / trow[n] - 1) if np.isfinite(row[n]) and np.isfinite(trow[n]) else np.nan
            diff["VAF (%)"] = row["VAF (%)"] - tv
            rows += [trow, diff]
    return pd.DataFrame(rows).set_index(["step", "source"])



def same_reduction_order(seq, thesis, n_steps: int) -> bool:
    """True when the first ``n_steps`` steps of ``seq`` have the thesis's free-gain sets.

    Parameters
    ----------
    seq : list of FitResult
        Our reduction sequence.
    thesis : list of (dict, float)
        The thesis's rows (e.g. ``printed.TABLE_4_1[105]["tau0"]``).
    n_steps : int
        Number of leading steps compared.

    Returns
    -------
    bool

    Examples
    --------
    >>> r = FitResult(np.ones(8), GAIN_NAMES, 0.0, 97.0, 90.0, True, np.zeros(1), np.zeros((1, 8)), 0, 0.0, "none")
    >>> same_reduction_order([r], printed.TABLE_4_1[105]["tau0"], 1)
    True
    """
    return [s.free for s in seq[:n_steps]] == [
        tuple(n for n in GAIN_NAMES if row[0][n] is not None) for row in thesis[:n_steps]]



def thesis_row_stable(problem: FitProblem, row_gains: dict, delay: str = "none") -> bool:
    """Whether a printed gain row (``None`` = removed) gives a stable closed loop.

    Parameters
    ----------
    problem : FitProblem
        Model set-up (bicycle, speed, ``H_fw``, rider lag); its delay is replaced.
    row_gains : dict of str -> float or None
        A row of :data:`TABLE_4_1`.
    delay : {"none", "pade", "exact"}, optional
        Delay model to test with.

    Returns
    -------
    bool

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0, w=pulse_train(100, starts=(10,)))
    >>> thesis_row_stable(p, dict(zip(GAIN_NAMES, KNOWN_TRUTH_GAINS)))
    True
    """
    g = np.array([0.0 if row_gains[n] is None else row_gains[n] for n in GAIN_NAMES])
    return bool(closed_loop_poles(problem.with_(delay=delay), g).real.max() < 0)



@needs_data
def failing_step_check(problem: FitProblem, sequences: dict, run_id: int = 105) -> pd.DataFrame:
    """The two reduction steps Table 4-1 reports as unstable (VAF 0.00), checked.

    For the last printed row of the tau_d = 0 and the Pade sequences: is the printed
    gain vector stable, and what does our refit with the same free gains (step 5 of
    ``tau0``, step 4 of ``pade``) reach?

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion of the run.
    sequences : dict
        ``{"tau0": [...], "pade": [...]}`` reduction sequences (:func:`fit_chapter`).
    run_id : int, optional
        Run of :data:`TABLE_4_1`.

    Returns
    -------
    pandas.DataFrame
        Index ``"τ = 0, 3 gains"``, ``"Padé, 4 gains"``; columns ``Table 4-1 gains
        stable?``, ``our refit, same free set: VAF (%)``, ``our refit stable?``.

    Examples
    --------
    >>> failing_step_check(problem, chapter["sequences"])   # doctest: +SKIP
    """
    t41 = printed.TABLE_4_1[run_id]
    ours = [step_with(sequences["tau0"], 3), step_with(sequences["pade"], 4)]
    return pd.DataFrame({
        "Table 4-1 gains stable?": [thesis_row_stable(problem, t41["tau0"][-1][0], "none"),
                                    thesis_row_stable(problem, t41["pade"][-1][0], "pade")],
        "our refit, same free set: VAF (%)": [s.vaf_fir for s in ours],
        "our refit stable?": [s.stable for s in ours],
    }, index=["τ = 0, 3 gains", "Padé, 4 gains"])



@needs_data
def delay_analysis(problem: FitProblem, full: FitResult, selected: FitResult, exact_full: FitResult,
                   tau_tiny: float = 1e-6, tau_preview: float = rider.TAU_D_PRINTED) -> dict:
    """Was the time delay destabilising? The three computations of section 4-2-2, checked.

    1. delay margins (:func:`delay_margin`) of the delay-free full and selected fits;
    2. the largest real part of the closed-loop poles with the full delay-free gains and a
       Pade delay of ``tau_tiny`` s, and of the exact-delay full fit (``fs ln z``);
    3. the poles of the Pade approximation of the *inverse* delay ``e^{+tau s}`` (a
       preview), i.e. the zeros of Pade(``e^{-tau s}``) (eq 4-42).

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion.
    full, selected : FitResult
        Delay-free full (eight-gain) and selected fits.
    exact_full : FitResult
        Full fit with the exact (sample) delay.
    tau_tiny : float, optional
        The "tiny" delay of section 4-2-2 (s).
    tau_preview : float, optional
        Delay of the preview check (s); eq 2-18's 0.03 s.

    Returns
    -------
    dict
        ``delay_margin_full``, ``delay_margin_selected`` (dicts of :func:`delay_margin`),
        ``max_re_tiny``, ``max_re_exact``, ``max_re_preview`` (1/s), ``vaf_exact`` (%),
        and ``table`` (pandas.DataFrame, one column ``value``; margins in ms).

    Examples
    --------
    >>> d = delay_analysis(problem, full, r_sel, seqs["exact_delay"][0])   # doctest: +SKIP
    """
    dm_full = delay_margin(problem, full.gains)
    dm_sel = delay_margin(problem, selected.gains)
    pole_exact = closed_loop_poles(problem.with_(delay="exact"), exact_full.gains)
    tiny = closed_loop_poles(problem.with_(delay="pade", tau_d=tau_tiny), full.gains)
    preview_poles = np.roots(rider.pade_delay(tau_preview).num[0][0])   # poles of 1/Pade(e^{-tau s})
    out = {"delay_margin_full": dm_full, "delay_margin_selected": dm_sel,
           "max_re_tiny": float(tiny.real.max()), "max_re_exact": float(pole_exact.real.max()),
           "vaf_exact": float(exact_full.vaf_fir), "max_re_preview": float(preview_poles.real.max())}
    out["table"] = pd.DataFrame({
        "value": [dm_full["delay_margin_s"] * 1e3, dm_sel["delay_margin_s"] * 1e3,
                  tiny.real.max(), pole_exact.real.max(), exact_full.vaf_fir,
                  preview_poles.real.max()],
    }, index=["delay margin, 8-gain τ=0 fit (ms)", "delay margin, selected 4-gain τ=0 fit (ms)",
              "max Re λ, 8-gain τ=0 gains with τ_d = 1e-6 s (Padé) (1/s)",
              "max Re λ, exact 6-sample delay, its own fit (1/s, via fs ln z)",
              "VAF of the exact-delay 8-gain fit (%)",
              "max Re of poles of Padé(e^{+0.03 s}) (1/s)"])
    return out



@needs_data
def eigenvalue_table(problem: FitProblem, gains, thesis=printed.TABLE_4_2[105]) -> tuple[np.ndarray, pd.DataFrame]:
    """Closed-loop eigenvalues beside Table 4-2.

    Both sets are sorted by real part, then imaginary part (``numpy.lexsort``).

    Parameters
    ----------
    problem : FitProblem
        Model set-up.
    gains : array_like, shape (8,)
        Rider gains.
    thesis : array_like, complex, optional
        Reference eigenvalues (1/s); default ``printed.TABLE_4_2[105]``. Same count as the model's.

    Returns
    -------
    lam : ndarray, complex, shape (n,)
        Our eigenvalues (1/s), sorted.
    table : pandas.DataFrame
        Columns ``ours`` and ``Table 4-2`` (as ``"re +imi"`` strings, 2 decimals) and
        ``|difference|`` (1/s, rounded to 3 decimals).

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0, w=pulse_train(100, starts=(10,)))
    >>> lam, t = eigenvalue_table(p, KNOWN_TRUTH_GAINS)
    >>> len(lam), list(t.columns)
    (7, ['ours', 'Table 4-2', '|difference|'])
    """
    lam = closed_loop_poles(problem, gains)
    lam = lam[np.lexsort((lam.imag, lam.real))]
    ref = np.asarray(thesis, dtype=complex)
    ref = ref[np.lexsort((ref.imag, ref.real))]
    if ref.shape != lam.shape:
        raise ValueError(f"the model has {lam.size} eigenvalues, the reference {ref.size}")
    table = pd.DataFrame({"ours": [f"{z.real:.2f} {z.imag:+.2f}i" for z in lam],
                          "Table 4-2": [f"{z.real:.2f} {z.imag:+.2f}i" for z in ref],
                          "|difference|": np.abs(lam - ref).round(3)})
    return lam, table



@needs_data
def contribution_analysis(problem: FitProblem, gains, duration: float = 3.0, early: float = 0.1) -> dict:
    """Impulse response and per-gain steer-torque contributions (Fig 4-15).

    Parameters
    ----------
    problem : FitProblem
        Model set-up (delay "none" or "pade").
    gains : array_like, shape (8,)
        Rider gains.
    duration : float, optional
        Length of the response (s).
    early : float, optional
        Window (s) over which the largest ``|contribution|`` of each gain is taken.

    Returns
    -------
    dict
        ``t`` (s, shape (n,)), ``roll``, ``steer`` (rad/(N s), shape (n,)),
        ``contributions`` (dict of N m/(N s) arrays, :func:`gain_contributions` with a
        zero-order hold, plus ``"total"``), ``peak_roll_t`` (s, time of the first local
        maximum of ``|roll|``, NaN if none) and ``early_max`` (dict: largest ``|contribution|`` of
        each gain within ``early`` s).

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0, w=pulse_train(100, starts=(10,)))
    >>> c = contribution_analysis(p, KNOWN_TRUTH_GAINS, duration=1.0)
    >>> c["roll"].shape, sorted(c["early_max"])
    ((200,), ['k_delta_d', 'k_delta_i', 'k_phi_d', 'k_phi_p'])
    """
    n_c = int(duration * problem.fs)
    w_imp = np.zeros(n_c)
    w_imp[0] = problem.fs
    contrib = gain_contributions(problem.with_(hold="zoh"), gains, w_imp)
    y_imp = impulse_response(problem, gains, n_c)
    t_c = np.arange(n_c) / problem.fs
    peaks = scipy.signal.argrelextrema(np.abs(y_imp[:, 0]), np.greater)[0]
    n_early = int(early * problem.fs)
    return {"t": t_c, "roll": y_imp[:, 0], "steer": y_imp[:, 1], "contributions": contrib,
            "peak_roll_t": t_c[peaks[0]] if peaks.size else np.nan,
            "early_max": {k: float(np.abs(v[:n_early]).max()) for k, v in contrib.items() if k != "total"}}



def heading_integral_error(problem: FitProblem, gains, par: dict, duration: float = 8.0) -> float:
    """Relative RMS error of the heading approximation ``psi ~ (v/w) cos(lam) int delta dt``.

    Eq 4-44..4-46: the steer integral acts on a quantity proportional to the heading.
    The heading ``psi`` of eq 2-3 of the fitted model's steer impulse response is compared
    with the approximation (:func:`bikeid_core.models.heading.heading_integral_error`).

    Parameters
    ----------
    problem : FitProblem
        Model set-up.
    gains : array_like, shape (8,)
        Rider gains.
    par : dict
        Bicycle parameters with ``w`` (m), ``c`` (m), ``lam`` (rad).
    duration : float, optional
        Length of the impulse response (s).

    Returns
    -------
    float
        ``rms(psi - psi_approx) / rms(psi)`` (-).

    Examples
    --------
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> p = synthetic_problem(noise_level=0.0, w=pulse_train(100, starts=(10,)))
    >>> bool(heading_integral_error(p, KNOWN_TRUTH_GAINS, benchmark_parameters(), 2.0) < 0.5)
    True
    """
    imp = impulse_response(problem, gains, int(duration * problem.fs))
    return heading.heading_integral_error(imp[:, 1], problem.fs, problem.v, par)



@needs_data
def observation_checks(problem: FitProblem, selected: FitResult, full: FitResult, sequence,
                       par: dict, contributions: dict) -> pd.DataFrame:
    """The observations of thesis section 4-3-2, each stated with our numbers.

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion.
    selected, full : FitResult
        Selected reduced and full delay-free fits.
    sequence : list of FitResult
        The delay-free reduction sequence (sign conservation is checked on its stable steps).
    par : dict
        Bicycle parameters (``w``, ``c``, ``lam``) for :func:`heading_integral_error`.
    contributions : dict
        Output of :func:`contribution_analysis` for ``selected``.

    Returns
    -------
    pandas.DataFrame
        One column ``check`` with five sentences.

    Examples
    --------
    >>> obs = observation_checks(problem, r_sel, full, seqs["tau0"], par, contrib)   # doctest: +SKIP
    """
    heading_err = heading_integral_error(problem, selected.gains, par)
    g = selected.gains_dict()
    first = contributions["early_max"]
    return pd.DataFrame({"check": [
        f"k_phi_p = {g['k_phi_p']:.2f} > 0 and k_phi_d = {g['k_phi_d']:.2f} > 0 (steer into the fall)",
        f"largest torque contribution in the first 0.1 s: {max(first, key=first.get)} (roll-rate feedback first)",
        f"first roll-angle peak at t = {contributions['peak_roll_t']:.2f} s (thesis: 0.2 s)",
        f"k_delta_i = {g['k_delta_i']:.2f} > 0; heading ≈ (v/w) cos λ ∫δ dt (eq 4-46) within {100*heading_err:.1f} % RMS",
        "signs of all gains conserved along the τ = 0 sequence: "
        + str(all(np.all(np.sign(s.gains[s.gains != 0]) == np.sign(full.gains[s.gains != 0]))
                  for s in sequence if s.stable)),
    ]})



@needs_data
def reduction_vaf_curves(sequence, orthogonal) -> dict:
    """VAF versus number of free parameters for the greedy and the orthogonal reduction.

    Parameters
    ----------
    sequence : list of FitResult
        Greedy reduction sequence (:func:`reduction_sequence`).
    orthogonal : list of dict
        Output of :func:`orthogonal_reduction`.

    Returns
    -------
    dict
        ``{"greedy (Table 4-1)": (n, vaf), "eigenvector basis": (n, vaf)}`` with lists of
        parameter counts and VAFs (%), the input of
        ``plotting.fit.plot_reduction_vaf``.

    Examples
    --------
    >>> c = reduction_vaf_curves([], [{"n_params": 8, "vaf_fir": 97.0}])
    >>> c["eigenvector basis"]
    ([8], [97.0])
    """
    return {"greedy (Table 4-1)": ([len(s.free) for s in sequence], [s.vaf_fir for s in sequence]),
            "eigenvector basis": ([s["n_params"] for s in orthogonal], [s["vaf_fir"] for s in orthogonal])}



@needs_data
def reduction_vaf_table(curves: dict) -> pd.DataFrame:
    """The two curves of :func:`reduction_vaf_curves` side by side, one row per model size.

    Parameters
    ----------
    curves : dict
        Output of :func:`reduction_vaf_curves`.

    Returns
    -------
    pandas.DataFrame
        Columns ``n``, ``VAF orthogonal (%)``, ``VAF greedy (%)`` (NaN where the greedy
        sequence has no model of that size).

    Examples
    --------
    >>> reduction_vaf_table({"greedy (Table 4-1)": ([8], [97.0]),
    ...                      "eigenvector basis": ([8, 7], [97.0, 90.0])}).shape
    (2, 3)
    """
    n_o, v_o = curves["eigenvector basis"]
    n_g, v_g = curves["greedy (Table 4-1)"]
    table = pd.DataFrame({"n": n_o, "VAF orthogonal (%)": v_o})
    return table.merge(pd.DataFrame({"n": n_g, "VAF greedy (%)": v_g}), on="n", how="left")



@needs_data
def normalised_covariances(sequence) -> tuple[list, list, list]:
    """Normalised Jacobian covariances (eq 4-43, 4-24) of the stable steps of a sequence.

    Parameters
    ----------
    sequence : list of FitResult
        A reduction sequence.

    Returns
    -------
    matrices : list of ndarray, shape (p_i, p_i)
        Dimensionless normalised covariances.
    names : list of tuple of str
        Free gains of each step.
    titles : list of str
        ``"step i: p gains, VAF x %"`` (for ``plotting.fit.plot_covariances``).

    Examples
    --------
    >>> p = synthetic_problem(w=pulse_train(600, starts=(10,)))
    >>> r = fit_gains(p, KNOWN_TRUTH_GAINS, REDUCED_FREE)
    >>> mats, names, titles = normalised_covariances([r])
    >>> mats[0].shape, titles[0][:15]
    ((4, 4), 'step 0: 4 gains')
    """
    mats, names, titles = [], [], []
    for i, s in enumerate(sequence):
        if not s.stable:
            continue
        P = covariance_jacobian(s.residual, s.jacobian)
        mats.append(normalised_covariance(P, s.theta))
        names.append(s.free)
        titles.append(f"step {i}: {len(s.free)} gains, VAF {s.vaf_fir:.2f} %")
    return mats, names, titles



@needs_data
def standard_error_table(problem: FitProblem, fits: dict, bootstrap: dict) -> "pd.DataFrame":
    """Standard errors of the gains three ways: Jacobian (thesis), Jacobian with the
    remnant's noise level, and the remnant block bootstrap.

    Parameters
    ----------
    problem : FitProblem
        The criterion (its ``measured`` steer angle gives the remnant noise level).
    fits : dict of str -> FitResult
        E.g. ``{"full": r8, "selected": r4}``.
    bootstrap : dict
        Output of :func:`block_bootstrap` with the same keys.

    Returns
    -------
    pandas.DataFrame
        Index (fit, gain); columns ``gain``, ``SE Jacobian (thesis)`` (eq 4-24 / D-20 with
        the factor 1/N restored), ``SE Jacobian, remnant λ`` (the same, scaled to the noise
        variance of ``measured - model``), ``SE bootstrap (std)``, ``SE bootstrap
        (robust)`` and ``robust / thesis``; gain units.

    Examples
    --------
    >>> se = standard_error_table(problem, {"full": full}, chapter["bootstrap"])   # doctest: +SKIP
    """
    rows = {}
    for label, res in fits.items():
        P = covariance_jacobian(res.residual, res.jacobian)
        lam_meas = noise_variance(problem.measured - simulate_steer(problem, res.gains))
        se_j = dict(zip(res.free, standard_errors(P)))
        se_m = dict(zip(res.free, standard_errors(P) * np.sqrt(lam_meas / noise_variance(res.residual))))
        b = bootstrap[label]
        for n in res.free:
            i = GAIN_INDEX[n]
            rows[(label, n)] = {"gain": res.gains[i], "SE Jacobian (thesis)": se_j[n],
                                "SE Jacobian, remnant λ": se_m[n],
                                "SE bootstrap (std)": b["std"][i], "SE bootstrap (robust)": b["robust_std"][i]}
    table = pd.DataFrame(rows).T
    table["robust / thesis"] = table["SE bootstrap (robust)"] / table["SE Jacobian (thesis)"]
    return table



def standard_error_summary(fits: dict, bootstrap: dict, block_length: int = 400) -> dict:
    """JSON-ready standard errors: Jacobian and bootstrap, per fit, for the free gains.

    Parameters
    ----------
    fits : dict of str -> FitResult
        E.g. ``{"full": r8, "selected": r4}``.
    bootstrap : dict
        Output of :func:`block_bootstrap` with the same keys.
    block_length : int, optional
        The bootstrap's block length (samples), recorded.

    Returns
    -------
    dict
        ``{name: {"free", "jacobian", "bootstrap_std", "bootstrap_robust", "n_runaway"}}``
        plus ``n_boot`` (of the first fit) and ``block_length``.

    Examples
    --------
    >>> std = standard_error_summary({"full": full}, chapter["bootstrap"])   # doctest: +SKIP
    """
    out = {}
    for name, res in fits.items():
        idx = [GAIN_INDEX[n] for n in res.free]
        b = bootstrap[name]
        out[name] = {"free": list(res.free),
                     "jacobian": standard_errors(covariance_jacobian(res.residual, res.jacobian)),
                     "bootstrap_std": b["std"][idx], "bootstrap_robust": b["robust_std"][idx],
                     "n_runaway": b["n_runaway"]}
    out["n_boot"] = bootstrap[next(iter(fits))]["n_boot"]
    out["block_length"] = block_length
    return out



def chapter_results(problem: FitProblem, chapter: dict, *, variants: dict, H_fw_virtual_power, eigenvalues,
                    delays: dict, known_truth: dict | None = None, timings: dict | None = None) -> dict:
    """JSON-ready headline numbers of the parametric-fitting chapter for one run.

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion of the run.
    chapter : dict
        Output of :func:`fit_chapter` (with its bootstrap).
    variants : dict of str -> FitResult
        Output of :func:`fit_modelling_choices`.
    H_fw_virtual_power : array_like, shape (2,)
        The eq 2-24 force map of the run (m).
    eigenvalues : array_like, complex
        Closed-loop eigenvalues (1/s) of the selected model (:func:`eigenvalue_table`).
    delays : dict
        Output of :func:`delay_analysis`.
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
        (:func:`standard_error_summary`), ``settings`` (the fitted problem's H_fw, zeta, delay, hold...), ``delay_margin_s``,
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
        "std_errors": standard_error_summary({"full": full, "selected": r_sel},
                                                         chapter["bootstrap"]),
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
            _, ax = plt.subplots(figsize=(6, 1.5))
            ax.text(0.5, 0.5, f"needs run {', '.join(str(r) for r in ch.missing)}", ha="center", va="center")
            ax.set_axis_off()
            return ax
        return func(ch, *args, **kwargs)
    return wrapper


def step_with(sequence, n_free: int):
    """The step of a reduction sequence with ``n_free`` free gains (named access, no magic index).

    Parameters
    ----------
    sequence : list of FitResult
        A reduction sequence.
    n_free : int
        Number of free gains.

    Returns
    -------
    FitResult

    Raises
    ------
    ValueError
        When no step has that many free gains.

    Examples
    --------
    >>> r = FitResult(np.ones(8), GAIN_NAMES, 0.0, 97.0, 90.0, True, np.zeros(1), np.zeros((1, 8)), 0, 0.0, "none")
    >>> step_with([r], 8) is r
    True
    """
    for s in sequence:
        if len(s.free) == n_free:
            return s
    raise ValueError(f"no step with {n_free} free gains; the sequence has {[len(s.free) for s in sequence]}")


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
        Output of :func:`fit_chapter`.
    variants : dict of str -> FitResult
        :func:`fit_modelling_choices`.
    H_fw_virtual_power : ndarray, shape (2,)
        Eq 2-24 for the run's geometry (m).
    delays : dict
        :func:`delay_analysis`.
    eigenvalues : ndarray, complex
        Of the selected model (1/s).
    eigenvalue_table : pandas.DataFrame
    contributions : dict
        :func:`contribution_analysis` of the selected model.
    observations : pandas.DataFrame
    se_table : pandas.DataFrame
        :func:`standard_error_table`.
    fit_wall_s : float
        Wall time of :func:`fit_chapter` (s).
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
        """Reduction sequence ``"tau0"``, ``"pade"`` or ``"exact_delay"``."""
        return self.fits["sequences"][name]

    def selected_step(self, name: str = "tau0") -> FitResult:
        """The selected model of a sequence (:func:`bikeid_core.ident.reduction.select_step`)."""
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
def analyse_run(run, *, seeds=(0, 1, 2), n_boot: int = 20) -> Chapter:
    """Pre-process, FIR-identify and fit one run once, and compute every table of the chapter.

    Parameters
    ----------
    run : Run
        A loaded run (``load_runs()``), or the stand-in for a missing run.
    seeds : sequence of int, optional
        Seeds of the random initialisation.
    n_boot : int, optional
        Bootstrap replicates.

    Returns
    -------
    Chapter
    """
    pre = preprocess(run)
    identified = fir.identify_run(pre)
    problem = problem_from_fir(identified, run.parameters, speed=pre.mean_speed)
    t = time.perf_counter()
    fits = fit_chapter(problem, seeds=seeds, n_boot=n_boot)
    wall = time.perf_counter() - t
    seqs = fits["sequences"]
    full, sel = seqs["tau0"][0], seqs["tau0"][fits["selected"]["tau0"]]
    H_vp = external.lateral_force_map(run.parameters)
    variants = fit_modelling_choices(problem, full, H_vp)
    delays = delay_analysis(problem, full, sel, seqs["exact_delay"][0], tau_tiny=1e-6, tau_preview=rider.TAU_D_PRINTED)
    lam, eig = eigenvalue_table(problem, sel.gains, printed.TABLE_4_2[105])
    contrib = contribution_analysis(problem, sel.gains, duration=3.0, early=0.1)
    obs = observation_checks(problem, sel, full, seqs["tau0"], run.parameters, contrib)
    se = standard_error_table(problem, {"full": full, "selected": sel}, fits["bootstrap"])
    return Chapter(run_id=int(run.run_id), problem=problem, identified=identified, fits=fits, variants=variants,
                   H_fw_virtual_power=H_vp, delays=delays, eigenvalues=lam, eigenvalue_table=eig,
                   contributions=contrib, observations=obs, se_table=se, fit_wall_s=wall)


def known_truth_check(seeds=(0, 1, 2)) -> dict:
    """The chapter's known-truth check: low-pass noise at 10 %, best of seeded fits.

    Returns
    -------
    dict
        ``problem``, ``best`` (FitResult), ``fits`` (one per seed), ``table``
        (:func:`known_truth_table`) and ``vafs`` (str, the seeds' VAFs).
    """
    p = synthetic_problem(KNOWN_TRUTH_GAINS, noise="lowpass", noise_level=0.1, noise_seed=11)
    best, fits = best_of_seeds(p, REDUCED_FREE, seeds=seeds, n_candidates=1000, n_evaluate=10)
    return {"problem": p, "best": best, "fits": fits, "table": known_truth_table(best, KNOWN_TRUTH_GAINS),
            "vafs": ", ".join(f"{f.vaf_fir:.2f} %" for f in fits)}


@needs_data
def seed_table(ch: Chapter) -> pd.DataFrame:
    """The seeded full fits, one column per seed (transposed to fit the page).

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
        pre = preprocess(runs[rid])
        p = problem_from_fir(fir.identify_run(pre), runs[rid].parameters, speed=pre.mean_speed)
        seq, selected = identify_reduced(p, seeds=(0, 1, 2))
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
    vp = ch.variants[CHOICE_NAMES[1]]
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
        "vaf_full_eq_4_23": f"{fir.vaf(p.target, y_full):.3f}",
        "vaf_full_vafm": f"{fir.vaf(p.target, y_full, remove_mean=True):.3f}",
        "H_fw_vp_diff_pct": f"{100 * np.max(np.abs(ch.H_fw_virtual_power / printed.H_FW_EQ_3_1 - 1)):.3f}",
        "vp_gain_dev_pct": f"{np.max(np.abs(vp.gains / full.gains - 1)) * 100:.3f}",
        "zeta_printed_dev_pct": f"{dev[CHOICE_NAMES[2]]:.0f}",
        "zeta_printed_vaf": f"{ch.variants[CHOICE_NAMES[2]].vaf_fir:.2f}",
        "zoh_dev_pct": f"{dev[CHOICE_NAMES[3]]:.1f}",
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
    """Fig 4-9: measured, FIR and selected-model steer angle, a 20 s window (axes)."""
    y_sel = simulate_steer(ch.problem, ch.selected.gains)
    return fplot.plot_steer_fit(ch.identified.t, ch.identified.steer, ch.identified.steer_fir, y_sel,
                                window=(10, 30))


@_placeholder_figure
def figure_impulse(ch: Chapter):
    """Fig 4-10: FIR impulse response beside the full and selected models (axes)."""
    model = ch.identified.model
    causal = model.lags >= 0
    n_imp = int(causal.sum())
    resp = {"8 gains": impulse_response(ch.problem, ch.full.gains, n_imp)[:, :2],
            "4 gains (selected)": impulse_response(ch.problem, ch.selected.gains, n_imp)[:, :2]}
    return fplot.plot_impulse(model.lags[causal] / model.fs, model.g[causal], resp)


@_placeholder_figure
def figure_covariances(ch: Chapter, name: str = "tau0"):
    """Figs 4-11, 4-12: normalised covariances along a reduction sequence (axes)."""
    return fplot.plot_covariances(*normalised_covariances(ch.sequence(name)))


@_placeholder_figure
def figure_contributions(ch: Chapter):
    """Fig 4-15: impulse response and per-gain torque contributions of the selected model (axes)."""
    c = ch.contributions
    return fplot.plot_contributions(c["t"], c["roll"], c["steer"], c["contributions"])


@_placeholder_figure
def figure_reduction_vaf(ch: Chapter):
    """VAF versus number of parameters, greedy and orthogonal reduction (axes)."""
    return fplot.plot_reduction_vaf(reduction_vaf_curves(ch.sequence("tau0"), ch.fits["orthogonal"]))


def results_record(ch, known: dict, errata: list, runs, other: dict) -> dict:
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

    Returns
    -------
    dict
    """
    out = {"errata": errata, "runs": sorted(runs)}
    if not isinstance(ch, Unavailable):
        out["105"] = chapter_results(ch.problem, ch.fits, variants=ch.variants,
                                     H_fw_virtual_power=ch.H_fw_virtual_power, eigenvalues=ch.eigenvalues,
                                     delays=ch.delays, known_truth={"true": KNOWN_TRUTH_GAINS,
                                                                    "fitted": known["best"].gains},
                                     timings={"chapter_fit_wall": ch.fit_wall_s})
    out.update(other["results"])
    return out


def errata_table(records: list) -> pd.DataFrame:
    """The chapter's errata records (``errata.for_chapter``) as a table.

    Parameters
    ----------
    records : list of dict
        Records with ``id, location, printed, used, status, evidence``.

    Returns
    -------
    pandas.DataFrame
        Index ``id``; columns ``location``, ``printed``, ``used``, ``status``, ``evidence``.

    Examples
    --------
    >>> errata_table([{"id": "x", "location": "eq 1", "printed": "a", "used": "b", "status": "confirmed",
    ...                "evidence": "e"}]).shape
    (1, 5)
    """
    cols = ["location", "printed", "used", "status", "evidence"]
    return pd.DataFrame([{k: r.get(k) for k in ["id"] + cols} for r in records]).set_index("id")
