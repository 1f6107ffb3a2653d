"""Tests of bikeid_core.mechanics.tmt: TMT derivations against the thesis's printed matrices."""
import time

import numpy as np
import pytest
import sympy as sp
from sympy.physics import mechanics as me

from bikeid_core.mechanics import tmt as mechanics
from bikeid_core.mechanics.tmt import f, g, h, m, r
from bikeid_core.mechanics.tmt import printed_matrices
from bikeid_core.thesis import printed

S2 = sp.sqrt(2)

PRINTED = {name: printed_matrices(name) for name in printed.MATRICES_6}  # eqs 6-11..6-13, 6-27..6-29, 6-40..6-42


@pytest.mark.parametrize("name", sorted(PRINTED))
@pytest.mark.parametrize("which", [0, 1, 2], ids=["M", "C", "K"])
def test_matrices_equal_printed(name, which):
    eom = mechanics.design(name)
    derived = (eom.M, eom.C, eom.K)[which]
    assert sp.simplify(sp.Matrix(derived) - PRINTED[name][which]) == sp.zeros(2, 2)


def test_matrices_are_symmetric():
    for name in PRINTED:
        eom = mechanics.design(name)
        for A in (eom.M, eom.C, eom.K):
            assert sp.simplify(A - A.T) == sp.zeros(*A.shape)


def test_printed_swing_stiffness_independent_transcription():
    # eq 6-13 typed again here as sympy, independently of the printed text in thesis.printed
    K = sp.Matrix([[-m * (2 * g * h - S2 * r * g) / 2, S2 * r * m * g / 2],
                   [S2 * r * m * g / 2, S2 * r * m * g / 2]])
    assert sp.simplify(sp.Matrix(mechanics.swing_perturbator().K) - K) == sp.zeros(2, 2)


def test_wrong_matrix_is_detected():
    # the check above can fail: a slider with k12 = +m g would not pass
    eom = mechanics.design("slider")
    wrong = sp.Matrix([[-m * g * h, m * g], [m * g, 0]])
    assert sp.simplify(sp.Matrix(eom.K) - wrong) != sp.zeros(2, 2)


def test_rope_roll_torque_eq_6_47():
    eom = mechanics.rope_perturbator()
    assert sp.simplify(eom.F[0] - (-h * f)) == 0  # T_phi = -h f
    assert eom.M == sp.zeros(1, 1) and eom.K == sp.zeros(1, 1)


def test_gravity_designs_have_no_constant_force():
    for name in PRINTED:
        assert mechanics.design(name).F == sp.zeros(2, 1)


def test_swing_against_sympy_mechanics_lagrange():
    """Independent derivation: two particles m/2 at 90 degrees, Lagrange's method."""
    q1, q2 = me.dynamicsymbols("q1 q2")  # phi, theta
    q1d, q2d = me.dynamicsymbols("q1 q2", 1)
    N = me.ReferenceFrame("N")  # N.x lateral, N.y down (as the thesis's z)
    A = me.Point("A")
    A.set_vel(N, 0)
    B = A.locatenew("B", h * sp.sin(q1) * N.x - h * sp.cos(q1) * N.y)
    particles = []
    for k, sign in enumerate((+1, -1)):
        ang = q1 + q2 + sign * sp.pi / 4
        P = B.locatenew(f"P{k}", -r * sp.sin(ang) * N.x + r * sp.cos(ang) * N.y)
        P.set_vel(N, P.pos_from(A).dt(N))
        pa = me.Particle(f"pa{k}", P, m / 2)
        pa.potential_energy = -(m / 2) * g * P.pos_from(A).dot(N.y)  # y points down
        particles.append(pa)
    L = me.Lagrangian(N, *particles)
    LM = me.LagrangesMethod(L, [q1, q2])
    LM.form_lagranges_equations()
    eqs = LM.eom  # = 0 form: d/dt dL/dqd - dL/dq
    qdd = [q1.diff(me.dynamicsymbols._t, 2), q2.diff(me.dynamicsymbols._t, 2)]
    zero = {q1: 0, q2: 0, q1d: 0, q2d: 0, qdd[0]: 0, qdd[1]: 0}
    M_l = eqs.jacobian(qdd).subs(zero)
    K_l = eqs.jacobian([q1, q2]).subs(zero)
    C_l = eqs.jacobian([q1d, q2d]).subs(zero)
    eom = mechanics.swing_perturbator()
    assert sp.simplify(M_l - eom.M) == sp.zeros(2, 2)
    assert sp.simplify(C_l - eom.C) == sp.zeros(2, 2)
    assert sp.simplify(K_l - eom.K) == sp.zeros(2, 2)


def test_numeric_examples_passive_terms():
    # thesis section 6-1-2 and 6-2-2 examples
    ex, ref = printed.PERTURBATOR_EXAMPLES, printed.PASSIVE_6
    Ms, _, Ks = mechanics.swing_perturbator().numeric(ex["swing"])
    assert Ms[0, 0] == pytest.approx(ref["swing"]["m11"], abs=0.005)
    # derived -2 m g h / 3 is 0.12 % off the printed value (see errata): 0.2 % tolerance
    assert Ks[0, 0] == pytest.approx(-2 * ex["swing"]["m"] * ex["swing"]["g"] * ex["swing"]["h"] / 3, rel=1e-12)
    assert Ks[0, 0] == pytest.approx(ref["swing"]["k11"], rel=2e-3)
    Mu, _, Ku = mechanics.sliding_mass_perturbator().numeric(ex["slider"])
    assert Mu[0, 0] == pytest.approx(ref["slider"]["m11"], abs=1e-12)
    assert Ku[0, 0] == pytest.approx(ref["slider"]["k11"], abs=1e-9)


def test_printed_swing_example_arm():
    # section 6-1-2: r = sqrt(2) h / 3
    ex = printed.PERTURBATOR_EXAMPLES["swing"]
    assert ex["r"] == pytest.approx(np.sqrt(2) * ex["h"] / 3, rel=1e-15)


def test_numeric_validation():
    eom = mechanics.sliding_mass_perturbator()
    with pytest.raises(ValueError, match="missing parameter 'h'"):
        eom.numeric({"m": 10.0})
    with pytest.raises(ValueError, match="unknown parameter"):
        eom.numeric({"m": 10.0, "h": 0.7, "r": 1.0})
    with pytest.raises(ValueError, match="positive"):
        eom.numeric({"m": -1.0, "h": 0.7})
    with pytest.raises(ValueError, match="must be a number"):
        eom.numeric({"m": "heavy", "h": 0.7})
    with pytest.raises(ValueError, match="dict"):
        eom.numeric([10.0, 0.7])
    with pytest.raises(ValueError, match="unknown perturbator design"):
        mechanics.design("catapult")


def test_derivations_are_fast_and_cached():
    for fn in mechanics.DESIGNS.values():
        fn.cache_clear()
    t0 = time.perf_counter()
    for fn in mechanics.DESIGNS.values():
        fn()
    assert time.perf_counter() - t0 < 10.0
    assert mechanics.swing_perturbator() is mechanics.swing_perturbator()
