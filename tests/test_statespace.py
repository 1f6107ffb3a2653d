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


def test_pade_realisations_have_one_transfer_function(ol):
    om = np.array([0.5, 3.0, 20.0])
    resp = []
    for form in rider.PADE_FORMS:
        A, B, C, _ = statespace.closed_loop_continuous(ol, "pade", 0.03, 2, form)
        resp.append(np.array([C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B) for w in om]))
    np.testing.assert_allclose(resp[0], resp[1], rtol=1e-9)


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
