"""Report layer of the perturbator chapter (thesis chapter 6 and section 7-6).

Everything here exists to set the book's perturbator numbers beside the thesis's: the
printed matrices as sympy, the comparison tables (derived vs printed matrices, passive terms,
Table 6-1, Table 6-2, the zero-gain analysis, cresting on the displacement), the numbers the
chapter's prose quotes (:func:`prose_numbers`, glued into the text) and the chapter's results
dictionary. The science
is in :mod:`bikeid_core.mechanics.tmt` and :mod:`bikeid_core.mechanics.perturbators`; the
printed values in :mod:`bikeid_core.thesis.printed`.

Examples
--------
>>> t = matrices_vs_printed()
>>> bool(t["derived == printed"].all()), len(t)
(True, 9)
"""
from __future__ import annotations

import numpy as np
import pandas as pd
import sympy as sp

from bikeid_core.design import signals
from bikeid_core.mechanics import perturbators as pt
from bikeid_core.mechanics import tmt
from bikeid_core.thesis import printed

__all__ = [
    "DESIGNS",
    "matrices_vs_printed",
    "eom_latex",
    "active_passive_latex",
    "swing_optimum_latex",
    "zero_gain_latex",
    "multisine_table",
    "passive_table",
    "zero_gain_table",
    "table_6_1",
    "table_6_2",
    "crest_table",
    "chapter_results",
    "prose_numbers",
]

#: The designs with a perturbator coordinate, in the order of thesis chapter 6.
DESIGNS = ("swing", "slider", "lateral")

#: Units of the four Table 6-1 quantities (max |x|, max |x_dot|, max |f_x|, max |P_x|) per design.
UNITS_6_1 = {"swing": ("rad", "rad/s", "N m", "W"), "slider": ("m", "m/s", "N", "W"),
             "lateral": ("m", "m/s", "N", "W")}

#: Thesis equations of the active and passive contributions per design.
_ACTIVE_PASSIVE_EQS = {"swing": "6-17, 6-22", "slider": "6-33, 6-35", "lateral": "6-46"}


def matrices_vs_printed() -> pd.DataFrame:
    """Derived against printed ``M, C, K`` of the three designs, compared symbolically.

    Returns
    -------
    pandas.DataFrame
        Nine rows; columns ``design, matrix, thesis eq, derived == printed``.
    """
    rows = []
    for name in DESIGNS:
        same = tmt.derived_equals_printed(name)
        for label, eq in zip("MCK", printed.MATRICES_6_EQUATIONS[name]):
            rows.append({"design": name, "matrix": label, "thesis eq": eq, "derived == printed": same[label]})
    return pd.DataFrame(rows)


def eom_latex() -> str:
    """LaTeX of the derived ``M`` and ``K`` of the three designs and the rope's roll torque.

    Returns
    -------
    str
        An ``aligned`` block for ``IPython.display.Math``.

    Examples
    --------
    >>> eom_latex().startswith(r"\\begin{aligned}")
    True
    """
    lines = []
    for name in DESIGNS:
        eom = tmt.design(name)
        lines.append(rf"\text{{{name}}}:&\quad M = {sp.latex(eom.M)},\quad K = {sp.latex(eom.K)}")
    lines.append(rf"\text{{rope}}:&\quad T_\phi = {sp.latex(tmt.rope_perturbator().F[0])}")
    return r"\begin{aligned}" + r"\\[4pt]".join(lines) + r"\end{aligned}"


def active_passive_latex() -> str:
    """LaTeX of the active ``T_phi / x`` and passive ``T_phi|_{x=0}`` contributions of the three designs.

    Returns
    -------
    str
        An ``aligned`` block for ``IPython.display.Math``.
    """
    phi_d, phi_dd = sp.symbols("phi_d phi_dd", real=True)
    lines = []
    for name in DESIGNS:
        eom = tmt.design(name)
        passive = sp.collect(pt.passive_roll_torque(eom), [phi_dd, tmt.phi], sp.factor)
        x = sp.latex(eom.q[1])
        lines.append(rf"\text{{{name}}}:&\quad \frac{{T_\phi}}{{{x}}} = {sp.latex(sp.factor(pt.active_roll_torque(eom)))},"
                     rf"\qquad T_\phi\big|_{{{x}=0}} = {sp.latex(passive)}"
                     rf"\qquad\text{{(thesis eqs {_ACTIVE_PASSIVE_EQS[name]})}}")
    return r"\begin{aligned}" + r"\\[4pt]".join(lines) + r"\end{aligned}"


