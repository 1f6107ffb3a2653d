"""Tests of bikeid_core.mechanics.sensors (thesis Appendix E)."""
import control
import numpy as np
import pytest

from bikeid_core.mechanics import sensors
from bikeid_core.report import sensors as report
from bikeid_core.thesis import printed as thesis


def test_models_as_printed():
    s = 2.0j
    assert set(sensors.SENSOR_MODELS) == set(thesis.SENSORS_E_1_1)
    for key, (name, stimulus, num, den) in thesis.SENSORS_E_1_1.items():
        m = sensors.SENSOR_MODELS[key]
        assert (m.name, m.stimulus) == (name, stimulus)
        assert m.tf(s) == pytest.approx(np.polyval(num, s) / np.polyval(den, s), rel=1e-12)
    assert sensors.TAU_NEURAL == thesis.TAU_NEURAL_E
    # the factored forms of §E-1-1: zeros and poles of the semicircular canal
    c = sensors.characteristics(sensors.SENSOR_MODELS["semicircular_canal"])
    np.testing.assert_allclose(np.sort(c["zeros"].real), [-100.0, 0.0], atol=1e-12)


def test_characteristics():
    c = sensors.characteristics(sensors.SENSOR_MODELS["semicircular_canal"])
    assert c["dc_gain"] == 0.0 and c["hf_gain"] == pytest.approx(thesis.SENSORS_E_1_1["semicircular_canal"][2][0])
    np.testing.assert_allclose(np.sort(c["poles"].real), np.sort(np.roots(thesis.SENSORS_E_1_1["semicircular_canal"][3])))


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
    with pytest.raises(TypeError, match="tau_ac"):
        sensors.activation_dynamics("0.04")
    with pytest.raises(ValueError, match="omega"):
        sensors.frequency_response(control.tf([1], [1]), [1.0, float("nan")])


def test_report_tables():
    t = report.sensor_table()
    assert t.loc["semicircular canal", "DC gain"] == 0.0
    assert report.delay_phase_table().iloc[2, 2] == pytest.approx(-90.0)
    c = report.activation_corner_table()
    np.testing.assert_allclose(c["corner 1/tau_ac [rad/s]"], [50.0, 25.0, 12.5])
    with pytest.raises(ValueError, match="taus"):
        report.activation_corner_table([])
