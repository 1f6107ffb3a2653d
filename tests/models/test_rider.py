"""Tests of bikeid_core.models.rider (eq 2-15 to 2-20, 4-42)."""
import math

import numpy as np
import pytest

from bikeid_core.models import rider
from bikeid_core.models.rider import RiderGains, RiderModel
from bikeid_core.thesis import printed


def test_constants():
    assert rider.OMEGA_C == pytest.approx(printed.NEUROMUSCULAR_EQ_2_17["f_c"] * 2 * math.pi)
    assert printed.NEUROMUSCULAR_EQ_2_17["zeta"] ** 2 == pytest.approx(2)
    assert rider.TAU_D_PRINTED == printed.TAU_D_EQ_2_18
    assert rider.ZETA == pytest.approx(1 / math.sqrt(2))  # reproduces thesis Table 4-2
    assert len(rider.GAIN_NAMES) == 8 == len(rider.GAIN_UNITS)


def test_four_gains_are_the_selected_table_4_1_row():
    row, _ = printed.selected_row(105)
    assert rider.FOUR_GAINS == tuple(printed.free_gains(row))
    assert rider.FOUR_GAINS == tuple(n for n in rider.GAIN_NAMES if n in rider.FOUR_GAINS)


def test_gains_roundtrip_and_replace():
    a = np.arange(1.0, 9.0)
    g = RiderGains.from_array(a)
    np.testing.assert_array_equal(g.as_array(), a)
    assert g.k_phi_p == 1.0 and g.k_delta_dd == 8.0
    assert g.replace(k_delta_i=0.0).k_delta_i == 0.0
    assert list(g.as_dict()) == list(rider.GAIN_NAMES)
    assert RiderGains().as_array().tolist() == [0.0] * 8


def test_gains_bad_input():
    with pytest.raises(ValueError, match="k_phi_d"):
        RiderGains(k_phi_d=float("nan"))
    with pytest.raises(ValueError, match="shape"):
        RiderGains.from_array(np.zeros(7))
    with pytest.raises(ValueError, match="k_phi_x"):
        RiderGains().replace(k_phi_x=1.0)


def test_model_bad_input():
    g = RiderGains(k_phi_p=1.0)
    with pytest.raises(ValueError, match="omega_c"):
        RiderModel(g, omega_c=-1.0)
    with pytest.raises(ValueError, match="zeta"):
        RiderModel(g, zeta=0.0)
    with pytest.raises(ValueError, match="tau_d"):
        RiderModel(g, tau_d=-0.01, delay="pade")
    with pytest.raises(ValueError, match="delay"):
        RiderModel(g, delay="fast")
    with pytest.raises(ValueError, match="delay='none'"):
        RiderModel(g, tau_d=0.03)
    with pytest.raises(ValueError, match="pade_order"):
        RiderModel(g, tau_d=0.03, delay="pade", pade_order=0)
    with pytest.raises(ValueError, match="RiderGains"):
        RiderModel([1.0] * 8)


def test_neuromuscular_lag_has_the_s_term():
    G = rider.neuromuscular_lag(rider.OMEGA_C, 0.5)
    wc = rider.OMEGA_C
    np.testing.assert_allclose(G.den[0][0], [1.0, wc, wc**2])
    # unit static gain, -90 deg at omega_c, |G(j wc)| = 1 / (2 zeta)
    assert abs(G(0)) == pytest.approx(1.0)
    assert np.angle(G(1j * wc), deg=True) == pytest.approx(-90.0)
    assert abs(G(1j * wc)) == pytest.approx(1.0)
    A, B, C, D = rider.neuromuscular_matrices(wc, 0.5)
    s = 2.0j
    np.testing.assert_allclose((C @ np.linalg.solve(s * np.eye(2) - A, B))[0, 0], G(s))


def test_pade_order_2_is_eq_4_42():
    tau = 0.03
    P = rider.pade_delay(tau, 2)
    for s in (1j, 10j, 3.0 + 5j):
        z = -tau * s
        eq_4_42 = (1 + z / 2 + z**2 / 12) / (1 - z / 2 + z**2 / 12)
        assert P(s) == pytest.approx(eq_4_42, rel=1e-12)


@pytest.mark.parametrize("order", [1, 2, 3, 5])
def test_pade_is_allpass_and_approximates_delay(order):
    tau = 0.03
    A, B, C, D = rider.pade_matrices(tau, order)
    om = np.array([0.1, 1.0, 10.0])
    H = np.array([(C @ np.linalg.solve(1j * w * np.eye(order) - A, B))[0, 0] + D[0, 0] for w in om])
    np.testing.assert_allclose(np.abs(H), 1.0, rtol=1e-10)
    np.testing.assert_allclose(H[:2], np.exp(-1j * om[:2] * tau), atol=1e-3)


def test_pade_zero_delay_is_identity():
    A, B, C, D = rider.pade_matrices(0.0, 2)
    assert A.shape == (0, 0) and D[0, 0] == 1.0
    assert rider.pade_delay(0.0)(1j) == pytest.approx(1.0)


def test_frequency_response_eq_2_19():
    g = RiderGains(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0)
    m = RiderModel(g, zeta=0.7, tau_d=0.03, delay="exact")
    s = 2.0j
    gnm = m.omega_c**2 / (s**2 + 1.4 * m.omega_c * s + m.omega_c**2)
    expected = [gnm * np.exp(-0.03 * s) * (1 + 2 / s + 3 * s + 4 * s**2),
                gnm * np.exp(-0.03 * s) * (5 + 6 / s + 7 * s + 8 * s**2)]
    np.testing.assert_allclose(m.frequency_response([2.0])[0], expected, rtol=1e-12)
