"""Appendix A (van Lunteren–Stassen and LQR riders) side by side with the thesis.

The models are in :mod:`bikeid_core.mechanics.literature`; the printed results they are
compared with (Table A-3, eq A-14, the DC gains after eq A-15, Fig A-2, Table 4-1) come from
:mod:`bikeid_core.thesis.printed`. Bicycles and riders are keyed as in the thesis tables
(``"lunteren_stassen"``, ``"stratos"``; ``"1969"``, ``"1972"``), combinations as
``"<bicycle>|<rider>"``.

Examples
--------
>>> list(COMBINATIONS)[:2]
['lunteren_stassen|1969', 'lunteren_stassen|1972']
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd

from bikeid_core import validate
from bikeid_core.mechanics import literature as lit
from bikeid_core.mechanics.rounding import HALF_ULP_A2, dc_gain_bound, lean_impulse_bound, pole_rounding_bound
from bikeid_core.thesis import printed

__all__ = ["BIKES", "RIDERS", "COMBINATIONS", "coefficients", "stratos_roll_row_table", "sign_comparison",
           "eq_a2_sign_table", "table_a3_comparison", "delay_root_table", "pade_table", "crossover_table",
           "lean_impulse_table", "dc_gain_table", "lqr_table", "lqr_vs_identified", "chapter_results"]

#: Bicycles of Table A-2 with the thesis's labels.
BIKES = {"lunteren_stassen": "H_phi1 (Lunteren-Stassen)", "stratos": "H_phi2 (Batavus Stratos)"}
#: Riders of Table A-1 with the thesis's labels.
RIDERS = {"1969": "C1 (1969)", "1972": "C2 (1972)"}
#: The four bicycle/rider combinations of Table A-3: key -> (bicycle, rider).
COMBINATIONS = {f"{b}|{c}": (b, c) for b in BIKES for c in RIDERS}

def coefficients(records: dict) -> pd.DataFrame:
    """Model inputs as used, one column per record (``.T`` for one row per record).

    Parameters
    ----------
    records : dict
        ``mechanics.literature.TABLE_A1`` (riders) or ``TABLE_A2`` (roll equations).

    Returns
    -------
    pandas.DataFrame
        Index the fields (``K_delta ... tau_theta`` or ``m11 ... k13``); columns the record keys.
    """
    return pd.DataFrame({k: vars(v) for k, v in records.items()}).drop(index="name")


def stratos_roll_row_table(v: float = lit.V_LUNTEREN_STASSEN) -> pd.DataFrame:
    """The Stratos column of Table A-2 next to the roll row of the §A-2 matrices.

    Parameters
    ----------
    v : float
        Forward speed [m/s], default 15 km/h.

    Returns
    -------
    pandas.DataFrame
        Index ``m11, k11, m12, c12, k12, m13, k13``; columns ``Table A-2``, ``from §A-2 matrices``.
    """
    strat = lit.stratos_roll_equation(v)
    cols = ["m11", "k11", "m12", "c12", "k12", "m13", "k13"]
    return pd.DataFrame({"Table A-2": [getattr(lit.TABLE_A2["stratos"], c) for c in cols],
                         "from §A-2 matrices": [getattr(strat, c) for c in cols]}, index=cols)


def sign_comparison() -> tuple[pd.DataFrame, dict]:
    """Largest real part of the closed-loop poles with the published and the corrected signs.

    Returns
    -------
    table : pandas.DataFrame
        One row per combination: ``max Re, published signs [1/s]``, ``max Re, corrected [1/s]``.
    uncorrected_stable : dict of str to bool
        Per combination key, whether the published-sign loop is stable.

    Examples
    --------
    >>> t, s = sign_comparison()
    >>> any(s.values()), bool((t["max Re, corrected [1/s]"] < 0).all())
    (False, True)
    """
    rows, stable = [], {}
    for key, (b, c) in COMBINATIONS.items():
        p_pub = lit.roll_loop_poles(*lit.published_model(b, c))
        p_cor = lit.roll_loop_poles(lit.TABLE_A2[b], lit.TABLE_A1[c])
        stable[key] = bool(p_pub.real.max() < 0)
        rows.append({"bicycle": BIKES[b], "rider": RIDERS[c], "max Re, published signs [1/s]": p_pub.real.max(),
                     "max Re, corrected [1/s]": p_cor.real.max()})
    return pd.DataFrame(rows), stable


def eq_a2_sign_table() -> pd.DataFrame:
    """Largest real part of the closed loop with the signs printed in eq A-2, per combination.

    Returns
    -------
    pandas.DataFrame
        Columns ``bicycle, rider, max Re with eq A-2 signs [1/s]``.
    """
    return pd.DataFrame([{"bicycle": BIKES[b], "rider": RIDERS[c], "max Re with eq A-2 signs [1/s]":
                          lit.roll_loop_poles(lit.TABLE_A2[b], lit.TABLE_A1[c], signs="eq A-2").real.max()}
                         for b, c in COMBINATIONS.values()])


def table_a3_comparison() -> tuple[pd.DataFrame, dict, dict]:
    """Table A-3: our poles next to the printed ones, with the coefficient rounding bound.

    Lunteren–Stassen poles use the unrounded speed coefficients
    (:func:`bikeid_core.mechanics.literature.lunteren_stassen_speed_coefficients`), the Stratos
    poles the printed Table A-2; both are also computed from the printed Table A-2.

    Returns
    -------
    table : pandas.DataFrame
        One row per pole: ``thesis``, ``ours``, ``ours, printed Table A-2`` (text),
        ``|ours - thesis|``, ``|diff|, printed A-2``, ``rounding bound`` (1/s).
    poles : dict of str to ndarray
        Our poles per combination (1/s).
    poles_table_a2 : dict of str to ndarray
        Poles from the printed Table A-2 per combination (1/s).
    """
    best = {"lunteren_stassen": lit.lunteren_stassen_speed_coefficients(), "stratos": lit.TABLE_A2["stratos"]}
    poles, poles_a2, rows = {}, {}, []
    for key, (b, c) in COMBINATIONS.items():
        poles[key] = lit.roll_loop_poles(best[b], lit.TABLE_A1[c])
        poles_a2[key] = lit.roll_loop_poles(lit.TABLE_A2[b], lit.TABLE_A1[c])
        bound = pole_rounding_bound(lit.TABLE_A2[b], lit.TABLE_A1[c], HALF_ULP_A2[b])
        for ours, ours_a2, ref, bd in zip(poles[key], poles_a2[key], printed.TABLE_A3[key], bound):
            rows.append({"bicycle": BIKES[b], "rider": RIDERS[c],
                         "thesis": f"{ref.real:.4f}{ref.imag:+.4f}j",
                         "ours": f"{ours.real:.4f}{ours.imag:+.4f}j",
                         "|ours - thesis|": abs(ours - ref),
                         "ours, printed Table A-2": f"{ours_a2.real:.4f}{ours_a2.imag:+.4f}j",
                         "|diff|, printed A-2": abs(ours_a2 - ref),
                         "rounding bound": abs(bd)})
    return pd.DataFrame(rows), poles, poles_a2


def delay_root_table(omega_max=(50, 200, 1000)) -> tuple[pd.DataFrame, dict]:
    """Right-half-plane roots of the exact delayed characteristic function.

    Parameters
    ----------
    omega_max : sequence of float
        Heights of the counting rectangles [rad/s].

    Returns
    -------
    table : pandas.DataFrame
        Counts per height, the count with the steer delay only (height 1000 rad/s) and the
        lowest RHP root.
    counts : dict of str to list of int
        Per combination, the counts per height.
    """
    omega_max = validate.nonempty("omega_max", omega_max)
    rows, counts_all = [], {}
    for key, (b, c) in COMBINATIONS.items():
        bike, rider = lit.TABLE_A2[b], lit.TABLE_A1[c]
        counts = {f"# RHP roots, |Im s|<{W:g}": lit.count_rhp_roots(bike, rider, W) for W in omega_max}
        first = lit.find_rhp_roots(bike, rider, 200.0)
        counts_all[key] = list(counts.values())
        rows.append({"bicycle": BIKES[b], "rider": RIDERS[c], **counts,
                     "steer delay only, |Im s|<1000": lit.count_rhp_roots(bike, replace(rider, tau_theta=0.0), 1000),
                     "lowest RHP root [1/s]": f"{first[0].real:.2f}{first[0].imag:+.2f}j"})
    return pd.DataFrame(rows), counts_all


def pade_table(order: int = 2) -> tuple[pd.DataFrame, dict]:
    """Closed-loop poles with the delays as Padé approximants (eq 4-42).

    Parameters
    ----------
    order : int
        Padé order.

    Returns
    -------
    table : pandas.DataFrame
        Number of RHP poles, the RHP poles and the slow poles (Re > -1.5) as text.
    rhp : dict of str to ndarray
        The RHP poles per combination (1/s).
    """
    rows, rhp_all = [], {}
    for key, (b, c) in COMBINATIONS.items():
        p = lit.roll_loop_poles_pade(lit.TABLE_A2[b], lit.TABLE_A1[c], order=order)
        rhp = p[p.real > 0]
        rhp_all[key] = rhp
        rows.append({"bicycle": BIKES[b], "rider": RIDERS[c], "# RHP poles": len(rhp),
                     "RHP poles [1/s]": ", ".join(f"{z.real:.1f}{z.imag:+.1f}j" for z in rhp),
                     "poles with Re > -1.5 [1/s]": ", ".join(f"{z.real:.2f}{z.imag:+.2f}j" for z in p[p.real > -1.5])})
    return pd.DataFrame(rows), rhp_all


def crossover_table(bike: lit.RollEquation, rider: lit.LSController) -> tuple[pd.DataFrame, np.ndarray, np.ndarray]:
    """Crossover frequencies and slope of ``|L|`` (``mechanics.literature.loop_slope``) against Fig A-2.

    Parameters
    ----------
    bike : RollEquation
    rider : LSController

    Returns
    -------
    table : pandas.DataFrame
        Columns ``quantity, ours, thesis`` (NaN where the thesis gives nothing).
    wc : ndarray
        Crossover frequencies without delays [rad/s].
    wc_delay : ndarray
        With delays [rad/s].
    """
    wc = lit.crossover_frequencies(bike, rider)
    wc_delay = lit.crossover_frequencies(bike, rider, delays=True)
    slope = lit.loop_slope(bike, rider, wc[0])
    table = pd.DataFrame({"quantity": ["omega_c, delays omitted [rad/s]", "omega_c, with delays [rad/s]",
                                       "second crossing, delays omitted [rad/s]", "slope of |L| at omega_c [-]"],
                          "ours": [wc[0], wc_delay[0], wc[1], slope],
                          "thesis": [printed.FIG_A2_OMEGA_C, np.nan, np.nan, printed.FIG_A2_SLOPE]})
    return table, wc, wc_delay


def lean_impulse_table() -> tuple[pd.DataFrame, np.ndarray, np.ndarray]:
    """Eq A-14: ours, printed, difference and rounding bound.

    Returns
    -------
    table : pandas.DataFrame
        Index ``phi_dot, delta_dot, theta_dot``.
    qdot : ndarray, shape (3,)
        Ours [rad/s].
    bound : ndarray, shape (3,)
        :func:`bikeid_core.mechanics.rounding.lean_impulse_bound`.
    """
    qdot, bound = lit.lean_impulse(), lean_impulse_bound()
    return _bounded(qdot, printed.EQ_A14_QDOT, bound, ["phi_dot", "delta_dot", "theta_dot"], "rad/s"), qdot, bound


def dc_gain_table(rider_key: str = "1972") -> tuple[pd.DataFrame, np.ndarray, np.ndarray]:
    """Rider torques per unit error at ``omega = 0`` (eq A-15) against the printed ones.

    Parameters
    ----------
    rider_key : {"1969", "1972"}

    Returns
    -------
    table : pandas.DataFrame
        Index ``T_delta/e at 0``, ``T_theta/e at 0``.
    dc : ndarray, shape (3,)
        ``T_phi/e, T_delta/e, T_theta/e`` at 0 [N m/rad].
    bound : ndarray, shape (2,)
        :func:`bikeid_core.mechanics.rounding.dc_gain_bound`.
    """
    validate.choice("rider_key", rider_key, RIDERS)
    rider = lit.TABLE_A1[rider_key]
    dc = lit.rider_torque_response(rider, [0.0])[:, 0].real
    bound = dc_gain_bound(rider)
    ref = np.array([printed.EQ_A15_DC["T_delta"], printed.EQ_A15_DC["T_theta"]])
    return _bounded(dc[1:], ref, bound, ["T_delta/e at 0", "T_theta/e at 0"], "N m/rad"), dc, bound


def _bounded(ours, thesis, bound, index, unit) -> pd.DataFrame:
    """Ours, the printed value, the difference and the rounding bound, one row per quantity."""
    return pd.DataFrame({f"ours [{unit}]": ours, f"thesis [{unit}]": thesis, "difference": ours - thesis,
                         "rounding bound": bound}, index=index)


#: State names of the Stratos LQR (eq A-16).
_STATE = ["phi_dot", "delta_dot", "theta_dot", "phi", "delta", "theta"]


def lqr_table(speeds) -> tuple[pd.DataFrame, dict]:
    """LQR gains and stability of the Stratos with rider lean per speed (§A-2).

    Parameters
    ----------
    speeds : sequence of float
        Forward speeds [m/s].

    Returns
    -------
    table : pandas.DataFrame
        Index ``v [m/s]``; one column per gain (``T_delta/<state>``, ``T_theta/<state>``) and
        ``max Re(pole) [1/s]``.
    lqr : dict
        ``f"{v:g}"`` -> ``{"gains": (2, 6), "poles": (6,)}``.
    """
    speeds = validate.nonempty("speeds", speeds)
    lqr, rows = {}, []
    for v in speeds:
        K, p = lit.lqr_gains(v)
        lqr[f"{v:g}"] = {"gains": K, "poles": p}
        rows.append({"v [m/s]": v, **{f"T_delta/{s}": k for s, k in zip(_STATE, K[0])},
                     **{f"T_theta/{s}": k for s, k in zip(_STATE, K[1])}, "max Re(pole) [1/s]": p.real.max()})
    return pd.DataFrame(rows).set_index("v [m/s]"), lqr


def lqr_vs_identified() -> pd.DataFrame:
    """LQR steer-torque gains next to the identified full-model gains (Table 4-1, tau_d = 0, row 1).

    ``k_phi_p = -K[T_delta, phi]``, ``k_phi_d = -K[T_delta, phi_dot]``,
    ``k_delta_p = -K[T_delta, delta]``, ``k_delta_d = -K[T_delta, delta_dot]``.

    Returns
    -------
    pandas.DataFrame
        One row per speed and gain: ``v [m/s]``, ``gain``, ``LQR (Stratos)``,
        ``identified (Table 4-1, published)``.

    Examples
    --------
    >>> lqr_vs_identified().shape
    (12, 4)
    """
    rows = []
    for run in printed.SPEED:
        v, ident = printed.TABLE_4_1[run]["v"], printed.TABLE_4_1[run]["tau0"][0][0]
        for name, k in lit.lqr_pid_gains(v).items():
            rows.append({"v [m/s]": v, "gain": name, "LQR (Stratos)": k, "identified (Table 4-1, published)": ident[name]})
    return pd.DataFrame(rows)


def chapter_results(*, poles, poles_table_a2, uncorrected_stable, delay_counts, omega_max, pade_rhp, wc, wc_delay,
                    qdot, dc, lqr, lqr_identified, errata) -> dict:
    """The ``results/lunteren_stassen.json`` content (keys as before the restructuring).

    Parameters
    ----------
    poles, poles_table_a2 : dict
        From :func:`table_a3_comparison`.
    uncorrected_stable, delay_counts, pade_rhp : dict
        From :func:`sign_comparison`, :func:`delay_root_table` and :func:`pade_table`.
    omega_max : sequence of float
        The heights of :func:`delay_root_table` [rad/s].
    wc, wc_delay, qdot, dc : ndarray
        From :func:`crossover_table`, :func:`lean_impulse_table` and :func:`dc_gain_table`.
    lqr, lqr_identified : dict, pandas.DataFrame
        From :func:`lqr_table` and :func:`lqr_vs_identified`.
    errata : list of dict
        The registry's records of appendices A, C and E.

    Returns
    -------
    dict
    """
    return {
        "poles": poles,
        "poles_table_a2": poles_table_a2,
        "table_a3_printed": printed.TABLE_A3,
        "uncorrected_stable": uncorrected_stable,
        "delay_rhp_root_counts": {"omega_max": list(omega_max), **delay_counts},
        "pade2_rhp_poles": pade_rhp,
        "omega_c": {"delays_omitted": wc[0], "with_delays": wc_delay[0], "thesis": printed.FIG_A2_OMEGA_C},
        "lean_impulse_qdot": qdot,
        "lean_impulse_qdot_thesis": printed.EQ_A14_QDOT,
        "dc_gains": {"T_delta": dc[1], "T_theta": dc[2], "thesis_T_delta": printed.EQ_A15_DC["T_delta"],
                     "thesis_T_theta": printed.EQ_A15_DC["T_theta"]},
        "lqr": lqr,
        "lqr_vs_identified": lqr_identified.to_dict(orient="records"),
        "errata": errata,
    }
