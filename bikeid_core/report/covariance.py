"""Appendix D (covariance of the gain estimates) beside the thesis.

:func:`compare_forms` tabulates the Jacobian (eq D-20) and Hessian (eq D-18) covariances of
the appendix's fits (:func:`bikeid_core.ident.analysis.covariance_fits`,
:func:`bikeid_core.ident.uncertainty.compare_covariances`);
:func:`printed_covariance_check` shows the two printing slips of eq D-4 / 4-24 and eq D-20.
The science is :mod:`bikeid_core.ident.uncertainty`.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core.ident.analysis import RUN_105, SIMULATED
from bikeid_core.ident.uncertainty import compare_covariances, covariance_jacobian, covariance_printed

__all__ = ["printed_covariance_check", "fit_table", "compare_forms",
           "appendix_numbers", "results_record", "SUMMARY"]

#: Row labels of :func:`compare_forms`'s summary, keyed by the entries of ``compare_covariances``.
SUMMARY = {"relative_residual": "relative residual ‖e‖/‖y‖",
           "second_order": "‖H − JᵀJ‖₂ / ‖JᵀJ‖₂",
           "max_correlation_change": "max |Δ correlation|"}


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


def fit_table(fitted: dict) -> pd.DataFrame:
    """The free gains and VAF (%) of each fit of :func:`bikeid_core.ident.analysis.covariance_fits`.

    Parameters
    ----------
    fitted : dict
        ``covariance_fits``: its ``fits`` by fit name.

    Returns
    -------
    pandas.DataFrame
        Index the free gains and ``VAF (%)``, one column per fit.
    """
    fits = fitted["fits"]
    free = next(iter(fits.values())).free
    return pd.DataFrame({name: list(r.theta) + [r.vaf_fir] for name, r in fits.items()},
                        index=list(free) + ["VAF (%)"])


def compare_forms(fitted: dict) -> dict:
    """:func:`bikeid_core.ident.uncertainty.compare_covariances` of every fit of ``covariance_fits``.

    Parameters
    ----------
    fitted : dict
        :func:`bikeid_core.ident.analysis.covariance_fits`: ``problems`` and ``fits`` by fit name.

    Returns
    -------
    dict
        ``forms`` (per fit, ``compare_covariances``); ``se`` (pandas.DataFrame, index (fit, gain),
        columns ``SE Jacobian, eq D-20``, ``SE Hessian, eq D-18``, ``difference (%)``) and
        ``summary`` (pandas.DataFrame, rows :data:`SUMMARY`, one column per fit).

    Examples
    --------
    >>> from bikeid_core.ident.synthetic import KNOWN_TRUTH_GAINS, hann_pulses, synthetic_problem
    >>> from bikeid_core.ident.output_error import fit_gains
    >>> p = synthetic_problem(noise="white", noise_level=0.05, noise_seed=1, w=hann_pulses(600, starts=(10,)))
    >>> from bikeid_core.models.rider import FOUR_GAINS
    >>> fit = fit_gains(p, KNOWN_TRUTH_GAINS, FOUR_GAINS)
    >>> c = compare_forms({"problems": {"sim": p}, "fits": {"sim": fit}})
    >>> c["se"].shape, c["summary"].shape
    ((4, 3), (3, 1))
    """
    forms = {name: compare_covariances(fitted["problems"][name], res) for name, res in fitted["fits"].items()}
    se = {name: pd.DataFrame({"SE Jacobian, eq D-20": f["se_jacobian"], "SE Hessian, eq D-18": f["se_hessian"],
                              "difference (%)": 100 * (f["se_hessian"] / f["se_jacobian"] - 1)},
                             index=list(fitted["fits"][name].free)) for name, f in forms.items()}
    return {"forms": forms, "se": pd.concat(se),
            "summary": pd.DataFrame({name: {label: f[key] for key, label in SUMMARY.items()}
                                     for name, f in forms.items()})}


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
        :func:`bikeid_core.ident.analysis.covariance_fits`.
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
                            "se_jacobian": forms[name]["se_jacobian"], "se_hessian": forms[name]["se_hessian"],
                            "second_order_ratio": forms[name]["second_order"]}
                     for name, r in fitted["fits"].items()},
            "errata": errata}
