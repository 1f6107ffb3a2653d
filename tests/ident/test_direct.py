"""The direct closed-loop method (ident.direct): known truth, exact Jacobian, intervals, bad input."""
import dataclasses

import numpy as np
import pytest

from bikeid_core.data.loader import Run
from bikeid_core.data.preprocess import preprocess
from bikeid_core.data.published import read_schwab2013
from bikeid_core.design.validation import truth_by_speed
from bikeid_core.models.rider import FOUR_GAINS
from bikeid_core.ident import direct, output_error, synthetic
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.models.statespace import UnstableLoopError

IDX = [GAIN_NAMES.index(n) for n in FOUR_GAINS]


@pytest.fixture(scope="module")
def truth():
    return truth_by_speed(read_schwab2013())


def _problem(speed, gains, remnant_scale=0.0, seed=3, duration=30.0, **kw):
    run = synthetic.simulate_run(speed, gains, remnant_scale=remnant_scale, seed=seed, duration=duration)
    pre = preprocess(run)
    true = np.array([gains.get(n, 0.0) for n in GAIN_NAMES])
    return direct.problem_from_preprocessed(pre, run.parameters, speed=pre.mean_speed, **kw), true


@pytest.fixture(scope="module")
def noisy(truth):
    """A 4.3 m/s run with run 105's remnant, fitted once."""
    t = truth[4.3]
    p, true = _problem(t["speed"], t["gains"], remnant_scale=1.0, seed=5, duration=40.0)
    return p, true, direct.fit_gains(p, true, FOUR_GAINS)


@pytest.mark.parametrize("group", [2.2, 7.4])
def test_noise_free_recovery_from_a_random_start(truth, group):
    t = truth[group]
    p, true = _problem(t["speed"], t["gains"])
    g0 = direct.initial_gains(p, 0, FOUR_GAINS)
    r = direct.fit_gains(p, g0, FOUR_GAINS)
    rel = np.abs(r.gains[IDX] - true[IDX]) / np.abs(true[IDX])
    assert rel.max() < 1e-4, rel               # target < 0.5 %; noise-free it is exact
    assert r.method == "direct" and r.stable and r.free == FOUR_GAINS
    assert r.vaf_fir == r.vaf_measured and r.vaf_fir > 99.999 and r.vaf_roll > 99.999
    assert r.residual.shape == (2 * p.n_samples,) and r.jacobian.shape == (2 * p.n_samples, 4)
    assert np.all(direct.loop_poles(p, r.gains).real < 0)


@pytest.mark.parametrize("delay", ["pade", "exact"])
def test_noise_free_recovery_with_a_delay(truth, delay):
    t = truth[3.2]
    p0, true = _problem(t["speed"], t["gains"], duration=20.0, delay=delay, tau_d=0.03)
    y = direct.simulate_angles(p0, true)
    p = p0.with_(roll=y[:, 0], steer=y[:, 1])
    r = direct.fit_gains(p, true * np.where(true != 0, 1.1, 0.0), FOUR_GAINS)
    assert np.allclose(r.gains, true, rtol=1e-5, atol=0)


@pytest.mark.parametrize("delay,free", [("none", FOUR_GAINS), ("pade", ("k_phi_p", "k_phi_dd", "k_delta_i")),
                                        ("exact", ("k_phi_d", "k_delta_p", "k_delta_d"))])
def test_jacobian_matches_central_differences(truth, delay, free):
    t = truth[3.2]
    p, true = _problem(t["speed"], t["gains"], remnant_scale=0.0, duration=30.0, delay=delay, tau_d=0.03)
    p = p.with_(noise_std=(0.01, 0.002))
    g = true.copy()
    rows = np.array([GAIN_NAMES.index(n) for n in free])
    assert output_error._steer_sensitivities(p.model, g, rows, True, outputs=(0, 1)) is not None  # the exact path
    J = direct.jacobian(p, g, free)
    Jn = np.empty_like(J)
    for j, name in enumerate(free):
        i = GAIN_NAMES.index(name)
        h = 1e-5 * max(abs(g[i]), 1.0)
        gp, gm = g.copy(), g.copy()
        gp[i] += h
        gm[i] -= h
        Jn[:, j] = (direct.residual(p, gp) - direct.residual(p, gm)) / (2 * h)
    scale = np.abs(Jn).max(axis=0)
    assert np.all(np.abs(J - Jn).max(axis=0) < 1e-5 * scale)


