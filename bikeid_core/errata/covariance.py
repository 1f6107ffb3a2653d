"""Errata of the thesis, appendix D (covariance): one registered check per erratum."""
from __future__ import annotations


import numpy as np

from bikeid_core.errata.registry import Evidence, erratum
from bikeid_core.errata.parametric_fitting import _least_squares_mc



@erratum(id="eq-D-20-transpose", location="eq D-20", chapter="covariance",
         printed="P = lambda [1/n jacobian . jacobian^T]^-1", used="P = lambda (J^T J)^-1")
def _eq_d_20():
    rng = np.random.default_rng(20)
    n, p = 300, 4
    J = rng.standard_normal((n, p))
    r_JJT = int(np.linalg.matrix_rank(J @ J.T))
    r_JTJ = int(np.linalg.matrix_rank(J.T @ J))
    return Evidence(r_JJT < n and r_JTJ == p,
                    f"for a Jacobian J of shape ({n}, {p}) (seeded), J J^T is {n}x{n} of rank {r_JJT}, not invertible; "
                    f"J^T J is {p}x{p} of rank {r_JTJ}", {"rank_JJT": r_JJT, "rank_JTJ": r_JTJ, "n": n, "p": p})


@erratum(id="eq-D-4-factor-n", location="eq D-4, D-18 (and eq 4-24)", chapter="covariance",
         printed="P = lambda [1/n sum psi psi^T]^-1", used="P = lambda [sum psi psi^T]^-1")
def _eq_d_4():
    mc = _least_squares_mc()
    r_ok = mc["std_over_sem"]
    return Evidence(abs(mc["ratio_printed"] - mc["N"]) < 1e-6 * mc["N"] and bool(np.all(np.abs(r_ok - 1) < 0.15)),
                    f"uncertainty.covariance_printed / covariance_jacobian = {mc['ratio_printed']:.1f} = n = {mc['N']}; "
                    f"in a known-truth least-squares problem ({mc['n_rep']} seeded draws) the empirical std is "
                    f"{r_ok.min():.2f}-{r_ok.max():.2f} times the SEM of lambda [sum psi psi^T]^-1",
                    {"ratio_printed": mc["ratio_printed"], "N": mc["N"], "std_over_sem": r_ok})
