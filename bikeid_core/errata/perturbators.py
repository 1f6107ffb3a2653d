"""Errata of the thesis, chapter 6 (perturbators) and section 7-6: one registered check per erratum.

Each check computes its evidence with :mod:`bikeid_core.mechanics.tmt` and
:mod:`bikeid_core.mechanics.perturbators`; the printed values it compares with come from
:mod:`bikeid_core.thesis.printed` (chapter 6 section). Registration order is the order of the
errata page.
"""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from bikeid_core.mechanics import perturbators as pt
from bikeid_core.mechanics import tmt
from bikeid_core.thesis import printed
from bikeid_core.errata._inputs import _multisine
from bikeid_core.errata.registry import Evidence, erratum

_T61 = printed.TABLE_6_1
_TEXT = printed.TEXT_6
_CREST = printed.CREST_7_6


def _response(name: str) -> pt.PerturbatorResponse:
    """Response of one of the thesis's examples to the book's multisine."""
    ms = _multisine()
    return pt.perturbator_response(tmt.design(name), printed.PERTURBATOR_EXAMPLES[name], ms.w, ms.fs)


@erratum(id="eq-6-3-parentheses", location="eq 6-3", chapter="perturbators",
         printed="f_x(w) = -w^2 m22 + i w c22 + k22 x(w)", used="f_x(w) = (-w^2 m22 + i w c22 + k22) x(w)")
def _eq_6_3():
    lat = _response("lateral")
    h = printed.PERTURBATOR_EXAMPLES["lateral"]["h"]
    w_max = float(np.abs(_multisine().w).max())
    k22 = tmt.design("lateral").K[1, 1]
    exact = abs(lat.max_force - w_max / h) < 1e-6 * w_max / h
    return Evidence(exact and k22 == 0,
                    f"with the parentheses the lateral accelerator's force is w/h: max |f_u| = {lat.max_force:.3f} N "
                    f"= {w_max:g}/{h} N (Table 6-1: {_T61['lateral']['max_force']} N); read literally only "
                    f"k22 = {k22} multiplies x, which would leave the lateral accelerator without a force "
                    "proportional to x",
                    {"max_force_lateral": lat.max_force, "k22_lateral": str(k22)})


@erratum(id="eq-6-10-tmt-notation", location="eq 6-10 and the line before eq 6-9", chapter="perturbators",
         printed="T_{i,s} = dT_i/dq_s; g_j = T_{j,p} q_p qdot_q",
         used="T_{i,s} = dx_i/dq_s; g_j = d(T_{j,p} qdot_p)/dq_q qdot_q")
def _eq_6_10():
    same = {name: all(tmt.derived_equals_printed(name).values()) for name in printed.PERTURBATOR_EXAMPLES}
    return Evidence(all(same.values()),
                    f"TMT with T_is = dx_i/dq_s reproduces the printed M, C, K of the three designs symbolically: "
                    f"{same}; the printed dT_i/dq_s is not defined (T_i is not a function)", {"reproduced": same})


@erratum(id="eq-6-21-6-22-theta-for-phi", location="eqs 6-21, 6-22, 6-34, 6-35, 6-44", chapter="perturbators",
         printed="6-21: m11 phi_dd + c11 phi_d + k11 theta; 6-22: T = -m(h^2 - sqrt2 h r + r^2) theta_dd "
                 "+ m g (h - sqrt2 r/2); 6-34/6-35: theta; 6-44: m12 theta_dd + c12 theta_d + k12 theta",
         used="phi in 6-21/6-22/6-34/6-35 (6-22 stiffness term times phi), u in 6-44")
def _eq_6_21():
    passive = pt.passive_roll_torque(tmt.swing_perturbator())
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
    so = pt.swing_optimum()
    return Evidence(so.com_height_over_h != sp.Rational(1, 2),
                    f"m12 is most negative at r = {so.r_opt}; the mass centre is then at h - r/sqrt2 = "
                    f"{so.com_height} ({so.com_height_over_h} of h), not h/2",
                    {"r_opt": str(so.r_opt), "height_over_h": float(so.com_height_over_h)})


