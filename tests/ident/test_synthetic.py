"""Synthetic runs: the force, the remnant, the file format and the true gains."""
import dataclasses

import numpy as np
import pytest
import scipy.io

from bikeid_core.data import loader
from bikeid_core.data.preprocess import preprocess
from bikeid_core.ident import synthetic
from bikeid_core.ident import fir
from bikeid_core.ident import metrics
from bikeid_core.ident.pulses import pulse_statistics
from bikeid_core.ident.output_error import simulate_steer
from bikeid_core.ident.problem import FitProblem
from bikeid_core.models import loop, whipple
from bikeid_core.models.rider import GAIN_NAMES, RiderGains, RiderModel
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
    stats = pulse_statistics(w, 200.0)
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
    v = synthetic.noise_with_psd(f, psd, 200 * 600, 200.0, seed=3)
    f2, p2 = metrics.remnant_spectrum(v, 200.0, nperseg=2048)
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


# --------------------------------------------------------------------------- remnant kinds

def test_output_kind_is_the_default_and_is_noise_on_the_angles():
    """remnant_kind="output" (the default): the clean loop plus remnant(...) drawn from the second
    spawned seed, exactly as before the torque kind existed; the torque is noise-free."""
    _run_105()
    a = synthetic.simulate_run(3.2, TRUE, remnant_scale=1.0, duration=30.0, seed=2)
    b = synthetic.simulate_run(3.2, TRUE, remnant_scale=1.0, duration=30.0, seed=2, remnant_kind="output")
    clean = synthetic.simulate_run(3.2, TRUE, remnant_scale=0.0, duration=30.0, seed=2)
    for name in ("roll_angle", "steer_angle", "steer_torque", "pull_force"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    f, psd = synthetic.remnant_model()
    _, seed_remnant = np.random.SeedSequence(2).spawn(2)
    v = synthetic.noise_with_psd(f, psd, a.n_samples, 200.0, seed=np.random.default_rng(seed_remnant).integers(2**63))
    np.testing.assert_array_equal(a.roll_angle, clean.roll_angle + v[:, 0])
    np.testing.assert_array_equal(a.steer_angle, clean.steer_angle + v[:, 1])
    np.testing.assert_array_equal(a.steer_torque, clean.steer_torque)
    assert a.metadata["remnant_kind"] == "output" and "torque_remnant" not in a.metadata


def test_correlated_noise_has_the_requested_cross_spectrum():
    f = np.linspace(0.0, 100.0, 201)
    S = np.zeros((f.size, 2, 2), complex)
    S[:, 0, 0] = np.where(f < 2.0, 1e-2, 1e-5)
    S[:, 1, 1] = 4e-3
    S[:, 1, 0] = np.where(f < 2.0, 0.5 * np.sqrt(4e-5) * np.exp(0.7j), 0.0)
    S[:, 0, 1] = S[:, 1, 0].conj()
    x = synthetic.correlated_noise(f, S, 200 * 600, 200.0, seed=4)
    f2, S2 = synthetic.cross_spectrum(x, 200.0, 2048)
    low = (f2 > 0.3) & (f2 < 1.5)
    assert np.median(S2[low, 0, 0].real) == pytest.approx(1e-2, rel=0.1)
    assert np.median(S2[low, 1, 1].real) == pytest.approx(4e-3, rel=0.1)
    assert np.median(np.abs(S2[low, 1, 0])) == pytest.approx(0.5 * np.sqrt(4e-5), rel=0.15)
    assert np.median(np.angle(S2[low, 1, 0])) == pytest.approx(0.7, abs=0.1)


def test_remnant_response_is_the_loop_from_the_torques():
    """A sinusoidal steer torque through the simulated loop has the amplitude of remnant_response."""
    from bikeid_core.models import loop, whipple

    bike = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())
    theta = np.array([TRUE.get(n, 0.0) for n in GAIN_NAMES])
    n, fs, f0 = 12000, 200.0, 1.0
    p = FitProblem(bike, 3.0, printed.H_FW_EQ_3_1, np.zeros(n), np.zeros(n), fs)
    t = np.arange(n) / fs
    nT = np.column_stack([np.sin(2 * np.pi * f0 * t), np.zeros(n)])
    y = synthetic._torque_response(p, theta, nT)
    H = synthetic.remnant_response(p, theta, [f0])[0]
    late = t > 40.0
    for i in range(2):
        assert y[late, i].std() * np.sqrt(2) == pytest.approx(abs(H[i, 0]), rel=2e-3)


@pytest.fixture(scope="module")
def torque_model():
    _run_105()
    return synthetic.torque_remnant_model()


