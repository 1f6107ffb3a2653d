"""Errata of the thesis, chapter 4 (parametric fitting): one registered check per erratum."""
from __future__ import annotations

import math

import numpy as np

import bikeid_core.errata._inputs as _inputs
from bikeid_core.errata.registry import Evidence, erratum
from bikeid_core.ident import uncertainty
from bikeid_core.ident.output_error import loop_poles, delay_margin, fit_gains, initial_gains
from bikeid_core.models import rider
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.thesis import printed



def _table_4_1_gains(key: str, row: int) -> np.ndarray:
    """Gains (GAIN_NAMES order, blanks = 0) of a printed Table 4-1 row of run 105."""

    gains = printed.TABLE_4_1[105][key][row][0]
    return np.array([0.0 if gains[n] is None else float(gains[n]) for n in GAIN_NAMES])


@erratum(id="eq-2-17-zeta-fit", location="eq 2-17 (used in Table 4-1)", chapter="parametric_fitting",
         printed="zeta = sqrt(2)", used="zeta = 1/sqrt(2) (RiderID riderfunc.m)", needs_data=True)
def _zeta_fit():
    problem = _inputs._problem105()
    g_41 = _table_4_1_gains("tau0", 0)
    vaf_41 = printed.TABLE_4_1[105]["tau0"][0][1]
    r = fit_gains(problem, g_41)
    nz = g_41 != 0
    dev = float(np.max(np.abs(r.gains[nz] / g_41[nz] - 1)))
    growth_printed = float(loop_poles(problem.with_(zeta=printed.NEUROMUSCULAR_EQ_2_17["zeta"]), g_41).real.max())
    return Evidence(dev < 0.02 and growth_printed > 0,
                    f"refitting the 8 gains to run 105 from Table 4-1 with zeta = 1/sqrt2 moves them by at most "
                    f"{100 * dev:.2f} % (VAF {r.vaf_fir:.2f} %, Table 4-1: {vaf_41} %): Table 4-1 is the optimum for "
                    f"zeta = 1/sqrt2; with the printed zeta = sqrt2 the Table 4-1 gains give an unstable loop "
                    f"(growth rate {growth_printed:.3f} 1/s)",
                    {"max_rel_dev": dev, "vaf": r.vaf_fir, "growth_rate_printed_zeta": growth_printed})


@erratum(id="table-4-1-failing-steps", location="Table 4-1 (VAF 0.00 rows), section 4-3-2",
         chapter="parametric_fitting",
         printed="removing k_phi_p (tau=0, 4 -> 3 gains) or k_delta_dd (Pade, 5 -> 4) makes the loop unstable, VAF 0",
         used="stable reduced models exist for the same free sets", needs_data=True)
def _failing_steps():
    problem = _inputs._problem105()
    g_fail = _table_4_1_gains("tau0", -1)
    g_fail_pade = _table_4_1_gains("pade", -1)
    growth = float(loop_poles(problem, g_fail).real.max())
    growth_pade = float(loop_poles(problem.with_(delay="pade"), g_fail_pade).real.max())
    free = tuple(n for n, g in zip(GAIN_NAMES, g_fail) if g != 0)
    r = fit_gains(problem, initial_gains(problem, seed=0, free=free), free)
    growth_refit = float(loop_poles(problem, r.gains).real.max())
    return Evidence(growth > 0 and growth_refit < 0 and r.vaf_fir > 50,
                    f"the printed gains of the failing rows are unstable (growth {growth:.3f} 1/s at tau = 0, "
                    f"{growth_pade:.3f} 1/s with Padé), but a fit of the same three free gains {list(free)} from a "
                    f"seeded random start (seed 0) is stable (max Re {growth_refit:.3f} 1/s) with VAF "
                    f"{r.vaf_fir:.1f} %: the failure came from the starting point, not the model set",
                    {"growth_printed_tau0": growth, "growth_printed_pade": growth_pade,
                     "refit_vaf": r.vaf_fir, "refit_max_real": growth_refit})


@erratum(id="delay-destabilises", location="section 4-2-2 (time delay), 4-4", chapter="parametric_fitting",
         printed="even tau_d = 1e-6 s destabilised the closed loop; the inversion (I - K P_yu)^-1 of the delay "
                 "acts as a preview",
         used="pure delays up to the delay margin keep the loop stable; the exact 6-sample delay fits as well as "
              "the Pade model", needs_data=True)
def _delay_destabilises():
    problem = _inputs._problem105()
    g = _table_4_1_gains("tau0", 0)
    dm = float(delay_margin(problem, g)["delay_margin_s"])
    tiny = float(loop_poles(problem.with_(delay="pade", tau_d=1e-6), g).real.max())
    return Evidence(dm > 1e-3 and tiny < 0,
                    f"run 105 loop with the 8 Table 4-1 gains (tau_d = 0): delay margin {1e3 * dm:.1f} ms; with "
                    f"tau_d = 1e-6 s (Padé) max Re = {tiny:.3f} 1/s (stable)",
                    {"delay_margin_s": dm, "max_real_tiny_delay": tiny})


@erratum(id="eq-4-24-missing-1-over-N", location="eq 4-24, eq D-4", chapter="parametric_fitting",
         printed="cov theta = lambda [1/N sum psi psi^T]^-1",
         used="cov theta = lambda [sum psi psi^T]^-1 = lambda (J^T J)^-1 (Ljung's asymptotic covariance divided by "
              "N; RiderID parametricmod.m)")
def _eq_4_24():
    mc = _least_squares_mc()
    r_ok, r_pr, N = mc["std_over_sem"], mc["std_over_sem_printed"], mc["N"]
    return Evidence(bool(np.all(np.abs(r_ok - 1) < 0.15) and np.all(np.abs(r_pr * math.sqrt(N) - 1) < 0.15)),
                    f"known-truth linear least squares (N = {N}, 3 parameters, {mc['n_rep']} seeded noise draws): "
                    f"empirical std / SEM = {r_ok.min():.2f}-{r_ok.max():.2f} with lambda (J^T J)^-1 and "
                    f"{r_pr.min():.4f}-{r_pr.max():.4f} (about 1/sqrt(N) = {1 / math.sqrt(N):.4f}) with the printed "
                    "form, which is N times too large", {"std_over_sem": r_ok, "std_over_sem_printed": r_pr, "N": N})


def _least_squares_mc(N: int = 2000, n_rep: int = 400, sigma: float = 0.1, seed: int = 424) -> dict:
    """Known-truth linear least squares: empirical spread against the Jacobian covariances of eq 4-24 / D-4."""

    rng = np.random.default_rng(seed)
    J = rng.standard_normal((N, 3))
    theta = np.array([1.0, -2.0, 0.5])
    E = sigma * rng.standard_normal((n_rep, N))
    est = np.linalg.lstsq(J, (J @ theta)[:, None] + E.T, rcond=None)[0].T  # (n_rep, 3)
    std_mc = est.std(axis=0, ddof=1)
    e0 = E[0] - J @ (est[0] - theta)  # residual of the first draw
    P = uncertainty.covariance_jacobian(e0, J)
    P_printed = uncertainty.covariance_printed(e0, J)
    return {"std_over_sem": std_mc / np.sqrt(np.diag(P)), "std_over_sem_printed": std_mc / np.sqrt(np.diag(P_printed)),
            "ratio_printed": float(P_printed[0, 0] / P[0, 0]), "N": N, "n_rep": n_rep, "J": J}
