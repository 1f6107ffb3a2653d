"""The adequacy checks: their statistics, their verdicts, and misuse they must catch."""
import dataclasses

import numpy as np
import pytest

from bikeid_core.ident import adequacy, pipeline, quality, synthetic
from bikeid_core.models.rider import FOUR_GAINS


def test_bartlett_band_covers_independent_coloured_series():
    # two independent strongly coloured series: the white band 1.96/sqrt(N) is far too narrow,
    # Bartlett's is right (the fraction of |r| beyond 1.96 sd over many seeds is about 5 %)
    rng = np.random.default_rng(3)
    N, k = 6000, np.ones(80) / 80
    z, zw = [], []
    for _ in range(200):
        u = np.convolve(rng.standard_normal(N), k, mode="same")
        e = np.convolve(rng.standard_normal(N), k, mode="same")
        r = adequacy.cross_correlation(u, e, [0])[0]
        z.append(abs(r) / adequacy.bartlett_sd(u, e, 400))
        zw.append(abs(r) * np.sqrt(N))
    assert 0.01 <= np.mean(np.array(z) > 1.96) <= 0.10
    assert np.mean(np.array(zw) > 1.96) > 0.5


def test_cross_correlation_check_fails_for_an_unmodelled_response():
    rng = np.random.default_rng(0)
    u = np.zeros(8000)
    for s in range(500, 7500, 1100):
        u[s:s + 50] = -200.0 * np.hanning(50)
    e_noise = np.convolve(rng.standard_normal(8000), np.ones(40) / 40, mode="same")
    leak = np.convolve(u, np.exp(-np.arange(300) / 60.0))[:8000] * 3e-4
    ok = adequacy.cross_correlation_check(u, e_noise, 200.0)
    bad = adequacy.cross_correlation_check(u, e_noise + leak, 200.0)
    assert ok["passed"] and not bad["passed"]
    assert bad["statistic"] > 2 * ok["statistic"]


def test_split_point_needs_pulses_in_each_part():
    w = np.zeros(4000)
    w[[500, 1500]] = -100.0
    assert adequacy.split_point(w, 100.0) is None


def test_quality_turns_failed_checks_into_flags():
    checks = {"halves": {"statistic": 5.0, "threshold": 3.5, "passed": False},
              "input_residual_roll": {"statistic": 1.0, "threshold": 3.5, "passed": True},
              "input_residual_steer": {"statistic": 9.0, "threshold": 3.5, "passed": False}}
    v = quality.assess(n_pulses=8, vaf=90.0, vaf_measured=60.0, gains={"k_phi_p": 30.0}, stderr={"k_phi_p": 1.0},
                       jacobian=None, bootstrap=None, poles=[-1.0 + 2j, -1.0 - 2j], speed=np.full(1000, 3.0),
                       fs=200.0, checks=checks)
    assert [f["code"] for f in v["flags"]] == ["not_stationary", "input_residual_correlation"]
    assert v["checks"] is not checks and v["checks"] == checks
    assert "input_residual_steer 9 > 3.5" in v["flags"][1]["message"]
    none = quality.assess(n_pulses=8, vaf=90.0, vaf_measured=60.0, gains={}, stderr={}, jacobian=None,
                          bootstrap=None, poles=[-1.0], speed=np.full(1000, 3.0), fs=200.0,
                          checks={"halves": {"statistic": None, "threshold": 3.5, "passed": None}})
    assert none["ok"]


@pytest.fixture(scope="module")
def run105():
    from bikeid_core.data.loader import load_run
    try:
        return load_run(105)
    except FileNotFoundError:
        pytest.skip("run 105 not available")


@pytest.fixture(scope="module")
def identified105(run105):
    return pipeline.identify(run105, model=FOUR_GAINS, n_boot=0, keep_traces=False)


def test_run105_checks_in_the_verdict(identified105):
    checks = identified105.quality["checks"]
    assert set(checks) == set(adequacy.CHECKS)
    for c in checks.values():
        assert set(c) >= {"statistic", "threshold", "passed"}
    # the finding of the adequacy chapter: the two parts of run 105 disagree
    assert checks["halves"]["passed"] is False
    assert "not_stationary" in [f["code"] for f in identified105.quality["flags"]]
    # ... and the direct and the efficient (Whittle) gains disagree beyond their sampling error
    assert checks["estimator_contrast"]["passed"] is False
    assert "model_inadequate" in [f["code"] for f in identified105.quality["flags"]]
    assert len(checks["input_residual_roll"]["lags_s"]) == 51


@pytest.mark.parametrize("misuse", ["swapped", "negated"])
def test_misuse_fails_a_check_clearly(run105, misuse):
    """Roll and steer swapped, or the force negated (issue 25, item 8): the input-residual check
    fails by more than twice its threshold."""
    if misuse == "swapped":
        bad = dataclasses.replace(run105, roll_angle=run105.steer_angle, steer_angle=run105.roll_angle,
                                  roll_rate=run105.steer_rate, steer_rate=run105.roll_rate)
    else:
        bad = dataclasses.replace(run105, pull_force=-run105.pull_force)
    res = pipeline.identify(bad, n_boot=0, keep_traces=False)
    checks = res.quality["checks"]
    worst = max(checks["input_residual_roll"]["statistic"], checks["input_residual_steer"]["statistic"])
    assert worst > 2 * adequacy.CROSS_MAX_Z
    assert "input_residual_correlation" in [f["code"] for f in res.quality["flags"]]


def test_matched_synthetic_run_passes(run105):
    gains = {"k_phi_p": 34.2, "k_phi_d": 32.4, "k_delta_i": 88.1, "k_delta_d": -3.16}
    run = synthetic.simulate_run(3.17, gains, remnant_scale=1.0, seed=7, duration=58.7, remnant_kind="torque")
    res = pipeline.identify(run, model=FOUR_GAINS, n_boot=0, keep_traces=False, n_starts=1)
    assert all(c["passed"] for c in res.quality["checks"].values()), res.quality["checks"]
