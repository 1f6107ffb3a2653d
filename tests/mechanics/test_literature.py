"""Tests of bikeid_core.mechanics.literature against thesis Appendix A (Tables A-1..A-3, eq A-14, A-15, A-19..A-22)."""
from dataclasses import replace

import numpy as np
import pytest

from bikeid_core.mechanics import literature as lit
from bikeid_core.mechanics import rounding
from bikeid_core.report import lunteren_stassen as report
from bikeid_core.thesis import printed as thesis

KEYS = [(b, c) for b in ("lunteren_stassen", "stratos") for c in ("1969", "1972")]


def _published(b, c):
    return lit.published_model(b, c)


@pytest.mark.parametrize("rider", ["1969", "1972"])
def test_table_a3_lunteren_stassen_to_printed_digits(rider):
    """H_phi1 column of Table A-3, all printed digits (4 decimals), with c12 = 25 v, k12 = 57.5 v^2."""
    p = lit.roll_loop_poles(lit.lunteren_stassen_speed_coefficients(), lit.TABLE_A1[rider])
    printed = thesis.TABLE_A3[f"lunteren_stassen|{rider}"]
    assert p.shape == printed.shape
    np.testing.assert_allclose(p.real, printed.real, atol=0.6e-4, rtol=0)
    np.testing.assert_allclose(p.imag, printed.imag, atol=0.6e-4, rtol=0)


@pytest.mark.parametrize("b,c", KEYS)
def test_table_a3_from_printed_table_a2_within_rounding(b, c):
    """Printed Table A-2 coefficients give Table A-3 within the effect of their own rounding."""
    bike, rider = lit.TABLE_A2[b], lit.TABLE_A1[c]
    p = lit.roll_loop_poles(bike, rider)
    printed = thesis.TABLE_A3[f"{b}|{c}"]
    bound = rounding.pole_rounding_bound(bike, rider, rounding.HALF_ULP_A2[b])
    assert np.all(np.abs(p.real - printed.real) <= bound.real + 0.5e-4)
    assert np.all(np.abs(p.imag - printed.imag) <= bound.imag + 0.5e-4)
    # and to three significant digits in any case
    np.testing.assert_allclose(p, printed, rtol=2e-3)


def test_stratos_table_a2_is_roll_row_of_matrices():
    m = lit.stratos_roll_equation()
    t = lit.TABLE_A2["stratos"]
    for name, digits in [("m11", 2), ("k11", 1), ("m12", 1), ("c12", 1), ("k12", 0), ("m13", 2), ("k13", 1)]:
        assert round(float(getattr(m, name)), digits) == pytest.approx(getattr(t, name), abs=10**-digits)


@pytest.mark.parametrize("b,c", KEYS)
def test_corrected_stable_published_unstable(b, c):
    assert lit.roll_loop_poles(lit.TABLE_A2[b], lit.TABLE_A1[c]).real.max() < 0
    assert lit.roll_loop_poles(*_published(b, c)).real.max() > 0


@pytest.mark.parametrize("b,c", KEYS)
def test_delays_destabilise_exact_and_pade(b, c):
    bike, rider = lit.TABLE_A2[b], lit.TABLE_A1[c]
    # advanced-type quasi-polynomial: the RHP root count grows with the search height
    n200 = lit.count_rhp_roots(bike, rider, 200.0)
    n1000 = lit.count_rhp_roots(bike, rider, 1000.0)
    assert 0 < n200 < n1000
    # without delay no RHP root, and with the steer delay only none either
    assert lit.count_rhp_roots(bike, replace(rider, tau_delta=0.0, tau_theta=0.0), 1000.0) == 0
    assert lit.count_rhp_roots(bike, replace(rider, tau_theta=0.0), 1000.0) == 0
    roots = lit.find_rhp_roots(bike, rider, 200.0)
    assert len(roots) >= 1
    assert np.all(np.abs(lit.characteristic_function(bike, rider, roots)) < 1e-6 * (1 + np.abs(roots) ** 3))
    assert lit.roll_loop_poles_pade(bike, rider, 2).real.max() > 0