def test_two_output_sensitivities_agree_with_the_steer_path(truth):
    t = truth[3.2]
    p, true = _problem(t["speed"], t["gains"], duration=30.0)
    rows = np.array(IDX)
    S1 = output_error._steer_sensitivities(p.model, true, rows, True)
    S2 = output_error._steer_sensitivities(p.model, true, rows, True, outputs=(0, 1))
    assert S2.shape == (p.n_samples, 2, 4)
    assert np.allclose(S2[:, 1, :], S1, rtol=1e-12, atol=1e-14 * np.abs(S1).max())


def test_model_means_are_removed_and_the_start_is_at_rest(truth):
    t = truth[2.2]
    p, true = _problem(t["speed"], t["gains"], duration=15.0)
    y = direct.simulate_angles(p, true)
    assert np.abs(y.mean(axis=0)).max() < 1e-15
    y_raw = direct.simulate_angles(p.with_(remove_mean=False), true)
    assert np.allclose(y_raw - y_raw.mean(axis=0), y, atol=1e-15)
    assert np.abs(y_raw[:100]).max() < 1e-12                 # at rest before the first pulse (6 s)
    assert p.settings()["initial_state"] == "rest" and p.settings()["method"] == "direct"


def test_cost_ranks_fits_with_data_fixed_weights(noisy):
    p, true, r = noisy
    # the fit's own weighted residual is ~N whatever the fit; the reported cost is comparable
    assert np.isclose(r.cost, 0.5 * p.n_samples * (2 - r.vaf_fir / 100 - r.vaf_roll / 100), rtol=1e-9)
    worse = direct.fit_gains(p, true, ("k_phi_p", "k_phi_d"), fixed={"k_delta_i": 150.0, "k_delta_d": -3.5})
    assert worse.cost > r.cost
    assert 0.5 * float(worse.residual @ worse.residual) < 1.01 * p.n_samples


def test_weights_are_the_residual_rms_per_channel(noisy):
    p, _, r = noisy
    assert r.noise_std is not None and len(r.noise_std) == 2
    e = r.residual.reshape(2, -1)
    assert np.allclose(np.sqrt(np.mean(e**2, axis=1)), 1.0, rtol=0.02)    # unit variance per channel
    assert 60.0 < r.vaf_fir < 100.0 and 60.0 < r.vaf_roll < 100.0


def test_intervals_are_well_formed_and_coloured_noise_widens_them(noisy):
    p, true, r = noisy
    out = {k: direct.intervals(p, r, k) for k in direct.INTERVAL_KINDS}
    assert direct.RECOMMENDED_INTERVAL in direct.INTERVAL_KINDS
    for kind, ci in out.items():
        assert ci["kind"] == kind and isinstance(ci["method"], str)
        assert set(ci["stderr"]) == set(ci["ci95"]) == set(FOUR_GAINS)
        assert ci["covariance"].shape == (4, 4)
        for n, g in zip(r.free, r.theta):
            lo, hi = ci["ci95"][n]
            assert lo < g < hi and ci["stderr"][n] > 0
            assert np.isclose(hi - lo, 2 * 1.959963984540054 * ci["stderr"][n])
    for n in FOUR_GAINS:      # the remnant is coloured: the plain interval is several times too narrow
        assert out["newey_west"]["stderr"][n] > 2 * out["gauss_newton"]["stderr"][n]
        assert out["spectral"]["stderr"][n] > 2 * out["gauss_newton"]["stderr"][n]


