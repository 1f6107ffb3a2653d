"""Errata of the thesis, chapter 6 (perturbators): one registered check per erratum."""
from __future__ import annotations

import math

import numpy as np

from bikeid_core.thesis.errata.registry import Evidence, erratum
import bikeid_core.thesis.errata._inputs as _inputs





def _responses(names=("swing", "slider", "lateral")):
    from bikeid_core.mechanics import tmt as mechanics
    from bikeid_core.mechanics import perturbators as pt

    ms = _inputs._multisine()
    return {n: pt.perturbator_response(mechanics.design(n), pt.EXAMPLES[n], ms.w, ms.fs) for n in names}


@erratum(id="eq-6-3-parentheses", location="eq 6-3", chapter="perturbators",
         printed="f_x(w) = -w^2 m22 + i w c22 + k22 x(w)", used="f_x(w) = (-w^2 m22 + i w c22 + k22) x(w)")
def _eq_6_3():
    from bikeid_core.mechanics import tmt as mechanics
    from bikeid_core.mechanics import perturbators as pt

    lat = _responses(("lateral",))["lateral"]
    h = pt.EXAMPLES["lateral"]["h"]
    eom = mechanics.design("lateral")
    k22 = eom.K[1, 1]
    exact = abs(lat.max_force - 40.0 / h) < 1e-6 * 40.0 / h
    return Evidence(exact and k22 == 0,
                    f"with the parentheses the lateral accelerator's force is w/h: max |f_u| = {lat.max_force:.3f} N "
                    f"= 40/{h} N (Table 6-1: 33.33 N); read literally only k22 = {k22} multiplies x, which would "
                    "leave the lateral accelerator without a force proportional to x",
                    {"max_force_lateral": lat.max_force, "k22_lateral": str(k22)})


@erratum(id="eq-6-10-tmt-notation", location="eq 6-10 and the line before eq 6-9", chapter="perturbators",
         printed="T_{i,s} = dT_i/dq_s; g_j = T_{j,p} q_p qdot_q",
         used="T_{i,s} = dx_i/dq_s; g_j = d(T_{j,p} qdot_p)/dq_q qdot_q")
def _eq_6_10():
    import sympy as sp

    from bikeid_core.mechanics import tmt as mechanics

    same = {}
    for name in ("swing", "slider", "lateral"):
        eom = mechanics.design(name)
        same[name] = all(sp.simplify(sp.Matrix(o) - sp.Matrix(p)) == sp.zeros(2, 2)
                         for o, p in zip((eom.M, eom.C, eom.K), mechanics.THESIS_MATRICES[name]))
    return Evidence(all(same.values()),
                    f"TMT with T_is = dx_i/dq_s reproduces the printed M, C, K of the three designs symbolically: "
                    f"{same}; the printed dT_i/dq_s is not defined (T_i is not a function)", {"reproduced": same})


@erratum(id="eq-6-21-6-22-theta-for-phi", location="eqs 6-21, 6-22, 6-34, 6-35, 6-44", chapter="perturbators",
         printed="6-21: m11 phi_dd + c11 phi_d + k11 theta; 6-22: T = -m(h^2 - sqrt2 h r + r^2) theta_dd "
                 "+ m g (h - sqrt2 r/2); 6-34/6-35: theta; 6-44: m12 theta_dd + c12 theta_d + k12 theta",
         used="phi in 6-21/6-22/6-34/6-35 (6-22 stiffness term times phi), u in 6-44")
def _eq_6_21():
    import sympy as sp

    from bikeid_core.mechanics import tmt as mechanics
    from bikeid_core.mechanics import perturbators as pt

    passive = pt.passive_roll_torque(mechanics.swing_perturbator())
    names = sorted(str(s) for s in passive.free_symbols)
    has_theta = any("theta" in n for n in names)
    return Evidence(not has_theta and any(n.startswith("phi") for n in names),
                    f"the derived passive swing torque {sp.sstr(passive)} contains only the roll angle and its "
                    "acceleration (no theta), and its stiffness term is proportional to phi",
                    {"passive_torque": sp.sstr(passive), "symbols": names})