def test_torque_remnant_gives_run_105_remnant(torque_model):
    """Run 105's loop driven by the torque remnant: the angle remnant's auto- and cross-spectra are
    run 105's. Tolerance: over 0.2-4 Hz, the variance ratio of each channel within 10 % and the median
    ratio of the PSDs and of |cross-spectrum| within 20 % (one 600 s realisation, Welch estimates with
    ~117 segments: a few percent of estimation noise)."""
    tm = torque_model
    gains = {g: v for g, v in tm["gains"].items() if v != 0.0}
    kw = dict(duration=600.0, seed=8)
    noisy = synthetic.simulate_run(tm["speed"], gains, remnant_kind="torque", torque_model=tm, **kw)
    clean = synthetic.simulate_run(tm["speed"], gains, remnant_scale=0.0, **kw)
    v = np.column_stack([noisy.roll_angle - clean.roll_angle, noisy.steer_angle - clean.steer_angle])
    f, S = synthetic.cross_spectrum(v, 200.0, tm["nperseg"])
    band = (f >= 0.2) & (f <= 4.0)
    for i in range(2):
        assert S[band, i, i].real.sum() / tm["S_v"][band, i, i].real.sum() == pytest.approx(1.0, abs=0.10)
        assert np.median(S[band, i, i].real / tm["S_v"][band, i, i].real) == pytest.approx(1.0, abs=0.20)
    assert np.median(np.abs(S[band, 0, 1]) / np.abs(tm["S_v"][band, 0, 1])) == pytest.approx(1.0, abs=0.20)
    assert min(tm["fraction_in_band"]) > 0.95
    # outside the torque band the remnant is run 105's too (the sensors' share, S_out), not zero
    for lo, hi in ((5.5, 20.0),):
        out = (f >= lo) & (f <= hi)
        for i in range(2):
            assert S[out, i, i].real.sum() / tm["S_v"][out, i, i].real.sum() == pytest.approx(1.0, abs=0.10)
    white = f >= synthetic.SENSOR_WHITE_HZ + 5.0      # held white at the level of SENSOR_WHITE_HZ
    for i in range(2):
        assert np.median(S[white, i, i].real) / tm["S_out"][-1, i, i].real == pytest.approx(1.0, abs=0.10)
    # inside the loop: the applied torque carries the remnant's response too
    assert noisy.steer_torque.std() > 1.2 * clean.steer_torque.std()
    md = noisy.metadata
    assert md["remnant_kind"] == "torque" and md["torque_remnant"]["band_hz"] == list(synthetic.TORQUE_BAND_HZ)


def test_outside_the_band_the_remnant_is_sensor_noise_and_leaves_the_torque_draw_alone(torque_model):
    """The floor is S_v outside TORQUE_BAND_HZ (zero inside), added to the angles only, from its own
    seed stream: the rider's torque remnant (and so the applied steer torque) is the draw it was
    without the floor, and the angles differ by noise with no power inside the band."""
    tm = torque_model
    f = tm["f"]
    inside = (f >= synthetic.TORQUE_BAND_HZ[0]) & (f <= synthetic.TORQUE_BAND_HZ[1])
    below = ~inside & (f < synthetic.SENSOR_WHITE_HZ)
    above = f >= synthetic.SENSOR_WHITE_HZ
    assert np.all(tm["S_out"][inside] == 0) and np.array_equal(tm["S_out"][below], tm["S_v"][below])
    assert np.all(tm["S_out"][above] == tm["S_v"][np.argmax(above)])
    no_floor = dict(tm, S_out=np.zeros_like(tm["S_out"]))
    kw = dict(remnant_kind="torque", duration=120.0, seed=5)
    a = synthetic.simulate_run(3.2, TRUE, torque_model=tm, **kw)
    b = synthetic.simulate_run(3.2, TRUE, torque_model=no_floor, **kw)
    np.testing.assert_array_equal(a.steer_torque, b.steer_torque)
    d = np.column_stack([a.roll_angle - b.roll_angle, a.steer_angle - b.steer_angle])
    fd, Sd = synthetic.cross_spectrum(d, 200.0, tm["nperseg"])
    mid = (fd >= 0.5) & (fd <= 4.5)
    hi = (fd >= 6.0) & (fd <= 60.0)
    for i in range(2):      # inside: Hann-window leakage only; outside: S_out's level
        assert Sd[mid, i, i].real.sum() < 1e-3 * tm["S_v"][mid, i, i].real.sum()
        assert Sd[hi, i, i].real.sum() / tm["S_out"][hi, i, i].real.sum() == pytest.approx(1.0, abs=0.15)
    md = a.metadata["torque_remnant"]
    assert md["rms_torque"] == b.metadata["torque_remnant"]["rms_torque"]
    assert md["rms_sensor_outside_band"][0] > 0 and b.metadata["torque_remnant"]["rms_sensor_outside_band"] == [0.0, 0.0]
    with pytest.raises(ValueError, match="S_out"):
        synthetic.simulate_run(3.2, TRUE, torque_model={k: v for k, v in tm.items() if k != "S_out"}, **kw)


