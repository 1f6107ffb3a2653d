"""The Whittle method (ident.whittle): known truth, the taper, the weighting, intervals, the chain, bad input."""
import numpy as np
import pytest

from bikeid_core.data.preprocess import preprocess
from bikeid_core.data.published import read_schwab2013
from bikeid_core.design.validation import truth_by_speed
from bikeid_core.ident import chain, crb, direct, pipeline, synthetic, whittle
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES

IDX = [GAIN_NAMES.index(n) for n in FOUR_GAINS]


@pytest.fixture(scope="module")
def truth():
    return truth_by_speed(read_schwab2013())


def _problem(speed, gains, remnant_scale=0.0, seed=3, duration=30.0, kind="torque", **kw):
    run = synthetic.simulate_run(speed, gains, remnant_scale=remnant_scale, seed=seed, duration=duration,
                                 remnant_kind=kind if remnant_scale > 0 else "output")
    pre = preprocess(run)
    true = np.array([gains.get(n, 0.0) for n in GAIN_NAMES])
    return whittle.problem_from_preprocessed(pre, run.parameters, speed=pre.mean_speed, **kw), true


@pytest.fixture(scope="module")
def noisy(truth):
    """A 4.3 m/s run with run 105's torque remnant, fitted once from the truth."""
    t = truth[4.3]
    p, true = _problem(t["speed"], t["gains"], remnant_scale=1.0, seed=5, duration=40.0)
    return p, true, whittle.fit_gains(p, true, FOUR_GAINS)


@pytest.fixture(scope="module")
def noisy_output(truth):
    """Run 105's remnant spectrum at every frequency (the output kind), 4.3 m/s, fitted once."""
    t = truth[4.3]
    p, true = _problem(t["speed"], t["gains"], remnant_scale=1.0, seed=6, duration=40.0, kind="output")
    return p, true, whittle.fit_gains(p, true, FOUR_GAINS)


@pytest.mark.parametrize("group", [2.2, 3.2, 4.3, 6.0, 7.4])
def test_noise_free_recovery_at_every_speed_group(truth, group):
    t = truth[group]
    p, true = _problem(t["speed"], t["gains"])
    r = whittle.fit_gains(p, true * np.where(true != 0, 1.05, 0.0), FOUR_GAINS)
    rel = np.abs(r.gains[IDX] - true[IDX]) / np.abs(true[IDX])
    assert rel.max() < 1e-5, rel                # target <= 0.5 %; noise-free it is exact
    assert r.method == "whittle" and r.stable and r.free == FOUR_GAINS
    assert r.vaf_fir == r.vaf_measured and r.vaf_fir > 99.999 and r.vaf_roll > 99.999
    nb = p.n_samples // 2
    assert r.residual.shape == (4 * nb,) and r.jacobian.shape == (4 * nb, 4)
    assert r.noise_spectrum.shape == (nb + 1, 2, 2)


def test_the_chain_recovers_a_noise_free_run_from_seeded_starts(truth):
    t = truth[2.2]
    p, true = _problem(t["speed"], t["gains"])
    best, fits = chain.best_of_starts(p, (0, 1), FOUR_GAINS, method="whittle")
    assert best.method == "whittle" and all(f.method == "direct" for f in fits)   # the prefit's starts
    assert np.allclose(best.gains, true, rtol=1e-5, atol=0)


@pytest.mark.parametrize("delay", ["pade", "exact"])
def test_noise_free_recovery_with_a_delay(truth, delay):
    t = truth[3.2]
    p0, true = _problem(t["speed"], t["gains"], duration=20.0, delay=delay, tau_d=0.03)
    y = whittle.simulate_angles(p0, true)
    p = p0.with_(roll=y[:, 0], steer=y[:, 1])
    r = whittle.fit_gains(p, true * np.where(true != 0, 1.05, 0.0), FOUR_GAINS)
    assert np.allclose(r.gains, true, rtol=1e-5, atol=0)


@pytest.mark.parametrize("delay,free", [("none", FOUR_GAINS), ("pade", ("k_phi_p", "k_phi_dd", "k_delta_i")),
                                        ("exact", ("k_phi_d", "k_delta_p", "k_delta_d"))])
def test_jacobian_matches_central_differences(noisy, delay, free):
    p0, true, r = noisy
    p = p0.with_(delay=delay, noise_spectrum=r.noise_spectrum)
    g = true.copy()
    g[GAIN_NAMES.index("k_phi_dd")] = 0.5
    g[GAIN_NAMES.index("k_delta_p")] = 1.0
    J = whittle.jacobian(p, g, free)
    for j, name in enumerate(free):
        i = GAIN_NAMES.index(name)
        h = 1e-5 * max(abs(g[i]), 1.0)
        gp, gm = g.copy(), g.copy()
        gp[i] += h
        gm[i] -= h
        fd = (whittle.residual(p, gp) - whittle.residual(p, gm)) / (2 * h)
        assert np.linalg.norm(J[:, j] - fd) < 1e-5 * np.linalg.norm(fd), name


