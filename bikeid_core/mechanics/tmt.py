"""Equations of motion of the perturbator designs of thesis chapter 6 (sympy, TMT method).

Every design is modelled in the *perturbation plane* (thesis Fig 6-1), a
lateral--vertical plane through the rear-wheel contact point, so it can only
exert a generalised roll torque. The generalised coordinates are the roll
angle ``phi`` and one perturbator coordinate ``x`` (swing angle ``theta`` or
slider/contact displacement ``u``). Following the thesis (eqs 6-6 -- 6-14):

1. write the positions (and rotations) of the mass centres ``x_i(q)``;
2. ``T = dx/dq``, ``M_sr = T^T M_ij T``;
3. ``f_s = T^T (f_i - M_ij g_j)`` with the convective accelerations
   ``g_j = d(T q_dot)/dq q_dot``;
4. linearise ``M_sr q_ddot - f_s`` about the upright state
   (``q = q_dot = q_ddot = 0``): its Jacobians with respect to ``q_ddot``,
   ``q_dot`` and ``q`` are ``M``, ``C`` and ``K``.

The vertical coordinate points *down* (``f_i = [0, m g]``), as in the thesis.
The linear equations are ``M q_ddot + C q_dot + K q = f_ext`` with
``f_ext = [roll_sign * T_phi, f_x]``: the thesis writes ``-T_phi`` for the swing
and the lateral accelerator (eqs 6-14, 6-43) and ``+T_phi`` for the slider
(eq 6-30); :attr:`PerturbatorEOM.roll_sign` records which.

The rope (eq 6-47) has no perturbator coordinate: its pull force enters through
virtual work, ``Q = T^T f`` (:func:`rope_perturbator`).

All derivations are cached (:func:`functools.lru_cache`) and take well under a
second each.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import sympy as sp

from bikeid_core.thesis import printed  # only for printed_matrices: the printed eqs 6-11 -- 6-42 as sympy

__all__ = [
    "m",
    "h",
    "r",
    "g",
    "f",
    "phi",
    "theta",
    "u",
    "PerturbatorEOM",
    "tmt_linearise",
    "swing_perturbator",
    "sliding_mass_perturbator",
    "lateral_accelerator",
    "rope_perturbator",
    "DESIGNS",
    "design",
    "printed_matrices",
    "derived_equals_printed",
]

#: Mass of the perturbator (kg), hinge/slider/mass-centre height (m), swing arm (m),
#: gravitational acceleration (m/s**2), rope pull force (N).
m, h, r, g = sp.symbols("m h r g", positive=True)
f = sp.Symbol("f", real=True)
#: Generalised coordinates: roll angle (rad), swing angle (rad), lateral displacement (m).
phi, theta, u = sp.symbols("phi theta u", real=True)


@dataclass(frozen=True)
class PerturbatorEOM:
    """Linearised equations of motion of one perturbator design.

    ``M q_ddot + C q_dot + K q = F + f_ext`` about the upright state, with
    ``q = [phi, x]`` (or ``[phi]`` for the rope) and
    ``f_ext = [roll_sign * T_phi, f_x]``.

    Attributes
    ----------
    name : str
        Short name: ``"swing"``, ``"slider"``, ``"lateral"`` or ``"rope"``.
    q : tuple of sympy.Symbol
        Generalised coordinates (``phi`` first).
    x : sympy.ImmutableMatrix
        Positions (and rotation) of the mass centres / force point in terms of
        ``q`` (eqs 6-6, 6-24, 6-37).
    M_ij : sympy.ImmutableMatrix
        Diagonal inertia matrix of the ``x`` coordinates (eqs 6-7, 6-25, 6-38).
    f_i : sympy.ImmutableMatrix
        Applied forces along ``x`` (gravity, or the rope force).
    M : sympy.ImmutableMatrix
        Linearised mass matrix (eqs 6-11, 6-27, 6-40); units follow ``q``
        (kg m**2, kg m, kg for ``[phi, u]``).
    C : sympy.ImmutableMatrix
        Linearised damping matrix (eqs 6-12, 6-28, 6-41).
    K : sympy.ImmutableMatrix
        Linearised stiffness matrix (eqs 6-13, 6-29, 6-42).
    F : sympy.ImmutableMatrix
        Generalised applied force at the upright state that is not a function
        of ``q`` (zero for gravity; ``[-h f]`` for the rope).
    roll_sign : int
        Sign with which the thesis adds the roll torque to the roll equation.
    parameters : tuple of sympy.Symbol
        Symbols that :meth:`numeric` needs values for.
    x_name : str
        Name of the perturbator coordinate (``"theta"``, ``"u"`` or ``""``).
    x_unit : str
        Unit of the perturbator coordinate (``"rad"``, ``"m"`` or ``""``).
    equations : str
        Thesis equations this design reproduces.
    """

    name: str
    q: tuple
    x: sp.ImmutableMatrix
    M_ij: sp.ImmutableMatrix
    f_i: sp.ImmutableMatrix
    M: sp.ImmutableMatrix
    C: sp.ImmutableMatrix
    K: sp.ImmutableMatrix
    F: sp.ImmutableMatrix
    roll_sign: int
    parameters: tuple
    x_name: str
    x_unit: str
    equations: str
    _lambdas: dict = field(default_factory=dict, repr=False, compare=False)

    def numeric(self, values: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Evaluate ``M``, ``C``, ``K`` for numeric parameter values.

        Parameters
        ----------
        values : dict
            ``{"m": kg, "h": m, "r": m, "g": m/s**2}``; exactly the names in
            :attr:`parameters` (``g`` defaults to 9.81 m/s**2 if absent).

        Returns
        -------
        M, C, K : ndarray, shape (n, n)
            ``n = len(q)``.

        Examples
        --------
        >>> M, C, K = sliding_mass_perturbator().numeric({"m": 1.0, "h": 2.0})
        >>> round(float(M[0, 0]), 2), round(float(K[0, 0]), 2)   # m h^2, -m g h
        (4.0, -19.62)
        """
        args = _parameter_values(self, values)
        if "MCK" not in self._lambdas:
            self._lambdas["MCK"] = sp.lambdify(self.parameters, [self.M, self.C, self.K], "numpy")
        return tuple(np.array(a, dtype=float).reshape(self.M.shape) for a in self._lambdas["MCK"](*args))


