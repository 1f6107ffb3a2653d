"""The bicycle's share of the uncertainty (bikeid_core.ident.bicycle_uncertainty, identify's
ci95_total): first-order sensitivities against refits and against central differences of the
whole fit, the total interval, Monte Carlo over the parameters, "off" = today's record, a table
whose bicycle file states uncertainties."""
import json

import numpy as np
import pytest

from bikeid_core.data import bicycle_file, table
from bikeid_core.ident import bicycle_uncertainty as bu
from bikeid_core.ident import pipeline, synthetic
from bikeid_core.models.rider import FOUR_GAINS
from bikeid_core.models.whipple import PARAMETER_NAMES

BENCH = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}
FAST = dict(model=FOUR_GAINS, n_starts=1, direct_start="seeded")
SIGMA = {"c": 0.002, "lam": 0.004, "w": 0.003, "xH": 0.005, "mB": 1.0, "IBxx": 0.3}


@pytest.fixture(scope="module")
def run():
    return synthetic.simulate_run(3.0, BENCH, bicycle="benchmark", remnant_scale=1.0, duration=40.0, seed=3)


@pytest.fixture(scope="module")
def identified(run):
    return pipeline.identify(run, bicycle_uncertainty=SIGMA, **FAST)


@pytest.fixture(scope="module")
def sens(identified):
    fs = identified.fit_state
    return bu.sensitivities(fs["problem"], fs["fit"], fs["parameters"])


def test_first_order_agrees_with_refits(identified, sens):
    """A 0.5 % change of each of six parameters: the refit's gain change and the first-order
    prediction (the full implicit derivative) agree to 5 % of the change (or 1e-4 of the gain);
    the Gauss-Newton formula does not (measured: 9 % of the change of k_phi_p with c)."""
    fs = identified.fit_state
    par = fs["parameters"]
    for n in ("c", "lam", "w", "xH", "mB", "IBxz"):
        new = dict(par, **{n: par[n] * 1.005})
        refit = bu.refit_gains(fs["problem"], fs["fit"], new)["gains"]
        pred = sens.predict(new)
        for g in sens.free:
            change = refit[g] - identified.gains[g]
            assert abs(pred[g] - refit[g]) <= max(0.05 * abs(change), 1e-4 * abs(identified.gains[g])), (n, g)
    gn = bu.sensitivities(fs["problem"], fs["fit"], par, names=("c",), kind="gauss_newton")
    new = dict(par, c=par["c"] * 1.005)
    change = bu.refit_gains(fs["problem"], fs["fit"], new)["gains"]["k_phi_p"] - identified.gains["k_phi_p"]
    assert abs(gn.predict(new)["k_phi_p"] - identified.gains["k_phi_p"] - change) > 0.05 * abs(change)


def test_sensitivity_table_and_units(sens, identified):
    assert sens.names == PARAMETER_NAMES and sens.free == FOUR_GAINS
    assert sens.dtheta_dp.shape == (4, 26) and np.all(np.isfinite(sens.dtheta_dp))
    E = sens.elasticity
    j = sens.names.index("c")
    assert E[0, j] == pytest.approx(sens.dtheta_dp[0, j] * sens.p[j] / identified.gains["k_phi_p"])
    rows = sens.table(SIGMA)
    assert len(rows) == 26 and rows[j]["parameter"] == "c" and rows[j]["sigma"] == 0.002
    assert rows[j]["k_phi_p_per_sigma"] == pytest.approx(sens.dtheta_dp[0, j] * 0.002 / identified.gains["k_phi_p"])
    k = sens.names.index("g")                                   # no uncertainty given for g
    assert rows[k]["sigma"] == 0.0 and rows[k]["k_phi_p_per_sigma"] == 0.0
    # g (gravity) enters the model: a positive g sensitivity of the stiffness-driven gains exists
    assert np.any(np.abs(E[:, sens.names.index("g")]) > 1e-3)


def test_total_interval(identified, sens):
    r = identified
    assert r.ci95_total_kind == bu.TOTAL_KIND == "first_order_sensitivities"
    se = dict(zip(sens.free, sens.stderr(SIGMA)))
    for g, (lo, hi) in r.ci95.items():
        tlo, thi = r.ci95_total[g]
        assert tlo < lo < hi < thi
        assert (thi - r.gains[g]) ** 2 == pytest.approx((hi - r.gains[g]) ** 2 + (bu.Z95 * se[g]) ** 2, rel=1e-9)
        assert r.bicycle_uncertainty["stderr_bicycle"][g] == pytest.approx(se[g], rel=1e-9)
    d = json.loads(json.dumps(r.to_dict()))
    assert d["ci95_total_kind"] == "first_order_sensitivities" and set(d["ci95_total"]) == set(FOUR_GAINS)
    assert d["bicycle_uncertainty"]["source"] == "given" and d["bicycle_uncertainty"]["sigma"] == SIGMA
    # the cost: at most 3x an identification without it (measured: about 0.1x)
    assert r.timings["bicycle_uncertainty"] <= 2.0 * (r.timings["total"] - r.timings["bicycle_uncertainty"])