@erratum(id="sec-6-1-2-com-height", location="section 6-1-2, after eq 6-18", chapter="perturbators",
         printed="the height of the combined center of mass is equal to half the swinging hinge height h",
         used="the mass centre is h/4 below the hinge, at 3h/4 above the contact point")
def _com_height():
    import sympy as sp

    from bikeid_core.mechanics import tmt as mechanics

    r_opt = sp.solve(sp.diff(mechanics.swing_perturbator().M[0, 1], mechanics.r), mechanics.r)[0]
    height = sp.simplify(mechanics.h - r_opt / sp.sqrt(2))
    ratio = sp.simplify(height / mechanics.h)
    return Evidence(ratio != sp.Rational(1, 2),
                    f"m12 is most negative at r = {r_opt}; the mass centre is then at h - r/sqrt2 = {height} "
                    f"({ratio} of h), not h/2", {"r_opt": str(r_opt), "height_over_h": float(ratio)})


@erratum(id="sec-6-1-2-inertia-missing-m", location="section 6-1-2, passive contribution", chapter="perturbators",
         printed="the inertia reduces to 1/2 r^2", used="m r^2 / 2")
def _inertia_missing_m():
    import sympy as sp

    from bikeid_core.mechanics import tmt as mechanics

    m11 = sp.simplify(mechanics.swing_perturbator().M[0, 0].subs(mechanics.h, mechanics.r / sp.sqrt(2)))
    return Evidence(any(str(s) == "m" for s in m11.free_symbols),
                    f"derived m11 at h = r/sqrt2: {m11} (kg m^2; the printed r^2/2 lacks the mass)",
                    {"m11": str(m11)})


@erratum(id="sec-6-1-2-swing-k11", location="section 6-1-2, swing example", chapter="perturbators",
         printed="k11 = -91.45 Nm/rad", used="k11 = -m g (h - r/sqrt2) = -2 m g h / 3 = -91.56 Nm/rad")
def _swing_k11():
    from bikeid_core.mechanics import tmt as mechanics
    from bikeid_core.mechanics import perturbators as pt

    c = pt.coefficients(mechanics.swing_perturbator(), pt.EXAMPLES["swing"])
    ref = pt.THESIS_PASSIVE["swing"]
    dk = c["k11"] - ref["k11"]
    return Evidence(abs(dk) > 0.005 and abs(c["m11"] - ref["m11"]) < 0.005,
                    f"computed k11 = {c['k11']:.4f} N m/rad vs printed {ref['k11']} ({100 * dk / abs(ref['k11']):+.2f} "
                    f"%, beyond the printed rounding), while m11 = {c['m11']:.4f} kg m^2 matches the printed 5.44",
                    {"k11": c["k11"], "m11": c["m11"], "k11_printed": ref["k11"]})


@erratum(id="fig-6-3-zero-gain-band", location="section 6-1-2 and Fig 6-3 caption", chapter="perturbators",
         printed="there is no feasible solution where the zero gain frequency is outside the input bandwidth of "
                 "0.2 to 4 Hz; the region 2r <= sqrt2 h is infeasible by the stability constraint",
         used="f0 never below 0.2 Hz (min 0.548 Hz), but above 4 Hz in a strip 0 < 2r - sqrt2 h < 22 mm; "
              "2r <= sqrt2 h is the region without a zero gain, not an unstable one")
def _zero_gain_band():
    from bikeid_core.mechanics import perturbators as pt

    zm = pt.zero_gain_map(size=2.0, n=401)
    return Evidence(zm.min_hz > 0.2 and zm.area_fraction_above_band > 0,
                    f"min f0 = {zm.min_hz:.4f} Hz (> 0.2 Hz), but f0 > 4 Hz on {100 * zm.area_fraction_above_band:.1f} "
                    f"% of the feasible grid (strip 2r - sqrt2 h < {1000 * zm.delta_above_band:.1f} mm)",
                    {"min_hz": zm.min_hz, "strip_mm": 1000 * zm.delta_above_band,
                     "area_fraction_above_band": zm.area_fraction_above_band})


@erratum(id="sec-6-2-2-slider-force", location="section 6-2-2 text vs Table 6-1", chapter="perturbators",
         printed="maximum absolute force 52.73 N (text); 52.78 N (Table 6-1)", used="Table 6-1 value as reference")
