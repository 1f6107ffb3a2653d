"""The external-force map H_fw from the principle of virtual power (thesis eq 2-22..2-24).

A lateral force w (N, along the benchmark y axis, positive to the right) acts at a point
P of the rear frame with benchmark coordinates (x, 0, z) in the upright reference
configuration (x forward from the rear contact point, z down, so a point above the ground
has z < 0). The generalized forces on the roll and steer equations are
``f_w = H_fw w`` with ``H_fw = [d(v_P,y)/d(phi_dot), d(v_P,y)/d(delta_dot)]`` evaluated
upright, where the lateral velocity of P is written in the independent speeds with the
non-holonomic constraints of the Whipple model:

* P moves with the rear frame: yaw psi, then roll phi (the frame pitch is constant to
  first order), ``y_P = y_R + x sin(psi) - z sin(phi) cos(psi) + ...``;
* the rear contact point moves along the heading, ``y_R_dot = v sin(psi)``;
* the heading follows eq 2-3, ``psi_dot = (v delta + c delta_dot) cos(lam) / w``.

Linearised: ``v_P,y = v psi + x (v delta + c delta_dot) cos(lam) / w - z phi_dot``, so

    H_fw = [ -z,  x c cos(lam) / w ]^T.

The roll entry is the height of P; the steer entry is the yaw/steer coupling through the
heading equation: steering with rate delta_dot yaws the frame and moves P sideways at
``x c cos(lam) / w`` per unit steer rate. :func:`derive_lateral_force_map` performs the
derivation in sympy; :func:`lateral_force_map` evaluates the closed form.
"""
from __future__ import annotations

import numpy as np

from bikeid_core import validate

__all__ = [
    "ROPE_POINT",
    "lateral_force_map",
    "derive_lateral_force_map",
    "rope_x_for_steer_entry",
]

#: Approximate rope attachment point (x, z) in the benchmark frame (m), the point used by
#: the companion code (just below the seat).
ROPE_POINT = (0.23, -0.91)


def lateral_force_map(par: dict, x: float = ROPE_POINT[0], z: float = ROPE_POINT[1]):
    """H_fw for a lateral force on the rear frame at ``(x, z)`` (eq 2-24).

    Parameters
    ----------
    par : dict
        Benchmark parameters; uses ``w`` (wheelbase, m), ``c`` (trail, m) and ``lam``
        (steer axis tilt, rad).
    x : float, default 0.23
        Longitudinal position of the force point from the rear contact (m).
    z : float, default -0.91
        Vertical position of the force point, benchmark z down (m; negative above the
        ground).

    Returns
    -------
    ndarray, shape (2,)
        ``[H_phi, H_delta]``: roll torque (N m) and steer torque (N m) per newton of
        lateral force, i.e. metres.

    Raises
    ------
    ValueError
        If a parameter is missing, the wheelbase is not positive or the steer axis tilt is
        outside [-pi/2, pi/2].
    TypeError
        If a parameter or ``x``, ``z`` is not a real number (text, a vector).

    References
    ----------
    Thesis eq 2-22..2-24 and eq 3-1; Meijaard et al. (2007) for the heading equation.

    Examples
    --------
    >>> par = {"w": 1.02, "c": 0.08, "lam": np.pi / 10}
    >>> lateral_force_map(par, x=0.3, z=-1.0).round(6)
    array([1.      , 0.022378])
    """
    missing = [k for k in ("w", "c", "lam") if k not in par]
    if missing:
        raise ValueError(f"lateral_force_map needs the parameters w, c and lam; missing "
                         f"{missing[0]!r}")
    wb = validate.positive("par['w'] (wheelbase)", par["w"], unit="m")
    c = validate.real("par['c'] (trail)", par["c"], unit="m")
    lam = validate.real("par['lam'] (steer axis tilt)", par["lam"], -np.pi / 2, np.pi / 2, unit="rad")
    x = validate.real("x", x, unit="m")
    z = validate.real("z", z, unit="m")
    return np.array([-z, x * c * np.cos(lam) / wb])


