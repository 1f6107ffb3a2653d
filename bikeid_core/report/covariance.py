"""Appendix D (covariance of the gain estimates) beside the thesis.

:func:`covariance_forms` puts the Jacobian (eq D-20) and Hessian (eq D-18) covariances of
one fit side by side; :func:`printed_covariance_check` computes the two printing slips of
eq D-4 / 4-24 and eq D-20. The science is :mod:`bikeid_core.ident.uncertainty`.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core.ident.problem import FitProblem, FitResult
from bikeid_core.ident.uncertainty import (correlation, covariance_hessian, covariance_jacobian,
                                           covariance_printed, hessian, standard_errors)

__all__ = ["covariance_forms", "printed_covariance_check"]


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
    >>> from bikeid_core.ident.known_truth import KNOWN_TRUTH_GAINS, pulse_train, synthetic_problem
    >>> from bikeid_core.ident.output_error import fit_gains
    >>> from bikeid_core.report.parametric_fitting import REDUCED_FREE
    >>> p = synthetic_problem(noise="white", noise_level=0.05, noise_seed=1,
    ...                       w=pulse_train(600, starts=(10,)))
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
