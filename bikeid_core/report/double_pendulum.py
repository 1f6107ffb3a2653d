"""Appendix C (double inverted pendulum on a cart) side by side with the thesis.

The model is :mod:`bikeid_core.mechanics.pendulum`; the printed matrices of eq C-3, C-4 and
the gains of eq C-12 come from :mod:`bikeid_core.thesis.printed`.

Examples
--------
>>> derived_vs_printed().loc["derived equals printed (eq C-3, C-4)"].tolist()
['True', 'True', 'True']
"""
from __future__ import annotations

import numpy as np
import pandas as pd
import sympy as sm

from bikeid_core.mechanics import pendulum
from bikeid_core.thesis import printed

__all__ = ["derived_vs_printed", "parameter_table", "cart_gain_table", "lean_gain_table", "coupling_table",
           "COUPLING_CASES", "chapter_results"]

#: Parameter sets of the coupling study (this book's choice: the thesis gives none).
COUPLING_CASES = (
    pendulum.PendulumParameters(),
    pendulum.PendulumParameters(m1=20.0, l1=1.0, m2=70.0, l2=0.8),
    pendulum.PendulumParameters(m1=90.0, l1=1.2, m2=10.0, l2=0.3),
    pendulum.PendulumParameters(m1=10.0, l1=0.5, m2=10.0, l2=1.5),
)


def derived_vs_printed(printed_coordinates: bool = False) -> pd.DataFrame:
    """Whether the derived ``M, C, K`` equal the printed ones exactly (eq C-3, C-4).

    From :func:`bikeid_core.mechanics.pendulum.printed_difference`.

    Parameters
    ----------
    printed_coordinates : bool
        Derive with the mass-centre coordinates as printed.

    Returns
    -------
    pandas.DataFrame
        One row, columns ``M, C, K`` (``"True"``/``"False"``).
    """
    diff = pendulum.printed_difference(printed_coordinates)
    return pd.DataFrame({k: [str(d == sm.zeros(3, 3))] for k, d in diff.items()},
                        index=["derived equals printed (eq C-3, C-4)"])


def parameter_table(par: pendulum.PendulumParameters) -> pd.DataFrame:
    """The chosen masses and lengths with units and meaning.

    Parameters
    ----------
    par : PendulumParameters

    Returns
    -------
    pandas.DataFrame
    """
    return pd.DataFrame({"value": [par.m1, par.l1, par.m2, par.l2, par.g],
                         "unit": ["kg", "m", "kg", "m", "m/s^2"],
                         "meaning": ["base pendulum mass", "base pendulum length", "upper pendulum mass",
                                     "upper pendulum length", "gravity"]},
                        index=["m1", "l1", "m2", "l2", "g"])


def cart_gain_table(K, poles) -> pd.DataFrame:
    """Gains and closed-loop poles of the §C-1 cart LQR.

    Parameters
    ----------
    K : ndarray, shape (1, 4)
    poles : ndarray, shape (4,)

    Returns
    -------
    pandas.DataFrame
    """
    return pd.DataFrame({"gain of F_u = -K x": np.asarray(K)[0], "unit": ["N s/m", "N s/rad", "N/m", "N/rad"],
                         "closed-loop pole [1/s]": [f"{z.real:.3f}{z.imag:+.3f}j" for z in poles]},
                        index=["u_dot", "phi_dot", "u", "phi"])


def lean_gain_table(K) -> pd.DataFrame:
    """The §C-2 lean-LQR gains next to eq C-12 (computed for unknown masses and lengths).

    Parameters
    ----------
    K : ndarray, shape (1, 4)

    Returns
    -------
    pandas.DataFrame
    """
    K = np.asarray(K)[0]
    return pd.DataFrame({"ours (our m, l)": K, "thesis eq C-12 (unknown m, l)": printed.EQ_C12_K,
                         "same sign": np.sign(K) == np.sign(printed.EQ_C12_K),
                         "unit": ["N m s/rad", "N m s/rad", "N m/rad", "N m/rad"]},
                        index=["phi_dot", "theta_dot", "phi", "theta"])


def coupling_table(cases=COUPLING_CASES) -> pd.DataFrame:
    """Correlation and slope of ``theta`` on ``phi`` under a white-noise base torque, per parameter set.

    Parameters
    ----------
    cases : sequence of PendulumParameters

    Returns
    -------
    pandas.DataFrame
        One row per case: masses, lengths, ``corr(phi, theta)``, ``slope theta/phi [rad/rad]``.

    Examples
    --------
    >>> bool((coupling_table(COUPLING_CASES[:1])["corr(phi, theta)"] < 0).all())
    True
    """
    rows = []
    for p in cases:
        rho, slope = pendulum.coupling(pendulum.simulate_lean_noise(p))
        rows.append({"m1 [kg]": p.m1, "l1 [m]": p.l1, "m2 [kg]": p.m2, "l2 [m]": p.l2,
                     "corr(phi, theta)": rho, "slope theta/phi [rad/rad]": slope})
    return pd.DataFrame(rows)


def chapter_results(*, par, K_cart, p_cart, K_lean, p_lean, coupling, errata) -> dict:
    """The ``results/double_pendulum.json`` content (keys as before, plus ``errata``).

    Parameters
    ----------
    par : PendulumParameters
    K_cart, p_cart : ndarray
        :func:`bikeid_core.mechanics.pendulum.cart_lqr`.
    K_lean, p_lean : ndarray
        :func:`bikeid_core.mechanics.pendulum.lean_lqr`.
    coupling : pandas.DataFrame
        :func:`coupling_table`.
    errata : list of dict
        ``errata.for_chapter("double_pendulum")``.

    Returns
    -------
    dict
    """
    return {"parameters": vars(par),
            "cart_lqr": {"gains": K_cart, "poles": p_cart, "Q_diag": [0.0, 0.0, 0.01, 1.0], "R": 1.0},
            "lean_lqr": {"gains": K_lean, "poles": p_lean, "thesis_eq_c12": printed.EQ_C12_K},
            "coupling": coupling.to_dict(orient="records"),
            "errata": errata}