@erratum(id="sec-6-1-2-inertia-missing-m", location="section 6-1-2, passive contribution", chapter="perturbators",
         printed="the inertia reduces to 1/2 r^2", used="m r^2 / 2")
def _inertia_missing_m():
    m11 = pt.swing_optimum().m11_at_contact
    return Evidence(any(str(s) == "m" for s in m11.free_symbols),
                    f"derived m11 at h = r/sqrt2: {m11} (kg m^2; the printed r^2/2 lacks the mass)",
                    {"m11": str(m11)})


@erratum(id="sec-6-1-2-swing-k11", location="section 6-1-2, swing example", chapter="perturbators",
         printed=f"k11 = {printed.PASSIVE_6['swing']['k11']} Nm/rad",
         used="k11 = -m g (h - r/sqrt2) = -2 m g h / 3 = -91.56 Nm/rad")
def _swing_k11():
    c = pt.example_coefficients()["swing"]
    ref = printed.PASSIVE_6["swing"]
    dk = c["k11"] - ref["k11"]
    return Evidence(abs(dk) > 0.005 and abs(c["m11"] - ref["m11"]) < 0.005,
                    f"computed k11 = {c['k11']:.4f} N m/rad vs printed {ref['k11']} ({100 * dk / abs(ref['k11']):+.2f} "
                    f"%, beyond the printed rounding), while m11 = {c['m11']:.4f} kg m^2 matches the printed "
                    f"{ref['m11']}",
                    {"k11": c["k11"], "m11": c["m11"], "k11_printed": ref["k11"]})


@erratum(id="fig-6-3-zero-gain-band", location="section 6-1-2 and Fig 6-3 caption", chapter="perturbators",
         printed="there is no feasible solution where the zero gain frequency is outside the input bandwidth of "
                 "0.2 to 4 Hz; the region 2r <= sqrt2 h is infeasible by the stability constraint",
         used="f0 never below 0.2 Hz (min 0.548 Hz), but above 4 Hz in a strip 0 < 2r - sqrt2 h < 22 mm; "
              "2r <= sqrt2 h is the region without a zero gain, not an unstable one")
def _zero_gain_band():
    zm = pt.zero_gain_map(size=2.0, n=401)
    return Evidence(zm.min_hz > zm.band[0] and zm.area_fraction_above_band > 0,
                    f"min f0 = {zm.min_hz:.4f} Hz (> {zm.band[0]} Hz), but f0 > {zm.band[1]:g} Hz on "
                    f"{100 * zm.area_fraction_above_band:.1f} % of the feasible grid (strip 2r - sqrt2 h < "
                    f"{1000 * zm.delta_above_band:.1f} mm)",
                    {"min_hz": zm.min_hz, "strip_mm": 1000 * zm.delta_above_band,
                     "area_fraction_above_band": zm.area_fraction_above_band})


@erratum(id="sec-6-2-2-slider-force", location="section 6-2-2 text vs Table 6-1", chapter="perturbators",
         printed=f"maximum absolute force {_TEXT['slider_max_force_6_2_2']} N (text); "
                 f"{_T61['slider']['max_force']} N (Table 6-1)",
         used="Table 6-1 value as reference")
def _slider_force():
    s = _response("slider")
    lo, hi = s.bounds()["max_force"]
    table, text = _T61["slider"]["max_force"], _TEXT["slider_max_force_6_2_2"]
    return Evidence(abs(text - table) > 0.005,
                    f"the text ({text} N) and Table 6-1 ({table} N) differ by {table - text:.2f} N; ours "
                    f"{s.max_force:.2f} N, phase-independent bracket [{lo:.1f}, {hi:.1f}] N",
                    {"ours": s.max_force, "bracket": [lo, hi]})