def test_simulated_remnant_spectrum_is_the_simulated_remnant(torque_model):
    """At a speed and rider other than the reference, the predicted cross-spectrum of the remnant
    (torque through that loop plus the sensors' share) is what the simulation produces: over
    0.2-4 Hz and 6-40 Hz each channel's variance within 10 % and |cross-spectrum| median within
    15 % (one 600 s realisation, ~117 Welch segments)."""
    tm = torque_model
    gains = {"k_phi_p": 30.7, "k_phi_d": 22.2, "k_delta_i": 317.0, "k_delta_d": -3.55}   # ~ the 6 m/s riders
    kw = dict(duration=600.0, seed=11)
    noisy = synthetic.simulate_run(6.0, gains, remnant_kind="torque", torque_model=tm, remnant_scale=0.5, **kw)
    clean = synthetic.simulate_run(6.0, gains, remnant_scale=0.0, **kw)
    v = np.column_stack([noisy.roll_angle - clean.roll_angle, noisy.steer_angle - clean.steer_angle])
    f, S = synthetic.cross_spectrum(v, 200.0, tm["nperseg"])
    _, S_y = synthetic.simulated_remnant_spectrum(6.0, gains, tm, f, remnant_scale=0.5)
    assert S_y.shape == (f.size, 2, 2) and np.allclose(S_y, np.conj(np.transpose(S_y, (0, 2, 1))))
    for lo, hi in ((0.2, 4.0), (6.0, 40.0)):
        b = (f >= lo) & (f <= hi)
        for i in range(2):
            assert S[b, i, i].real.sum() / S_y[b, i, i].real.sum() == pytest.approx(1.0, abs=0.10)
        assert np.median(np.abs(S[b, 0, 1]) / np.abs(S_y[b, 0, 1])) == pytest.approx(1.0, abs=0.15)
    with pytest.raises(ValueError, match="S_out"):
        synthetic.simulated_remnant_spectrum(6.0, gains, {"f": tm["f"], "S_n": tm["S_n"]})


def test_torque_remnant_seeded_and_recorded_in_the_file(torque_model, tmp_path):
    kw = dict(remnant_kind="torque", torque_model=torque_model, duration=30.0)
    a = synthetic.simulate_run(3.2, TRUE, seed=3, **kw)
    b = synthetic.simulate_run(3.2, TRUE, seed=3, **kw)
    c = synthetic.simulate_run(3.2, TRUE, seed=4, **kw)
    np.testing.assert_array_equal(a.roll_angle, b.roll_angle)
    np.testing.assert_array_equal(a.steer_torque, b.steer_torque)
    assert not np.array_equal(a.roll_angle, c.roll_angle)
    half = synthetic.simulate_run(3.2, TRUE, seed=3, remnant_scale=0.5, **kw)
    clean = synthetic.simulate_run(3.2, TRUE, seed=3, remnant_scale=0.0, duration=30.0)
    np.testing.assert_allclose(half.steer_angle - clean.steer_angle, 0.5 * (a.steer_angle - clean.steer_angle),
                               rtol=0, atol=1e-12)
    path = synthetic.write_run(a, tmp_path / "torque.mat")
    assert synthetic.read_metadata(path)["remnant_kind"] == "torque"
    with pytest.raises(ValueError, match="remnant_kind"):
        synthetic.simulate_run(3.2, TRUE, remnant_kind="input", duration=30.0)


# --------------------------------------------------------------------------- the FIR chapter's known truth
def test_simulated_pulse_run_known_truth_and_seed():
    G = loop.closed_loop(whipple.thesis_model(), 3.2, RiderModel(RiderGains(**printed.free_gains(printed.selected_row(105)[0]))), printed.H_FW_EQ_3_1)
    a = synthetic.simulated_pulse_run(G, n=4000, seed=5)
    b = synthetic.simulated_pulse_run(G, n=4000, seed=5)
    np.testing.assert_array_equal(a.w, b.w)
    np.testing.assert_array_equal(a.noise, b.noise)
    assert not np.array_equal(a.w, synthetic.simulated_pulse_run(G, n=4000, seed=6).w)
    assert a.w.max() <= 0 and a.w.min() < -100  # pulls to the left
    np.testing.assert_allclose(a.y_true.std(axis=0) / a.noise.std(axis=0), 1.5, rtol=1e-12)
    t_h, h = loop.impulse_response(G, 200.0, 3.84)
    np.testing.assert_array_equal(a.h_true, h[:, :2, 0])
    np.testing.assert_allclose(a.y_noisy, a.y_true + a.noise)
    np.testing.assert_allclose(a.y_true, loop.simulate(G, a.w, 200.0)[:, :2])


def test_simulated_pulse_run_bad_input():
    G = loop.closed_loop(whipple.thesis_model(), 3.2, RiderModel(RiderGains(**printed.free_gains(printed.selected_row(105)[0]))), printed.H_FW_EQ_3_1)
    with pytest.raises(ValueError, match="snr"):
        synthetic.simulated_pulse_run(G, snr=0.0)
    with pytest.raises(ValueError, match="n must be"):
        synthetic.simulated_pulse_run(G, n=1000)
