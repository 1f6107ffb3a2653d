"""Errata of the thesis, chapter 2 (system description): one registered check per erratum."""
from __future__ import annotations

import math

import numpy as np

from bikeid_core.thesis import printed
from bikeid_core.errata.registry import Evidence, erratum
import bikeid_core.errata._inputs as _inputs
from bikeid_core.models import loop, pole_analysis, rider, whipple
from bikeid_core.models.rider import RiderGains, RiderModel
from bikeid_core.models.neuromuscular import fit_zeta


def _selected_gains() -> dict:
    """Run id -> (speed in m/s, the selected reduced Table 4-1 gains (tau_d = 0) as printed, removed ones left out)."""
    return {run: (printed.SPEED[run], printed.free_gains(printed.selected_row(run)[0])) for run in printed.TABLE_4_1}



@erratum(id="eq-2-17-missing-s", location="eq 2-17", chapter="system_description",
         printed="G_nm = omega_c^2 / (s^2 + 2 zeta omega_c + omega_c^2)",
         used="G_nm = omega_c^2 / (s^2 + 2 zeta omega_c s + omega_c^2)")
def _eq_2_17_missing_s():
    wc, z = rider.OMEGA_C, rider.ZETA
    G = rider.neuromuscular_lag(wc, z)
    poles = np.asarray(G.poles())
    zeta_poles = float(-poles.real[0] / abs(poles[0]))
    # printed form: s^2 + (2 zeta omega_c + omega_c^2), no s^1 term
    printed_poles = np.roots([1.0, 0.0, 2 * z * wc + wc**2])
    dc_printed = wc**2 / (2 * z * wc + wc**2)
    dc_ours = float(abs(G(0)))
    return Evidence(
        bool(np.allclose(printed_poles.real, 0.0) and abs(dc_ours - 1) < 1e-12 and abs(zeta_poles - z) < 1e-9),
        f"with the s, G_nm(0) = {dc_ours:.3f} and the poles have damping ratio {zeta_poles:.4f} = zeta; as "
        f"printed the poles are undamped (+-{abs(printed_poles[0].imag):.2f}i rad/s, zeta plays no role as a "
        f"damping) and G_nm(0) = {dc_printed:.3f}; 2 zeta omega_c (rad/s) cannot be added to omega_c^2 ((rad/s)^2)",
        {"dc_gain_with_s": dc_ours, "dc_gain_printed": dc_printed, "pole_damping_with_s": zeta_poles,
         "printed_poles": printed_poles})


def _table_4_2_errors(zeta: float) -> dict:
    """Max relative eigenvalue error against Table 4-2 per speed for damping ratio ``zeta``."""
    cases = [(v, RiderGains(**row), printed.TABLE_4_2[run])  # thesis Table 4-2, conjugates included
             for run, (v, row) in _selected_gains().items()]
    scan = pole_analysis.scan_zeta(whipple.thesis_model(), cases, [zeta], printed.H_FW_EQ_3_1)
    return {v: {"max_rel_error": float(e[0]), "n_poles": int(n[0]), "max_real": float(r[0])}
            for (v, _, _), e, n, r in zip(cases, scan["max_rel_error"], scan["n_poles"], scan["max_real"])}


@erratum(id="eq-2-17-zeta", location="text below eq 2-17", chapter="system_description",
         printed="zeta = sqrt(2)", used="zeta = 1/sqrt(2) (rider.ZETA)")
