"""Rounding bounds: how far a result can move when its printed inputs are rounded (appendix A).

A printed coefficient ``x`` stands for any value within half a unit of its last digit. The
linearised worst case of a result ``f(x)`` is ``sum_i |df/dx_i| half_ulp_i``
(:func:`rounding_bound`); applied to the Table A-3 poles (:func:`pole_rounding_bound`), the
lean impulse of eq A-14 (:func:`lean_impulse_bound`) and the DC gains of eq A-15
(:func:`dc_gain_bound`), it says whether a difference from the thesis is rounding or an error.

Examples
--------
>>> rounding_bound(lambda x: np.array([x[0] + x[1]]), [1.0, 2.0], [0.05, 0.005]).real.round(3)
array([0.055])
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from bikeid_core import validate
from bikeid_core.mechanics import literature as lit

__all__ = ["HALF_ULP_A2", "rounding_bound", "pole_rounding_bound", "lean_impulse_bound", "dc_gain_bound"]

#: Half a unit of the last printed digit of each Table A-2 coefficient (``m12`` of the
#: Stratos from the §A-2 mass matrix, printed 2.40).
HALF_ULP_A2 = {
    "lunteren_stassen": {"m11": 0.5, "k11": 0.5, "c12": 0.05, "k12": 0.05, "m13": 0.05, "k13": 0.5},
    "stratos": {"m11": 0.005, "k11": 0.05, "m12": 0.005, "c12": 0.05, "k12": 0.5, "m13": 0.005, "k13": 0.05},
}

#: Unique entries of the symmetric §A-2 mass matrix, for its rounding bound.
_M_UNIQUE = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
#: Half a unit of the last digit of the §A-2 matrices (printed with two decimals).
_HALF_ULP_A2_MATRICES = 0.005


def rounding_bound(func, x, half_ulp, rel_step: float = 1e-6) -> np.ndarray:
    """Linearised worst-case change of ``func(x)`` when each input moves by its rounding half-unit.

    ``sum_i |d func / d x_i| * half_ulp_i`` (central differences), applied
    separately to real and imaginary parts.

    Parameters
    ----------
    func : callable
        ``func(x) -> ndarray`` (real or complex), smooth near ``x``.
    x : array_like, shape (n,)
        Printed input values.
    half_ulp : array_like, shape (n,)
        Half a unit of the last printed digit of each input.
    rel_step : float
        Relative finite-difference step.

    Returns
    -------
    ndarray of complex, shape of ``func(x)``
        Bound on ``|Delta Re|`` + 1j * bound on ``|Delta Im|``.

    Examples
    --------
    >>> rounding_bound(lambda x: np.array([x[0] * x[1]]), [2.0, 3.0], [0.05, 0.05]).real.round(3)
    array([0.25])
    """
    x = np.asarray(x, dtype=float)
    half_ulp = np.asarray(half_ulp, dtype=float)
    if x.shape != half_ulp.shape:
        raise ValueError(f"x {x.shape} and half_ulp {half_ulp.shape} must have the same shape")
    f0 = np.asarray(func(x), dtype=complex)
    bre = np.zeros(f0.shape)
    bim = np.zeros(f0.shape)
    for i in range(x.size):
        h = rel_step * max(abs(x[i]), 1.0)
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        d = (np.asarray(func(xp), dtype=complex) - np.asarray(func(xm), dtype=complex)) / (2 * h)
        bre += np.abs(d.real) * half_ulp[i]
        bim += np.abs(d.imag) * half_ulp[i]
    return bre + 1j * bim


def pole_rounding_bound(bike: lit.RollEquation, rider: lit.LSController, half_ulp: dict) -> np.ndarray:
    """Linearised bound on the Table A-3 poles from rounding of the printed coefficients.

    Parameters
    ----------
    bike : RollEquation
    rider : LSController
    half_ulp : dict[str, float]
        Coefficient name (``"m11"``, ``"c12"``, ...) -> half unit of its last
        printed digit (same unit as the coefficient), e.g. ``HALF_ULP_A2["stratos"]``.

    Returns
    -------
    ndarray of complex, shape (n_poles,)
        ``|Delta Re| + 1j |Delta Im|`` bounds, in the order of
        :func:`bikeid_core.mechanics.literature.roll_loop_poles`.

    Examples
    --------
    >>> b = pole_rounding_bound(lit.TABLE_A2["stratos"], lit.TABLE_A1["1972"], HALF_ULP_A2["stratos"])
    >>> bool(b.real[0] > 0)
    True
    """
    names = list(half_ulp)
    for n in names:
        if n not in ("m11", "c11", "k11", "m12", "c12", "k12", "m13", "c13", "k13"):
            raise ValueError(f"unknown coefficient {n!r} in half_ulp; use m11, c11, ..., k13")
    x0 = [getattr(bike, n) for n in names]

    def poles(x):
        return lit.roll_loop_poles(replace(bike, **dict(zip(names, x))), rider)

    return rounding_bound(poles, x0, [half_ulp[n] for n in names])


def lean_impulse_bound(half_ulp: float = _HALF_ULP_A2_MATRICES) -> np.ndarray:
    """Linearised rounding bound of eq A-14 from the 2-decimal §A-2 mass matrix.

    Parameters
    ----------
    half_ulp : float
        Half a unit of the last printed digit of ``M0`` [kg m^2].

    Returns
    -------
    ndarray, shape (3,)
        Bound on ``|Delta qdot|`` [rad/s].
    """
    half_ulp = validate.positive("half_ulp", half_ulp, unit="kg m^2")

    def impulse_from(z):
        M = np.zeros((3, 3))
        for (i, j), val in zip(_M_UNIQUE, z):
            M[i, j] = M[j, i] = val
        return lit.lean_impulse(M)

    return rounding_bound(impulse_from, [lit.STRATOS_M0[i, j] for i, j in _M_UNIQUE],
                              [half_ulp] * len(_M_UNIQUE)).real


def dc_gain_bound(rider: lit.LSController, half_ulp: float = _HALF_ULP_A2_MATRICES) -> np.ndarray:
    """Linearised rounding bound of the eq A-15 DC gains from the 2-decimal ``K0, K2``.

    Parameters
    ----------
    rider : LSController
    half_ulp : float
        Half a unit of the last printed digit of the matrices.

    Returns
    -------
    ndarray, shape (2,)
        Bounds on ``T_delta/e`` and ``T_theta/e`` at ``omega = 0`` [N m/rad].
    """
    half_ulp = validate.positive("half_ulp", half_ulp)

    def dc_from(z):
        matrices = (lit.STRATOS_M0, lit.STRATOS_C1, z[:9].reshape(3, 3), z[9:].reshape(3, 3))
        return lit.rider_torque_response(rider, [0.0], matrices=matrices)[1:, 0].real

    return rounding_bound(dc_from, np.r_[lit.STRATOS_K0.ravel(), lit.STRATOS_K2.ravel()], [half_ulp] * 18).real
