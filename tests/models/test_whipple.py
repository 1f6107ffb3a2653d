"""Tests of bikeid_core.models.whipple against Meijaard et al. (2007)."""
import math

import numpy as np
import pytest

from bikeid_core.models import whipple
from bikeid_core.thesis import printed

# Meijaard et al. (2007), section 5 / Table 2: canonical matrices of the benchmark
M_MEIJAARD = np.array([[80.81722, 2.31941332208709], [2.31941332208709, 0.29784188199686]])
C1_MEIJAARD = np.array([[0.0, 33.86641391492494], [-0.85035641456978, 1.68540397397560]])
K0_MEIJAARD = np.array([[-80.95, -2.59951685249872], [-2.59951685249872, -0.80329488458618]])
K2_MEIJAARD = np.array([[0.0, 76.59734589573222], [0.0, 2.65431523794604]])
WEAVE_MEIJAARD = 4.292382  # m/s, Meijaard et al. (2007)
CAPSIZE_MEIJAARD = 6.024262  # m/s


@pytest.fixture(scope="module")
def bike():
    return whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())


def test_benchmark_parameters_names_and_values():
    par = whipple.benchmark_parameters()
    assert tuple(par) == whipple.PARAMETER_NAMES
    assert par["IHxx"] == 0.05892 and par["IHxz"] == -0.00756 and par["IHzz"] == 0.00708
    assert par["lam"] == pytest.approx(math.pi / 10, abs=1e-15)


def test_canonical_matrices_match_meijaard(bike):
    for ours, ref in zip((bike.M, bike.C1, bike.K0, bike.K2),
                         (M_MEIJAARD, C1_MEIJAARD, K0_MEIJAARD, K2_MEIJAARD)):
        np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-12)


def test_weave_and_capsize_speeds(bike):
    assert abs(bike.weave_speed() - WEAVE_MEIJAARD) < 1e-5
    assert abs(bike.capsize_speed() - CAPSIZE_MEIJAARD) < 1e-5


def test_capsize_speed_is_root_of_stiffness_determinant(bike):
    # independent check: an eigenvalue passes through 0 where det(g K0 + v^2 K2) = 0
    vc = bike.capsize_speed()
    K = bike.g * bike.K0 + vc**2 * bike.K2
    assert abs(np.linalg.det(K)) < 1e-8


def test_eigenvalues_at_5_mps(bike):
    # Meijaard et al. (2007) Table 2, v = 5 m/s
    ev = bike.eigenvalues(5.0)[0]
    expected = np.array([-0.32286642900409, -0.77534188219585 + 4.46486771378823j,
                         -0.77534188219585 - 4.46486771378823j, -14.07838969279822])
    for e in expected:
        assert np.min(np.abs(ev - e)) < 1e-6
    assert bike.eigenvalues(np.linspace(0, 10, 11)).shape == (11, 4)


def test_stability_between_weave_and_capsize(bike):
    ev = bike.eigenvalues([4.0, 5.0, 6.0, 6.5])
    assert ev[0].real.max() > 0 and ev[1].real.max() < 0 and ev[2].real.max() < 0 and ev[3].real.max() > 0


def test_state_space_structure(bike):
    A, B = bike.A(3.0), bike.B()
    np.testing.assert_array_equal(A[2:], np.hstack([np.eye(2), np.zeros((2, 2))]))
    np.testing.assert_allclose(B[:2], np.linalg.inv(bike.M))
    sys = bike.state_space(3.0)
    assert sys.output_labels == ["phi", "delta"]
    # H_yf(0) = (g K0)^-1 (static response)
    H0 = bike.frequency_response(0.0, [0.0])[0]
    np.testing.assert_allclose(H0, np.linalg.inv(bike.g * bike.K0), rtol=1e-10)


def test_frequency_response_matches_transfer_function(bike):
    H = bike.transfer_function(4.0)
    om = np.array([0.5, 3.0, 20.0])
    ours = bike.frequency_response(4.0, om)
    theirs = np.moveaxis(H(1j * om), -1, 0)
    np.testing.assert_allclose(ours, theirs, rtol=1e-8)


@pytest.mark.parametrize("name, value, match", [
    ("mB", -1.0, "mB"), ("IFyy", 0.0, "IFyy"), ("rR", -0.3, "rR"), ("w", float("nan"), "w"),
    ("lam", 2.0, "lam"), ("IBxz", 10.0, "body B"),
])
def test_bad_parameters_raise(name, value, match):
    par = dict(whipple.benchmark_parameters(), **{name: value})
    with pytest.raises(ValueError, match=match):
        whipple.canonical_matrices(par)


def test_missing_parameter_raises():
    par = whipple.benchmark_parameters()
    del par["xH"]
    with pytest.raises(ValueError, match="xH"):
        whipple.WhippleModel.from_parameters(par)


def test_bad_speed_and_matrices(bike):
    with pytest.raises(ValueError, match="v"):
        bike.A(-1.0)
    with pytest.raises(ValueError, match="v"):
        bike.A(float("inf"))
    with pytest.raises(ValueError, match="M must have shape"):
        whipple.WhippleModel(np.eye(3), bike.C1, bike.K0, bike.K2)
    with pytest.raises(ValueError, match="positive definite"):
        whipple.WhippleModel(-np.eye(2), bike.C1, bike.K0, bike.K2)
    with pytest.raises(ValueError, match="g"):
        whipple.WhippleModel(bike.M, bike.C1, bike.K0, bike.K2, g=-9.81)


