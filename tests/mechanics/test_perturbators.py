"""Tests of bikeid_core.mechanics.perturbators (thesis chapter 6 analysis)."""
import numpy as np
import pytest
import sympy as sp

from bikeid_core.mechanics import tmt as mechanics
from bikeid_core.design import signals
from bikeid_core.mechanics import perturbators as pt
from bikeid_core.mechanics.tmt import g, h, m, r
from bikeid_core.thesis import printed

EX = printed.PERTURBATOR_EXAMPLES  # the thesis's example parameters (sections 6-1-2, 6-2-2, 6-3-2)

S2 = sp.sqrt(2)
om = pt.omega


@pytest.fixture(scope="module")
def ms():
    return signals.design_multisine()  # the book's multisine, default seed


# ---------------------------------------------------------------- active / passive (symbolic)


def test_active_roll_torque_swing_eq_6_17():
    expr = pt.active_roll_torque(mechanics.swing_perturbator())
    printed = m * r * (2 * r - S2 * h) * om**2 / 2 - S2 * r * m * g / 2
    assert sp.simplify(expr - printed) == 0


def test_active_roll_torque_slider_eq_6_33():
    expr = pt.active_roll_torque(mechanics.sliding_mass_perturbator())
    assert sp.simplify(expr - (-m * (h * om**2 + g))) == 0


def test_active_roll_torque_lateral_eq_6_46():
    expr = pt.active_roll_torque(mechanics.lateral_accelerator())
    assert sp.simplify(expr - m * h * om**2) == 0


def test_passive_roll_torque_eq_6_22_and_6_35():
    phi = mechanics.phi
    phi_dd = sp.Symbol("phi_dd", real=True)
    # eq 6-22 with phi for the printed theta: T = -m(h^2 - sqrt2 h r + r^2) phi_dd + m g (h - r/sqrt2) phi
    swing = pt.passive_roll_torque(mechanics.swing_perturbator())
    assert sp.simplify(swing - (-m * (h**2 - S2 * h * r + r**2) * phi_dd + m * g * (h - S2 * r / 2) * phi)) == 0
    slider = pt.passive_roll_torque(mechanics.sliding_mass_perturbator())
    assert sp.simplify(slider - (m * h**2 * phi_dd - m * g * h * phi)) == 0


def test_zero_gain_omega_eq_6_20():
    assert sp.simplify(pt.zero_gain_omega() ** 2 - S2 * g / (2 * r - S2 * h)) == 0


def test_no_perturbator_coordinate_is_refused():
    with pytest.raises(ValueError, match="no perturbator coordinate"):
        pt.active_roll_torque(mechanics.rope_perturbator())
    with pytest.raises(ValueError, match="no perturbator coordinate"):
        pt.coefficients(mechanics.rope_perturbator(), {"h": 1.0})


# ---------------------------------------------------------------- passive terms of the examples


@pytest.mark.parametrize("name", ["swing", "slider"])
def test_passive_terms_of_examples(name):
    c = pt.coefficients(mechanics.design(name), EX[name])
    ref = printed.PASSIVE_6[name]
    assert c["m11"] == pytest.approx(ref["m11"], abs=0.005)  # printed to 2 decimals
    # swing k11: derived -2mgh/3 is 0.12 % larger in size than the printed value: 0.2 % tolerance (erratum)
    assert c["k11"] == pytest.approx(ref["k11"], rel=2e-3)


def test_swing_k11_is_two_thirds_mgh():
    ex = EX["swing"]
    c = pt.coefficients(mechanics.swing_perturbator(), ex)
    assert c["k11"] == pytest.approx(-2 / 3 * ex["m"] * ex["g"] * ex["h"], rel=1e-12)
    # the printed value is not reproduced exactly (erratum sec-6-1-2-swing-k11)
    assert c["k11"] != pytest.approx(printed.PASSIVE_6["swing"]["k11"], abs=0.05)


# ---------------------------------------------------------------- eqs 6-2 .. 6-4


