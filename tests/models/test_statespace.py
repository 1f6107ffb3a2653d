"""Tests of bikeid_core.models.statespace: the one closed-loop implementation."""
import numpy as np
import pytest
from threadpoolctl import threadpool_info

from bikeid_core.ident import threads
from bikeid_core.models import loop, rider, statespace, whipple
from bikeid_core.thesis import printed

GAINS = np.array([12.0, -3.0, 40.0, 0.8, -5.0, 90.0, -3.0, -0.12])


@pytest.fixture(scope="module")
def ol():
    bike = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())
    return statespace.open_loop(bike.A(3.0), bike.B(), printed.H_FW_EQ_3_1, GAINS, rider.OMEGA_C, rider.ZETA)


def test_open_loop_is_affine_in_the_gains():
    bike = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())

    def S(g):
        return statespace.open_loop(bike.A(3.0), bike.B(), printed.H_FW_EQ_3_1, g, rider.OMEGA_C, rider.ZETA,
                                    has_int=True).S()
    a, b = np.array(GAINS), np.roll(GAINS, 3)
    for M0, Ma, Mb, Mab in zip(S(np.zeros(8)), S(a), S(b), S(0.3 * a + 0.7 * b)):
        np.testing.assert_allclose(Mab, M0 + 0.3 * (Ma - M0) + 0.7 * (Mb - M0), atol=1e-9)


@pytest.mark.parametrize("hold", statespace.HOLDS)
def test_discretisation_derivative_matches_finite_differences(ol, hold):
    A, B, _, _ = statespace.closed_loop_continuous(ol)
    rng = np.random.default_rng(1)
    dA, dB = rng.standard_normal(A.shape), rng.standard_normal(B.shape)
    _, [(dPhi, dG0, dG1)] = statespace.discretisation_derivative(A, B, [dA], [dB], 0.005, hold)
    h = 1e-6
    p = statespace.discretise(A + h * dA, B + h * dB, 0.005, hold)
    m = statespace.discretise(A - h * dA, B - h * dB, 0.005, hold)
    for exact, plus, minus in zip((dPhi, dG0, dG1), p, m):
        np.testing.assert_allclose(exact, (plus - minus) / (2 * h), atol=1e-7)


@pytest.mark.parametrize("tau_d, order", [(1e-6, 2), (0.03, 2), (0.03, 6), (0.1, 4)])
def test_the_pade_realisation_is_control_pade(tau_d, order):
    """The one Padé state-space form has the transfer function of ``control.pade`` (the
    realisation the fits used before, ``tf2ss`` of it, had the same one)."""
    import control

    A, B, C, D = rider.pade_matrices(tau_d, order)
    num, den = control.pade(tau_d, order)
    s = 1j * np.array([0.5, 3.0, 20.0, 200.0])
    H = np.array([(C @ np.linalg.solve(x * np.eye(order) - A, B) + D)[0, 0] for x in s])
    np.testing.assert_allclose(H, np.polyval(num, s) / np.polyval(den, s), rtol=1e-9)


def test_pade_closed_loop_has_the_poles_of_the_transfer_function_loop(ol):
    """Closed through the Padé form, the loop's transfer function equals the one closed
    through ``control.pade`` as a transfer function (eq 4-42), at 1e-9."""
    import control

    A, B, C, _ = statespace.closed_loop_continuous(ol, "pade", 0.03, 2)
    A0, B0, C0, _ = statespace.closed_loop_continuous(ol)
    om = np.array([0.5, 3.0, 20.0])
    num, den = control.pade(0.03, 2)
    # the delay sits between T and T_a: the undelayed loop's open system S closed by hand
    A_S, B_S = ol.S()
    iT = ol.iT
    for w_ in om:
        s = 1j * w_
        P = np.polyval(num, s) / np.polyval(den, s)
        # x' = A_S x + B_S[:, 0] w + B_S[:, 1] T_a, T_a = P e_T^T x
        M = s * np.eye(A_S.shape[0]) - A_S - P * np.outer(B_S[:, 1], np.eye(A_S.shape[0])[iT])
        x = np.linalg.solve(M, B_S[:, 0])
        H_ref = np.array([x[2], x[3]])
        H = (C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B))[:2, 0]
        np.testing.assert_allclose(H, H_ref, rtol=1e-9)


def test_delay_line_structure():
    Phi = np.diag([0.5, 0.25])
    G0 = np.array([[1.0, 2.0], [0.0, 3.0]])
    G1 = np.array([[0.0, 5.0], [0.0, 7.0]])
    A, Bw, B1 = statespace.close_delay_line(3, Phi, G0, G1, np.array([1.0, 0.0]))
    assert A.shape == (5, 5)
    np.testing.assert_array_equal(A[:2, 4], G0[:, 1])          # u[k] = z_3
    np.testing.assert_array_equal(A[:2, 3], G1[:, 1])          # u[k+1] = z_2
    np.testing.assert_array_equal(A[2, :2], [1.0, 0.0])        # z_1[k+1] = s[k]
    np.testing.assert_array_equal(A[3:, 2:4], np.eye(2))       # shift register
    with pytest.raises(ValueError, match="d"):
        statespace.close_delay_line(0, Phi, G0, G1, np.ones(2))


def test_growth_rate():
    assert statespace.growth_rate([[2.0]], 10.0) == pytest.approx(10 * np.log(2.0))
    assert np.isnan(statespace.growth_rate([[np.inf]], 10.0))


def test_single_thread_blas_limits_and_restores():
    before = [i["num_threads"] for i in threadpool_info()]
    with threads.single_thread_blas():
        assert all(i["num_threads"] == 1 for i in threadpool_info() if i["user_api"] == "blas")
    assert [i["num_threads"] for i in threadpool_info()] == before


def test_the_pade_form_discretises_for_a_tiny_delay_at_high_order():
    """Why the balanced realisation is the one kept: at tau_d = 1e-6 s the companion form
    (``tf2ss`` of ``control.pade``, the fits' realisation before) is off by 25 % at order 4
    and overflows at order 6 once discretised; the balanced one gives the same response at
    every order, within 1e-4 of the undelayed loop (a 1 us delay)."""
    def response(*mats):
        Ad, Bd, _ = statespace.discretise(mats[0], mats[1], 0.005, "zoh")
        return loop.simulate_matrices(Ad, Bd, mats[2], mats[3], w)

    g = rider.RiderGains(**printed.free_gains(printed.TABLE_4_1[105]["tau0"][4][0]))  # a stable loop (Table 4-1, run 105, 3.2 m/s)
    bike = whipple.thesis_model()
    ol = statespace.open_loop(bike.A(3.2), bike.B(), printed.H_FW_EQ_3_1, g.as_array(), rider.OMEGA_C, rider.ZETA)
    w = np.zeros(2000)
    w[100:160] = -200.0 * np.hanning(60)
    y0 = response(*statespace.closed_loop_continuous(ol))
    y2 = response(*statespace.closed_loop_continuous(ol, "pade", 1e-6, 2))
    for order in (4, 6):
        y = response(*statespace.closed_loop_continuous(ol, "pade", 1e-6, order))
        np.testing.assert_allclose(y, y2, atol=1e-7 * np.abs(y0).max())
    np.testing.assert_allclose(y2, y0, atol=1e-4 * np.abs(y0).max())
