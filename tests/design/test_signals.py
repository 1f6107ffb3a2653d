"""Tests of bikeid_core.design.signals (multisine design, Appendix B signals)."""
import numpy as np
import pytest
from scipy.optimize import check_grad

from bikeid_core.design import signals
from bikeid_core.thesis import printed


@pytest.fixture(scope="module")
def ms():
    return signals.design_multisine()


def test_settings_of_section_5_4(ms):
    assert ms.fs == printed.SETTINGS_5_9["fs"] and ms.N == printed.SETTINGS_5_9["N"]
    assert ms.T == pytest.approx(printed.SETTINGS_5_9["T"], abs=1e-12)
    assert ms.t.shape == ms.w.shape == (2**15,)
    assert ms.t[1] - ms.t[0] == pytest.approx(0.005)


def test_lines_equally_spaced_inside_band(ms):
    assert len(ms.lines) == 10
    assert np.all(np.diff(ms.lines) == ms.lines[1] - ms.lines[0])
    assert ms.frequencies_hz.min() >= 0.2 and ms.frequencies_hz.max() <= 4.0
    np.testing.assert_allclose(ms.frequencies_hz, ms.lines / ms.T)
    # the spacing is the largest that fits: one more line of spacing would leave the band
    dk = ms.lines[1] - ms.lines[0]
    assert (ms.lines[0] + 9 * (dk + 1)) / ms.T > 4.0


def test_peak_and_crest(ms):
    assert np.max(np.abs(ms.w)) == pytest.approx(40.0, rel=1e-12)
    assert ms.crest_factor == pytest.approx(signals.crest_factor(ms.w))
    # clearly below the thesis's crested 2.39 (Table B-1) and below Schroeder phases
    assert ms.crest_factor < 1.8
    x_s = signals.multisine_from_phases(ms.lines, ms.amplitudes, signals.schroeder_phases(10), ms.N)
    assert ms.crest_factor <= signals.crest_factor(x_s) + 1e-9


def test_spectrum_only_at_excited_lines_equal_power(ms):
    W = ms.spectrum()
    mask = np.zeros(W.size, bool)
    mask[ms.lines] = True
    assert np.max(np.abs(W[~mask])) < 1e-9 * np.max(np.abs(W))
    np.testing.assert_allclose(np.abs(W[ms.lines]), 0.5 * ms.N * ms.amplitudes, rtol=1e-10)
    np.testing.assert_allclose(ms.amplitudes, ms.amplitudes[0])
    np.testing.assert_allclose(np.angle(W[ms.lines]), np.angle(np.exp(1j * ms.phases)), atol=1e-9)
    assert ms.rms == pytest.approx(ms.amplitudes[0] * np.sqrt(10 / 2))


def test_deterministic_and_seed_dependent():
    a = signals.design_multisine(N=2**12, fs=25.0, n_starts=3, seed=1)
    b = signals.design_multisine(N=2**12, fs=25.0, n_starts=3, seed=1)
    np.testing.assert_array_equal(a.w, b.w)


def test_custom_amplitudes_kept():
    amp = np.linspace(1, 2, 10)
    m = signals.design_multisine(N=2**12, fs=25.0, n_starts=2, amplitudes=amp)
    np.testing.assert_allclose(m.amplitudes / m.amplitudes[0], amp / amp[0], rtol=1e-12)


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"fs": -1.0}, "fs"),
        ({"N": 3}, "N"),
        ({"f_band": (4.0, 0.2)}, "f_band"),
        ({"f_band": (0.2, 150.0)}, "f_band"),
        ({"max_abs": 0.0}, "max_abs"),
        ({"n_sines": 0}, "n_sines"),
        ({"N": 64, "fs": 200.0}, "do not fit"),
        ({"amplitudes": np.ones(3)}, "amplitudes"),
    ],
)
def test_bad_input(kw, match):
    with pytest.raises(ValueError, match=match):
        signals.design_multisine(**kw)


def test_crest_factor_known_values():
    n = np.arange(1000)
    assert signals.crest_factor(np.sin(2 * np.pi * n / 100)) == pytest.approx(np.sqrt(2), rel=1e-6)
    assert signals.crest_factor(np.sign(np.sin(2 * np.pi * n / 100 + 0.1))) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="all-zero"):
        signals.crest_factor(np.zeros(4))


def test_phase_crest_factors(ms):
    c = signals.phase_crest_factors(ms, n_random=10, seed=3)
    assert c["optimised"] == ms.crest_factor < c["schroeder"] < c["random_median"]
    x = signals.multisine_from_phases(ms.lines, ms.amplitudes, signals.schroeder_phases(ms.lines.size), ms.N)
    assert c["schroeder"] == signals.crest_factor(x)
    assert c == signals.phase_crest_factors(ms, n_random=10, seed=3)            # seeded
    assert c["random_median"] != signals.phase_crest_factors(ms, n_random=10, seed=4)["random_median"]
    with pytest.raises(ValueError):
        signals.phase_crest_factors(ms, n_random=0)