def swing_optimum_latex(so: pt.SwingOptimum) -> str:
    """LaTeX of :func:`bikeid_core.mechanics.perturbators.swing_optimum`'s result.

    Parameters
    ----------
    so : SwingOptimum

    Returns
    -------
    str
    """
    return (rf"r_\mathrm{{opt}} = {sp.latex(so.r_opt)},\quad h - r_\mathrm{{opt}}/\sqrt2 = {sp.latex(so.com_height)},"
            rf"\quad m_{{11}}\big|_{{h = r/\sqrt2}} = {sp.latex(so.m11_at_contact)}")


def zero_gain_latex() -> str:
    r"""LaTeX of the swing's zero-gain frequency (eq 6-20).

    Returns
    -------
    str

    Examples
    --------
    >>> zero_gain_latex().startswith(r"\omega_0 = ")
    True
    """
    return r"\omega_0 = " + sp.latex(pt.zero_gain_omega()) + r"\qquad\text{(eq 6-20)}"


def multisine_table(ms: signals.Multisine) -> pd.DataFrame:
    """The perturbation signal's key numbers (one column).

    Parameters
    ----------
    ms : Multisine
        The book's multisine (:func:`bikeid_core.design.signals.design_multisine`).

    Returns
    -------
    pandas.DataFrame
        Column ``value``, nine rows (fs, N, T, number of sines, band, peak, rms, crest factor).
    """
    return pd.DataFrame(
        {"value": [ms.fs, ms.N, ms.T, len(ms.lines), ms.frequencies_hz[0], ms.frequencies_hz[-1],
                   np.abs(ms.w).max(), ms.rms, ms.crest_factor]},
        index=["fs [Hz]", "N", "T [s]", "sines", "lowest [Hz]", "highest [Hz]", "max |w| [N m]",
               "rms w [N m]", "crest factor"])


def passive_table(coef: dict) -> pd.DataFrame:
    """Passive terms of the examples against sections 6-1-2 and 6-2-2.

    Parameters
    ----------
    coef : dict
        Output of :func:`bikeid_core.mechanics.perturbators.example_coefficients`.

    Returns
    -------
    pandas.DataFrame
        Index ``(design, term)``; columns ``ours, thesis, difference, rel. diff [%]``.
    """
    rows = []
    for name, ref in printed.PASSIVE_6.items():
        for key, unit in (("m11", "kg m^2"), ("k11", "N m/rad")):
            rows.append({"design": name, "term": f"{key} [{unit}]", "ours": coef[name][key], "thesis": ref[key],
                         "difference": coef[name][key] - ref[key],
                         "rel. diff [%]": 100 * (coef[name][key] - ref[key]) / abs(ref[key])})
    return pd.DataFrame(rows).set_index(["design", "term"])


def zero_gain_table(zm: pt.ZeroGainMap) -> pd.DataFrame:
    """The zero-gain analysis of the swing against section 6-1-2.

    Parameters
    ----------
    zm : ZeroGainMap

    Returns
    -------
    pandas.DataFrame
        Column ``value``, six rows.
    """
    ref = printed.ZERO_GAIN_MIN_HZ
    return pd.DataFrame({
        "value": [zm.min_hz, ref, zm.min_hz - ref, 1000 * zm.delta_above_band,
                  100 * zm.area_fraction_in_band, 100 * zm.area_fraction_above_band],
    }, index=["lowest f0, at r = h = 2 m [Hz] (ours)", "thesis [Hz]", "difference [Hz]",
              "width of the strip with f0 > 4 Hz, 2r - sqrt2 h [mm]",
              "feasible area with f0 in 0.2-4 Hz [%]", "feasible area with f0 > 4 Hz [%]"])


def table_6_1(resp: dict) -> pd.DataFrame:
    """Table 6-1: our peaks, the thesis's, and the phase-independent bracket of our spectrum.

    Parameters
    ----------
    resp : dict
        Output of :func:`bikeid_core.mechanics.perturbators.example_responses`.

    Returns
    -------
    pandas.DataFrame
        Index ``(design, quantity)``; columns ``ours, thesis, ours / thesis, lower: rms,
        upper: sum |a_k|`` (the phase-independent bracket; NaN for the power).
    """
    rows = []
    for name, res in resp.items():
        bounds = res.bounds()
        for (key, val), unit in zip(res.maxima().items(), UNITS_6_1[name]):
            ref = printed.TABLE_6_1[name][key]
            lo, hi = bounds.get(key, (np.nan, np.nan))
            rows.append({"design": name, "quantity": f"{key} [{unit}]", "ours": val, "thesis": ref,
                         "ours / thesis": val / ref, "lower: rms": lo, "upper: sum |a_k|": hi})
    return pd.DataFrame(rows).set_index(["design", "quantity"])