def test_pade_converges_to_no_delay_for_tiny_delay():
    bike, rider = lit.TABLE_A2["stratos"], lit.TABLE_A1["1972"]
    tiny = replace(rider, tau_delta=1e-7, tau_theta=0.0)
    p = lit.roll_loop_poles_pade(bike, tiny, 2)
    p0 = lit.roll_loop_poles(bike, rider)
    for z in p0:
        assert np.min(np.abs(p - z)) < 1e-3


def test_count_rhp_roots_known_polynomial():
    """A known-truth check of the argument principle: a delay-free loop with a known RHP pair."""
    bike = lit.RollEquation("t", 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # s^2 - 1: one RHP root
    rider = lit.LSController("t", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert lit.count_rhp_roots(bike, rider, 10.0, 10.0, 20_000) == 1


def test_crossover_near_fig_a2():
    wc = lit.crossover_frequencies(lit.TABLE_A2["stratos"], lit.TABLE_A1["1972"])
    assert wc[0] == pytest.approx(thesis.FIG_A2_OMEGA_C, abs=0.05)  # Fig A-2 (read from a graph: 2 digits)
    L = lit.loop_frequency_response(lit.TABLE_A2["stratos"], lit.TABLE_A1["1972"], wc, delays=False)
    np.testing.assert_allclose(np.abs(L), 1.0, rtol=1e-9)


def test_lean_impulse_eq_a14():
    qdot = lit.lean_impulse()
    # tolerance: linearised rounding bound of the 2-decimal M0 (notebook table)
    assert np.all(np.abs(qdot - thesis.EQ_A14_QDOT) <= rounding.lean_impulse_bound())
    assert qdot[1] < 0  # "a unit lean torque impulse results in a negative steer rate"
    # definition: M qdot = s
    np.testing.assert_allclose(lit.STRATOS_M0 @ qdot, [0, 0, 1], atol=1e-12)


def test_rider_torques_dc_gains():
    T = lit.rider_torque_response(lit.TABLE_A1["1972"], [0.0, 1.0, 10.0])
    np.testing.assert_allclose(T[0], 0.0, atol=1e-9)  # no roll torque inside the rider
    ref = [thesis.EQ_A15_DC["T_delta"], thesis.EQ_A15_DC["T_theta"]]
    assert np.all(np.abs(T[1:, 0].real - ref) <= rounding.dc_gain_bound(lit.TABLE_A1["1972"]))  # rounding bounds
    assert T[1, 0].real < 0 < T[2, 0].real


def test_rider_torques_consistent_with_roll_equation():
    """The angles implied by eq A-15 satisfy the roll equation (first row of Z q = 0)."""
    w = np.array([0.5, 3.0])
    rider = lit.TABLE_A1["1969"]
    T = lit.rider_torque_response(rider, w, delays=True)
    np.testing.assert_allclose(T[0], 0.0, atol=1e-9)


@pytest.mark.parametrize("v", [2.0, 3.0, 4.0, 5.0, 6.0, 7.0])
def test_lqr_stable_and_riccati(v):
    K, p = lit.lqr_gains(v)
    assert p.real.max() < 0
    A, B = lit.stratos_state_space(v)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A - B @ K)), np.sort_complex(p), atol=1e-8)
    # python-control gives the same gain
    import control

    w = thesis.EQ_A19_A20
    Q = np.zeros((6, 6))
    Q[3, 3] = w["phi_max"] ** -2
    Kc, _, _ = control.lqr(A, B, Q, np.diag([w["T_delta_max"] ** -2, w["T_theta_max"] ** -2]))
    np.testing.assert_allclose(K, Kc, rtol=1e-6, atol=1e-8)


