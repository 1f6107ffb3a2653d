"""The quality verdict: a run the chain should not be trusted on is flagged, run 105 is clean."""
import dataclasses

import numpy as np
import pytest

from bikeid_core.data import registry
from bikeid_core.ident import pipeline, quality, synthetic

BENCH = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}
RUN105_GAINS = {"k_phi_p": 36.8, "k_phi_d": 33.0, "k_delta_i": 89.5, "k_delta_d": -3.25}
CLEAN = dict(n_pulses=8, vaf=94.0, vaf_measured=60.0, gains={"k_phi_p": 36.8}, stderr={"k_phi_p": 0.15},
             jacobian=None, bootstrap={"n_boot": 20, "n_unstable": 0, "n_runaway": 0,
                                       "robust_std": {"k_phi_p": 3.4}},
             poles=[-1.16 + 2.6j, -1.16 - 2.6j, -22.8], speed=np.full(2000, 3.17), fs=200.0, fir_window_s=3.52)


def _codes(**changes):
    return [f["code"] for f in quality.assess(**dict(CLEAN, **changes))["flags"]]


def test_each_check_can_fire_and_a_clean_fit_passes():
    assert quality.assess(**CLEAN) == {"ok": True, "flags": [], "checks": {}}
    assert _codes(n_pulses=1) == ["few_pulses"]
    assert _codes(vaf=30.0) == ["low_vaf"] and _codes(vaf_measured=5.0) == ["low_vaf"]
    assert _codes(stderr={"k_phi_p": 40.0}) == ["gains_undetermined"]
    assert _codes(stderr={"k_phi_p": None}) == ["gains_undetermined"]
    assert _codes(jacobian=np.column_stack([np.arange(9.0), 2 * np.arange(9.0)])) == ["gains_undetermined"]
    assert _codes(bootstrap=dict(CLEAN["bootstrap"], n_runaway=7)) == ["bootstrap_runaway"]
    assert _codes(speed=np.r_[np.full(1200, 3.2), np.zeros(800)]) == ["speed_not_steady"]
    assert _codes(poles=[0.3, -2.0]) == ["unstable_loop"]
    assert _codes(poles=[-0.26 + 4.6j, -0.26 - 4.6j]) == ["loop_slower_than_window"]   # the 2.2 m/s loop
    assert _codes(poles=[-0.26 + 4.6j, -0.26 - 4.6j], fir_window_s=None) == []         # direct: no window
    assert set(_codes(n_pulses=0, vaf=0.0)) <= set(quality.CODES)


def test_summary_for_the_table():
    assert quality.summary(quality.assess(**CLEAN)) == "ok"
    assert quality.summary(quality.assess(**dict(CLEAN, n_pulses=1, vaf=1.0))) == "few_pulses;low_vaf"


def test_single_pulse_run_is_flagged():
    if 105 not in registry.available_runs():
        pytest.skip("run 105 not available (its remnant spectrum)")
    run = synthetic.simulate_run(3.2, RUN105_GAINS, remnant_scale=1.0, duration=14.0, seed=3)
    assert len(run.metadata["pulses"]) == 1
    res = pipeline.identify(run, method="two-stage", model="full", n_boot=6, keep_traces=False)
    codes = [f["code"] for f in res.quality["flags"]]
    assert not res.quality["ok"] and "few_pulses" in codes and "gains_undetermined" in codes
    assert res.to_dict()["quality"] == res.quality


def test_treadmill_that_stops_is_flagged():
    run = synthetic.simulate_run(3.0, BENCH, bicycle="benchmark", remnant_scale=0.0, duration=60.0)
    v = run.forward_speed.copy()
    v[int(0.6 * v.size):] = 0.0                         # the treadmill stops for the last 40 %
    stops = dataclasses.replace(run, forward_speed=v, mean_speed=float(v.mean()))
    res = pipeline.identify(stops, method="two-stage", model=tuple(BENCH), n_boot=0, n_starts=1,
                            keep_traces=False)
    assert "speed_not_steady" in [f["code"] for f in res.quality["flags"]]
    steady = pipeline.identify(run, method="two-stage", model=tuple(BENCH), n_boot=0, n_starts=1,
                               keep_traces=False)
    assert "speed_not_steady" not in [f["code"] for f in steady.quality["flags"]]
