"""Chapter 4's comparison tables: our fits beside Table 4-1 and Table 4-2 of the thesis.

* the modelling-choice variants beside Table 4-1 (:func:`choice_table`);
* Table 4-1: the reduction sequences (:func:`sequence_table`), its failing steps
  (:func:`failing_step_check`);
* Table 4-2 (:func:`eigenvalue_table`); the observations of section 4-3-2
  (:func:`observation_checks`);
* run 105 by both methods beside Table 4-1 (:func:`method_table`).

The computations are the package's (:mod:`bikeid_core.ident`, the analysed chain
:class:`bikeid_core.ident.analysis.ChainAnalysis`); :mod:`bikeid_core.report.parametric_fitting`
runs the chapter. Helpers that take a run's results pass the stand-in of a missing run through
(:func:`bikeid_core.report.missing.needs_data`).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core.ident import analysis
from bikeid_core.ident.reduction import step_with
from bikeid_core.ident.synthetic import KNOWN_TRUTH_GAINS, hann_pulses, synthetic_problem  # noqa: F401 (examples)
from bikeid_core.ident.output_error import fit_gains  # noqa: F401 (examples)
from bikeid_core.ident.problem import FitProblem, FitResult  # noqa: F401 (examples)
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES  # noqa: F401 (FOUR_GAINS: examples)
from bikeid_core.report.missing import needs_data
from bikeid_core.thesis import printed

__all__ = ["choice_table", "sequence_table", "failing_step_check", "eigenvalue_table",
           "observation_checks", "method_table"]


@needs_data
def choice_table(fits: dict, thesis=None) -> pd.DataFrame:
    """Table 4-1's full model beside the full fits of the modelling-choice variants.

    Parameters
    ----------
    fits : dict of str -> FitResult
        E.g. the output of ``analysis.fit_modelling_choices``.
    thesis : (dict, float), optional
        Reference row ``(gains, VAF %)``; default Table 4-1, run 105, tau_d = 0, full model.

    Returns
    -------
    pandas.DataFrame
        One row for ``"Table 4-1"`` and one per fit; columns the eight gains and ``VAF (%)``.

    Examples
    --------
    >>> r = fit_gains(synthetic_problem(w=hann_pulses(600, starts=(10,))), KNOWN_TRUTH_GAINS, FOUR_GAINS)
    >>> choice_table({"known truth": r}).shape
    (2, 9)
    """
    thesis_gains, thesis_vaf = printed.TABLE_4_1[105]["tau0"][0] if thesis is None else thesis
    rows = {"Table 4-1": [thesis_gains[n] for n in GAIN_NAMES] + [thesis_vaf]}
    for name, r in fits.items():
        rows[name] = list(r.gains) + [r.vaf_fir]
    return pd.DataFrame(rows, index=list(GAIN_NAMES) + ["VAF (%)"]).T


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


@needs_data
def failing_step_check(problem: FitProblem, fitted, run_id: int = 105) -> pd.DataFrame:
    """The two reduction steps Table 4-1 reports as unstable (VAF 0.00), checked.

    For the last printed row of the tau_d = 0 and the Pade sequences: is the printed
    gain vector stable, and what does our refit with the same free gains (three gains of
    the delay-free sequence, four of the Pade one) reach?

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion of the run.
    fitted : ident.chain.ChainFit
        The chain, with its ``"none"`` and ``"pade"`` reduction sequences.
    run_id : int, optional
        Run of :data:`TABLE_4_1`.

    Returns
    -------
    pandas.DataFrame
        Index ``"τ = 0, 3 gains"``, ``"Padé, 4 gains"``; columns ``Table 4-1 gains
        stable?``, ``our refit, same free set: VAF (%)``, ``our refit stable?``.

    Examples
    --------
    >>> failing_step_check(problem, fitted)   # doctest: +SKIP
    """
    t41 = printed.TABLE_4_1[run_id]
    ours = [step_with(fitted.sequences["none"], 3), step_with(fitted.sequences["pade"], 4)]
    return pd.DataFrame({
        "Table 4-1 gains stable?": [analysis.row_stable(problem, t41["tau0"][-1][0], "none"),
                                    analysis.row_stable(problem, t41["pade"][-1][0], "pade")],
        "our refit, same free set: VAF (%)": [s.vaf_fir for s in ours],
        "our refit stable?": [s.stable for s in ours],
    }, index=["τ = 0, 3 gains", "Padé, 4 gains"])


@needs_data
def eigenvalue_table(eigenvalues, thesis=printed.TABLE_4_2[105]) -> pd.DataFrame:
    """Closed-loop eigenvalues beside Table 4-2, both sorted by real, then imaginary part.

    Parameters
    ----------
    eigenvalues : array_like, complex
        Ours (1/s), e.g. ``ChainAnalysis.eigenvalues``.
    thesis : array_like, complex, optional
        Reference eigenvalues (1/s); default ``printed.TABLE_4_2[105]``. Same count as ours.

    Returns
    -------
    pandas.DataFrame
        Columns ``ours`` and ``Table 4-2`` (as ``"re +imi"`` strings, 2 decimals) and
        ``|difference|`` (1/s, rounded to 3 decimals).

    Examples
    --------
    >>> list(eigenvalue_table(printed.TABLE_4_2[105][::-1]).columns)
    ['ours', 'Table 4-2', '|difference|']
    """
    lam, ref = (np.asarray(z, dtype=complex) for z in (eigenvalues, thesis))
    if ref.shape != lam.shape:
        raise ValueError(f"the model has {lam.size} eigenvalues, the reference {ref.size}")
    lam, ref = lam[np.lexsort((lam.imag, lam.real))], ref[np.lexsort((ref.imag, ref.real))]
    return pd.DataFrame({"ours": [f"{z.real:.2f} {z.imag:+.2f}i" for z in lam],
                         "Table 4-2": [f"{z.real:.2f} {z.imag:+.2f}i" for z in ref],
                         "|difference|": np.abs(lam - ref).round(3)})


@needs_data
def observation_checks(a) -> pd.DataFrame:
    """The observations of thesis section 4-3-2, each stated with our numbers.

    Parameters
    ----------
    a : ident.analysis.ChainAnalysis
        The analysed chain (its selected model, contributions, heading error, sign check).

    Returns
    -------
    pandas.DataFrame
        One column ``check`` with five sentences.

    Examples
    --------
    >>> obs = observation_checks(analysis.analyse_chain(problem, fitted, boot, par))   # doctest: +SKIP
    """
    g, c = a.selected.gains_dict(), a.contributions
    first = c["early_max"]
    return pd.DataFrame({"check": [
        f"k_phi_p = {g['k_phi_p']:.2f} > 0 and k_phi_d = {g['k_phi_d']:.2f} > 0 (steer into the fall)",
        f"largest torque contribution in the first 0.1 s: {max(first, key=first.get)} (roll-rate feedback first)",
        f"first roll-angle peak at t = {c['peak_roll_t']:.2f} s (thesis: 0.2 s)",
        f"k_delta_i = {g['k_delta_i']:.2f} > 0; heading ≈ (v/w) cos λ ∫δ dt (eq 4-46) within "
        f"{100 * a.heading_error:.1f} % RMS",
        f"signs of all gains conserved along the τ = 0 sequence: {a.signs_conserved}",
    ]})


@needs_data
def method_table(identified: dict, run_id: int = 105) -> pd.DataFrame:
    """Run ``run_id`` identified by each method, beside the thesis's selected model (Table 4-1).

    Parameters
    ----------
    identified : dict of str -> ident.pipeline.Identification
        One identification per method name.
    run_id : int, optional
        Run of ``printed.TABLE_4_1``.

    Returns
    -------
    pandas.DataFrame
        Index: the gains of Table 4-1's selected model and of any method's model; columns
        ``Table 4-1`` and, per method, ``<method>``, ``<method> ci95`` (``"[low, high]"``)
        and ``<method> difference (%)`` (NaN where a model lacks the gain); a last row
        ``interval`` names each method's ``ci95_kind``; the gains with 4 significant digits.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> r = SimpleNamespace(gains={"k_phi_p": 37.0}, ci95={"k_phi_p": (30.0, 40.0)}, ci95_kind="jacobian")
    >>> method_table({"two-stage": r}).loc["k_phi_p", "two-stage ci95"]
    '[30, 40]'
    """
    row, _ = printed.selected_row(run_id)
    names = [n for n in GAIN_NAMES if row[n] is not None or any(n in r.gains for r in identified.values())]
    table = pd.DataFrame(index=names)
    table["Table 4-1"] = [row[n] if row[n] is not None else np.nan for n in names]
    kinds = {"Table 4-1": "printed"}
    for method, r in identified.items():
        table[method] = [float(f"{r.gains[n]:.4g}") if n in r.gains else np.nan for n in names]
        table[f"{method} ci95"] = [f"[{r.ci95[n][0]:.4g}, {r.ci95[n][1]:.4g}]" if n in r.ci95 else ""
                                   for n in names]
        table[f"{method} difference (%)"] = (100 * (np.array([r.gains.get(n, np.nan) for n in names])
                                                    / table["Table 4-1"] - 1)).round(2)
        kinds[f"{method} ci95"] = r.ci95_kind
    interval = pd.DataFrame([{c: kinds.get(c, "") for c in table.columns}], index=["interval"])
    return pd.concat([table.astype(object), interval])
