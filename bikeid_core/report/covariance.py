"""Appendix D (covariance of the gain estimates) beside the thesis.

:func:`covariance_forms` puts the Jacobian (eq D-20) and Hessian (eq D-18) covariances of
one fit side by side; :func:`printed_covariance_check` computes the two printing slips of
eq D-4 / 4-24 and eq D-20. The science is :mod:`bikeid_core.ident.uncertainty`.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core.data.preprocess import preprocess
from bikeid_core.ident import fir
from bikeid_core.ident.chain import best_of_starts
from bikeid_core.ident.synthetic import KNOWN_TRUTH_GAINS, synthetic_problem
from bikeid_core.ident.problem import FitProblem, FitResult, problem_from_fir
from bikeid_core.report.missing import is_missing
from bikeid_core.report.parametric_tables import REDUCED_FREE
from bikeid_core.ident.uncertainty import (correlation, covariance_hessian, covariance_jacobian,
                                           covariance_printed, hessian, standard_errors)

__all__ = ["SIMULATED", "RUN_105", "covariance_forms", "printed_covariance_check", "appendix_fits",
           "compare_forms", "appendix_numbers", "results_record"]


def covariance_forms(problem: FitProblem, result: FitResult, rel_step: float = 1e-4) -> dict:
    """Jacobian and Hessian covariance of one fit side by side (Appendix D).

    Parameters
    ----------
    problem : FitProblem
        The criterion the fit minimised.
    result : FitResult
        A plain gain fit.
    rel_step : float, optional
        Relative step of :func:`hessian`.

    Returns
    -------
    dict
        ``P_J`` (eq D-20 corrected, :func:`covariance_jacobian`) and ``P_H`` (eq D-18,
        :func:`covariance_hessian`), shape (p, p); ``se`` (pandas.DataFrame, index the free
        gains, columns ``SE Jacobian, eq D-20``, ``SE Hessian, eq D-18``,
        ``difference (%)``); ``summary`` (dict: the relative residual ``‖e‖/‖y‖``, the size
        of the second-order term ``‖H − JᵀJ‖₂ / ‖JᵀJ‖₂`` and the largest change of a
        correlation, ``max |Δ correlation|``).

    References
    ----------
    Thesis eq D-2, D-18, D-20; Ljung (1987) eq 9.17.

    Examples
    --------
    >>> from bikeid_core.ident.synthetic import KNOWN_TRUTH_GAINS, hann_pulses, synthetic_problem
    >>> from bikeid_core.ident.output_error import fit_gains
    >>> from bikeid_core.report.parametric_tables import REDUCED_FREE
    >>> p = synthetic_problem(noise="white", noise_level=0.05, noise_seed=1,
    ...                       w=hann_pulses(600, starts=(10,)))
    >>> r = fit_gains(p, KNOWN_TRUTH_GAINS, REDUCED_FREE)
    >>> f = covariance_forms(p, r)
    >>> f["se"].shape, bool(f["summary"]["‖H − JᵀJ‖₂ / ‖JᵀJ‖₂"] < 0.1)
    ((4, 3), True)
    """
    J, e = result.jacobian, result.residual
    H = hessian(problem, result, rel_step)
    JTJ = J.T @ J
    P_J = covariance_jacobian(e, J)
    P_H = covariance_hessian(e, H)
    rows = {}
    for g, sj, sh in zip(result.free, standard_errors(P_J), standard_errors(P_H)):
        rows[g] = {"SE Jacobian, eq D-20": sj, "SE Hessian, eq D-18": sh,
                   "difference (%)": 100 * (sh / sj - 1)}
    summary = {
        "relative residual ‖e‖/‖y‖": float(np.sqrt(e @ e / (problem.target @ problem.target))),
        "‖H − JᵀJ‖₂ / ‖JᵀJ‖₂": float(np.linalg.norm(H - JTJ, 2) / np.linalg.norm(JTJ, 2)),
        "max |Δ correlation|": float(np.abs(correlation(P_J) - correlation(P_H)).max()),
    }
    return {"P_J": P_J, "P_H": P_H, "se": pd.DataFrame(rows).T, "summary": summary}



def printed_covariance_check(e, J) -> "pd.DataFrame":
    """The two printing slips of eq D-4 / 4-24 and eq D-20, computed.

    Parameters
    ----------
    e : array_like, shape (n,)
        Residual at the optimum (rad).
    J : array_like, shape (n, p)
        Jacobian of the residual.

    Returns
    -------
    pandas.DataFrame
        One column ``value``: the ratio of the (1,1) entries of the printed eq D-4
        covariance and the corrected one (= n), n, the rank of ``J Jᵀ`` (eq D-20 as
        printed; n x n of rank p) and p.

    Examples
    --------
    >>> printed_covariance_check(np.ones(4), np.eye(4)[:, :2])["value"].tolist()
    [4.0, 4.0, 2.0, 2.0]
    """
    J = np.asarray(J, dtype=float)
    n, p = J.shape
    P_J = covariance_jacobian(e, J)
    P_printed = covariance_printed(e, J)
    return pd.DataFrame({
        "value": [float(P_printed[0, 0] / P_J[0, 0]), float(n), float(np.linalg.matrix_rank(J)), float(p)],
    }, index=["P(printed eq D-4) / P(eq D-20 with JᵀJ), entry (1,1)", "number of samples n",
              "rank of J Jᵀ (eq D-20 as printed)", "number of parameters p"])


SIMULATED = "simulated, correct model"
RUN_105 = "run 105, selected model"


def appendix_fits(run105, seeds=(0, 1, 2)) -> dict:
    """The appendix's two four-gain fits from seeded random starts.

    A simulated run in which the model structure is correct and the noise white (5 % of
    the response RMS) and, when the run is available, the selected delay-free model of
    run 105.

    Parameters
    ----------
    run105 : Run or Unavailable
        Run 105 (``load_runs()``) or the stand-in for a missing run.
    seeds : sequence of int, optional
        Seeds of the random starts.

    Returns
    -------
    dict
        ``problems`` and ``fits`` (dicts keyed :data:`SIMULATED`, :data:`RUN_105`),
        ``table`` (pandas.DataFrame: the free gains and VAF per fit).
    """
    problems = {SIMULATED: synthetic_problem(KNOWN_TRUTH_GAINS, noise="white", noise_level=0.05, noise_seed=1)}
    if not is_missing(run105):
        pre = preprocess(run105)
        problems[RUN_105] = problem_from_fir(fir.identify_run(pre), run105.parameters, speed=pre.mean_speed)
    fits = {name: best_of_starts(prob, seeds, REDUCED_FREE, n_candidates=1500)[0]
            for name, prob in problems.items()}
    table = pd.DataFrame({name: list(r.theta) + [r.vaf_fir] for name, r in fits.items()},
                         index=list(REDUCED_FREE) + ["VAF (%)"])
    return {"problems": problems, "fits": fits, "table": table}


def compare_forms(fitted: dict) -> dict:
    """:func:`covariance_forms` of every fit of :func:`appendix_fits`.

    Parameters
    ----------
    fitted : dict
        :func:`appendix_fits`: ``problems`` and ``fits`` by fit name.

    Returns
    -------
    dict
        ``forms`` (per fit), ``se`` (standard errors of all fits, stacked) and ``summary``
        (pandas.DataFrame, one column per fit).
    """
    forms = {name: covariance_forms(fitted["problems"][name], res) for name, res in fitted["fits"].items()}
    return {"forms": forms, "se": pd.concat({name: f["se"] for name, f in forms.items()}),
            "summary": pd.DataFrame({name: f["summary"] for name, f in forms.items()})}


def appendix_numbers(compared: dict) -> dict:
    """The numbers the appendix's prose quotes, formatted (``"n/a"`` for a missing run 105).

    Parameters
    ----------
    compared : dict
        :func:`compare_forms` (its ``summary`` and ``se``).

    Returns
    -------
    dict of str -> str
    """
    s, se = compared["summary"], compared["se"]
    out = {"sim_second_order": f"{s.loc['‖H − JᵀJ‖₂ / ‖JᵀJ‖₂', SIMULATED]:.1e}",
           "sim_se_diff_pct": f"{se.loc[SIMULATED]['difference (%)'].abs().max():.2f}"}
    if RUN_105 in s:
        out.update({"r105_residual_pct": f"{100 * s.loc['relative residual ‖e‖/‖y‖', RUN_105]:.0f}",
                    "r105_second_order_pct": f"{100 * s.loc['‖H − JᵀJ‖₂ / ‖JᵀJ‖₂', RUN_105]:.0f}",
                    "r105_se_diff_pct": f"{se.loc[RUN_105]['difference (%)'].abs().max():.0f}"})
    else:
        out.update({"r105_residual_pct": "n/a", "r105_second_order_pct": "n/a", "r105_se_diff_pct": "n/a"})
    return out


def results_record(fitted: dict, compared: dict, errata: list) -> dict:
    """``results/covariance.json``: per fit the free gains, both standard errors and the
    size of the second-order term, and the appendix's errata records.

    Parameters
    ----------
    fitted : dict
        :func:`appendix_fits`.
    compared : dict
        :func:`compare_forms` of ``fitted``.
    errata : list
        The appendix's errata records, stored as given.

    Returns
    -------
    dict
    """
    forms = compared["forms"]
    return {"fits": {name: {"free": list(r.free), "gains": r.theta,
                            "se_jacobian": standard_errors(forms[name]["P_J"]),
                            "se_hessian": standard_errors(forms[name]["P_H"]),
                            "second_order_ratio": forms[name]["summary"]["‖H − JᵀJ‖₂ / ‖JᵀJ‖₂"]}
                     for name, r in fitted["fits"].items()},
            "errata": errata}
