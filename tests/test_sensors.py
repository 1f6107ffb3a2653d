"""Tests of bikeid_core.mechanics.sensors (thesis Appendix E)."""
import control
import numpy as np
import pytest

from bikeid_core.mechanics import sensors


def test_models_as_printed():
    m = sensors.SENSOR_MODELS
    s = 2.0j
    assert m["muscle_spindle"].tf(s) == pytest.approx(5 * (s + 4) / (s + 20))
    assert m["semicircular_canal"].tf(s) == pytest.approx(0.574 * s * (s + 100) / ((s + 0.1) * (s + 0.033)))
    assert m["otolith"].tf(s) == pytest.approx(90 * (s + 0.1) / (s + 0.2))
    assert m["vision"].tf(s) == pytest.approx(1.0)
    assert m["tactile"].tf(s) == pytest.approx((s + 0.01) / (s + 0.1))


def test_characteristics():
    c = sensors.characteristics(sensors.SENSOR_MODELS["semicircular_canal"])
    assert c["dc_gain"] == 0.0 and c["hf_gain"] == pytest.approx(0.574)
    np.testing.assert_allclose(np.sort(c["poles"].real), [-0.1, -0.033])


def test_delay_and_activation():
    w = np.array([0.0, 10.0, 25.0])
    H = sensors.frequency_response(sensors.activation_dynamics(0.04), w, sensors.TAU_NEURAL)
    np.testing.assert_allclose(np.abs(H), 1 / np.sqrt(1 + (0.04 * w) ** 2))
    np.testing.assert_allclose(np.angle(H[1]), -np.arctan(0.4) - 1.0)
    assert abs(H[2]) == pytest.approx(1 / np.sqrt(2))  # corner at 1/tau_ac


def test_bad_input():
    with pytest.raises(ValueError, match="tau_ac"):
        sensors.activation_dynamics(0.0)
    with pytest.raises(ValueError, match="tau_d"):
        sensors.frequency_response(control.tf([1], [1]), [1.0], -0.1)