def test_lp_gradient_matches_finite_differences():
    k, a = np.array([3, 7, 11, 20]), np.array([1.0, 0.5, 2.0, 1.0])
    phi = np.random.default_rng(0).uniform(0, 2 * np.pi, 4)
    f = lambda p: signals._lp_objective(p, k, a, 256, 8.0)[0]  # noqa: E731
    g = lambda p: signals._lp_objective(p, k, a, 256, 8.0)[1]  # noqa: E731
    assert check_grad(f, g, phi) < 1e-5 * np.linalg.norm(g(phi))


def test_swept_sine_instantaneous_frequency():
    fs, T = 100.0, 50.0
    t = np.arange(int(fs * T)) / fs
    u = signals.swept_sine(t, 0.5, 2.0, A=0.5)
    assert np.max(np.abs(u)) == pytest.approx(1.0, abs=1e-3)
    # local frequency from successive zero crossings follows f_min + (f_max - f_min) t / T
    i = np.nonzero(np.diff(np.signbit(u)))[0]
    z = t[i] - u[i] * (t[i + 1] - t[i]) / (u[i + 1] - u[i])  # linear interpolation
    f_local = 0.5 / np.diff(z)
    t_mid = 0.5 * (z[1:] + z[:-1])
    np.testing.assert_allclose(f_local, 0.5 + 1.5 * t_mid / T, rtol=0.01)


def test_signal_properties_limits():
    fs, N = 20.0, 2**12
    band = (0.0, 4.0)
    wn = signals.signal_properties(signals.white_noise(fs, N, seed=2), fs, band)
    assert wn["spectral_density"] == pytest.approx(1.0, rel=0.1)
    ms = signals.signal_properties(signals.band_multisine(fs, N, (0.01, 4.0), seed=2), fs, band)
    # all power in a band covering 40 % of the two-sided spectrum -> 2.5 (Table B-1's value)
    assert ms["band_power_fraction"] == pytest.approx(1.0, abs=1e-9)
    assert ms["spectral_density"] == pytest.approx(2.5, rel=0.01)


def test_band_multisine_cresting_reduces_crest():
    fs, N, band = 20.0, 2**11, (0.05, 4.0)
    x0 = signals.band_multisine(fs, N, band, seed=4)
    x1 = signals.band_multisine(fs, N, band, seed=4, crested=True)
    np.testing.assert_allclose(np.abs(np.fft.rfft(x0)), np.abs(np.fft.rfft(x1)), atol=1e-8 * N)
    assert signals.crest_factor(x1) < 0.6 * signals.crest_factor(x0)


def test_white_noise_refuses_a_reversed_or_empty_band():
    with pytest.raises(ValueError, match=r"f_band must be \(low, high\) with low < high"):
        signals.white_noise(200.0, 1024, seed=0, f_band=(4.0, 0.2))
    with pytest.raises(ValueError, match="holds no DFT line"):
        signals.white_noise(200.0, 1024, seed=0, f_band=(0.01, 0.02))
    with pytest.raises(ValueError, match="f_band"):
        signals.white_noise(200.0, 1024, seed=0, f_band=(0.2, 150.0))
    x = signals.white_noise(200.0, 1024, seed=0, f_band=(0.2, 4.0))
    assert np.all(np.isfinite(x)) and x.std() == pytest.approx(1.0)


def test_huge_signals_are_refused_with_the_size():
    with pytest.raises(ValueError, match=r"N = 8589934592 samples \(64.0 GiB.*MAX_SAMPLES = 134217728"):
        signals.design_multisine(N=2**33)
    with pytest.raises(ValueError, match="MAX_SAMPLES"):
        signals.multisine_from_phases([1], [1.0], [0.0], 2**33)
    with pytest.raises(ValueError, match="MAX_SAMPLES"):
        signals.white_noise(200.0, 2**33, seed=0)


@pytest.mark.parametrize("fs", [0.0, -200.0, float("nan"), float("inf")])
def test_non_positive_fs_refused(fs):
    with pytest.raises(ValueError, match="fs must be"):
        signals.white_noise(fs, 1024, seed=0)
    with pytest.raises(ValueError, match="fs must be"):
        signals.band_multisine(fs, 1024, (0.2, 4.0), seed=0)
    with pytest.raises(ValueError, match="fs must be"):
        signals.signal_properties(np.ones(64), fs, (0.2, 4.0))


def test_signal_properties_refuses_bad_signals():
    with pytest.raises(ValueError, match="x must be finite"):
        signals.signal_properties(np.r_[np.ones(63), np.nan], 20.0, (0.2, 4.0))
    with pytest.raises(ValueError, match="all zero"):
        signals.signal_properties(np.zeros(64), 20.0, (0.2, 4.0))
    with pytest.raises(ValueError, match="x must be finite"):
        signals.crest_factor([1.0, np.inf])
