"""Synthetic runs: the force, the remnant, the file format and the true gains."""
import dataclasses

import numpy as np
import pytest
import scipy.io

from bikeid_core.data import loader
from bikeid_core.data.preprocess import preprocess
from bikeid_core.ident import synthetic
from bikeid_core.ident import fir
from bikeid_core.ident.output_error import simulate_steer
from bikeid_core.ident.problem import FitProblem
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.models.whipple import PARAMETER_NAMES
from bikeid_core.thesis import printed

TRUE = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}


def _run_105():
    try:
        return loader.load_run(105)
    except FileNotFoundError:
        pytest.skip("run 105 not available (set BIKEID_DATA_DIR)")


def test_pulse_train_like_run_105_and_preprocessing_keeps_it_whole():
    w, pulses = synthetic.pulse_train(60.0, 200.0, seed=4)
    stats = fir.pulse_statistics(w, 200.0)
    assert len(pulses) == len(stats["pulses"]) >= 6
    assert np.all(w <= 0.0)
    assert np.all((stats["peak"] >= synthetic.PULSE_PEAK_N[0] * 0.95) & (stats["peak"] <= synthetic.PULSE_PEAK_N[1]))
    assert np.all((stats["spacing"] >= synthetic.PULSE_SPACING_S[0] - 0.1) & (stats["spacing"] <= synthetic.PULSE_SPACING_S[1] + 0.1))
    quiet = int(synthetic.QUIET_S * 200)
    assert not w[:quiet].any() and not w[-quiet:].any()
    run = synthetic.simulate_run(3.0, TRUE, bicycle="benchmark", remnant_scale=0.0, duration=60.0, seed=4)
    pre = preprocess(run)
    # nothing truncated, the drift line is zero: the fit sees exactly the simulated force
    assert (pre.i_start, pre.i_stop) == (0, run.n_samples)
    assert pre.drift == (0.0, 0.0)
    np.testing.assert_array_equal(pre.w, run.pull_force)


def test_seeds_are_deterministic_and_independent():
    a = synthetic.simulate_run(3.0, TRUE, bicycle="benchmark", remnant_scale=0.0, duration=20.0, seed=1)
    b = synthetic.simulate_run(3.0, TRUE, bicycle="benchmark", remnant_scale=0.0, duration=20.0, seed=1)
    c = synthetic.simulate_run(3.0, TRUE, bicycle="benchmark", remnant_scale=0.0, duration=20.0, seed=2)
    np.testing.assert_array_equal(a.steer_angle, b.steer_angle)
    assert not np.array_equal(a.pull_force, c.pull_force)


def test_noise_free_run_is_the_fit_model():
    """The steer angle is exactly the fit's simulation of the true gains (same model)."""
    run = synthetic.simulate_run(3.0, TRUE, bicycle="benchmark", remnant_scale=0.0, duration=20.0)
    assert run.metadata["true_gains"] == {n: TRUE.get(n, 0.0) for n in GAIN_NAMES}
    from bikeid_core.models import loop, whipple

    p = FitProblem(whipple.WhippleModel.from_parameters(run.parameters), 3.0, printed.H_FW_EQ_3_1,
                       run.pull_force, np.zeros(run.n_samples), 200.0)
    np.testing.assert_allclose(run.steer_angle, simulate_steer(p, [TRUE.get(n, 0.0) for n in GAIN_NAMES]),
                               rtol=0, atol=1e-15)


def test_remnant_has_the_requested_spectrum():
    f = np.linspace(0.0, 100.0, 201)
    psd = np.where(f < 2.0, 1e-3, 1e-6)
    v = synthetic.remnant(f, psd, 200 * 600, 200.0, seed=3)
    f2, p2 = fir.remnant_spectrum(v, 200.0, nperseg=2048)
    low = (f2 > 0.3) & (f2 < 1.5)
    high = (f2 > 5) & (f2 < 50)
    assert np.median(p2[low]) == pytest.approx(1e-3, rel=0.15)
    assert np.median(p2[high]) == pytest.approx(1e-6, rel=0.15)
    assert v.var() == pytest.approx(np.trapezoid(psd, f), rel=0.1)


def test_remnant_of_run_105_scaled():
    run105 = _run_105()
    res = fir.identify_run(preprocess(run105))
    clean = synthetic.simulate_run(3.2, TRUE, remnant_scale=0.0, duration=60.0, seed=5)
    noisy = synthetic.simulate_run(3.2, TRUE, remnant_scale=1.0, duration=60.0, seed=5)
    half = synthetic.simulate_run(3.2, TRUE, remnant_scale=0.5, duration=60.0, seed=5)
    v = noisy.steer_angle - clean.steer_angle
    assert v.std() == pytest.approx(res.remnant_steer.std(), rel=0.25)
    np.testing.assert_allclose(half.steer_angle - clean.steer_angle, 0.5 * v, atol=1e-12)
    assert clean.parameters == run105.parameters     # bicycle "run105": the file's parameters


def test_written_file_has_the_export_format(tmp_path):
    run = synthetic.simulate_run(3.0, TRUE, bicycle="benchmark", remnant_scale=0.0, duration=20.0, run_id=7)
    path = synthetic.write_run(run, tmp_path / "any name.mat")
    raw = scipy.io.loadmat(path, squeeze_me=True)
    expected = {*loader.REQUIRED_SIGNALS, *loader.OPTIONAL_SIGNALS, *PARAMETER_NAMES,
                "RunID", "Rider", "Bicycle", "Maneuver", "Environment", "DateTime", "NISampleRate"}
    assert expected <= set(raw)
    assert int(raw["NISampleRate"]) == 200
    back = loader.load_file(path)
    assert back.run_id == 7 and back.fs == 200.0 and back.n_samples == 4000
    np.testing.assert_array_equal(back.steer_angle, run.steer_angle)
    np.testing.assert_array_equal(back.pull_force, run.pull_force)
    meta = synthetic.read_metadata(path)
    assert meta["true_gains"]["k_phi_d"] == 25.0 and meta["bicycle"] == "benchmark"
    # never overwritten without being asked; nothing half-written on refusal
    before = path.read_bytes()
    with pytest.raises(FileExistsError):
        synthetic.write_run(dataclasses.replace(run, run_id=8), path)
    assert path.read_bytes() == before
    synthetic.write_run(dataclasses.replace(run, run_id=8), path, overwrite=True)
    assert loader.load_file(path).run_id == 8
    assert sorted(p.name for p in tmp_path.iterdir()) == ["any name.mat"]


def test_measured_run_has_no_synthetic_metadata():
    run105 = _run_105()
    assert synthetic.read_metadata(run105.path) is None


@pytest.mark.parametrize("kwargs, match", [
    ({"speed": 0.2}, "speed must be in"),
    ({"gains": {"k_phi_x": 1.0}}, "unknown name"),
    ({"gains": {"k_phi_p": float("nan")}}, "finite"),
    ({"gains": {"k_phi_p": 1.0}}, "do not stabilise"),
    ({"remnant_scale": -1.0}, "remnant_scale"),
    ({"duration": 5.0}, "duration"),
    ({"bicycle": "davis"}, "bicycle must be one of"),
])
def test_bad_arguments(kwargs, match):
    args = {"speed": 3.0, "gains": TRUE, "bicycle": "benchmark", "remnant_scale": 0.0, "duration": 20.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        synthetic.simulate_run(args.pop("speed"), args.pop("gains"), **args)