def test_spectral_middle_is_the_white_noise_covariance_for_white_residuals():
    rng = np.random.default_rng(1)
    N, p = 4000, 3
    Jc = rng.standard_normal((2, N, p))
    E = np.vstack([2.0 * rng.standard_normal(N), 0.5 * rng.standard_normal(N)])
    Omega = direct._spectral_middle(Jc, E, 200.0, 1.0)
    expected = 4.0 * Jc[0].T @ Jc[0] + 0.25 * Jc[1].T @ Jc[1]
    assert np.allclose(Omega, expected, rtol=0.15, atol=0.1 * np.abs(expected).max())
    g = np.einsum("cnp,cn->np", Jc, E)
    assert np.allclose(direct._newey_west(g, 0), g.T @ g)


def test_block_bootstrap_is_seeded_and_well_formed(noisy):
    p, _, r = noisy
    b1 = direct.block_bootstrap(p, r, n_boot=3, block_length=400, seed=7)
    b2 = direct.block_bootstrap(p, r, n_boot=3, block_length=400, seed=7)
    assert b1["kind"] == "bootstrap" and b1["gains"].shape == (3, 8)
    assert np.array_equal(b1["gains"], b2["gains"], equal_nan=True)
    assert set(b1["ci95"]) == set(b1["stderr"]) == set(FOUR_GAINS)
    assert b1["n_unstable"] == 0 and not np.allclose(b1["gains"][0], r.gains)


def test_bad_input(truth, noisy):
    p, true, r = noisy
    with pytest.raises(ValueError, match="roll"):
        p.with_(roll=np.zeros(p.n_samples - 1))
    with pytest.raises(ValueError, match="noise_std"):
        p.with_(noise_std=(0.01, -1.0))
    with pytest.raises(ValueError, match="v must be"):
        p.with_(v=0.0)
    with pytest.raises(ValueError, match="delay"):
        p.with_(delay="lag")
    with pytest.raises(ValueError, match="theta0"):
        direct.fit_gains(p, np.ones(3), FOUR_GAINS)
    with pytest.raises(ValueError, match="free"):
        direct.fit_gains(p, true, ("k_phi_q",))
    with pytest.raises(ValueError, match="unstable"):
        direct.fit_gains(p, np.zeros(8), FOUR_GAINS)
    with pytest.raises(ValueError, match="all zero"):
        direct.fit_gains(p.with_(roll=np.zeros(p.n_samples), steer=np.zeros(p.n_samples)), true, FOUR_GAINS)
    with pytest.raises(UnstableLoopError):
        direct.simulate_angles(p, np.zeros(8))
    with pytest.raises(ValueError, match="kind"):
        direct.intervals(p, r, "jackknife")
    with pytest.raises(ValueError, match="direct fit"):
        direct.intervals(p, dataclasses.replace(r, method="two-stage"))
    with pytest.raises(ValueError, match="does not belong"):
        direct.intervals(p.with_(w=p.w[:-1], roll=p.roll[:-1], steer=p.steer[:-1]), r)
    with pytest.raises(ValueError, match="n_boot"):
        direct.block_bootstrap(p, r, n_boot=0, block_length=400, seed=0)


def test_a_record_starting_after_a_pulse_is_refused():
    n = 6000
    w = np.zeros(n)
    w[300:330] = -200.0
    w[3000:3030] = -200.0
    pre = preprocess(Run.from_arrays(w, fs=200.0, roll=np.ones(n), steer=np.ones(n)))
    assert pre.i_start > 0
    with pytest.raises(ValueError, match="quiet segment"):
        direct.problem_from_preprocessed(pre, synthetic.bicycle_parameters("benchmark"), speed=3.0)


def test_the_direct_method_has_one_weighting():
    """The spectral weighting lives in ident.whittle (one spectral weighting, not two)."""
    assert "weighting" not in {f.name for f in dataclasses.fields(direct.DirectProblem)}
    assert not hasattr(direct, "WEIGHTINGS")