def _eq_2_17_zeta():
    res = {name: _table_4_2_errors(z) for name, z in
           (("sqrt(2)", printed.NEUROMUSCULAR_EQ_2_17["zeta"]), ("1/sqrt(2)", 1 / math.sqrt(2)), ("1", 1.0))}
    worst = {k: max(r["max_rel_error"] for r in v.values()) for k, v in res.items()}
    unstable_printed = [v for v, r in res["sqrt(2)"].items() if r["max_real"] >= 0]
    zeta_fit = fit_zeta(whipple.thesis_model(), [(v, RiderGains(**row), printed.TABLE_4_2[run])
                                                 for run, (v, row) in _selected_gains().items()],
                        printed.H_FW_EQ_3_1)
    return Evidence(
        worst["1/sqrt(2)"] < 0.05 and worst["sqrt(2)"] > 0.2 and abs(rider.ZETA - 1 / math.sqrt(2)) < 1e-15
        and abs(zeta_fit - 1 / math.sqrt(2)) < 0.05,
        "largest relative error of the 21 eigenvalues of Table 4-2 (printed matrices of §3-1-2, Table 4-1 gains): "
        + ", ".join(f"zeta = {k}: {100 * w:.1f} %" for k, w in worst.items())
        + f"; the least-squares zeta is {zeta_fit:.3f}; with sqrt(2) the loop is unstable at {unstable_printed} m/s",
        {"max_rel_error": worst, "per_speed": {k: {str(v): r["max_rel_error"] for v, r in d.items()}
                                               for k, d in res.items()},
         "unstable_with_printed_zeta": unstable_printed, "zeta_used": rider.ZETA, "zeta_fit": zeta_fit})


@erratum(id="eq-2-17-critically-damped", location="text below eq 2-17", chapter="system_description",
         printed="a critically damped second order filter with a cutoff frequency equal to omega_0",
         used="second order filter with zeta = 1/sqrt(2) and natural frequency omega_c")
def _eq_2_17_critically_damped():
    p_printed = np.asarray(rider.neuromuscular_lag(rider.OMEGA_C, printed.NEUROMUSCULAR_EQ_2_17["zeta"]).poles())
    p_used = np.asarray(rider.neuromuscular_lag(rider.OMEGA_C, rider.ZETA).poles())
    p_crit = np.asarray(rider.neuromuscular_lag(rider.OMEGA_C, 1.0).poles())
    overdamped = bool(np.all(p_printed.imag == 0) and abs(p_printed[0] - p_printed[1]) > 1e-6)
    return Evidence(
        overdamped and bool(np.any(p_used.imag != 0)),
        f"zeta = sqrt(2) gives two distinct real poles {np.sort(p_printed.real).round(2).tolist()} rad/s "
        f"(overdamped); critical damping (zeta = 1) is a double pole at {p_crit.real[0]:.2f} rad/s, and the "
        f"zeta = 1/sqrt(2) that reproduces Table 4-2 gives {p_used[0].real:.2f} +- {abs(p_used[0].imag):.2f}i "
        "(underdamped); omega_0 is not defined (omega_c is meant)",
        {"poles_zeta_printed": p_printed, "poles_zeta_used": p_used, "poles_critical": p_crit})


@erratum(id="fig-2-2-unit", location="Fig 2-2 caption", chapter="system_description",
         printed="0 < v < 10 m/s^2", used="0 < v < 10 m/s")
def _fig_2_2_unit():
    bench = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())
    v_w, v_c = bench.weave_speed(), bench.capsize_speed()
    return Evidence(True, f"editorial: v is a speed (m/s); the plotted benchmark eigenvalues change stability at "
                          f"the weave speed {v_w:.4f} m/s and the capsize speed {v_c:.4f} m/s",
                    {"weave_speed": v_w, "capsize_speed": v_c})


@erratum(id="eq-2-12-selector", location="eq 2-12", chapter="system_description",
         printed="H_zf = -[0, 0, 1, 0] H_yf", used="H_zf = -[1, 0] H_yf (z = -phi)")
def _eq_2_12_selector():
    bike = whipple.thesis_model()
    v = printed.SPEED[105]
    shape = tuple(bike.frequency_response(v, [1.0])[0].shape)
    P = loop.generalized_plant(bike, v, printed.H_FW_EQ_3_1)
    return Evidence(shape[0] != 4,
                    f"H_yf has shape {shape} (outputs phi, delta: C = [0 I] of eq 2-9), so a 1x4 selector cannot "
                    f"multiply it; the generalized plant has outputs {list(P.output_labels)}",
                    {"H_yf_shape": list(shape), "plant_outputs": list(P.output_labels)})


@erratum(id="davis-matrices-digits", location="§3-1-2 (M0, C1, K0, K2)", chapter="system_description",
         printed=f"M0[1,1] = {printed.MATRICES_3_1_2['M'][0, 0]}, K0[1,1] = {printed.MATRICES_3_1_2['K0'][0, 0]}, "
                 f"C1[2,2] = {printed.MATRICES_3_1_2['C1'][1, 1]}, ...",
         used="matrices computed from the benchmark parameters stored in run 105", needs_data=True)