def tmt_linearise(x, M_ij, f_i, q):
    """Linearised mass, damping and stiffness matrices by the TMT method.

    Parameters
    ----------
    x : sympy.Matrix, shape (n_x, 1)
        Mass-centre coordinates (and rotations) as functions of ``q``.
    M_ij : sympy.Matrix, shape (n_x, n_x)
        Inertia matrix of the ``x`` coordinates.
    f_i : sympy.Matrix, shape (n_x, 1)
        Applied forces along ``x``.
    q : sequence of sympy.Symbol, length n
        Generalised coordinates; the linearisation point is ``q = 0``.

    Returns
    -------
    M, C, K, F : sympy.ImmutableMatrix
        ``M``, ``C``, ``K`` of shape (n, n) and the constant generalised force
        ``F = f_s(q=0, q_dot=0)`` of shape (n, 1).

    References
    ----------
    Thesis eqs 6-8 -- 6-14 (with ``T_{i,s} = dx_i/dq_s`` and
    ``g_j = (dT_{j,p}/dq_q) q_dot_p q_dot_q``; see the errata on eq 6-10).

    Examples
    --------
    >>> M, C, K, F = tmt_linearise(sp.Matrix([h * sp.sin(phi), -h * sp.cos(phi)]),
    ...                            sp.diag(m, m), sp.Matrix([0, m * g]), [phi])
    >>> M, K
    (Matrix([[h**2*m]]), Matrix([[-g*h*m]]))
    """
    x = sp.Matrix(x)
    M_ij = sp.Matrix(M_ij)
    f_i = sp.Matrix(f_i)
    q = sp.Matrix(list(q))
    n = len(q)
    qd = sp.Matrix(sp.symbols(f"qd0:{n}", real=True))
    qdd = sp.Matrix(sp.symbols(f"qdd0:{n}", real=True))
    T = x.jacobian(q)
    M_sr = T.T * M_ij * T
    g_j = (T * qd).jacobian(q) * qd  # convective accelerations
    f_s = T.T * (f_i - M_ij * g_j)
    residual = M_sr * qdd - f_s
    at_rest = {s: 0 for s in list(q) + list(qd) + list(qdd)}
    M = sp.simplify(residual.jacobian(qdd).subs(at_rest))
    C = sp.simplify(residual.jacobian(qd).subs(at_rest))
    K = sp.simplify(residual.jacobian(q).subs(at_rest))
    F = sp.simplify(f_s.subs(at_rest))
    return (sp.ImmutableMatrix(M), sp.ImmutableMatrix(C), sp.ImmutableMatrix(K), sp.ImmutableMatrix(F))


