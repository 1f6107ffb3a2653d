"""Tests of bikeid_core.ident.fir: fast vs dense least squares, smoothing, window, simulation,
known-truth recovery through the closed loop, bad input."""

import numpy as np
import pytest
from scipy import signal

from bikeid_core.ident import fir
from bikeid_core.ident import metrics
from bikeid_core.thesis import printed

# Thesis section 3-1-2 matrices (printed) and the reduced Table 4-1 gains at 3.2 m/s (run 105).
MATRICES = printed.MATRICES_3_1_2
_T41 = printed.TABLE_4_1[105]
GAINS_32 = printed.free_gains(printed.selected_row(105)[0])


@pytest.mark.parametrize("lags", [(-20, 50), (0, 40), (3, 40), (-40, -5), (-10, 0)])
def test_normal_matrix_and_rhs_equal_dense(lags):
    rng = np.random.default_rng(0)
    n = 300
    w, y = rng.standard_normal(n), rng.standard_normal((n, 2))
    F = fir._regression_matrix(w, *lags)
    # F itself: column j holds w(t - lag_j), zero outside the record
    j = 7
    lag = lags[0] + j
    expect = np.array([w[t - lag] if 0 <= t - lag < n else 0.0 for t in range(n)])
    np.testing.assert_array_equal(F[:, j], expect)
    np.testing.assert_allclose(fir.normal_matrix(w, lags), F.T @ F, rtol=0, atol=1e-11)
    np.testing.assert_allclose(fir.cross_correlation(y, w, lags), F.T @ y, atol=1e-11)
    # the pure autocorrelation matrix is Toeplitz and differs by the edge products
    T = fir.normal_matrix(w, lags, exact=False)
    assert np.allclose(T[1:, 1:], T[:-1, :-1])
    assert not np.allclose(T, F.T @ F)


def test_exact_equals_dense_least_squares_on_pulse_data(pulses):
    """Fast (FFT correlations + edge terms + Cholesky) vs dense lstsq: rel. diff <= 1e-8."""
    rng = np.random.default_rng(1)
    n, lags = 4000, (-64, 192)
    w = pulses(n, rng, spacing=700, first=300) + rng.standard_normal(n)
    y = np.column_stack([np.convolve(w, np.exp(-np.arange(150) / 30.0))[:n],
                         np.convolve(w, np.sin(np.arange(150) / 9.0))[:n]]) * 1e-3
    y += 1e-3 * rng.standard_normal(y.shape)
    fast = fir.estimate_fir(w, y, 200.0, lags=lags, smooth=False)
    dense = fir.estimate_fir(w, y, 200.0, lags=lags, method="dense", smooth=False)
    rel = np.linalg.norm(fast.g_raw - dense.g_raw) / np.linalg.norm(dense.g_raw)
    assert rel <= 1e-8


def test_toeplitz_method_is_least_squares_with_zero_padded_output():
    rng = np.random.default_rng(2)
    n, (m1, m2) = 500, (-10, 30)
    w, y = rng.standard_normal(n), rng.standard_normal(n)
    model = fir.estimate_fir(w, y, 1.0, lags=(m1, m2), method="toeplitz", smooth=False)
    # rows t = m1 .. n-1+m2, w and y zero outside the record
    wz = np.concatenate([np.zeros(-m1 + m2), w, np.zeros(-m1 + m2)])
    yz = np.concatenate([np.zeros(m2 - m1), y, np.zeros(m2 - m1)])
    Fz = fir._regression_matrix(wz, m1, m2)
    x, *_ = np.linalg.lstsq(Fz, yz, rcond=None)
    np.testing.assert_allclose(model.g_raw, x, rtol=1e-8, atol=1e-12)


def test_noise_free_fir_recovered_exactly():
    rng = np.random.default_rng(3)
    n, fs = 3000, 100.0
    w = rng.standard_normal(n)
    g_true = np.exp(-np.arange(60) / 12.0) * np.cos(np.arange(60) / 5.0)
    y = np.convolve(w, g_true)[:n] / fs
    m = fir.estimate_fir(w, y, fs, lags=(-10, 80), smooth=False)
    np.testing.assert_allclose(m.g_raw[10:70], g_true, atol=1e-9)
    assert np.max(np.abs(m.g_raw[:10])) < 1e-9 and np.max(np.abs(m.g_raw[70:])) < 1e-9
    # causal simulation with g_raw reproduces y
    np.testing.assert_allclose(fir.simulate_fir(m, w, smoothed=False), y, atol=1e-10)