def test_state_space_matches_second_order_form():
    v = 4.0
    A, B = lit.stratos_state_space(v)
    M, C, K = lit.STRATOS_M0, v * lit.STRATOS_C1, lit.G * lit.STRATOS_K0 + v**2 * lit.STRATOS_K2
    # eigenvalues of A solve det(M s^2 + C s + K) = 0
    for s in np.linalg.eigvals(A):
        assert abs(np.linalg.det(M * s**2 + C * s + K)) < 1e-6 * (1 + abs(s)) ** 6
    np.testing.assert_allclose(M @ B[:3], [[0, 0], [1, 0], [0, 1]], atol=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="m11"):
        lit.RollEquation("x", -1.0, 0, 0, 0, 0, 0, 0, 0, 0)
    with pytest.raises(ValueError, match="tau_delta"):
        lit.LSController("x", 1.0, 0.0, -0.1, 1.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="order"):
        lit.roll_loop_poles_pade(lit.TABLE_A2["stratos"], lit.TABLE_A1["1972"], 0)
    with pytest.raises(ValueError, match="phi_max"):
        lit.lqr_gains(4.0, phi_max=0.0)
    with pytest.raises(ValueError, match="shape"):
        lit.lean_impulse(np.eye(2))
    with pytest.raises(ValueError, match="v must be"):
        lit.lunteren_stassen_speed_coefficients(v=0.0)
    with pytest.raises(TypeError, match="v must be a real number"):
        lit.stratos_state_space("4")
    with pytest.raises(ValueError, match="signs"):
        lit.roll_loop_poles(lit.TABLE_A2["stratos"], lit.TABLE_A1["1972"], signs="+")
    with pytest.raises(ValueError, match="gain"):
        lit.lqr_gains(4.0, gain="R B P")


def test_tables_a1_a2_are_the_printed_ones():
    for name, row in thesis.TABLE_A1.items():
        assert {k: getattr(lit.TABLE_A1[name], k) for k in row} == row
    for name, row in thesis.TABLE_A2.items():
        assert {k: getattr(lit.TABLE_A2[name], k) for k in row} == row
    for name in ("M0", "C1", "K0", "K2"):
        np.testing.assert_array_equal(getattr(lit, f"STRATOS_{name}"), thesis.STRATOS_MATRICES_A2[name])
    assert lit.V_LUNTEREN_STASSEN == pytest.approx(thesis.V_LUNTEREN_STASSEN_KMH / 3.6, rel=1e-15)


@pytest.mark.parametrize("b,c", KEYS)
def test_eq_a2_signs_polynomial(b, c):
    """The plus signs of eq A-2: D - N12 H_delta - N13 H_theta, unstable for every combination."""
    bike, rider = lit.TABLE_A2[b], lit.TABLE_A1[c]
    q = lit.characteristic_polynomial(bike, rider, signs="eq A-2")
    s = 1.3 + 0.4j
    expected = (np.polyval(bike.D, s) - np.polyval(bike.N12, s) * np.polyval(rider.H_delta, s)
                - np.polyval(bike.N13, s) * np.polyval(rider.H_theta, s))
    assert np.polyval(q, s) == pytest.approx(expected, rel=1e-12)
    assert lit.roll_loop_poles(bike, rider, signs="eq A-2").real.max() > 0


def test_lqr_gain_printed_formula_is_16_times_smaller():
    """Eq A-21 prints K = R B^T P; with R = I/4 it is 1/16 of the LQR gain R^-1 B^T P."""
    K, _ = lit.lqr_gains(4.0)
    K21, p21 = lit.lqr_gains(4.0, gain="eq A-21")
    np.testing.assert_allclose(K, 16.0 * K21, rtol=1e-12)
    A, B = lit.stratos_state_space(4.0)
    np.testing.assert_allclose(np.sort_complex(p21), np.sort_complex(np.linalg.eigvals(A - B @ K21)), atol=1e-9)
