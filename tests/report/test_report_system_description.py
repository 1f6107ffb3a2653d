"""Tests of bikeid_core.report.system_description: chapter 2 against the thesis (§3-1-2, Tables 4-1, 4-2)."""
import math

import numpy as np
import pytest

from bikeid_core.report import rider_loop
from bikeid_core.report.missing import note

from bikeid_core.models import loop
from bikeid_core.models import rider
from bikeid_core.models import whipple
from bikeid_core.models.rider import RiderModel
from bikeid_core.report import system_description as sd
from bikeid_core.report.missing import Unavailable
from bikeid_core.models.heading import pull_response
from bikeid_core.plotting.system import eigenvalues_vs_speed
from bikeid_core.models.neuromuscular import fit_zeta
from bikeid_core.thesis import printed


def test_table_4_2_view_keyed_by_speed():
    view = sd.table_4_2_by_speed()
    assert set(view) == {f"{v:.1f}" for v in printed.SPEED.values()}
    for run, v in printed.SPEED.items():
        assert view[f"{v:.1f}"] is printed.TABLE_4_2[run]
    assert sd.table_4_1_by_speed()["3.2"][4][0] == [0.0 if printed.selected_row(105)[0][k] is None
                                                    else printed.selected_row(105)[0][k] for k in printed.TABLE_4_1_COLUMNS]


def test_meijaard_speeds_constant_matches_model():
    bench = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())
    ref = sd.MEIJAARD_2007_SPEEDS
    assert abs(bench.weave_speed() - ref["weave speed v_w"]) < 1e-6
    assert abs(bench.capsize_speed() - ref["capsize speed v_c"]) < 1e-6


def test_matrices_vs_reference_columns_and_values():
    bench = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())
    t = sd.matrices_vs_reference({"bench": bench, "printed": printed.MATRICES_3_1_2})
    assert list(t.columns) == ["thesis", "bench", "bench − thesis", "rel. diff bench",
                               "printed", "printed − thesis", "rel. diff printed"]
    M11 = printed.MATRICES_3_1_2["M"][0, 0]
    K011 = printed.MATRICES_3_1_2["K0"][0, 0]
    assert t.loc["M[phi,phi]", "bench"] == pytest.approx(bench.M[0, 0], abs=1e-12)
    assert t.loc["M[phi,phi]", "bench − thesis"] == pytest.approx(bench.M[0, 0] - M11, abs=1e-12)
    # relative difference is (ours - thesis) / |thesis|, NaN at the structural zeros
    assert t.loc["K0[phi,phi]", "rel. diff bench"] == pytest.approx((bench.K0[0, 0] - K011) / abs(K011), rel=1e-12)
    assert np.isnan(t.loc["C1[phi,phi]", "rel. diff bench"])
    assert (t["printed − thesis"] == 0).all()


def test_matrices_vs_reference_bad_shape():
    with pytest.raises(ValueError, match="shape"):
        sd.matrices_vs_reference({"bad": {"M": np.eye(3), "C1": np.eye(2), "K0": np.eye(2), "K2": np.eye(2)}})


def test_missing_davis_run_passes_through():
    u = Unavailable([105])
    assert sd.davis_model(u) is u and sd.matrices_vs_reference({"run 105": u}) is u
    assert sd.matrix_max_rel(u) is u
    assert eigenvalues_vs_speed([0.0, 1.0], u.eigenvalues([0.0, 1.0]), u) is u
    bike, source = sd.closed_loop_bicycle(u)
    np.testing.assert_array_equal(bike.M, printed.MATRICES_3_1_2["M"])
    assert "not available" in source
    html = note(u, "Skipped.").data
    assert 'class="admonition warning"' in html and ":::" not in html
    assert note(object(), "Skipped.") is None  # a loaded run: nothing missing


@pytest.fixture(scope="module")
def selected():
    bike = whipple.thesis_model()
    sel = sd.table_4_1_candidates(bike, {"sqrt(2)": math.sqrt(2), "1/sqrt(2)": 1 / math.sqrt(2)})
    rows, gains = sd.selected_gains(sel, "1/sqrt(2)")
    return bike, sel, rows, gains


def test_table_4_1_candidates_select_reduced_rows(selected):
    bike, sel, rows, gains = selected
    # with the printed matrices the 7-pole rows without roll integral are selected
    assert rows == {"3.2": 5, "4.3": 3, "7.4": 5}
    for run, v in printed.SPEED.items():
        row = printed.TABLE_4_1[run]["tau0"][rows[f"{v:.1f}"] - 1][0]
        assert gains[f"{v:.1f}"].as_dict() == {k: (0.0 if x is None else x) for k, x in row.items()}
    assert sel.shape == (16, 7)
    best = sel.groupby(level=0)["max rel. error, zeta=1/sqrt(2)"].min()
    assert (best < 0.05).all()
    # the printed zeta = sqrt(2) reproduces no speed within 5 %
    assert (sel.groupby(level=0)["max rel. error, zeta=sqrt(2)"].min() > 0.05).all()
    assert sel.loc[("3.2", 1), "n, zeta=1/sqrt(2)"] == 7  # one integrator state for both integral gains
    assert sel.loc[("3.2", 5), "n, zeta=1/sqrt(2)"] == 7


def test_selected_rows_bad_label(selected):
    with pytest.raises(ValueError, match="zeta_label"):
        sd.selected_gains(selected[1], "2")


