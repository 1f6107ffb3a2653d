"""The one-call identification: known-truth recovery, settings, validation of the run."""
import dataclasses
import json
import pickle

import numpy as np
import pytest

from bikeid_core import __version__
from bikeid_core.data import registry
from bikeid_core.ident import fir, synthetic
from bikeid_core.ident import pipeline
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.thesis import printed

# the thesis's selected delay-free model of run 105 (Table 4-1) as the known truth
TRUE = printed.free_gains(printed.selected_row(105)[0])
BENCH = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}


@pytest.fixture(scope="module")
def recovered():
    """Noise-free synthetic run (run 105's bicycle, 30 s), identified with the default chain."""
    if 105 not in registry.available_runs():
        pytest.skip("run 105 not available (set BIKEID_DATA_DIR)")
    run = synthetic.simulate_run(3.2, TRUE, remnant_scale=0.0, duration=30.0, seed=0)
    return run, pipeline.identify(run, method="two-stage", n_boot=2)


def test_noise_free_synthetic_run_recovers_its_gains(recovered):
    run, res = recovered
    assert res.free == tuple(TRUE)                 # the reduction finds the true structure
    for name, value in TRUE.items():
        assert res.gains[name] == pytest.approx(value, rel=0.01), name
    assert res.metadata["true_gains"] == run.metadata["true_gains"]
    assert res.stable and res.vaf > 99.5


def test_record_is_json_ready_with_settings(recovered):
    _, res = recovered
    d = json.loads(json.dumps(res.to_dict()))
    assert d["method"] == d["settings"]["method"] == "two-stage"
    assert d["settings"]["fir_window"] == "thesis" and d["settings"]["fir_taper"] == [448, 704]
    assert set(d["ci95"]) == set(TRUE) and d["ci95_kind"] == "bootstrap_percentile"
    assert d["ci95"] == d["ci95_bootstrap"]                         # the two-stage method's recommendation
    assert d["quality"] == {"ok": True, "flags": []}
    # one name for the speed: the model's (kept samples) and the record's mean, named apart
    assert d["speed"] == res.speed and "record_mean_speed" in d["metadata"] and "mean_speed" not in d["metadata"]
    assert d["settings"]["package_version"] == __version__
    assert d["settings"]["seeds"] == [0, 1, 2] and d["settings"]["boot_seed"] == 2011
    assert d["settings"]["H_fw"] == list(printed.H_FW_EQ_3_1)
    assert set(d["gains"]) == set(d["stderr_jacobian"]) == set(d["stderr_bootstrap"]) == set(TRUE)
    assert set(d["all_gains"]) == set(GAIN_NAMES)
    assert len(d["poles"]) == res.poles.size and "traces" not in d
    assert d["sequence"][d["selected"]]["free"] == list(TRUE)
    lo, hi = d["ci95_jacobian"]["k_phi_p"]
    assert lo < d["gains"]["k_phi_p"] < hi
    assert pickle.loads(pickle.dumps(res)).gains == res.gains    # crosses process boundaries


def test_fixed_structure_and_delay_models():
    run = synthetic.simulate_run(3.0, BENCH, bicycle="benchmark", remnant_scale=0.0, duration=14.0)
    res = pipeline.identify(run, method="two-stage", model=("k_delta_d", "k_phi_p", "k_phi_d", "k_delta_i"),
                            n_boot=0, n_starts=1, keep_traces=False)
    assert res.free == tuple(BENCH)                                   # GAIN_NAMES order
    assert res.stderr_bootstrap == dict.fromkeys(BENCH) and res.traces == {}
    pade = pipeline.identify(run, method="two-stage", model=tuple(BENCH), delay="pade", n_boot=0, n_starts=1,
                             keep_traces=False)
    assert pade.settings["delay"] == "pade" and pade.settings["tau_d"] == 0.03
    assert pade.poles.size == res.poles.size + 2                       # second-order Pade states


def _bad(**changes):
    run = synthetic.simulate_run(3.0, BENCH, bicycle="benchmark", remnant_scale=0.0, duration=20.0)
    return dataclasses.replace(run, **changes)


@pytest.mark.parametrize("changes, match", [
    ({"fs": 100.0}, "sample rate is 100.0 Hz"),
    ({"pull_force": np.zeros(4000)}, "no pull-force pulse"),
    ({"steer_angle": np.r_[np.zeros(100), np.nan, np.zeros(3899)]}, "steer_angle must be finite"),
    ({"forward_speed": np.full(4000, 0.3), "mean_speed": 0.3}, "below 0.5 m/s"),
])
def test_runs_the_chain_cannot_use(changes, match):
    with pytest.raises(ValueError, match=match):
        pipeline.identify(_bad(**changes), n_boot=0)


@pytest.mark.parametrize("kwargs, match", [
    ({"model": "tiny"}, "model must be one of"),
    ({"model": ("k_phi_p", "k_phi_x")}, "unknown"),
    ({"delay": "long"}, "delay must be one of"),
    ({"n_boot": -1}, "n_boot"),
    ({"method": "one-stage"}, "method must be one of"),
    ({"fir_window": "long"}, "fir_window must be one of"),
])
def test_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        pipeline.identify(_bad(), **kwargs)


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        pipeline.identify(tmp_path / "nothing.mat")


def test_both_methods_recover_a_noise_free_run():
    run = synthetic.simulate_run(3.0, BENCH, bicycle="benchmark", remnant_scale=0.0, duration=30.0)
    for method in pipeline.METHODS:
        res = pipeline.identify(run, method=method, model=tuple(BENCH), n_boot=0, n_starts=1, keep_traces=False)
        assert res.method == method == res.to_dict()["method"]
        assert res.stable and set(res.ci95) == set(BENCH) and res.ci95_kind
        tol = 0.05 if method == "two-stage" else 0.005   # the two-stage gains carry the FIR window's bias
        for name, value in BENCH.items():
            assert res.gains[name] == pytest.approx(value, rel=tol), (method, name)


def test_auto_fir_window_follows_the_loop():
    run = synthetic.simulate_run(3.0, BENCH, bicycle="benchmark", remnant_scale=0.0, duration=60.0)
    res = pipeline.identify(run, method="two-stage", model=tuple(BENCH), n_boot=0, n_starts=1, keep_traces=False,
                            fir_window="auto")
    rounds = res.settings["fir_window_rounds"]
    assert 1 <= len(rounds) <= fir.ADAPT_ROUNDS
    last = [fir.LAGS[1]] + [r["lags"][1] for r in rounds]
    assert all(abs(b - a) > fir.ADAPT_REL_CHANGE * a for a, b in zip(last, last[1:]))   # each refit moved it
    sigma = rounds[-1]["slowest_pole_real"]
    a, b = res.settings["fir_taper"]
    assert b / 200.0 == pytest.approx(np.log(100) / -sigma, abs=1 / 200.0)   # taper ends at 1 % decay
    assert (b - a, res.settings["fir_lags"][1] - b) == (256, 64)             # the thesis's taper shape
    # the rounds stopped because the final loop's window is within ADAPT_REL_CHANGE of the one used
    i0, i1 = res.metadata["kept_samples"]
    proposal = fir.window_for_poles(res.poles, 200.0, i1 - i0).lags[1]
    assert 0 < abs(proposal - last[-1]) <= fir.ADAPT_REL_CHANGE * last[-1]
    assert res.settings["fir_window_rule"] == {"rel_change": fir.ADAPT_REL_CHANGE, "max_rounds": fir.ADAPT_ROUNDS,
                                               "converged": True}