def test_window_shape():
    lags = np.arange(-256, 769)
    win = fir.fir_window(lags)
    assert np.all(win[lags <= 0] == 0) and np.all(win[(lags > 0) & (lags <= 448)] == 1)
    assert np.all(win[lags >= 704] == 0)
    taper = win[(lags >= 448) & (lags <= 704)]
    assert np.all(np.diff(taper) <= 0)
    assert win[lags == 576][0] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="taper end"):
        fir.fir_window(lags, (500, 400))


def test_smoothing_is_zero_phase_with_minus_6db_at_cutoff():
    fs, n = 200.0, 1025
    lags = np.arange(n) - 256
    k = np.arange(n)
    for f, gain in [(1.0, 1.0), (10.0, 0.5), (40.0, 0.0)]:
        x = np.cos(2 * np.pi * f * k / fs)
        y = fir.smooth_and_window(x, lags, fs, taper=(760, 766))
        mid = slice(400, 600)  # window = 1 here, away from the filter edges
        # zero phase: the output is the input scaled by the gain, no shift
        np.testing.assert_allclose(y[mid], gain * x[mid], atol=0.02)


def test_smoothing_rejects_bad_cutoff():
    with pytest.raises(ValueError, match="cutoff_hz"):
        fir.smooth_and_window(np.ones(50), np.arange(50), 200.0, cutoff_hz=150.0)


def test_simulate_uses_causal_part_only():
    lags = np.arange(-3, 5)
    g = np.array([7.0, 7.0, 7.0, 1.0, 2.0, 0.0, 0.0, 0.0])  # non-causal part ignored
    m = fir.FIRModel(lags=lags, fs=10.0, g_raw=g)
    w = np.zeros(6)
    w[2] = 10.0
    np.testing.assert_allclose(fir.simulate_fir(m, w, smoothed=False),
                               [0, 0, 1.0, 2.0, 0, 0], atol=1e-12)


@pytest.mark.parametrize("bad, match", [
    (dict(w=np.ones(100), y=np.ones(99)), "y must have shape"),
    (dict(w=np.r_[np.ones(99), np.nan], y=np.ones(100)), "w must be finite; it has 1 NaN/inf"),
    (dict(w=np.ones(100), y=np.r_[np.ones(99), np.inf]), "y must be finite; it has 1 NaN/inf"),
    (dict(w=np.ones((100, 2)), y=np.ones(100)), "w must be 1-D, got shape"),
    (dict(w=np.ones(100), y=np.ones((2, 100))), r"y must have shape \(100,\) or \(100, n_out\)"),
    (dict(w=np.ones(100), y=np.ones((100, 2, 1))), "y must have shape"),
    (dict(w=np.ones(100), y=np.ones(100), lags=(10, 5)), "first <= last"),
    (dict(w=np.ones(100), y=np.ones(100), lags=(-50, 60)), "longer than 100"),
    (dict(w=np.ones(100), y=np.ones(100), method="qr"), "method must be one of"),
    (dict(w=np.zeros(100), y=np.ones(100), lags=(0, 5)), "singular"),
    (dict(w=np.zeros(100), y=np.ones(100), lags=(0, 5), method="toeplitz"), "identically zero"),
    (dict(w=np.ones(100), y=np.ones(100), fs=0.0), r"fs must be in \(0, inf\) Hz, got 0.0"),
    (dict(w=np.ones(100), y=np.ones(100), fs=-200.0), "fs must be in"),
    (dict(w=np.ones(100), y=np.ones(100), fs=float("nan")), "fs must be finite"),
])
def test_bad_input(bad, match):
    kw = dict(fs=200.0, lags=(-5, 20))
    kw.update(bad)
    with pytest.raises(ValueError, match=match):
        fir.estimate_fir(**kw)


def test_known_truth_closed_loop_recovery(pulses):
    """Simulated run (thesis matrices, Table 4-1 reduced gains at 3.2 m/s, pulses and
    coloured noise, fixed seed): the smoothed FIR recovers the true impulse response."""
    whipple = pytest.importorskip("bikeid_core.models.whipple")
    loop = pytest.importorskip("bikeid_core.models.loop")
    rider = pytest.importorskip("bikeid_core.models.rider")
    bike = whipple.WhippleModel(M=MATRICES["M"], C1=MATRICES["C1"], K0=MATRICES["K0"], K2=MATRICES["K2"])
    G = loop.closed_loop(bike, 3.2, rider.RiderModel(rider.RiderGains(**GAINS_32)),
                         printed.H_FW_EQ_3_1)
    fs, n = 200.0, 12000
    rng = np.random.default_rng(42)
    w = pulses(n, rng)
    y = loop.simulate(G, w, fs)[:, :2]
    b, a = signal.butter(2, 1.0 / (fs / 2))
    v = signal.lfilter(b, a, rng.standard_normal((n, 2)), axis=0)
    v *= np.array([0.01, 0.03]) / v.std(axis=0)
    _, h = loop.impulse_response(G, fs, 3.84)
    h = h[:, :2, 0]
    sl = slice(1, 448)  # positive lags before the taper
    for noise, tol, vaf_min in [(0.0, 0.03, 99.0), (1.0, 0.2, 55.0)]:
        m = fir.estimate_fir(w, y + noise * v, fs)
        g = m.g_causal
        for i in (0, 1):
            err = np.linalg.norm(g[sl, i] - h[sl, i]) / np.linalg.norm(h[sl, i])
            assert err < tol, (noise, i, err)
        assert np.all(metrics.vaf(y + noise * v, fir.simulate_fir(m, w)) > vaf_min)