@erratum(id="sec-6-3-2-lateral-displacement", location="section 6-3-2 text vs Table 6-1", chapter="perturbators",
         printed=f"+-{_TEXT['lateral_max_x_6_3_2']} m (text, section 6-3-3 and 6-5-2); "
                 f"{_T61['lateral']['max_x']} m (Table 6-1)",
         used="Table 6-1 value as reference")
def _lateral_displacement():
    s = _response("lateral")
    table, text = _T61["lateral"]["max_x"], _TEXT["lateral_max_x_6_3_2"]
    return Evidence(abs(table - text) > 0.005,
                    f"text {text} m vs Table 6-1 {table} m; ours {s.max_x:.3f} m (phase dependent)",
                    {"ours": s.max_x, "table": table})


@erratum(id="sec-6-5-2-swing-angle", location="section 6-5-2", chapter="perturbators",
         printed=f"the swing example shows swinging angles of over {_TEXT['swing_angle_6_5_2_deg']:.0f} degrees",
         used=f"{_T61['swing']['max_x']} rad = {math.degrees(_T61['swing']['max_x']):.0f} degrees "
              "(section 6-1-2, Table 6-1)")
def _swing_angle():
    s = _response("swing")
    rad = _T61["swing"]["max_x"]
    deg = math.degrees(rad)
    return Evidence(deg < _TEXT["swing_angle_6_5_2_deg"],
                    f"Table 6-1: {rad} rad = {deg:.1f} deg (< {_TEXT['swing_angle_6_5_2_deg']:.0f}); ours "
                    f"{s.max_x:.3f} rad = {math.degrees(s.max_x):.1f} deg",
                    {"table_deg": deg, "ours_deg": math.degrees(s.max_x)})


@erratum(id="sec-6-5-2-slider-deviation", location="section 6-5-2", chapter="perturbators",
         printed=f"the deviation is only {_TEXT['slider_deviation_6_5_2']} m",
         used=f"{_T61['slider']['max_x']} m (Table 6-1); {_TEXT['slider_deviation_6_5_2']} m is close to twice "
              "that, probably the peak-to-peak range")
def _slider_deviation():
    s = _response("slider")
    table, text = _T61["slider"]["max_x"], _TEXT["slider_deviation_6_5_2"]
    return Evidence(abs(table - text) > 0.05,
                    f"Table 6-1: max |u| = {table} m (2 x = {2 * table:.2f} m); ours max |u| = {s.max_x:.3f} m, "
                    f"peak-to-peak {np.ptp(s.x):.3f} m", {"ours_max": s.max_x, "ours_ptp": float(np.ptp(s.x))})


@erratum(id="sec-7-6-crest-displacement", location="section 7-6, Cresting of the sliding displacement",
         chapter="perturbators",
         printed=f"the example in section 6-3-2 shows a required displacement of +-{_CREST['printed_before']:.2f} m; "
                 f"by cresting we can reduce this displacement to +-{_CREST['printed_after']:.2f} m",
         used=f"section 6-2-2; from +-{_CREST['printed_after']:.2f} m to +-{_CREST['printed_before']:.2f} m "
              f"(a reduction of about {100 * _CREST['reduction']:.0f} %)")
def _crest_displacement():
    cr = pt.crest_on_displacement(_multisine(), tmt.sliding_mass_perturbator(),
                                  printed.PERTURBATOR_EXAMPLES["slider"], n_starts=4, seed=7)
    return Evidence(cr.max_x_x_crested < cr.max_x_w_crested,
                    f"cresting on u lowers the peak: {cr.max_x_w_crested:.3f} m -> {cr.max_x_x_crested:.3f} m "
                    f"({100 * cr.reduction:.1f} %), so the printed {_CREST['printed_before']:.2f} -> "
                    f"{_CREST['printed_after']:.2f} m is reversed",
                    {"before": cr.max_x_w_crested, "after": cr.max_x_x_crested, "reduction": cr.reduction})