def _davis_matrices_digits():
    run = _inputs._run(105)
    davis = whipple.WhippleModel.from_parameters(run.parameters)
    rel, beyond = {}, 0
    for name, ref in printed.MATRICES_3_1_2.items():
        ours = getattr(davis, name)
        nz = ref != 0
        rel[name] = float(np.max(np.abs((ours[nz] - ref[nz]) / ref[nz])))
        # half a unit of the last printed digit (5 significant digits)
        half_ulp = 0.5 * 10.0 ** (np.floor(np.log10(np.abs(ref[nz]))) - 4)
        beyond += int(np.sum(np.abs(ours[nz] - ref[nz]) > half_ulp))
    return Evidence(beyond > 0,
                    f"{beyond} non-zero entries differ from the printed ones by more than their rounding, largest "
                    f"relative difference {max(rel.values()):.1e} (M[1,1] = {davis.M[0, 0]:.4f} vs "
                    f"{printed.MATRICES_3_1_2['M'][0, 0]}); the "
                    "digits cannot be reproduced from the parameters stored with run 105",
                    {"max_rel_diff": rel, "entries_beyond_rounding": beyond, "M11": davis.M[0, 0]})


@erratum(id="tiny-delay-instability", location="§4-2-2 (text before eq 4-42)", chapter="system_description",
         printed="Even for tiny time delays tau_d = 1e-6 the system destabilized",
         used="delay as Padé (eq 4-42, order 2 or 6) or exact sample delay in a state-space loop")
def _tiny_delay():
    bike = whipple.thesis_model()
    max_re = {}
    for v, row in _selected_gains().values():
        g = RiderGains(**row)
        max_re[str(v)] = {
            "none": float(loop.closed_loop_poles(bike, v, RiderModel(g), printed.H_FW_EQ_3_1).real.max()),
            "pade2": float(loop.closed_loop_poles(bike, v, RiderModel(g, tau_d=1e-6, delay="pade", pade_order=2),
                                                  printed.H_FW_EQ_3_1).real.max())}
    stable = all(d["pade2"] < 0 for d in max_re.values())
    return Evidence(stable, "with tau_d = 1e-6 s (Padé 2) the largest real parts of the Table 4-2 loops are "
                    + ", ".join(f"{d['pade2']:.3f} 1/s at {v} m/s" for v, d in max_re.items())
                    + " (all stable, equal to the undelayed loop); the reported instability came from the "
                      "transfer-function computation, not from the model", {"max_real": max_re})


@erratum(id="sec-4-3-1-state-count", location="§4-3-1 (Table 4-2)", chapter="system_description",
         printed="the state has increased from 4 to 7 dimensions (1 integrator, 2 neuromuscular)",
         used="as printed")
def _state_count():
    bike = whipple.thesis_model()
    n = {str(v): int(loop.closed_loop_poles(bike, v, RiderModel(RiderGains(**row)), printed.H_FW_EQ_3_1).size)
         for v, row in _selected_gains().values()}
    return Evidence(any(k != 7 for k in n.values()),
                    f"dismissed: the closed loops of the three selected models have {sorted(set(n.values()))} "
                    "states (4 bicycle + 1 steer integrator + 2 lag), as the text says", {"n_states": n})


@erratum(id="sec-4-3-1-real-part", location="§4-3-1 (eigenvalue analysis)", chapter="system_description",
         printed="The positive part of the resulting eigenvalues are all negative, which indicates stability",
         used="the real parts of the eigenvalues are all negative")
def _real_part():
    res = _table_4_2_errors(1 / math.sqrt(2))
    mx = max(r["max_real"] for r in res.values())
    return Evidence(mx < 0, f"editorial: stability is about the real parts; the largest real part of the three "
                            f"Table 4-2 loops is {mx:.3f} 1/s (Table 4-2: "
                            f"{max(p.real.max() for p in printed.TABLE_4_2.values()):.2f} 1/s)", {"max_real": mx})