def table_6_2(scores: dict) -> pd.DataFrame:
    """Table 6-2: weights, ratings and total scores, ours and the thesis's.

    Parameters
    ----------
    scores : dict
        Output of :func:`bikeid_core.mechanics.perturbators.weighted_scores` for the printed
        weights and ratings.

    Returns
    -------
    pandas.DataFrame
        Rows: the five criteria, ``total score (ours)``, ``total score (thesis)``, ``difference``;
        columns ``weight`` and the four designs.
    """
    ratings = printed.TABLE_6_2_RATINGS
    table = pd.DataFrame(ratings, index=list(printed.TABLE_6_2_WEIGHTS), dtype=float)
    table.insert(0, "weight", list(printed.TABLE_6_2_WEIGHTS.values()))
    table.loc["total score (ours)"] = [np.nan] + [scores[k] for k in ratings]
    table.loc["total score (thesis)"] = [np.nan] + [printed.TABLE_6_2_SCORES[k] for k in ratings]
    table.loc["difference"] = table.loc["total score (ours)"] - table.loc["total score (thesis)"]
    return table


def _crest_printed() -> tuple[float, float]:
    """Section 7-6's two printed peak displacements (m) in the corrected order: (w-crested, u-crested)."""
    c = printed.CREST_7_6
    return max(c["printed_before"], c["printed_after"]), min(c["printed_before"], c["printed_after"])


def crest_table(cr: pt.CrestResult, ms: signals.Multisine) -> pd.DataFrame:
    """Cresting on ``w`` against cresting on the slider displacement ``u`` (section 7-6).

    Parameters
    ----------
    cr : CrestResult
    ms : Multisine
        The ``w``-crested signal of ``cr``.

    Returns
    -------
    pandas.DataFrame
        Rows: ``max |u|``, crest factor of u, ``max |w|``, rms w, reduction; columns ``crested on w``,
        ``crested on u``, ``thesis (section 7-6)``.
    """
    before, after = _crest_printed()
    table = pd.DataFrame({
        "crested on w": [cr.max_x_w_crested, cr.crest_x_before, cr.max_w_w_crested, ms.rms],
        "crested on u": [cr.max_x_x_crested, cr.crest_x_after, cr.max_w_x_crested, np.sqrt(np.mean(cr.w_x_crested**2))],
        "thesis (section 7-6)": [before, np.nan, np.nan, np.nan],
    }, index=["max |u| [m]", "crest factor of u", "max |w| [N m]", "rms w [N m]"])
    table.loc["max |u| reduction [%]"] = [np.nan, 100 * cr.reduction, 100 * (1 - after / before)]
    return table


def chapter_results(coef: dict, resp: dict, zm: pt.ZeroGainMap, scores: dict, cr: pt.CrestResult,
                    ms: signals.Multisine, errata: list) -> dict:
    """The content of ``results/perturbators.json``.

    Parameters
    ----------
    coef : dict
        Output of :func:`bikeid_core.mechanics.perturbators.example_coefficients`.
    resp : dict
        Output of :func:`bikeid_core.mechanics.perturbators.example_responses`.
    zm : ZeroGainMap
    scores : dict
        Table 6-2 totals (ours).
    cr : CrestResult
    ms : Multisine
    errata : list of dict
        ``bikeid_core.errata.for_chapter("perturbators")``.

    Returns
    -------
    dict
    """
    out = {name: {"m11": coef[name]["m11"], "k11": coef[name]["k11"], **resp[name].maxima(),
                  "thesis": printed.TABLE_6_1[name]} for name in resp}
    # the lateral accelerator's m11, k11 are the rider and bicycle's own (m h^2, -m g h): it adds nothing
    out["lateral"].update({"m11": 0.0, "k11": 0.0, "m11_rider_bicycle": coef["lateral"]["m11"],
                           "k11_rider_bicycle": coef["lateral"]["k11"]})
    rope = tmt.rope_perturbator()
    out["rope"] = {"m11": float(rope.M[0, 0]), "k11": float(rope.K[0, 0])}
    out.update({
        "zero_gain_min_hz": zm.min_hz,
        "zero_gain_strip_above_4hz_m": zm.delta_above_band,
        "scores": scores,
        "thesis_scores": printed.TABLE_6_2_SCORES,
        "crest_on_u": {"max_u_w_crested": cr.max_x_w_crested, "max_u_u_crested": cr.max_x_x_crested,
                       "reduction": cr.reduction, "max_w_u_crested": cr.max_w_x_crested},
        "multisine": {"seed": signals.DEFAULT_SEED, "crest_factor": ms.crest_factor,
                      "max_abs": float(np.abs(ms.w).max())},
        "errata": errata,
    })
    return out


