"""Errata of the thesis, chapters 7 and 8 (discussion, recommendations): one registered check per erratum.

The printed values compared with come from :mod:`bikeid_core.thesis.printed` (Table 4-1 and the
chapter 8 section).
"""
from __future__ import annotations

import numpy as np

from bikeid_core.design import fisher
from bikeid_core.thesis import printed
from bikeid_core.errata.registry import Evidence, erratum
from bikeid_core.models.rider import FOUR_GAINS


def _selected_table_4_1() -> dict[str, dict[str, float]]:
    """Free gains of the selected tau_d = 0 rows of Table 4-1, keyed by speed (m/s, as str)."""
    out = {}
    for run in printed.TABLE_4_1:
        out[str(printed.SPEED[run])] = printed.free_gains(printed.selected_row(run)[0])
    return out


@erratum(id="eq-8-3-transposes", location="eq 8-3", chapter="conclusions",
         printed="cov theta' = J^T cov theta J = (1/N)[sum (dG/dtheta') W (dG/dtheta')^T]^-1, J = dtheta'/dtheta",
         used="cov theta' = J cov theta J^T = (1/N)[sum (dG/dtheta')^T W (dG/dtheta')]^-1")
def _eq_8_3():
    rng = np.random.default_rng(83)
    p, n = 4, 12
    dG = rng.standard_normal((p, n)) + 1j * rng.standard_normal((p, n))  # rows: d G / d theta_i
    W = rng.uniform(0.5, 2.0, n)
    var = rng.uniform(0.5, 2.0, n)
    J = rng.standard_normal((p, p)) + 2 * np.eye(p)
    F = fisher.fisher_information(dG, W, var)  # (dG/dtheta)^T W (dG/dtheta) form
    cov = np.linalg.inv(F)
    # theta' = J theta  =>  dG/dtheta = dG/dtheta' J  =>  dG/dtheta' = dG/dtheta J^-1 (row vectors)
    dG_prime = np.linalg.solve(J.T, dG)
    cov_prime = np.linalg.inv(fisher.fisher_information(dG_prime, W, var))
    err_used = float(np.abs(cov_prime - J @ cov @ J.T).max() / np.abs(cov_prime).max())
    err_printed = float(np.abs(cov_prime - J.T @ cov @ J).max() / np.abs(cov_prime).max())
    return Evidence(err_used < 1e-10 and err_printed > 1e-3,
                    f"random full-rank J (seed 83, 4 gains, 12 lines) and the Fisher form of eq 5-5: cov theta' "
                    f"equals J cov J^T to {err_used:.1e} (relative) but differs from the printed J^T cov J by "
                    f"{err_printed:.2f}; the printed sum dG' W dG'^T of row sensitivities is a 1x1 per line, "
                    f"not a {p}x{p} matrix", {"rel_err_corrected": err_used, "rel_err_printed": err_printed})


@erratum(id="sec-7-2-integral-sign", location="§7-2 (different riders and task instructions)", chapter="conclusions",
         printed="heading control in terms of negative integrative steering feedback is observed for all cases",
         used="positive k_delta_i in every selected model (as §8-1-3 says: 'the integral action is positive')")
def _integral_sign():
    k = {v: row["k_delta_i"] for v, row in _selected_table_4_1().items()}
    return Evidence(all(x > 0 for x in k.values()),
                    "the steer-integral gains of the selected models of Table 4-1 are "
                    + ", ".join(f"{x:+.2f} N m/(rad s) at {v} m/s" for v, x in k.items())
                    + ": all positive (u = +K y), contradicting 'negative' in §7-2 and agreeing with §8-1-3",
                    {"k_delta_i": k})


@erratum(id="sec-7-3-reduction-counts", location="§7-3 (parameter reduction failed for 4.3 m/s)",
         chapter="conclusions",
         printed="3.2 and 7.4 m/s reduced by 4 parameters (k_phi_p, k_phi_d, k_delta_i, k_delta_d); 4.3 m/s only by 2, "
                 "a 6-parameter model with k_phi_dd and k_delta_p", used="as printed")
def _reduction_counts():
    free = {v: sorted(k for k, x in row.items() if x != 0) for v, row in _selected_table_4_1().items()}
    n = {v: len(f) for v, f in free.items()}
    counts_7_3 = {str(printed.SPEED[run]): c for run, c in printed.REDUCED_FREE_GAINS_7_3.items()}
    ok = (n == counts_7_3 and free["3.2"] == free["7.4"] == sorted(FOUR_GAINS)
          and {"k_phi_dd", "k_delta_p"} <= set(free["4.3"]))
    return Evidence(not ok, f"dismissed: the selected rows of Table 4-1 have {n} free gains (of 8), the 4.3 m/s "
                            f"model adds {sorted(set(free['4.3']) - set(free['3.2']))}, as the text says",
                    {"n_free": n})