def test_identify_run_entry_point(synthetic_fir_run):
    """identify_run: the signals other chapters use, consistent with each other."""
    pre, res = synthetic_fir_run
    fs = pre.fs
    assert res.w.shape == res.steer_fir.shape == res.roll_fir.shape == (pre.n_samples,)
    np.testing.assert_allclose(res.remnant_steer, pre.steer - res.steer_fir)
    np.testing.assert_allclose(np.column_stack([res.roll_fir, res.steer_fir]),
                               fir.simulate_fir(res.model, pre.w))
    assert res.vaf_steer == pytest.approx(metrics.vaf(pre.steer, res.steer_fir))
    assert res.vaf_steer > 95.0 and res.vaf_roll > 80.0
    f, psd = res.remnant_spectrum(nperseg=1024)
    assert psd.shape == (f.size, 2) and f[-1] == pytest.approx(fs / 2)


def test_identify_run_refuses_a_nan_force():
    """A NaN in the pre-processed force (e.g. from a bad drift window) is refused, not passed on."""
    from types import SimpleNamespace

    n = 3000
    pre = SimpleNamespace(run_id=1, fs=200.0, t=np.arange(n) / 200.0, w=np.full(n, np.nan),
                          roll=np.zeros(n), steer=np.zeros(n))
    with pytest.raises(ValueError, match="w must be finite; it has 3000 NaN/inf"):
        fir.identify_run(pre)


@pytest.mark.parametrize("call", [
    lambda: fir.smooth_and_window(np.ones(11), np.arange(11), 0.0),
    lambda: fir.hf_fraction(np.ones(8), 0.0),
    lambda: fir.lobes(np.ones(8), np.arange(8), 0.0),
])
def test_non_positive_fs_refused(call):
    with pytest.raises(ValueError, match="fs must be in"):
        call()


def test_nan_coefficients_and_signals_refused():
    with pytest.raises(ValueError, match="g_raw must be finite"):
        fir.smooth_and_window(np.r_[np.ones(10), np.nan], np.arange(11), 200.0)


def test_nan_force_from_preprocessing_is_refused_by_the_estimator(pulses):
    """``preprocess(..., n_drift=0)`` yields an all-NaN force (data layer); the FIR estimate
    refuses it with a message instead of passing NaN on."""
    from bikeid_core.data.loader import Run
    from bikeid_core.data.preprocess import preprocess

    rng = np.random.default_rng(0)
    n = 6000
    w = pulses(n, rng, spacing=1300, first=1500) + rng.standard_normal(n)
    run = Run.from_arrays(w, fs=200.0, roll=1e-3 * rng.standard_normal(n), steer=1e-3 * rng.standard_normal(n))
    with pytest.raises(ValueError, match="n_drift"):
        preprocess(run, n_drift=0)  # refused at the data boundary
    pre = preprocess(run)
    bad = np.array(pre.w, dtype=float)
    bad[100] = np.nan
    with pytest.raises(ValueError, match="w must be finite"):
        fir.estimate_fir(bad, pre.y, pre.fs)  # and a NaN force never reaches the estimate


def test_decay_time_of_a_known_pole():
    """exp(-0.5 t) reaches 1 % at ln(100) / 0.5 s; the slowest pole decides; unstable -> inf."""
    assert fir.decay_time([-0.5]) == pytest.approx(np.log(100.0) / 0.5, rel=1e-12)
    assert fir.decay_time([-0.5 + 3j, -0.5 - 3j, -40.0]) == pytest.approx(np.log(100.0) / 0.5, rel=1e-12)
    assert fir.decay_time([-2.0], level=0.1) == pytest.approx(np.log(10.0) / 2.0, rel=1e-12)
    assert fir.decay_time([0.0, -1.0]) == np.inf
    with pytest.raises(ValueError, match="level"):
        fir.decay_time([-1.0], level=1.0)
    with pytest.raises(ValueError, match="poles"):
        fir.decay_time([])