def test_the_taper_lies_in_the_quiet_segments(noisy):
    p = noisy[0]
    h = p.taper
    n_ramp = int(round(p.taper_used_s * p.fs))
    assert p.taper_used_s == whittle.TAPER_S and min(p.quiet_s) >= 2 * whittle.TAPER_S
    assert np.all(h[n_ramp:-n_ramp] == 1.0) and h[0] < 1e-3 and h[-1] < 1e-3
    assert np.all(np.abs(p.w[:n_ramp]) < 5.0) and np.all(np.abs(p.w[-n_ramp:]) < 5.0)
    s = p.settings()
    assert s["taper"] == "tukey" and s["taper_used_s"] == whittle.TAPER_S
    assert s["spectrum_smoothing_hz"] == whittle.SMOOTHING_HZ and s["spectrum_passes"] == 2


def test_a_short_quiet_segment_shrinks_the_taper_or_is_refused(noisy):
    p = noisy[0]
    w = p.w.copy()
    first = int(np.flatnonzero(np.abs(w) > 50)[0])
    pulse = w[first:first + 80].copy()
    w2 = w.copy()
    w2[700:780] = pulse                               # a pulse 3.5 s into the record
    q = p.with_(w=w2)
    assert q.taper_used_s == pytest.approx(0.5 * 700 / p.fs, abs=0.01) and q.settings()["taper_used_s"] < 3.0
    w3 = w.copy()
    w3[100:180] = pulse                               # 0.5 s of quiet
    with pytest.raises(ValueError, match="quiet"):
        p.with_(w=w3)


def test_the_weighting_whitens_the_remnant(noisy_output):
    """White after weighting, in every band (the taper keeps the leakage out of the bins where the
    remnant is small)."""
    p, true, r = noisy_output
    f = np.fft.rfftfreq(p.n_samples, 1 / p.fs)[1:]
    nb = p.n_samples // 2
    E = r.residual.reshape(2, nb, 2)
    P = (E[0] ** 2 + E[1] ** 2) / np.where(np.arange(1, nb + 1) == nb, 1.0, 2.0)[:, None]
    for lo, hi in ((0.1, 1.0), (1.0, 5.0), (5.0, 20.0)):
        band = (f > lo) & (f < hi)
        assert np.all(np.abs(P[band].mean(axis=0) - 1.0) < 0.2), (lo, hi, P[band].mean(axis=0))
    # above 20 Hz the steer remnant dips below the power floor in places: less, never more, than 1
    band = (f > 20.0) & (f < 90.0)
    assert np.all((P[band].mean(axis=0) > 0.5) & (P[band].mean(axis=0) < 1.2)), P[band].mean(axis=0)
    # the raw remnant is far from white
    V = p.measured - whittle.simulate_angles(p, r.gains)
    Pv = np.abs(np.fft.rfft(V, axis=0)[1:]) ** 2
    assert Pv[(f > 0.1) & (f < 1)].mean() > 100 * Pv[(f > 20) & (f < 90)].mean()


def test_whitening_factors_invert_the_spectrum():
    rng = np.random.default_rng(2)
    A = rng.standard_normal((50, 2, 2)) + 1j * rng.standard_normal((50, 2, 2))
    S = A @ A.conj().transpose(0, 2, 1) + 0.1 * np.eye(2)
    W = whittle._whitening(S)
    assert np.allclose(W[0], 0.0)                               # the mean bin carries no weight
    eye = W[1:] @ S[1:] @ W[1:].conj().transpose(0, 2, 1)
    assert np.allclose(eye, np.eye(2), atol=1e-10)


def test_cost_ranks_fits_and_structures(noisy):
    p, true, r = noisy
    assert r.cost == pytest.approx(whittle.comparable_cost(p, r.gains))
    assert r.cost < whittle.comparable_cost(p, true * np.where(true != 0, 1.1, 0.0))
    # a restricted structure (k_delta_d fixed off its optimum) fits worse: higher cost
    kdd = r.gains[GAIN_NAMES.index("k_delta_d")]
    r3 = whittle.fit_gains(p, r.gains, ("k_phi_p", "k_phi_d", "k_delta_i"), fixed={"k_delta_d": 0.9 * kdd})
    assert r3.cost > r.cost