def test_canonical_does_not_mutate_input():
    par = whipple.benchmark_parameters()
    before = dict(par)
    whipple.canonical_matrices(par)
    assert par == before


def test_heading_and_path_constant_steer_is_a_circle():
    # constant steer: psi_dot = v delta cos(lam) / w, path radius R = w / (delta cos(lam))
    w, c, lam, v, delta = 1.02, 0.08, math.pi / 10, 4.0, 0.05
    R = w / (delta * math.cos(lam))
    T = 2 * math.pi * R / v  # one full circle
    t = np.linspace(0.0, T, 20001)
    psi, x, y = whipple.heading_and_path(t, np.full_like(t, delta), v, w, c, lam)
    assert psi[-1] == pytest.approx(2 * math.pi, rel=1e-12)
    np.testing.assert_allclose(x**2 + (y - R) ** 2, R**2, rtol=1e-6)
    assert abs(x[-1]) < 1e-4 and abs(y[-1]) < 1e-4


def test_heading_and_path_rate_term():
    t = np.linspace(0.0, 1.0, 1001)
    delta = 0.1 * t
    psi, _, _ = whipple.heading_and_path(t, delta, 0.0, 1.0, 0.1, 0.0)
    # v = 0: psi = c delta / w exactly
    np.testing.assert_allclose(psi, 0.1 * delta, atol=1e-12)


def test_heading_and_path_bad_input():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="same length"):
        whipple.heading_and_path(t, np.zeros(10), 1.0, 1.0, 0.1, 0.3)
    with pytest.raises(ValueError, match="increasing"):
        whipple.heading_and_path(t[::-1], np.zeros(11), 1.0, 1.0, 0.1, 0.3)
    with pytest.raises(ValueError, match="wheelbase"):
        whipple.heading_and_path(t, np.zeros(11), 1.0, -1.0, 0.1, 0.3)
    with pytest.raises(ValueError, match="forward speed"):
        whipple.heading_and_path(t, np.zeros(11), -1.0, 1.0, 0.1, 0.3)


def test_lateral_acceleration_is_v_times_heading_rate():
    v, w, c, lam = 5.0, 1.02, 0.08, 0.3
    a = whipple.lateral_acceleration(0.02, 0.3, v, w, c, lam)
    psi_dot = (v * 0.02 + c * 0.3) * math.cos(lam) / w
    assert a == pytest.approx(v * psi_dot, rel=1e-14)


# ----------------------------------------------------------------- thesis section 3-1-2 matrices
def test_thesis_model_is_the_printed_matrices():
    for name, X in printed.MATRICES_3_1_2.items():
        np.testing.assert_array_equal(printed.MATRICES_3_1_2[name], X)
    bike = whipple.thesis_model()
    for name in ("M", "C1", "K0", "K2"):
        np.testing.assert_array_equal(getattr(bike, name), printed.MATRICES_3_1_2[name])
    assert bike.g == 9.81 and bike.params is None


# ----------------------------------------------------------------- bad input at the public boundary
@pytest.mark.parametrize("name, value, exc, match", [
    ("mB", "85", TypeError, r"parameter 'mB' \(mass, kg\) must be a real number, got str '85'"),
    ("w", np.array([1.02]), TypeError, r"parameter 'w' \(wheelbase, m\) must be a real number"),
    ("c", [0.08, 0.08], TypeError, r"parameter 'c' \(trail, m\)"),
    ("lam", True, TypeError, "parameter 'lam'"),
    ("mB", 85000.0, ValueError, r"parameter 'mB' \(mass, kg\) must be in \(0.0, 1000.0\], got 85000.0"),
    ("rR", 300.0, ValueError, "rear wheel radius"),
    ("IBxx", 1e6, ValueError, "inertia"),
    ("g", 981.0, ValueError, "gravity"),
])
def test_from_parameters_bad_values_name_the_parameter(name, value, exc, match):
    par = dict(whipple.benchmark_parameters(), **{name: value})
    with pytest.raises(exc, match=match):
        whipple.WhippleModel.from_parameters(par)


def test_from_parameters_accepts_nominal_values_and_numpy_scalars():
    class U:  # an uncertainties-like number
        nominal_value = 85.0

    par = dict(whipple.benchmark_parameters(), mB=U(), w=np.float64(1.02))
    np.testing.assert_array_equal(whipple.WhippleModel.from_parameters(par).M,
                                  whipple.WhippleModel.from_parameters(whipple.benchmark_parameters()).M)


def test_from_parameters_not_a_dict():
    with pytest.raises(ValueError, match="par must be a dict"):
        whipple.WhippleModel.from_parameters([1.0] * 26)


def test_speed_and_geometry_must_be_real_numbers(bike):
    with pytest.raises(TypeError, match=r"v \(forward speed\) must be a real number, got str"):
        bike.A("3.2")
    with pytest.raises(TypeError, match="v"):
        bike.A(np.array([3.2, 4.0]))
    with pytest.raises(TypeError, match="wheelbase"):
        whipple.lateral_acceleration(0.01, 0.0, 5.0, "1.02", 0.08, 0.3)
    with pytest.raises(ValueError, match="steer axis tilt"):
        whipple.lateral_acceleration(0.01, 0.0, 5.0, 1.02, 0.08, 2.0)
    with pytest.raises(TypeError, match="delta"):
        whipple.heading_and_path([0.0, 1.0], ["a", "b"], 5.0, 1.02, 0.08, 0.3)