def test_window_for_poles_ends_its_taper_at_the_decay_time():
    fs = 200.0
    win = fir.window_for_poles([-0.5], fs)
    end = int(np.ceil(np.log(100.0) / 0.5 * fs))
    assert win.taper == (end - 256, end) and win.lags == (-256, end + 64) and not win.capped
    assert win.length == pytest.approx((end + 64) / fs)
    # the thesis's window is what a loop decaying to 1 % at 3.52 s gets
    sigma = -np.log(100.0) / (fir.TAPER[1] / fs)
    thesis = fir.window_for_poles([sigma], fs)
    assert thesis.lags == fir.LAGS and thesis.taper == fir.TAPER
    # capped by the record, never shorter than the taper
    capped = fir.window_for_poles([-0.05], fs, n_samples=12000)
    assert capped.capped and capped.lags[1] == 3000 and capped.taper[1] == 3000 - 64
    fast = fir.window_for_poles([-500.0], fs)
    assert fast.taper[0] >= 1
    with pytest.raises(ValueError, match="does not decay"):
        fir.window_for_poles([0.2, -1.0], fs)
    with pytest.raises(ValueError, match="too short"):
        fir.window_for_poles([-0.05], fs, n_samples=1000)


def test_window_truncation_equals_the_energy_the_window_removes_from_a_first_order_response():
    """For h(t) = exp(sigma t) the envelope is the response: compare with the windowed
    response summed on a fine lag grid."""
    fs, sigma = 200.0, -0.8
    tr = fir.window_truncation([sigma], fir.LAGS, fs, fir.TAPER)
    k = np.arange(0, int(60 * fs))
    h = np.exp(sigma * k / fs)
    win = fir.fir_window(k, fir.TAPER)
    win[0] = 1.0  # the FIR window drops lag 0 (smoothing edge); the envelope integral keeps it
    exact = 1.0 - np.sum((win * h) ** 2) / np.sum(h ** 2)
    assert tr.energy_beyond == pytest.approx(exact, rel=1e-2)  # integral vs sum on the grid: O(sigma / fs)
    assert tr.slower_than_window == (np.log(100) / 0.8 > 3.52)
    assert tr.window_end == pytest.approx(3.52)
    # a window that follows the decay loses (almost) nothing; an unstable loop loses all
    auto = fir.window_for_poles([sigma], fs)
    assert fir.window_truncation([sigma], auto.lags, fs, auto.taper).energy_beyond < 1e-3
    assert not fir.window_truncation([sigma], auto.lags, fs, auto.taper).slower_than_window
    assert fir.window_truncation([0.1], fir.LAGS, fs, fir.TAPER).energy_beyond == 1.0
    with pytest.raises(ValueError, match="taper"):
        fir.window_truncation([sigma], (-10, 100), fs, (50, 200))


def test_adapt_window_refits_until_the_last_lag_stops_changing():
    fs, calls = 200.0, []

    def fit(window, previous):   # a loop that decays more slowly the longer the window it is fitted through
        calls.append((window.lags[1], previous))
        sigma = -np.log(100.0) / (0.6 * window.taper[1] / fs + 3.0)
        return len(calls), np.array([sigma + 3j, sigma - 3j])

    a = fir.adapt_window(fit, fs, 12000)
    last = [w.lags[1] for w in a.windows]
    assert last[0] == fir.LAGS[1] and a.converged and a.result == len(calls) == len(last) == 4
    assert [p for _, p in calls] == [None] + list(range(1, len(last)))     # each refit gets the fit before
    assert all(abs(b - x) > fir.ADAPT_REL_CHANGE * x for x, b in zip(last, last[1:]))
    proposal = fir.window_for_poles(a.poles, fs, 12000).lags[1]
    assert abs(proposal - last[-1]) <= fir.ADAPT_REL_CHANGE * last[-1]
    assert np.array_equal(a.poles, a.poles_by_window[-1]) and a.window == a.windows[-1]
    # a zero tolerance refits until the window repeats or the rounds run out; no rounds: one fit
    strict = fir.adapt_window(fit, fs, 12000, rel_change=0.0)
    assert len(strict.windows) == fir.ADAPT_ROUNDS + 1 and not strict.converged
    one = fir.adapt_window(fit, fs, 12000, rounds=0, first=fir.window_of_length(6.0, fs))
    assert [w.lags[1] for w in one.windows] == [1200] and not one.converged


def test_adapt_window_gives_a_loop_that_does_not_decay_the_longest_window():
    def fit(window, previous):
        return None, np.array([0.3, -2.0])

    a = fir.adapt_window(fit, 200.0, 4000)
    assert [w.lags for w in a.windows] == [fir.LAGS, (-256, 1000)] and a.window.taper == (680, 936)
    assert a.window.capped and a.converged
    with pytest.raises(ValueError, match="rel_change"):
        fir.adapt_window(fit, 200.0, 4000, rel_change=-0.1)