def test_intervals_hold_the_truth_and_agree_with_each_other(noisy):
    p, true, r = noisy
    out = {k: whittle.intervals(p, r, k) for k in whittle.INTERVAL_KINDS}
    for k, ci in out.items():
        assert ci["kind"] == k and set(ci["stderr"]) == set(FOUR_GAINS)
        for n in FOUR_GAINS:
            lo, hi = ci["ci95"][n]
            assert lo < r.gains[GAIN_NAMES.index(n)] < hi
    ratio = np.array([out["sandwich"]["stderr"][n] / out["fisher"]["stderr"][n] for n in FOUR_GAINS])
    assert np.all((ratio > 0.7) & (ratio < 1.4)), ratio
    assert whittle.RECOMMENDED_INTERVAL in whittle.INTERVAL_KINDS


def test_the_fisher_interval_is_near_the_bound_of_the_estimated_spectrum(noisy_output):
    """The Fisher interval with the estimated spectrum is the Whittle bound of that spectrum
    (a remnant with power at every frequency: the torque kind is zero above 5 Hz, and its
    bound is degenerate)."""
    p, true, r = noisy_output
    f = np.fft.rfftfreq(p.n_samples, 1 / p.fs)
    psd = (f, r.noise_spectrum * 2.0 / p.fs)
    psd[1][0] = psd[1][1]                               # bin 0 carries no weight; keep it positive definite
    b = crb.bound(p.as_direct(), r.gains, psd, FOUR_GAINS, kind="whittle")
    ci = whittle.intervals(p, r, "fisher")
    ratio = np.array([ci["stderr"][n] / b["sd"][n] for n in FOUR_GAINS])
    # the same units and scaling (a lost factor 2 of the one-sided density would show as 0.71 or
    # 1.41); not equal: the Fisher form is of the tapered, floored criterion, the bound untapered
    assert np.all((ratio > 0.85) & (ratio < 1.25)), ratio


def test_block_bootstrap_and_the_chain_with_reduction_and_delays(noisy):
    p, true, r = noisy
    b = whittle.block_bootstrap(p, r, n_boot=2, block_length=400, seed=1)
    assert b["gains"].shape == (2, 8) and b["n_boot"] == 2
    b2 = chain.bootstrap(p.with_(noise_spectrum=r.noise_spectrum), {"x": r}, method="whittle", n_boot=2,
                         block_length=400, seed=1)["x"]
    assert np.array_equal(b["gains"], b2["gains"], equal_nan=True)
    c = chain.fit_chain(p, method="whittle", seeds=(0,), free=FOUR_GAINS, delay="pade", reduce="final")
    assert c.method == "whittle" and c.problem.noise_spectrum is not None
    seq = c.sequences["pade"]
    assert [len(s.free) for s in seq][:2] == [4, 3] and all(s.method == "whittle" for s in seq)
    assert c.chosen.delay == "pade" and c.chosen.stable


def test_pipeline_identifies_with_the_whittle_method(truth):
    run = synthetic.simulate_run(3.0, {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0},
                                 bicycle="benchmark", remnant_scale=0.0, duration=30.0)
    res = pipeline.identify(run, method="whittle", model=FOUR_GAINS, n_boot=0, n_starts=1, keep_traces=False)
    d = res.to_dict()
    assert d["method"] == "whittle" and d["ci95_kind"] == whittle.RECOMMENDED_INTERVAL
    assert d["settings"]["whittle"]["taper_used_s"] == whittle.TAPER_S
    assert d["settings"]["whittle"]["spectrum_smoothing_hz"] == whittle.SMOOTHING_HZ
    assert res.gains["k_phi_d"] == pytest.approx(25.0, rel=1e-4)
    assert "whittle" in pipeline.METHODS and pipeline.DEFAULT_N_BOOT["whittle"] == 0


def test_bad_input(noisy):
    p, true, r = noisy
    with pytest.raises(ValueError, match="weighting spectrum"):
        whittle.residual(p, true)
    with pytest.raises(ValueError, match="shape"):
        p.with_(noise_spectrum=np.ones((3, 2, 2)))
    with pytest.raises(ValueError, match="Whittle fit"):
        whittle.intervals(p, direct.fit_gains(p.as_direct(), true, FOUR_GAINS))
    with pytest.raises(ValueError, match="kind"):
        whittle.intervals(p, r, "bootstrap")
    with pytest.raises(TypeError, match="WhittleProblem"):
        whittle.fit_gains(p.as_direct(), true, FOUR_GAINS)
    with pytest.raises(ValueError, match="unstable"):
        whittle.fit_gains(p, np.zeros(8), FOUR_GAINS)
    with pytest.raises(ValueError, match="Whittle fit"):
        whittle.block_bootstrap(p, direct.fit_gains(p.as_direct(), true, FOUR_GAINS))
    with pytest.raises(ValueError, match="taper_s"):
        p.with_(taper_s=-1.0)