@lru_cache(maxsize=None)
def swing_perturbator() -> PerturbatorEOM:
    """Swing perturbator: two point masses ``m/2`` at 90 degrees on a hinge at height ``h``.

    Each mass hangs at distance ``r`` from the hinge B, 45 degrees either side
    of the swing axis, so the combined mass centre lies ``r/sqrt(2)`` below B
    and the rotational inertia about it is ``m r**2 / 2`` (eqs 6-6, 6-7).
    ``q = [phi, theta]``, ``f_ext = [-T_phi, T_theta]``.

    Returns
    -------
    PerturbatorEOM
        ``M`` (eq 6-11), ``C = 0`` (eq 6-12), ``K`` (eq 6-13); parameters
        ``(m, h, r, g)``.

    References
    ----------
    Thesis section 6-1-1, eqs 6-5 -- 6-14, Fig 6-2.

    Examples
    --------
    >>> sp.factor(swing_perturbator().M[0, 1])
    m*r*(-sqrt(2)*h + 2*r)/2
    """
    a = r / sp.sqrt(2)  # hinge-to-mass-centre distance
    x = sp.Matrix([h * sp.sin(phi) - a * sp.sin(phi + theta), -h * sp.cos(phi) + a * sp.cos(phi + theta), phi + theta])
    M_ij = sp.diag(m, m, m * r**2 / 2)
    f_i = sp.Matrix([0, m * g, 0])
    M, C, K, F = tmt_linearise(x, M_ij, f_i, [phi, theta])
    return PerturbatorEOM("swing", (phi, theta), sp.ImmutableMatrix(x), sp.ImmutableMatrix(M_ij),
                          sp.ImmutableMatrix(f_i), M, C, K, F, -1, (m, h, r, g), "theta", "rad",
                          "6-5 -- 6-14")


@lru_cache(maxsize=None)
def sliding_mass_perturbator() -> PerturbatorEOM:
    """Sliding mass perturbator: point mass ``m`` sliding laterally ``u`` at height ``h``.

    ``x = R(phi) [u, -h]`` (eq 6-24); ``q = [phi, u]``,
    ``f_ext = [+T_phi, T_u]`` (eq 6-30).

    Returns
    -------
    PerturbatorEOM
        ``M`` (eq 6-27), ``C = 0`` (eq 6-28), ``K`` (eq 6-29); parameters ``(m, h, g)``.

    References
    ----------
    Thesis section 6-2-1, eqs 6-23 -- 6-30, Fig 6-6.

    Examples
    --------
    >>> sliding_mass_perturbator().K
    Matrix([
    [-g*h*m, -g*m],
    [  -g*m,    0]])
    """
    R_phi = sp.Matrix([[sp.cos(phi), -sp.sin(phi)], [sp.sin(phi), sp.cos(phi)]])
    x = R_phi * sp.Matrix([u, -h])
    M_ij = sp.diag(m, m)
    f_i = sp.Matrix([0, m * g])
    M, C, K, F = tmt_linearise(x, M_ij, f_i, [phi, u])
    return PerturbatorEOM("slider", (phi, u), sp.ImmutableMatrix(x), sp.ImmutableMatrix(M_ij),
                          sp.ImmutableMatrix(f_i), M, C, K, F, +1, (m, h, g), "u", "m", "6-23 -- 6-30")


@lru_cache(maxsize=None)
def lateral_accelerator() -> PerturbatorEOM:
    """Lateral accelerator: the contact point of a point mass ``m`` at height ``h`` moves laterally ``u``.

    ``x = [u + h sin(phi), -h cos(phi)]`` (eq 6-37); ``q = [phi, u]``,
    ``f_ext = [-T_phi, T_u]`` (eq 6-43). Here ``m`` and ``h`` are the rider and
    bicycle's own mass and mass-centre height.

    Returns
    -------
    PerturbatorEOM
        ``M`` (eq 6-40), ``C = 0`` (eq 6-41), ``K`` (eq 6-42); parameters ``(m, h, g)``.

    References
    ----------
    Thesis section 6-3-1, eqs 6-36 -- 6-43, Fig 6-9.

    Examples
    --------
    >>> lateral_accelerator().M
    Matrix([
    [h**2*m, h*m],
    [   h*m,   m]])
    """
    x = sp.Matrix([u + h * sp.sin(phi), -h * sp.cos(phi)])
    M_ij = sp.diag(m, m)
    f_i = sp.Matrix([0, m * g])
    M, C, K, F = tmt_linearise(x, M_ij, f_i, [phi, u])
    return PerturbatorEOM("lateral", (phi, u), sp.ImmutableMatrix(x), sp.ImmutableMatrix(M_ij),
                          sp.ImmutableMatrix(f_i), M, C, K, F, -1, (m, h, g), "u", "m", "6-36 -- 6-43")