def test_fit_zeta_near_butterworth(selected):
    bike, _, _, gains = selected
    z = fit_zeta(bike, sd.table_4_2_cases(gains), printed.H_FW_EQ_3_1)
    assert abs(z - 1 / math.sqrt(2)) < 0.05  # printed sqrt(2) is far away
    with pytest.raises(ValueError, match="bounds"):
        fit_zeta(bike, sd.table_4_2_cases(gains), printed.H_FW_EQ_3_1, bounds=(1.6, 0.3))
    with pytest.raises(ValueError, match="cases"):
        fit_zeta(bike, [], printed.H_FW_EQ_3_1)


def test_zeta_comparison_and_table_4_2(selected):
    bike, _, _, gains = selected
    zt = sd.zeta_comparison(bike, gains, {"1/sqrt(2)": 1 / math.sqrt(2), "sqrt(2)": math.sqrt(2)})
    assert bool(zt.loc["1/sqrt(2)", "all three loops stable"])
    assert not bool(zt.loc["sqrt(2)", "all three loops stable"])
    table, poles = sd.table_4_2_comparison(bike, gains, rider.ZETA)
    assert len(table) == 21 and set(poles) == set(gains)
    assert table["relative"].max() < 0.05
    assert table["relative"].max() == pytest.approx(zt.loc["1/sqrt(2)"].iloc[1:4].max(), rel=1e-12)


@pytest.mark.parametrize("zetas", [{}, {"a": 0.0}, {"a": "0.7"}, [0.7]])
def test_bad_zetas(selected, zetas):
    bike, _, _, gains = selected
    with pytest.raises((TypeError, ValueError), match="zeta"):
        sd.zeta_comparison(bike, gains, zetas)


def test_table_4_2_error_sources_seeded(selected):
    bike, _, _, gains = selected
    a = sd.table_4_2_error_sources(bike, gains, n_draws=5, seed=1)
    b = sd.table_4_2_error_sources(bike, gains, n_draws=5, seed=1)
    assert a.equals(b)
    assert (a["max shift from gain rounding (1/s)"] > 0).all()
    assert (a["max shift with printed matrices (1/s)"] < 1e-9).all()  # same bicycle
    with pytest.raises(ValueError, match="n_draws"):
        sd.table_4_2_error_sources(bike, gains, n_draws=0)
    with pytest.raises(ValueError, match="n_draws"):
        sd.table_4_2_error_sources(bike, gains, n_draws=2.5)


def test_delay_stability_tiny_delay_is_harmless(selected):
    bike, _, _, gains = selected
    t, s = rider_loop.delay_stability(bike, {"3.2": gains["3.2"]}, [1e-6, 0.01])
    p0 = loop.closed_loop_poles(bike, 3.2, RiderModel(gains["3.2"]), printed.H_FW_EQ_3_1)
    for col in ("max Re, Padé 2 (1/s)", "max Re, Padé 6 (1/s)"):
        assert t.loc[("3.2", 1e-6), col] == pytest.approx(p0.real.max(), abs=1e-4)
    # exact delay of 10 samples at 1 kHz agrees with Padé 6 on the growth rate
    assert t.loc[("3.2", 0.01), "delay samples at 1 kHz"] == 10
    assert t.loc[("3.2", 0.01), "max Re, exact at 1 kHz (1/s)"] == pytest.approx(
        t.loc[("3.2", 0.01), "max Re, Padé 6 (1/s)"], abs=0.05)
    assert s["tiny_stable"] and s["unstable_at"] == {"3.2": None}
    with pytest.raises(ValueError, match="tiny"):
        rider_loop.delay_stability(bike, {"3.2": gains["3.2"]}, [1e-6, 0.01], tiny=0.5)


@pytest.mark.parametrize("kw, match", [({"taus": []}, "taus"), ({"taus": [0.0]}, "taus"),
                                       ({"taus": [0.01], "fs_exact": 0.0}, "fs_exact")])
def test_delay_stability_bad_input(selected, kw, match):
    bike, _, _, gains = selected
    with pytest.raises(ValueError, match=match):
        rider_loop.delay_stability(bike, {"3.2": gains["3.2"]}, **kw)


def test_impulse_and_steer_into_fall(selected):
    bike, _, _, gains = selected
    t, h = rider_loop.impulse_responses(bike, {"3.2": gains["3.2"]}, fs=100.0, duration=2.0)
    assert t.shape == (201,) and h["3.2"].shape == (201, 3)
    peaks = rider_loop.impulse_peaks(t, h)
    assert peaks.loc["3.2", "peak phi (mrad/(N s))"] > 0
    d = pull_response(bike, gains["3.2"], printed.H_FW_EQ_3_1, duration=2.0)
    assert d["t"].shape == d["y"].shape == (400,)
    np.testing.assert_allclose(d["a_steer"] + d["a_rate"], whipple.lateral_acceleration(
        d["delta"], np.gradient(d["delta"], d["t"]), 3.2, **d["geometry"]))
    assert 0 < d["steer_energy"] < 1.5
    with pytest.raises(ValueError, match="v"):
        pull_response(bike, gains["3.2"], printed.H_FW_EQ_3_1, v=0.0)
    with pytest.raises(ValueError, match="fs"):
        rider_loop.impulse_responses(bike, gains, fs=-1.0)
