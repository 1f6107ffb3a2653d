"""Tests of bikeid_core.models.external: H_fw from virtual power vs the thesis Autolev value."""
import numpy as np
import pytest

from bikeid_core.models import external
from bikeid_core.thesis import printed

# Run 105 parameters w, c, lam (as stored in 00105.mat).
PAR_105 = {"w": 1.07592990113, "c": 0.0717614614396, "lam": 0.350468370354}


def test_symbolic_derivation_matches_closed_form():
    import sympy as sp

    d = external.derive_lateral_force_map()
    s = d["symbols"]
    vals = {s["x"]: 0.3, s["z"]: -1.1, s["c"]: 0.08, s["w"]: 1.02, s["lam"]: 0.31}
    H_sym = np.array([float(e) for e in d["H_fw"].subs(vals)])
    par = {"w": 1.02, "c": 0.08, "lam": 0.31}
    np.testing.assert_allclose(H_sym, external.lateral_force_map(par, 0.3, -1.1), rtol=1e-14)
    # the linearised velocity holds the yaw term v*psi, which gives no generalized force
    assert sp.simplify(d["v_Py"].diff(s["v"]) - (s["psi"] + s["x"] * s["delta"]
                                                 * sp.cos(s["lam"]) / s["w"])) == 0


def test_virtual_power_by_finite_differences():
    """Independent check: the lateral velocity of the point (nonlinear kinematics with the
    heading constraint) per unit roll/steer rate, by finite differences."""
    x, z = 0.23, -0.91
    c, wb, lam = PAR_105["c"], PAR_105["w"], PAR_105["lam"]

    def vy(phid, deltad, phi=0.0, psi=0.0, delta=0.0, v=3.0):
        psid = (v * delta + c * deltad) * np.cos(lam) / wb
        # y = y_R + x sin(psi) - z sin(phi) cos(psi)
        return (v * np.sin(psi) + x * np.cos(psi) * psid
                - z * (np.cos(phi) * phid * np.cos(psi) - np.sin(phi) * np.sin(psi) * psid))

    h = 1e-6
    H_fd = np.array([(vy(h, 0) - vy(-h, 0)) / (2 * h), (vy(0, h) - vy(0, -h)) / (2 * h)])
    np.testing.assert_allclose(H_fd, external.lateral_force_map(PAR_105, x, z), rtol=1e-8)


def test_reproduces_thesis_autolev_value():
    """Eq 3-1: H_fw = [0.91, 0.014408] (Autolev) for the rope point x = 0.23, z = -0.91."""
    H = external.lateral_force_map(PAR_105)
    np.testing.assert_allclose(H, printed.H_FW_EQ_3_1, rtol=1e-4)
    x = external.rope_x_for_steer_entry(PAR_105, printed.H_FW_EQ_3_1[1])
    assert x == pytest.approx(external.ROPE_POINT[0], abs=1e-4)


def test_bad_parameters():
    with pytest.raises(ValueError, match="missing 'lam'"):
        external.lateral_force_map({"w": 1.0, "c": 0.1})
    with pytest.raises(ValueError, match="wheelbase"):
        external.lateral_force_map({"w": 0.0, "c": 0.1, "lam": 0.3})


def test_force_at_rear_contact_line_gives_no_steer_torque():
    H = external.lateral_force_map(PAR_105, x=0.0, z=-1.0)
    assert H[1] == 0.0 and H[0] == 1.0


def test_parameters_as_text_or_vector_are_named():
    with pytest.raises(TypeError, match=r"par\['lam'\] \(steer axis tilt\) must be a real number, got str"):
        external.lateral_force_map({"w": 1.0, "c": 0.1, "lam": "0.3"})
    with pytest.raises(TypeError, match="x must be a real number, got ndarray"):
        external.lateral_force_map(PAR_105, x=np.array([0.2, 0.3]))
    with pytest.raises(ValueError, match="steer entry of H_fw is 0"):
        external.rope_x_for_steer_entry({"w": 1.0, "c": 0.0, "lam": 0.3}, 0.01)
