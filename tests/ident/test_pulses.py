"""Tests of bikeid_core.ident.pulses: pulse detection, pulse statistics, linear-scaling check."""
import numpy as np
import pytest

from bikeid_core.ident.pulses import detect_pulses, linear_scaling, pulse_statistics


def test_linear_scaling_detects_offset():
    fs = 100.0
    rng = np.random.default_rng(5)
    w = np.zeros(8000)
    amps = rng.uniform(50, 200, size=7)
    for k, amp in enumerate(amps):
        w[500 + 1000 * k: 510 + 1000 * k] = -amp
    h = np.sin(np.arange(150) / 15.0) * np.exp(-np.arange(150) / 60.0)
    y = np.convolve(w, h / fs)[:8000]
    r = linear_scaling(w, y, fs)
    assert len(r["impulse"]) == 7 and abs(r["intercept"]) < 1e-9 and r["r2"] > 0.999999
    np.testing.assert_allclose(r["impulse"], -amps * 0.1 * (1 - 0.1 / 1.0), rtol=1e-12)
    # a saturating output does not scale linearly: positive intercept for negative J
    r2 = linear_scaling(w, np.tanh(5 * y) / 5, fs)
    assert r2["intercept"] < -1e-3 or r2["intercept"] > 1e-3
    with pytest.raises(ValueError, match="at least 3 pulses"):
        linear_scaling(w[:1600], y[:1600], fs)


def test_detect_pulses():
    w = np.zeros(3000)
    w[100:110] = -80.0
    w[98:100] = -20.0
    w[1000:1010] = 60.0
    w[1050:1060] = 70.0  # closer than min_gap: same pulse
    np.testing.assert_array_equal(detect_pulses(w, 100.0), [[98, 110], [1000, 1060]])
    assert detect_pulses(np.zeros(10), 100.0).shape == (0, 2)


def test_pulse_statistics():
    w = np.zeros(2000)
    w[100:120] = -80.0
    w[900:930] = -120.0
    s = pulse_statistics(w, 100.0)
    np.testing.assert_allclose(s["width"], [0.2, 0.3])
    np.testing.assert_allclose(s["peak"], [80.0, 120.0])
    np.testing.assert_allclose(s["spacing"], [8.0])
    np.testing.assert_allclose(pulse_statistics(w, 100.0, t=np.arange(2000) / 100.0 + 1.0)["onset"],
                               [2.0, 10.0])


def test_bad_input_refused():
    with pytest.raises(ValueError, match="fs must be in"):
        detect_pulses(np.ones(64), 0.0)
    with pytest.raises(ValueError, match="y must have shape"):
        linear_scaling(np.ones(64), np.ones(63), 200.0)