def test_response_single_sine_known_truth():
    # slider, one cosine: x = A / (-omega^2 m h - m g) cos, f = -omega^2 m x
    fs, N = 100.0, 2000
    t = np.arange(N) / fs
    A, f0 = 5.0, 0.5
    w = A * np.cos(2 * np.pi * f0 * t)
    vals = EX["slider"]
    res = pt.perturbator_response(mechanics.sliding_mass_perturbator(), vals, w, fs)
    wo = 2 * np.pi * f0
    H = -(wo**2) * vals["m"] * vals["h"] - vals["m"] * vals["g"]
    np.testing.assert_allclose(res.x, A / H * np.cos(wo * t), atol=1e-12)
    np.testing.assert_allclose(res.xdot, -A / H * wo * np.sin(wo * t), atol=1e-12)
    np.testing.assert_allclose(res.f_x, -(wo**2) * vals["m"] * res.x, atol=1e-10)
    np.testing.assert_allclose(res.P_x, res.f_x * res.xdot)


def test_response_satisfies_roll_equation(ms):
    # time-domain check of eq 6-2: m12 x_dd + k12 x = w (C = 0), x_dd by FFT differentiation
    for name in ["swing", "slider", "lateral"]:
        eom = mechanics.design(name)
        res = pt.perturbator_response(eom, EX[name], ms.w, ms.fs)
        M, _, K = eom.numeric(EX[name])
        om_ = 2 * np.pi * np.fft.rfftfreq(ms.N, 1 / ms.fs)
        xdd = np.fft.irfft(-(om_**2) * np.fft.rfft(res.x), n=ms.N)
        np.testing.assert_allclose(M[0, 1] * xdd + K[0, 1] * res.x, ms.w, atol=1e-9)


def test_lateral_force_is_w_over_h(ms):
    # phase independent: f_u = m u_dd = w / h, so max |f_u| = max |w| / h (Table 6-1)
    res = pt.perturbator_response(mechanics.lateral_accelerator(), EX["lateral"], ms.w, ms.fs)
    np.testing.assert_allclose(res.f_x, ms.w / EX["lateral"]["h"], atol=1e-9)
    assert res.max_force == pytest.approx(printed.TABLE_6_1["lateral"]["max_force"], rel=1e-3)


@pytest.mark.parametrize("name", ["swing", "slider", "lateral"])
def test_table_6_1_within_phase_independent_bounds(ms, name):
    """The thesis values depend on its multisine's phases; ours on ours.

    Whatever the phases, rms <= max|.| <= sum of amplitudes; the thesis's values
    must fall in that bracket for our spectrum, and ours agree with them in size
    (factor 2).
    """
    res = pt.perturbator_response(mechanics.design(name), EX[name], ms.w, ms.fs)
    ref = printed.TABLE_6_1[name]
    for key, (lo, hi) in res.bounds().items():
        assert lo <= ref[key] <= hi, (key, lo, ref[key], hi)
    for key, val in res.maxima().items():
        assert 0.5 < val / ref[key] < 2.0, (key, val, ref[key])


def test_response_validation():
    eom = mechanics.sliding_mass_perturbator()
    with pytest.raises(ValueError, match="1-D signal"):
        pt.perturbator_response(eom, EX["slider"], np.zeros((3, 3)), 100.0)
    with pytest.raises(ValueError, match="non-finite"):
        pt.perturbator_response(eom, EX["slider"], np.array([0, np.nan, 0, 0.0]), 100.0)
    with pytest.raises(ValueError, match="sampling frequency"):
        pt.perturbator_response(eom, EX["slider"], np.zeros(8), -1.0)
    with pytest.raises(ValueError, match="missing parameter 'r'"):
        pt.perturbator_response(mechanics.swing_perturbator(), EX["slider"], np.zeros(8), 100.0)


# ---------------------------------------------------------------- Fig 6-3


