"""Tests of bikeid_core.mechanics.pendulum against thesis Appendix C (eq C-1..C-12)."""
import numpy as np
import pytest
import sympy as sm

from bikeid_core.thesis import printed as thesis

from bikeid_core.mechanics import pendulum as pen
from bikeid_core.report import double_pendulum as report


def test_derived_matrices_equal_printed():
    eq, pr = pen.derive_equations(), pen.printed_matrices()
    for k in ("M", "C", "K"):
        assert sm.simplify(eq[k] - pr[k]) == sm.zeros(3, 3), k


def test_printed_coordinates_do_not_give_printed_matrices():
    """The printed x2, y2 (l1 and theta instead of l2 and phi + theta) contradict eq C-3/C-4."""
    eq, pr = pen.derive_equations(printed_coordinates=True), pen.printed_matrices()
    assert sm.simplify(eq["M"] - pr["M"]) != sm.zeros(3, 3)


def test_single_pendulum_limit():
    """m2 -> 0: base pendulum on a cart, known result M22 = m l^2/3, K22 = -m g l/2."""
    M, C, K = pen.matrices(pen.PendulumParameters(m1=2.0, l1=1.5, m2=1e-12, l2=1.0))
    assert M[1, 1] == pytest.approx(2.0 * 1.5**2 / 3)
    assert K[1, 1] == pytest.approx(-2.0 * 9.81 * 1.5 / 2)
    assert M[0, 1] == pytest.approx(2.0 * 1.5 / 2)
    np.testing.assert_allclose(C, 0.0)


def test_matrices_symmetric_and_upright_unstable():
    M, C, K = pen.matrices()
    np.testing.assert_allclose(M, M.T)
    np.testing.assert_allclose(K, K.T)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    Mr, _, Kr = pen.reduce(M, C, K, np.eye(3)[:, 1:])
    assert np.linalg.eigvals(np.linalg.solve(Mr, -Kr)).real.max() > 0  # s^2 > 0: unstable


def test_cart_lqr_accelerates_into_fall():
    K, p, A, B = pen.cart_lqr()
    assert p.real.max() < 0
    # F_u = -K x: positive phi (falling towards +x) must push the cart towards +x
    assert K[0, 3] < 0 and K[0, 1] < 0


def test_lean_lqr_positive_feedback_and_stable():
    K, p, A, B = pen.lean_lqr()
    assert p.real.max() < 0
    assert np.all(K < 0)  # "positive roll and lean angle and rate feedback" (signs of eq C-12)
    import control

    Kc, _, _ = control.lqr(A, B, np.diag([0, 0, 1.0, 0]), np.array([[1.0]]))
    np.testing.assert_allclose(K, Kc, rtol=1e-6)


def test_lean_noise_simulation_matches_reference_and_is_deterministic():
    out = pen.simulate_lean_noise(duration=2.0, fs=100.0, seed=3)
    again = pen.simulate_lean_noise(duration=2.0, fs=100.0, seed=3)
    np.testing.assert_array_equal(out["phi"], again["phi"])
    # reference: scipy's dlsim of the same ZOH discretisation
    import scipy.signal

    K, _, A, B = pen.lean_lqr()
    Mr = pen.reduce(*pen.matrices(), np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))[0]
    Bw = np.vstack([np.linalg.solve(Mr, [[1.0], [0.0]]), np.zeros((2, 1))])
    Ad, Bd, *_ = scipy.signal.cont2discrete((A - B @ K, Bw, np.eye(4), np.zeros((4, 1))), 0.01, method="zoh")
    _, y, _ = scipy.signal.dlsim(scipy.signal.dlti(Ad, Bd, np.eye(4), np.zeros((4, 1)), dt=0.01), out["T_phi"][:, None])
    np.testing.assert_allclose(out["phi"], y[:, 2], atol=1e-12)
    np.testing.assert_allclose(out["theta"], y[:, 3], atol=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="m1"):
        pen.PendulumParameters(m1=0.0)
    with pytest.raises(ValueError, match="q_u"):
        pen.cart_lqr(q_u=0.0)
    with pytest.raises(ValueError, match="Q must be"):
        pen.lean_lqr(Q=np.eye(3))
    with pytest.raises(ValueError, match="reduction matrix"):
        pen.reduce(*pen.matrices(), np.eye(2))
    with pytest.raises(ValueError, match="duration"):
        pen.simulate_lean_noise(duration=0.0)


@pytest.mark.parametrize("kw, exc, match", [
    ({"m1": "50"}, TypeError, "PendulumParameters.m1"), ({"l2": 0.0}, ValueError, "PendulumParameters.l2"),
    ({"g": [9.81]}, TypeError, "PendulumParameters.g"), ({"m2": float("nan")}, ValueError, "m2"),
])
def test_parameters_validated(kw, exc, match):
    with pytest.raises(exc, match=match):
        pen.PendulumParameters(**kw)


def test_public_functions_validate():
    with pytest.raises(TypeError, match="par must be a PendulumParameters"):
        pen.matrices({"m1": 50.0})
    with pytest.raises(ValueError, match="q_u"):
        pen.cart_lqr(q_u=0.0)
    with pytest.raises(TypeError, match="seed"):
        pen.simulate_lean_noise(seed=1.5)
    with pytest.raises(ValueError, match="fs"):
        pen.simulate_lean_noise(fs=-100.0)


def test_report_tables():
    K, p, _, _ = pen.lean_lqr()
    t = report.lean_gain_table(K)
    assert t["same sign"].all()
    assert (t["thesis eq C-12 (unknown m, l)"].to_numpy() == thesis.EQ_C12_K).all()
    assert report.derived_vs_printed(printed_coordinates=True).loc[:, "M"].item() == "False"
    d = pen.printed_difference(printed_coordinates=True)
    assert d["M"] != sm.zeros(3, 3) and d["C"] == sm.zeros(3, 3)
    assert all(x == sm.zeros(3, 3) for x in pen.printed_difference().values())
