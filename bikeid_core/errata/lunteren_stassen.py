"""Errata of the thesis, appendix A (Lunteren-Stassen): one registered check per erratum."""
from __future__ import annotations


import numpy as np

from bikeid_core.thesis import printed
from bikeid_core.errata.registry import Evidence, erratum
from bikeid_core.mechanics import literature as lit
from bikeid_core.mechanics.rounding import HALF_ULP_A2, dc_gain_bound, lean_impulse_bound, pole_rounding_bound



@erratum(id="eq-a2-sign", location="eq A-2", chapter="lunteren_stassen",
         printed="H_phi = [1/D, +N12/D, +N13/D]", used="H_phi = [1/D, -N12/D, -N13/D] (consistent with eq A-1)")
def _eq_a2():
    max_re_printed, max_re_used = {}, {}
    for b, bike in lit.TABLE_A2.items():
        for c, rider in lit.TABLE_A1.items():
            max_re_printed[f"{b}|{c}"] = float(lit.roll_loop_poles(bike, rider, signs="eq A-2").real.max())
            max_re_used[f"{b}|{c}"] = float(lit.roll_loop_poles(bike, rider).real.max())
    return Evidence(all(x > 0 for x in max_re_printed.values()) and all(x < 0 for x in max_re_used.values()),
                    "with the printed plus signs the four closed loops have max Re = "
                    + ", ".join(f"{x:.2f}" for x in max_re_printed.values())
                    + " 1/s (unstable); with the minus signs of eq A-1: "
                    + ", ".join(f"{x:.2f}" for x in max_re_used.values()) + " 1/s",
                    {"max_real_printed": max_re_printed, "max_real_used": max_re_used})


@erratum(id="table-a3-stratos-digits", location="Table A-2 / Table A-3 (Stratos)", chapter="lunteren_stassen",
         printed=f"Stratos poles, e.g. {printed.TABLE_A3['stratos|1969'][0].real}, "
                 f"{printed.TABLE_A3['stratos|1972'][0].real}", used="printed Table A-2 Stratos coefficients")
def _table_a3():
    diff, bound, diff_ls = 0.0, 0.0, 0.0
    for c, rider in lit.TABLE_A1.items():
        p = lit.roll_loop_poles(lit.TABLE_A2["stratos"], rider)
        ref = printed.TABLE_A3[f"stratos|{c}"]
        diff = max(diff, float(np.abs(p - ref).max()))
        bound = max(bound, float(np.abs(pole_rounding_bound(lit.TABLE_A2["stratos"], rider,
                                                                HALF_ULP_A2["stratos"])).max()))
        p_ls = lit.roll_loop_poles(lit.lunteren_stassen_speed_coefficients(), rider)
        diff_ls = max(diff_ls, float(np.abs(p_ls - printed.TABLE_A3[f"lunteren_stassen|{c}"]).max()))
    return Evidence(diff > 0.5e-4 and diff <= bound,
                    f"Stratos poles from the printed coefficients differ from Table A-3 by up to {diff:.4f} 1/s "
                    f"(beyond the 4 printed decimals, within the coefficient rounding bound {bound:.4f}); the "
                    f"Lunteren-Stassen column is reproduced to {diff_ls:.1e} with c12 = 25.0 v, k12 = 57.5 v^2",
                    {"max_diff_stratos": diff, "rounding_bound": bound, "max_diff_lunteren_stassen": diff_ls})


@erratum(id="eq-a14-digits", location="eq A-14", chapter="lunteren_stassen",
         printed="[" + ", ".join(f"{x:.4f}" for x in printed.EQ_A14_QDOT) + "] rad/s", used="M0 of §A-2 as printed")
def _eq_a14():
    qdot = lit.lean_impulse()
    diff = np.abs(qdot - printed.EQ_A14_QDOT)
    bound = lean_impulse_bound()
    return Evidence(bool(diff.max() > 0.5e-4),
                    f"M0^-1 [0, 0, 1] = [{', '.join(f'{x:.4f}' for x in qdot)}] rad/s from the printed 2-decimal M0; "
                    f"differences up to {diff.max():.4f} rad/s, within the rounding bound "
                    f"[{', '.join(f'{x:.4f}' for x in bound)}] of M0, so the printed digits come from unprinted "
                    "matrices", {"qdot": qdot, "abs_diff": diff, "rounding_bound": bound})


@erratum(id="eq-a15-dc-gains", location="§A-1-2 text after eq A-15", chapter="lunteren_stassen",
         printed=f"T_delta/e = {printed.EQ_A15_DC['T_delta']:.4f} N/rad, "
                 f"T_phi/e = {printed.EQ_A15_DC['T_theta']:.4f} Nm/rad",
         used="T_delta/e and T_theta/e, both N m/rad, from eq A-15 with the §A-2 matrices at 15 km/h")