def test_zero_gain_frequency_formula():
    rr, hh = 1.5, 1.2
    expected = np.sqrt(np.sqrt(2) * 9.81 / (2 * rr - np.sqrt(2) * hh)) / (2 * np.pi)
    assert float(pt.zero_gain_frequency(rr, hh)) == pytest.approx(expected, rel=1e-12)
    assert np.isnan(pt.zero_gain_frequency(0.3, 1.0))  # 2r < sqrt2 h: no zero gain
    with pytest.raises(ValueError, match="positive"):
        pt.zero_gain_frequency(-1.0, 1.0)


def test_zero_gain_map_minimum_and_band():
    zm = pt.zero_gain_map(n=201)
    assert zm.min_hz == pytest.approx(printed.ZERO_GAIN_MIN_HZ, abs=0.01)  # printed truncated
    assert zm.min_hz > 0.2  # never below the band: this half of the thesis's claim holds
    assert zm.min_hz <= zm.grid_min_hz < zm.min_hz + 0.01  # the corner r = h = 2 m is the infimum
    # but f0 > 4 Hz in a strip of width sqrt2 g / (8 pi)^2 = 22 mm above 2r = sqrt2 h
    assert zm.delta_above_band == pytest.approx(np.sqrt(2) * 9.81 / (8 * np.pi) ** 2)
    assert zm.area_fraction_above_band > 0
    f_edge = pt.zero_gain_frequency(0.7 / np.sqrt(2) + 0.005, 0.7)
    assert f_edge > 4.0 and 0.7 / np.sqrt(2) + 0.005 < 0.7  # feasible and above the band
    with pytest.raises(ValueError, match="grid"):
        pt.zero_gain_map(n=1)


# ---------------------------------------------------------------- Table 6-2


def test_weighted_scores_table_6_2():
    s = pt.weighted_scores(printed.TABLE_6_2_WEIGHTS, printed.TABLE_6_2_RATINGS)
    for name, ref in printed.TABLE_6_2_SCORES.items():
        assert s[name] == pytest.approx(ref, abs=1e-9)
    assert max(s, key=s.get) == "slider"


def test_weighted_scores_validation():
    with pytest.raises(ValueError, match="sum to 1"):
        pt.weighted_scores({"a": 0.5, "b": 0.6}, {"x": (1, 2)})
    with pytest.raises(ValueError, match="criteria"):
        pt.weighted_scores({"a": 0.5, "b": 0.5}, {"x": (1, 2, 3)})
    with pytest.raises(ValueError, match="1..10"):
        pt.weighted_scores({"a": 0.5, "b": 0.5}, {"x": (0, 11)})


# ---------------------------------------------------------------- section 7-6


def test_crest_on_displacement_keeps_spectrum_and_lowers_peak():
    ms_small = signals.design_multisine(N=2**12, fs=25.0, n_starts=1)
    eom = mechanics.sliding_mass_perturbator()
    cr = pt.crest_on_displacement(ms_small, eom, EX["slider"], n_starts=2, seed=1)
    lines = ms_small.lines
    np.testing.assert_allclose(np.abs(np.fft.rfft(cr.w_x_crested)[lines]), np.abs(np.fft.rfft(ms_small.w)[lines]),
                               rtol=1e-9)
    assert np.sqrt(np.mean(cr.w_x_crested**2)) == pytest.approx(ms_small.rms, rel=1e-9)
    assert cr.max_x_x_crested < cr.max_x_w_crested
    assert cr.reduction == pytest.approx(1 - cr.max_x_x_crested / cr.max_x_w_crested)
    # the displacement of the w-crested signal is the one perturbator_response gives
    res = pt.perturbator_response(eom, EX["slider"], ms_small.w, ms_small.fs)
    assert cr.max_x_w_crested == pytest.approx(res.max_x, rel=1e-9)
    with pytest.raises(ValueError, match="n_starts"):
        pt.crest_on_displacement(ms_small, eom, EX["slider"], n_starts=0)


# ---------------------------------------------------------------- section 6-1-2, eq 6-18


def test_swing_optimum():
    so = pt.swing_optimum()
    assert sp.simplify(so.r_opt - S2 * h / 4) == 0
    assert sp.simplify(so.com_height - 3 * h / 4) == 0 and so.com_height_over_h == sp.Rational(3, 4)
    assert sp.simplify(so.m11_at_contact - m * r**2 / 2) == 0
    with pytest.raises(ValueError, match="swing design"):
        pt.swing_optimum(mechanics.sliding_mass_perturbator())