def rope_x_for_steer_entry(par: dict, H_delta: float) -> float:
    """Longitudinal force position x (m) that gives the steer entry ``H_delta``.

    Inverts ``H_delta = x c cos(lam) / w``.

    Parameters
    ----------
    par : dict
        Benchmark parameters ``w``, ``c``, ``lam``.
    H_delta : float
        Steer entry of H_fw (m), e.g. the printed one of thesis eq 3-1
        (:data:`bikeid_core.thesis.printed.H_FW_EQ_3_1`).

    Returns
    -------
    float
        x (m).

    >>> par = {"w": 1.02, "c": 0.08, "lam": np.pi / 10}
    >>> round(rope_x_for_steer_entry(par, 0.022378), 4)
    0.3
    """
    H_delta = validate.real("H_delta", H_delta, unit="m")
    unit = float(lateral_force_map(par, x=1.0, z=0.0)[1])
    if unit == 0.0:
        raise ValueError(f"the steer entry of H_fw is 0 for every x (trail c = {par['c']!r} m "
                         f"or cos(lam) = 0): no x gives H_delta = {H_delta}")
    return H_delta / unit


def derive_lateral_force_map() -> dict:
    """Derive H_fw with sympy from the virtual power balance (eq 2-22..2-24).

    Returns
    -------
    dict
        ``"H_fw"``: sympy Matrix (2, 1) in the symbols ``x, z, c, w, lam`` (the result);
        ``"v_Py"``: the linearised lateral velocity of the force point in the
        independent speeds (coordinates as plain symbols); ``"symbols"``: dict of the
        sympy symbols used.

    References
    ----------
    Thesis eq 2-22..2-24; the constraint equations are eq 2-3..2-5.

    Examples
    --------
    >>> d = derive_lateral_force_map()
    >>> s = d["symbols"]
    >>> d["H_fw"].T
    Matrix([[-z, c*x*cos(lambda)/w]])
    """
    import sympy as sp

    t = sp.symbols("t")
    x, z, c, wb, lam, v = sp.symbols("x z c w lambda v", real=True)
    phi, delta, psi, yR = (sp.Function(n)(t) for n in ("phi", "delta", "psi", "y_R"))
    phid, deltad = sp.symbols(r"\dot{\phi} \dot{\delta}", real=True)
    phi_s, delta_s, psi_s = sp.symbols("phi delta psi", real=True)

    # Rear-frame point: yaw psi about z, then roll phi about the rotated x axis.
    Rz = sp.Matrix([[sp.cos(psi), -sp.sin(psi), 0], [sp.sin(psi), sp.cos(psi), 0], [0, 0, 1]])
    Rx = sp.Matrix([[1, 0, 0], [0, sp.cos(phi), -sp.sin(phi)], [0, sp.sin(phi), sp.cos(phi)]])
    r_P = sp.Matrix([0, yR, 0]) + Rz * Rx * sp.Matrix([x, 0, z])
    vy = sp.diff(r_P[1], t)
    # Non-holonomic constraints (eq 2-3, 2-5): rear contact along the heading, heading rate.
    psid = (v * delta + c * sp.diff(delta, t)) * sp.cos(lam) / wb
    vy = vy.subs({sp.diff(yR, t): v * sp.sin(psi), sp.diff(psi, t): psid})
    vy = vy.subs({sp.diff(phi, t): phid, sp.diff(delta, t): deltad})
    # Virtual power [dq_dot]^T f_w = [dx_dot]^T w  ->  H_fw = [d x_dot / d q_dot]^T
    upright = {phi: 0, delta: 0, psi: 0}
    H = sp.Matrix([sp.diff(vy, phid), sp.diff(vy, deltad)]).subs(upright)
    H = sp.simplify(H)
    # Linearised velocity, for display.
    eps = sp.symbols("epsilon")
    lin = vy.subs({phi: eps * phi, delta: eps * delta, psi: eps * psi,
                   phid: eps * phid, deltad: eps * deltad})
    v_lin = sp.diff(lin, eps).subs(eps, 0).subs({phi: phi_s, delta: delta_s, psi: psi_s})
    v_lin = sp.expand(v_lin)
    return {"H_fw": H, "v_Py": v_lin,
            "symbols": {"x": x, "z": z, "c": c, "w": wb, "lam": lam, "v": v,
                        "phi": phi_s, "delta": delta_s, "psi": psi_s,
                        "phi_dot": phid, "delta_dot": deltad}}
