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

from bikeid_core.thesis import printed

__all__ = [
    "ROPE_POINT",
    "H_FW_AUTOLEV",
    "lateral_force_map",
    "derive_lateral_force_map",
    "rope_x_for_steer_entry",
    "force_map_table",
]

#: Approximate rope attachment point (x, z) in the benchmark frame (m), the point used by
#: the companion code (just below the seat).
ROPE_POINT = (0.23, -0.91)
#: Thesis eq 3-1 (computed by the thesis author with Autolev).
H_FW_AUTOLEV = printed.H_FW_EQ_3_1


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
        If a parameter is missing or the wheelbase is not positive.

    References
    ----------
    Thesis eq 2-22..2-24 and eq 3-1; Meijaard et al. (2007) for the heading equation.

    Examples
    --------
    >>> par = {"w": 1.02, "c": 0.08, "lam": np.pi / 10}
    >>> lateral_force_map(par, x=0.3, z=-1.0).round(6)
    array([1.      , 0.022378])
    """
    try:
        wb, c, lam = float(par["w"]), float(par["c"]), float(par["lam"])
    except KeyError as exc:
        raise ValueError(f"lateral_force_map needs the parameters w, c and lam; missing "
                         f"{exc.args[0]!r}") from exc
    if not wb > 0:
        raise ValueError(f"wheelbase w must be positive, got {wb}")
    return np.array([-float(z), float(x) * c * np.cos(lam) / wb])


def rope_x_for_steer_entry(par: dict, H_delta: float = H_FW_AUTOLEV[1]) -> float:
    """Longitudinal force position x (m) that gives the steer entry ``H_delta``.

    Inverts ``H_delta = x c cos(lam) / w``.

    Parameters
    ----------
    par : dict
        Benchmark parameters ``w``, ``c``, ``lam``.
    H_delta : float, default 0.014408
        Steer entry of H_fw (m); default thesis eq 3-1.

    Returns
    -------
    float
        x (m).

    >>> par = {"w": 1.02, "c": 0.08, "lam": np.pi / 10}
    >>> round(rope_x_for_steer_entry(par, 0.022378), 4)
    0.3
    """
    unit = float(lateral_force_map(par, x=1.0, z=0.0)[1])
    return float(H_delta) / unit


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


def force_map_table(parameters: dict, x: float = ROPE_POINT[0], z: float = ROPE_POINT[1],
                    include_autolev: bool = True):
    """H_fw from virtual power for several parameter sets, next to the thesis's eq 3-1.

    Parameters
    ----------
    parameters : dict of str to dict
        Meijaard parameter sets by row label (SI units).
    x, z : float, optional
        Force application point in the benchmark frame (m); default :data:`ROPE_POINT`.
    include_autolev : bool, default True
        Append the row ``thesis eq 3-1 (Autolev)`` with :data:`H_FW_AUTOLEV`.

    Returns
    -------
    pandas.DataFrame
        Index ``source``; columns ``H_phi (m)``, ``H_delta (m)`` (:func:`lateral_force_map`)
        and ``x for printed H_delta (m)`` (:func:`rope_x_for_steer_entry`; NaN for Autolev).

    References
    ----------
    de Lange (2011), eq 2-22 to 2-24 and eq 3-1.

    Examples
    --------
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> t = force_map_table({"benchmark": benchmark_parameters()})
    >>> t.shape, float(t.loc["benchmark", "H_phi (m)"])
    ((2, 3), 0.91)
    """
    import pandas as pd

    rows = []
    for label, par in parameters.items():
        H = lateral_force_map(par, x, z)
        rows.append({"source": label, "H_phi (m)": H[0], "H_delta (m)": H[1],
                     "x for printed H_delta (m)": rope_x_for_steer_entry(par)})
    if include_autolev:
        rows.append({"source": "thesis eq 3-1 (Autolev)", "H_phi (m)": H_FW_AUTOLEV[0],
                     "H_delta (m)": H_FW_AUTOLEV[1], "x for printed H_delta (m)": np.nan})
    return pd.DataFrame(rows).set_index("source")