# ---------------------------------------------------------------- printed values live in one file


def _distinctive_printed_values():
    """Printed values of chapters 6 and 8 with at least three significant digits (as typed)."""
    values = [v for d in printed.TABLE_6_1.values() for v in d.values()]
    values += [v for d in printed.PASSIVE_6.values() for v in d.values()]
    values += list(printed.TABLE_6_2_SCORES.values()) + list(printed.TEXT_6.values())
    return sorted({repr(float(v)) for v in values if len(repr(float(v)).replace("-", "").replace(".", "").strip("0")) >= 3})


def test_printed_values_only_in_printed_py():
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    files = [p for d in ("bikeid_core", "tests", "scripts") for p in (root / d).rglob("*.py")]
    files += list((root / "notebooks").glob("*.md"))
    offenders = {}
    literals = _distinctive_printed_values()
    assert len(literals) >= 10  # the scan is not vacuous
    pattern = re.compile(r"(?<![\w.])(" + "|".join(re.escape(v.lstrip("-")) for v in literals) + r")(?![\d])")
    for p in files:
        if p.name == "printed.py" and p.parent.name == "thesis":
            continue
        hits = pattern.findall(p.read_text())
        if hits:
            offenders[str(p.relative_to(root))] = sorted(set(hits))
    assert not offenders, f"printed values of chapter 6 typed outside thesis/printed.py: {offenders}"


# ---------------------------------------------------------------- report layer (bikeid_core.report.perturbators)


def test_report_tables_and_results(ms):
    from bikeid_core.report import perturbators as report

    assert report.matrices_vs_printed()["derived == printed"].all()
    with pytest.raises(ValueError, match="no printed matrices"):
        mechanics.printed_matrices("rope")
    coef = pt.example_coefficients()
    assert report.passive_table(coef).loc[("slider", "m11 [kg m^2]"), "difference"] == pytest.approx(0, abs=1e-12)
    resp = pt.example_responses(ms.w, ms.fs)
    assert list(resp) == ["swing", "slider", "lateral"]
    slider = pt.perturbator_response(mechanics.design("slider"), EX["slider"], ms.w, ms.fs)
    np.testing.assert_array_equal(resp["slider"].f_x, slider.f_x)
    t61 = report.table_6_1(resp)
    assert t61.shape == (12, 5)  # 3 designs x 4 quantities; five columns beside the (design, quantity) index
    scores = pt.weighted_scores(printed.TABLE_6_2_WEIGHTS, printed.TABLE_6_2_RATINGS)
    zm = pt.zero_gain_map(n=51)
    cr = pt.crest_on_displacement(ms, mechanics.sliding_mass_perturbator(), EX["slider"], n_starts=1)
    nums = report.prose_numbers(coef, resp, zm, scores, cr, ms)
    k11, k11_printed = nums["k11_swing"], nums["k11_swing_printed"]
    assert nums["k11_swing_excess_pct"] == pytest.approx(100 * (abs(k11) / abs(k11_printed) - 1))
    assert nums["t61_inside"] == nums["t61_brackets"] == 9
    assert nums["lateral_force_phase_free"] == pytest.approx(resp["lateral"].max_force, rel=1e-9)
    assert nums["t62_best"] == "slider"
    assert nums["f0_min_hz"] == zm.min_hz and nums["crest_reduction_pct"] == pytest.approx(100 * cr.reduction)
    out = report.chapter_results(coef, resp, zm, scores, cr, ms, [])
    assert set(out) >= {"swing", "slider", "lateral", "rope", "zero_gain_min_hz", "scores", "crest_on_u", "errata"}
    assert out["lateral"]["m11"] == 0.0 and out["thesis_scores"] == printed.TABLE_6_2_SCORES
    assert report.crest_table(cr, ms).loc["max |u| reduction [%]", "crested on u"] == pytest.approx(100 * cr.reduction)