def prose_numbers(coef: dict, resp: dict, zm: pt.ZeroGainMap, scores: dict, cr: pt.CrestResult,
                  ms: signals.Multisine) -> dict:
    """The numbers the chapter's prose quotes (glued as numbers; the prose gives their format).

    Parameters
    ----------
    coef : dict
        :func:`bikeid_core.mechanics.perturbators.example_coefficients`.
    resp : dict
        :func:`bikeid_core.mechanics.perturbators.example_responses` of ``ms``.
    zm : ZeroGainMap
        The swing's zero-gain map.
    scores : dict
        Table 6-2 totals (ours).
    cr : CrestResult
        Cresting on the slider displacement.
    ms : Multisine
        The ``w``-crested multisine of ``resp`` and ``cr``.

    Returns
    -------
    dict
        Passive terms: ``k11_swing`` (N m/rad), ``k11_swing_printed``, ``k11_swing_excess_pct``
        (how much larger in size ours is, %), ``k11_swing_g980`` (N m/rad with g = 9.80 m/s**2).
        Zero gain: ``f0_min_hz``, ``f0_min_hz_printed``, ``f0_strip_mm``, ``f0_above_band_pct``.
        Table 6-1: ``t61_inside`` / ``t61_brackets`` (thesis values inside our bracket / values
        with a bracket), ``t61_ratio_min``, ``t61_ratio_max``, ``slider_crest_u`` (crest factor of
        our slider displacement), ``slider_printed_over_rms`` (Table 6-1's slider peak over our
        rms), ``lateral_a1_m`` (amplitude of the lowest line of the lateral displacement, m),
        ``lateral_printed_max_x``, ``swing_max_x`` (rad), ``swing_max_x_deg``,
        ``swing_printed_max_x``, ``slider_max_power`` (W), ``lateral_force_phase_free``
        (``max |w| / h``, N). Table 6-2: ``t62_max_diff``, ``t62_best`` (design name),
        ``t62_best_score``, ``t62_slider_lead``. Section 7-6: ``crest_reduction_pct``,
        ``crest_max_w_before``, ``crest_max_w_after`` (N m), and the thesis's ``crest_printed_pct``
        ("around 15 %"), ``crest_printed_from`` / ``crest_printed_to`` (m, in the corrected
        order) and ``crest_printed_ratio_pct``.
    """
    k11, ref = coef["swing"]["k11"], printed.PASSIVE_6["swing"]["k11"]
    g980 = pt.coefficients(tmt.swing_perturbator(), {**printed.PERTURBATOR_EXAMPLES["swing"], "g": 9.80})["k11"]
    t61, t62 = table_6_1(resp), table_6_2(scores)
    inside = (t61["thesis"] >= t61["lower: rms"]) & (t61["thesis"] <= t61["upper: sum |a_k|"])
    rms_u = resp["slider"].bounds()["max_x"][0]
    a1 = 2 * np.abs(np.fft.rfft(resp["lateral"].x)[ms.lines[0]]) / ms.N
    best = max(scores, key=scores.get)
    before, after = _crest_printed()
    return {"k11_swing": k11, "k11_swing_printed": ref,
            "k11_swing_excess_pct": 100 * (abs(k11) - abs(ref)) / abs(ref), "k11_swing_g980": g980,
            "f0_min_hz": zm.min_hz, "f0_min_hz_printed": printed.ZERO_GAIN_MIN_HZ,
            "f0_strip_mm": 1000 * zm.delta_above_band, "f0_above_band_pct": 100 * zm.area_fraction_above_band,
            "t61_inside": int(inside.sum()), "t61_brackets": int(t61["lower: rms"].notna().sum()),
            "t61_ratio_min": float(t61["ours / thesis"].min()),
            "t61_ratio_max": float(t61["ours / thesis"].max()),
            "slider_crest_u": resp["slider"].max_x / rms_u,
            "slider_printed_over_rms": printed.TABLE_6_1["slider"]["max_x"] / rms_u,
            "lateral_a1_m": float(a1), "lateral_printed_max_x": printed.TABLE_6_1["lateral"]["max_x"],
            "swing_max_x": resp["swing"].max_x, "swing_max_x_deg": float(np.degrees(resp["swing"].max_x)),
            "swing_printed_max_x": printed.TABLE_6_1["swing"]["max_x"],
            "slider_max_power": resp["slider"].max_power,
            "lateral_force_phase_free": float(np.abs(ms.w).max()) / printed.PERTURBATOR_EXAMPLES["lateral"]["h"],
            "t62_max_diff": float(np.abs(t62.loc["difference"].iloc[1:]).max()), "t62_best": best,
            "t62_best_score": scores[best], "t62_slider_lead": scores["slider"] - scores["swing"],
            "crest_reduction_pct": 100 * cr.reduction, "crest_max_w_before": cr.max_w_w_crested,
            "crest_max_w_after": cr.max_w_x_crested, "crest_printed_pct": 100 * printed.CREST_7_6["reduction"],
            "crest_printed_from": before, "crest_printed_to": after,
            "crest_printed_ratio_pct": 100 * (1 - after / before)}