def _slider_force():
    from bikeid_core.mechanics import perturbators as pt

    s = _responses(("slider",))["slider"]
    lo, hi = s.bounds()["max_force"]
    printed = pt.THESIS_TABLE_6_1["slider"]["max_force"]
    return Evidence(abs(52.73 - printed) > 0.005,
                    f"the text (52.73 N) and Table 6-1 ({printed} N) differ by {printed - 52.73:.2f} N; ours "
                    f"{s.max_force:.2f} N, phase-independent bracket [{lo:.1f}, {hi:.1f}] N",
                    {"ours": s.max_force, "bracket": [lo, hi]})


@erratum(id="sec-6-3-2-lateral-displacement", location="section 6-3-2 text vs Table 6-1", chapter="perturbators",
         printed="+-0.05 m (text, section 6-3-3 and 6-5-2); 0.06 m (Table 6-1)", used="Table 6-1 value as reference")
def _lateral_displacement():
    from bikeid_core.mechanics import perturbators as pt

    s = _responses(("lateral",))["lateral"]
    printed = pt.THESIS_TABLE_6_1["lateral"]["max_x"]
    return Evidence(abs(printed - 0.05) > 0.005,
                    f"text 0.05 m vs Table 6-1 {printed} m; ours {s.max_x:.3f} m (phase dependent)",
                    {"ours": s.max_x, "table": printed})


@erratum(id="sec-6-5-2-swing-angle", location="section 6-5-2", chapter="perturbators",
         printed="the swing example shows swinging angles of over 30 degrees",
         used="0.35 rad = 20 degrees (section 6-1-2, Table 6-1)")
def _swing_angle():
    from bikeid_core.mechanics import perturbators as pt

    s = _responses(("swing",))["swing"]
    deg = math.degrees(pt.THESIS_TABLE_6_1["swing"]["max_x"])
    return Evidence(deg < 30,
                    f"Table 6-1: {pt.THESIS_TABLE_6_1['swing']['max_x']} rad = {deg:.1f} deg (< 30); ours "
                    f"{s.max_x:.3f} rad = {math.degrees(s.max_x):.1f} deg", {"table_deg": deg,
                                                                         "ours_deg": math.degrees(s.max_x)})


@erratum(id="sec-6-5-2-slider-deviation", location="section 6-5-2", chapter="perturbators",
         printed="the deviation is only 0.23 m",
         used="0.12 m (Table 6-1); 0.23 m is close to twice that, probably the peak-to-peak range")
def _slider_deviation():
    from bikeid_core.mechanics import perturbators as pt

    s = _responses(("slider",))["slider"]
    table = pt.THESIS_TABLE_6_1["slider"]["max_x"]
    return Evidence(abs(table - 0.23) > 0.05,
                    f"Table 6-1: max |u| = {table} m (2 x = {2 * table:.2f} m); ours max |u| = {s.max_x:.3f} m, "
                    f"peak-to-peak {np.ptp(s.x):.3f} m", {"ours_max": s.max_x, "ours_ptp": float(np.ptp(s.x))})


@erratum(id="sec-7-6-crest-displacement", location="section 7-6, Cresting of the sliding displacement",
         chapter="perturbators",
         printed="the example in section 6-3-2 shows a required displacement of +-0.10 m; by cresting we can reduce "
                 "this displacement to +-0.12 m",
         used="section 6-2-2; from +-0.12 m to +-0.10 m (a reduction of about 15 %)")
def _crest_displacement():
    from bikeid_core.mechanics import tmt as mechanics
    from bikeid_core.mechanics import perturbators as pt

    cr = pt.crest_on_displacement(_inputs._multisine(), mechanics.sliding_mass_perturbator(), pt.EXAMPLES["slider"],
                                  n_starts=4, seed=7)
    return Evidence(cr.max_x_x_crested < cr.max_x_w_crested,
                    f"cresting on u lowers the peak: {cr.max_x_w_crested:.3f} m -> {cr.max_x_x_crested:.3f} m "
                    f"({100 * cr.reduction:.1f} %), so the printed 0.10 -> 0.12 m is reversed",
                    {"before": cr.max_x_w_crested, "after": cr.max_x_x_crested, "reduction": cr.reduction})
