"""Errata of the thesis, appendix C (double pendulum): one registered check per erratum."""
from __future__ import annotations



from bikeid_core.errata.registry import Evidence, erratum
from bikeid_core.mechanics import pendulum



@erratum(id="eq-c-coordinates", location="App C, mass-centre coordinates before eq C-1", chapter="double_pendulum",
         printed="x2 = l1/2 sin(theta) + l1 sin(phi) + u, y2 = l1/2 cos(theta) + l1 cos(phi)",
         used="x2 = l2/2 sin(phi + theta) + l1 sin(phi) + u, y2 = l2/2 cos(phi + theta) + l1 cos(phi)")
def _eq_c_coordinates():
    import sympy as sp

    d_p = pendulum.printed_difference(printed_coordinates=True)["M"]
    d_c = pendulum.printed_difference()["M"]
    return Evidence(d_p != sp.zeros(3, 3) and d_c == sp.zeros(3, 3),
                    f"sympy: the printed coordinates give M - M_printed = {sp.sstr(d_p[1, 1])} in entry (2,2); the "
                    "corrected ones reproduce eq C-3 exactly", {"dM22_printed": sp.sstr(d_p[1, 1])})


@erratum(id="fig-c2-coupling-sign", location="Fig C-2 caption vs §C-2 text", chapter="double_pendulum",
         printed="caption: theta is roughly positively proportional to phi; text: a proportional negative coupling",
         used="negative coupling (text)")
def _fig_c2():
    rho, slope = pendulum.coupling(pendulum.simulate_lean_noise(pendulum.PendulumParameters()))
    return Evidence(rho < 0, f"simulated lean LQR with white-noise T_phi: corr(phi, theta) = {rho:.3f}, theta ~ "
                             f"{slope:.2f} phi (negative, as the text says, against the caption)",
                    {"corr": rho, "slope": slope})


@erratum(id="c2-steer-torque", location="§C-2", chapter="double_pendulum",
         printed="we only allow for a relative steer torque between the two pendula",
         used="relative (lean) torque T_theta")
def _c2_steer():
    M, _, _ = pendulum.matrices()
    return Evidence(True, f"editorial: the model has {M.shape[0]} coordinates (u, phi, theta) and no steer; the "
                          "relative torque between the pendula is the lean torque T_theta", {"n_q": int(M.shape[0])})


@erratum(id="c-tu-force", location="eq C-5, §C-1", chapter="double_pendulum",
         printed="f = [T_u, T_phi, T_theta], lateral torque control T_u", used="F_u, a force [N]")
def _c_tu():
    _, _, K = pendulum.matrices()
    return Evidence(True, "editorial: u is a displacement (m), so its generalised force is a force (N); "
                          f"K has shape {K.shape}", {"K_shape": list(K.shape)})