@lru_cache(maxsize=None)
def rope_perturbator() -> PerturbatorEOM:
    """Rope perturbator: a massless rope pulls laterally with force ``f`` at height ``h``.

    The rope point is ``x = [h sin(phi), -h cos(phi)]``; the pull force is
    taken positive towards ``-y`` (``f_i = [-f, 0]``), so that virtual work
    gives the generalised roll force ``F = T^T f_i = [-h f]`` at the upright
    state, which is the roll torque on the bicycle, ``T_phi = -h f``
    (eq 6-47). The rope adds no mass, so ``M = C = K = 0`` (no passive
    contribution). ``q = [phi]``.

    Returns
    -------
    PerturbatorEOM
        1 x 1 zero ``M``, ``C``, ``K`` and ``F = [-h f]``; parameters ``(h,)``.

    References
    ----------
    Thesis section 6-4, eq 6-47, Fig 6-12.

    Examples
    --------
    >>> rope_perturbator().F
    Matrix([[-f*h]])
    """
    x = sp.Matrix([h * sp.sin(phi), -h * sp.cos(phi)])
    M_ij = sp.zeros(2, 2)
    f_i = sp.Matrix([-f, 0])
    M, C, K, F = tmt_linearise(x, M_ij, f_i, [phi])
    return PerturbatorEOM("rope", (phi,), sp.ImmutableMatrix(x), sp.ImmutableMatrix(M_ij),
                          sp.ImmutableMatrix(f_i), M, C, K, F, +1, (h,), "", "", "6-47")


#: The four designs by name, in the order of thesis chapter 6.
DESIGNS = {
    "swing": swing_perturbator,
    "slider": sliding_mass_perturbator,
    "lateral": lateral_accelerator,
    "rope": rope_perturbator,
}


def design(name: str) -> PerturbatorEOM:
    """Return the equations of motion of a design by name.

    Parameters
    ----------
    name : str
        One of ``"swing"``, ``"slider"``, ``"lateral"``, ``"rope"``.

    Returns
    -------
    PerturbatorEOM

    Examples
    --------
    >>> design("slider").q
    (phi, u)
    """
    try:
        return DESIGNS[name]()
    except (KeyError, TypeError):
        raise ValueError(f"unknown perturbator design {name!r}; choose one of {sorted(DESIGNS)}") from None


# --------------------------------------------------------------------------- private


def _parameter_values(eom: PerturbatorEOM, values: dict) -> list[float]:
    """Numeric values of ``eom.parameters`` from ``values`` (validated)."""
    if not isinstance(values, dict):
        raise ValueError(f"values must be a dict of parameter values, got {type(values).__name__}")
    names = [str(s) for s in eom.parameters]
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown} for the {eom.name} design; it takes {names}")
    out = []
    for name in names:
        if name not in values:
            if name == "g":
                out.append(9.81)
                continue
            raise ValueError(f"missing parameter {name!r} for the {eom.name} design (needs {names})")
        try:
            v = float(values[name])
        except (TypeError, ValueError):
            raise ValueError(f"parameter {name!r} must be a number, got {values[name]!r}") from None
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"parameter {name!r} must be positive and finite, got {v!r}")
        out.append(v)
    return out


def printed_matrices(name: str) -> tuple[sp.ImmutableMatrix, sp.ImmutableMatrix, sp.ImmutableMatrix]:
    """The thesis's printed ``M, C, K`` of one design as sympy matrices.

    Parameters
    ----------
    name : str
        ``"swing"``, ``"slider"`` or ``"lateral"``.

    Returns
    -------
    M, C, K : sympy.ImmutableMatrix, shape (2, 2)
        In the symbols :data:`m`, :data:`h`, :data:`r`, :data:`g`.

    References
    ----------
    Thesis eqs 6-11 -- 6-13, 6-27 -- 6-29, 6-40 -- 6-42 (:data:`bikeid_core.thesis.printed.MATRICES_6`).

    Examples
    --------
    >>> printed_matrices("slider")[2]
    Matrix([
    [-g*h*m, -g*m],
    [  -g*m,    0]])
    """
    if name not in printed.MATRICES_6:
        raise ValueError(f"no printed matrices for design {name!r}; choose one of {sorted(printed.MATRICES_6)}")
    names = {"m": m, "h": h, "r": r, "g": g, "sqrt": sp.sqrt}
    return tuple(sp.ImmutableMatrix([[sp.sympify(e, locals=names) for e in row] for row in printed.MATRICES_6[name][k]])
                 for k in "MCK")


def derived_equals_printed(name: str) -> dict[str, bool]:
    """Whether the TMT-derived ``M, C, K`` of one design equal the printed ones (sympy).

    Parameters
    ----------
    name : str
        ``"swing"``, ``"slider"`` or ``"lateral"``.

    Returns
    -------
    dict
        ``"M"``, ``"C"``, ``"K"`` -> True when ``simplify(derived - printed)`` is zero.

    Examples
    --------
    >>> derived_equals_printed("slider")
    {'M': True, 'C': True, 'K': True}
    """
    eom = design(name)
    return {label: bool(sp.simplify(sp.Matrix(ours) - sp.Matrix(ref)) == sp.zeros(2, 2))
            for label, ours, ref in zip("MCK", (eom.M, eom.C, eom.K), printed_matrices(name))}