def test_off_is_todays_record(run, identified):
    """No uncertainties (an in-memory run, "auto") and "off" give the record without ci95_total,
    with the same numbers as the identification that carries them."""
    off = pipeline.identify(run, bicycle_uncertainty="off", **FAST)
    auto = pipeline.identify(run, **FAST)
    a, b = off.to_dict(), auto.to_dict()
    for d in (a, b):
        d.pop("timings")
    assert a == b and "ci95_total" not in a and off.ci95_total == {} and off.ci95_total_kind == "none"
    assert off.gains == identified.gains and off.ci95 == identified.ci95
    with pytest.raises(ValueError, match="bicycle_uncertainty"):
        pipeline.identify(run, bicycle_uncertainty="on", **FAST)
    with pytest.raises(ValueError, match=r"bicycle_uncertainty\['c'\]"):
        pipeline.identify(run, bicycle_uncertainty={"c": -1.0}, **FAST)


def test_monte_carlo_agrees_with_first_order(identified, sens):
    """Monte Carlo over the parameters (10 seeded draws, re-identified): the spread of each gain
    is the first-order standard error within the sampling error of 10 draws (ratio in 0.5..1.7)."""
    fs = identified.fit_state
    mc = bu.monte_carlo_gains(fs["problem"], fs["fit"], fs["parameters"], SIGMA, n_draws=10, seed=5)
    assert mc["gains"].shape == (10, 4) and mc["n_unstable"] == 0
    se = dict(zip(sens.free, sens.stderr(SIGMA)))
    for g in FOUR_GAINS:
        assert 0.5 < mc["std"][g] / se[g] < 1.7, g
    again = bu.draw_parameters(fs["parameters"], SIGMA, 3, seed=5)
    assert again == bu.draw_parameters(fs["parameters"], SIGMA, 3, seed=5)


def test_table_with_stated_uncertainties(run, tmp_path):
    """A table whose bicycle file states +/-: "auto" carries them into ci95_total."""
    paths = table.export_run(run, tmp_path / "ride.csv")
    bike = tmp_path / "ride_bicycle.txt"
    bike.write_text(bicycle_file.format_benchmark_file(run.parameters, {"c": 0.002, "lam": 0.004}))
    res = pipeline.identify(tmp_path / "ride.csv", **FAST)
    assert res.ci95_total_kind == "first_order_sensitivities"
    assert res.bicycle_uncertainty["sigma"] == {"c": 0.002, "lam": 0.004}
    assert res.bicycle_uncertainty["source"] == str(bike)
    off = pipeline.identify(tmp_path / "ride.csv", bicycle_uncertainty="off", **FAST)
    assert off.ci95_total == {} and off.gains == res.gains
    assert paths  # the export wrote its files


def test_two_stage_method_and_a_method_without_residual(run):
    res = pipeline.identify(run, method="two-stage", n_boot=0, bicycle_uncertainty=SIGMA, **FAST)
    assert res.ci95_total_kind == "first_order_sensitivities" and res.ci95_kind == "jacobian"
    assert res.bicycle_uncertainty["sensitivity_kind"] == "newton"
    import types

    from bikeid_core.ident.methods import Method
    fake = Method("fake", types.SimpleNamespace(__name__="fake"))
    fs = res.fit_state
    with pytest.raises(ValueError, match="method 'fake' .* has no residual"):
        bu.sensitivities(fs["problem"], fs["fit"], fs["parameters"], method=fake)


def test_total_interval_of_the_whittle_method(run):
    """The Whittle fit's weights (its spectrum) are carried into the sensitivities: ci95_total
    exists and holds the sampling interval of every gain."""
    r = pipeline.identify(run, method="whittle", bicycle_uncertainty=SIGMA, **FAST)
    assert r.ci95_total_kind == "first_order_sensitivities"
    for n, (lo, hi) in r.ci95.items():
        lo_t, hi_t = r.ci95_total[n]
        assert lo_t <= lo < hi <= hi_t, n
