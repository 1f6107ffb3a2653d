"""Tests of bikeid_core.models.pole_analysis: closed-loop poles against Table 4-2, rounding, delays."""
import math

import numpy as np
import pytest

from bikeid_core.models import loop, pole_analysis, whipple
from bikeid_core.models.rider import RiderGains, RiderModel
from bikeid_core.thesis import printed

H = printed.H_FW_EQ_3_1


@pytest.fixture(scope="module")
def bike():
    return whipple.thesis_model()


def _cases():
    return [(printed.SPEED[run], RiderGains(**printed.free_gains(printed.selected_row(run)[0])),
             printed.TABLE_4_2[run]) for run in printed.TABLE_4_2]


def test_matched_poles_pairs_every_reference_pole(bike):
    v, g, ref = _cases()[0]
    poles, matched, rel = pole_analysis.matched_poles(bike, v, g, ref, H)
    np.testing.assert_array_equal(poles, loop.closed_loop_poles(bike, v, RiderModel(g), H))
    assert matched.shape == rel.shape == (7,)
    np.testing.assert_allclose(rel, np.abs(matched - ref) / np.abs(ref), rtol=1e-15)
    assert set(np.round(matched, 12)) <= set(np.round(poles, 12))
    # a loop with fewer poles than the reference: NaN, not an error
    p, m, e = pole_analysis.matched_poles(bike, v, g, np.r_[ref, ref], H)
    assert p.size == 7 and np.isnan(e).all() and np.isnan(m).all()


def test_scan_zeta_butterworth_reproduces_table_4_2(bike):
    zetas = [1 / math.sqrt(2), math.sqrt(2), 1.0]
    s = pole_analysis.scan_zeta(bike, _cases(), zetas, H)
    assert s["n_poles"].shape == (3, 3) and (s["n_poles"] == 7).all()
    assert (s["max_rel_error"][:, 0] < 0.05).all()  # 1/sqrt(2): every speed within 5 %
    assert (s["max_rel_error"][:, 1] > 0.05).all()  # the printed sqrt(2): none
    assert (s["max_real"][:, 0] < 0).all() and (s["max_real"][:, 1] >= 0).any()
    for (v, g, ref), err in zip(_cases(), s["max_rel_error"][:, 0]):
        assert err == pole_analysis.matched_poles(bike, v, g, ref, H, zetas[0])[2].max()


@pytest.mark.parametrize("zetas, match", [([], "zetas"), ([0.0], "zetas"), ([-1.0], "zetas")])
def test_scan_zeta_bad_zetas(bike, zetas, match):
    with pytest.raises(ValueError, match=match):
        pole_analysis.scan_zeta(bike, _cases(), zetas, H)


def test_scan_zeta_needs_a_case(bike):
    with pytest.raises(ValueError, match="cases"):
        pole_analysis.scan_zeta(bike, [], [1.0], H)


def test_rounding_shift_seeded_and_zero_without_perturbation(bike):
    v, g, ref = _cases()[0]
    a = pole_analysis.rounding_shift(bike, v, g, ref, H, np.random.default_rng(1), n_draws=5)
    b = pole_analysis.rounding_shift(bike, v, g, ref, H, np.random.default_rng(1), n_draws=5)
    assert a == b and 0 < a < 0.1
    rng = np.random.default_rng(1)
    assert pole_analysis.rounding_shift(bike, v, g, ref, H, rng, 3, half_width=0.0) == 0.0
    # the zero (removed) gains stay zero: one draw of 8 numbers, applied to the non-zero gains only
    rng = np.random.default_rng(7)
    u = rng.uniform(-0.005, 0.005, 8)
    x = g.as_array() + np.where(g.as_array() != 0, u, 0.0)
    ours = pole_analysis.matched_poles(bike, v, g, ref, H)[1]
    expected = np.abs(pole_analysis.matched_poles(bike, v, RiderGains.from_array(x), ref, H)[1] - ours).max()
    assert pole_analysis.rounding_shift(bike, v, g, ref, H, np.random.default_rng(7), n_draws=1) == expected


@pytest.mark.parametrize("kw", [{"n_draws": 0}, {"n_draws": 2.5}, {"half_width": -0.1}])
def test_rounding_shift_bad_input(bike, kw):
    v, g, ref = _cases()[0]
    with pytest.raises(ValueError, match=next(iter(kw))):
        pole_analysis.rounding_shift(bike, v, g, ref, H, np.random.default_rng(1), **kw)


def test_delay_growth_rates_tiny_delay_is_harmless(bike):
    v, g, _ = _cases()[0]
    r = pole_analysis.delay_growth_rates(bike, v, g, [1e-6, 0.01], H)
    p0 = loop.closed_loop_poles(bike, v, RiderModel(g), H)
    np.testing.assert_allclose(r["pade"][0], p0.real.max(), atol=1e-4)
    assert r["samples"].tolist() == [0, 10]
    # an exact delay of 10 samples at 1 kHz agrees with Padé 6 on the growth rate
    assert r["exact"][1] == pytest.approx(r["pade"][1, 1], abs=0.05)
    orders = pole_analysis.delay_growth_rates(bike, v, g, [0.01], H, pade_orders=(1, 2, 3))
    assert orders["pade"].shape == (1, 3)


@pytest.mark.parametrize("kw, match", [({"taus": []}, "taus"), ({"taus": [0.0]}, "taus"),
                                       ({"taus": [0.01], "fs_exact": 0.0}, "fs_exact")])
def test_delay_growth_rates_bad_input(bike, kw, match):
    v, g, _ = _cases()[0]
    with pytest.raises(ValueError, match=match):
        pole_analysis.delay_growth_rates(bike, v, g, H_fw=H, **kw)
