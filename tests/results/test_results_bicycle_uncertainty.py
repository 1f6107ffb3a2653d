"""results/bicycle_uncertainty.json, written by notebooks/bicycle_uncertainty.md: run 105 through two
parameter sets of its bicycle, the sensitivities, the total intervals and their checks.

These check that the page computed what it says and is internally consistent (the total interval
contains the sampling one, the first-order form agrees with refits, the Monte Carlo with the first
order, the cost); the sizes of the bicycle's share are reported on the page as found."""
import math

import pytest

from bikeid_core.models.rider import FOUR_GAINS
from bikeid_core.models.whipple import PARAMETER_NAMES


@pytest.fixture
def res(chapter_results):
    r = chapter_results("bicycle_uncertainty")
    if "missing_runs" in r:
        pytest.skip("run 105 missing: the page is empty")
    return r


def test_off_is_the_record_without_the_bicycle(res):
    assert res["gains_off"] == res["gains_stored"] and res["ci95_off"] == res["ci95"]
    assert res["ci95_total_kind"] == "first_order_sensitivities"
    for g in FOUR_GAINS:
        lo, hi = res["ci95"][g]
        tlo, thi = res["ci95_total"][g]
        assert tlo < lo < res["gains_stored"][g] < hi < thi
        half = res["gains_stored"][g] - tlo
        assert half == pytest.approx(math.hypot(res["gains_stored"][g] - lo,
                                                1.959963984540054 * res["stderr_bicycle_stated"][g]), rel=1e-9)


def test_two_parameter_sets_of_one_bicycle(res):
    par = res["parameters_bicycleparameters"]
    assert set(par) == set(PARAMETER_NAMES)
    assert par["c"] == 0.06 and par["lam"] == pytest.approx(0.317489078499)    # RigidBenchmark.txt
    for n in ("mB", "xB", "zB", "IBxx", "IBxz", "IByy", "IBzz"):              # the rider from run 105
        assert n not in res["parameters_differing"]
    # the chain with the other set, and the refit from the stored optimum, find the same gains
    for g in FOUR_GAINS:
        assert res["gains_refit"][g] == pytest.approx(res["gains_bicycleparameters"][g], rel=1e-4)
        row = res["gains_table"][g]
        assert row["change (%)"] == pytest.approx(100 * (res["gains_bicycleparameters"][g]
                                                         / res["gains_stored"][g] - 1), rel=1e-12)
        # the first-order prediction has the sign of the change
        assert row["first order (%)"] * row["change (%)"] > 0


def test_first_order_agrees_with_refits(res):
    rows = res["first_order_check"].values()
    biggest = max(abs(r["refit"]) for r in rows)
    for r in rows:
        if abs(r["refit"]) > 1e-3 * biggest:
            assert abs(r["newton error (% of change)"]) <= 10.0, r


def test_sensitivity_tables(res):
    assert set(res["elasticity"]) == set(FOUR_GAINS)
    assert all(set(v) == set(PARAMETER_NAMES) for v in res["elasticity"].values())
    assert len(res["elasticity_top"]) == len(res["per_sigma_top"]) == 10
    for p, row in res["elasticity_top"].items():
        for g in FOUR_GAINS:
            assert row[g] == pytest.approx(res["elasticity"][g][p], rel=1e-12)


def test_shares_and_monte_carlo(res):
    for g, row in res["shares"].items():
        assert 0 < row["bicycle share (stated, %)"] < row["bicycle share (difference, %)"] < 100
    for label, mc in res["monte_carlo"].items():
        assert mc["n_unstable"] == 0, label
        for g in FOUR_GAINS:   # 8 draws: a standard deviation uncertain by about 27 %
            assert 0.5 < mc["ratio"][g] < 2.0, (label, g)


def test_cost(res):
    c = res["cost"]
    assert c["ratio_on_off"] <= 3.0
    assert c["sensitivities_s"] < c["identify_off_s"]
    assert res["settings"]["mc_draws"] >= 8