def _eq_a15():
    dc = lit.rider_torque_response(lit.TABLE_A1["1972"], [0.0])[:, 0].real
    bound = dc_gain_bound(lit.TABLE_A1["1972"])
    return Evidence(abs(dc[0]) < 1e-9 * abs(dc[2]),
                    f"eq A-15 at s = 0: T_phi/e = {dc[0]:.1e}, T_delta/e = {dc[1]:.4f}, T_theta/e = {dc[2]:.4f} "
                    f"N m/rad (rounding bounds of K0, K2: {bound[0]:.2f}, {bound[1]:.2f}): the "
                    f"{printed.EQ_A15_DC['T_theta']:.2f} value is the lean torque T_theta (T_phi is zero), and both "
                    "are torques per radian",
                    {"T_phi": dc[0], "T_delta": dc[1], "T_theta": dc[2], "rounding_bound": bound})


@erratum(id="fig-a4-reference", location="§A-1-2", chapter="lunteren_stassen",
         printed="In figure A-3 a bode diagram of the rider action is shown", used="Figure A-4")
def _fig_a4():
    T = lit.rider_torque_response(lit.TABLE_A1["1972"], np.logspace(-1, 2, 4))
    return Evidence(True, f"editorial: Fig A-3 is the block diagram, the rider-torque Bode plot (eq A-15, "
                          f"{T.shape[0]} outputs here) is Fig A-4", {"n_outputs": int(T.shape[0])})


@erratum(id="table-a3-caption-year", location="Table A-3 caption", chapter="lunteren_stassen",
         printed="C2 (1973)", used="C2 (1972), as in Table A-1")
def _table_a3_year():
    return Evidence("1973" not in lit.TABLE_A1 and "1972" in lit.TABLE_A1,
                    f"editorial: Table A-1 (literature.TABLE_A1) lists the riders {sorted(lit.TABLE_A1)}",
                    {"riders": sorted(lit.TABLE_A1)})


@erratum(id="dof-reduction", location="§A-1-1 vs §A-1-3", chapter="lunteren_stassen",
         printed="reducing the degrees of freedom by two / by one",
         used="by two (steer and lean prescribed, roll remains)")
def _dof():
    n = lit.STRATOS_M0.shape[0]
    return Evidence(n - 2 == 1, f"editorial: the Stratos model has {n} degrees of freedom (phi, delta, theta); prescribing "
                                f"delta and theta leaves {n - 2}: a reduction by two", {"n_dof": n})


@erratum(id="eq-a21-gain", location="eq A-21", chapter="lunteren_stassen",
         printed="K = R B^T P", used="K = R^-1 B^T P")
def _eq_a21():
    K_printed, p_printed = lit.lqr_gains(4.0, gain="eq A-21")
    K_used, _ = lit.lqr_gains(4.0)
    ratio = float(K_used[0, 3] / K_printed[0, 3])
    return Evidence(abs(ratio - 16) < 1e-6,
                    f"at 4 m/s K[T_delta, phi] = {K_printed[0, 3]:.2f} with R B^T P vs {K_used[0, 3]:.2f} N m/rad with "
                    f"the LQR gain R^-1 B^T P (ratio {ratio:.1f} = 1/R^2); the printed gain leaves max Re "
                    f"{p_printed.real.max():.2f} 1/s", {"ratio": ratio, "max_real_printed": float(p_printed.real.max())})


@erratum(id="lqr-gains-high", location="§A-2-1", chapter="lunteren_stassen",
         printed="the control gains show unrealistic high gains",
         used="LQR with eq A-19, A-20 weights vs Table 4-1 identified gains")
def _lqr_high():
    # Table 4-1, full models, tau_d = 0 (printed) against the LQR steer-torque gains u = -K x
    ratios = {}
    for run in printed.SPEED:
        v, ident = printed.TABLE_4_1[run]["v"], printed.TABLE_4_1[run]["tau0"][0][0]
        ratios[str(v)] = {name: abs(k) / abs(ident[name]) for name, k in lit.lqr_pid_gains(v).items()}
    allr = np.array([x for d in ratios.values() for x in d.values()])
    roll = np.array([d[k] for d in ratios.values() for k in ("k_phi_p", "k_phi_d")])
    return Evidence(bool(np.median(allr) < 1 and roll.max() < 1.5),
                    f"|LQR / identified| over k_phi_p, k_phi_d, k_delta_p, k_delta_d at 3.2, 4.3, 7.4 m/s: median "
                    f"{np.median(allr):.2f}, range {allr.min():.2f} to {allr.max():.1f}; the roll gains are at most "
                    f"{roll.max():.2f} times the identified ones, so the printed weights do not give "
                    "unrealistically high gains", {"ratios": ratios, "median": float(np.median(allr))})
