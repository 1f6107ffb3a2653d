"""What the speed-dependence chapter shows: the 2013 paper's fifteen runs beside the thesis.

Each helper takes the published table (:func:`bikeid_core.data.published.read_schwab2013`)
and, where a bicycle is needed, the **stand-in** of run 105 (:func:`stand_in`: run 105's
bicycle and rider, ``H_fw`` of eq 3-1, the neuromuscular lag of ``models.rider``): the
measured runs behind the published gains are not in this repository. Helpers that need run
105 are decorated with :func:`bikeid_core.report.missing.needs_data`.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core.data import published
from bikeid_core.ident import chain, output_error, trends
from bikeid_core.ident.problem import FitProblem
from bikeid_core.mechanics import literature as lit
from bikeid_core.models import loop, optimal, whipple
from bikeid_core.plotting import speed as splot
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.report.missing import needs_data
from bikeid_core import errata
from bikeid_core.errata.speed_dependence import selected_rows
from bikeid_core.thesis import printed

__all__ = [
    "STAND_IN_NOTE",
    "stand_in",
    "run105_gains",
    "gains_table",
    "trend_table",
    "closed_loop",
    "closed_loop_table",
    "open_loop_eigenvalues",
    "delay_margin_check",
    "lqr_fits",
    "lqr_table",
    "appendix_a_lqr",
    "chapter_results",
    "thesis_points",
    "run105_point",
    "count_stable",
    "delay_margin_range",
    "closed_loop_arrays",
    "lqr_summary",
    "lqr_arrays",
    "closed_loop_figure",
    "lqr_weights_figure",
    "lqr_weight_trend",
]

#: Said on every table and figure that uses a bicycle.
STAND_IN_NOTE = "stand-in bicycle: run 105's bicycle and rider (the paper's runs are not here)"
_G4 = published.SCHWAB2013_GAINS


@needs_data
def stand_in(run) -> dict:
    """The stand-in bicycle of run 105 and a criterion template at any speed.

    Parameters
    ----------
    run : data.Run
        Run 105 (or an ``Unavailable`` stand-in, passed through).

    Returns
    -------
    dict
        ``bike`` (WhippleModel from the run's parameters), ``H_fw`` (eq 3-1, m),
        ``template`` (an ``ident.problem.FitProblem`` at the run's mean speed with a dummy record; use
        ``template.with_(v=...)``).
    """
    bike = whipple.WhippleModel.from_parameters(run.parameters)
    w = np.zeros(16)
    template = FitProblem(bike, run.mean_speed, printed.H_FW_EQ_3_1, w, w, run.fs)
    return {"bike": bike, "H_fw": printed.H_FW_EQ_3_1, "template": template}


@needs_data
def run105_gains(problem) -> dict:
    """Run 105's selected reduced model, identified by the fit chapter's method.

    Parameters
    ----------
    problem : ident.problem.FitProblem
        ``ident.problem.problem_from_run(105)``.

    Returns
    -------
    dict
        ``gains`` (the four free gains), ``free``, ``vaf`` (%), ``speed`` (m/s).
    """
    seq, sel = chain.identify_reduced(problem, method="two-stage")
    r = seq[sel]
    return {"gains": {n: float(r.gains[GAIN_NAMES.index(n)]) for n in r.free}, "free": list(r.free),
            "vaf": float(r.vaf_fir), "speed": float(problem.v)}


def gains_table(table, run105=None) -> pd.DataFrame:
    """The fifteen published runs, with run 105 (ours) and the thesis rows at their speed.

    Parameters
    ----------
    table : pandas.DataFrame
        Published gains.
    run105 : dict, optional
        :func:`run105_gains` (omitted when None or unavailable).

    Returns
    -------
    pandas.DataFrame
        Index ``source`` / ``run``; columns speed (m/s), the four gains, VAF (%), group.
    """
    rows = [{"source": "Schwab 2013", "run": int(r["run"]), "v (m/s)": r["speed_m_s"], **{g: r[g] for g in _G4},
             "VAF (%)": r["vaf_percent"], "group (m/s)": r["speed_group"]} for _, r in table.iterrows()]
    for run, t in selected_rows().items():
        rows.append({"source": f"thesis Table 4-1 ({t['n_gains']} gains)", "run": run, "v (m/s)": t["speed"],
                     **{g: t["gains"].get(g, np.nan) for g in _G4}, "VAF (%)": t["vaf"],
                     "group (m/s)": published.speed_group(t["speed"])})
    if run105 is not None and isinstance(run105, dict):
        rows.append({"source": "run 105, this book", "run": 105, "v (m/s)": run105["speed"],
                     **{g: run105["gains"].get(g, 0.0) for g in _G4}, "VAF (%)": run105["vaf"],
                     "group (m/s)": published.speed_group(run105["speed"])})
    return pd.DataFrame(rows).sort_values(["group (m/s)", "source", "run"]).set_index(["source", "run"])


def trend_table(tr: dict) -> pd.DataFrame:
    """One row per gain: power-law exponent with 95 % interval, tests, ANOVA, chosen model.

    Parameters
    ----------
    tr : dict
        :func:`bikeid_core.ident.trends.gain_trends`.

    Returns
    -------
    pandas.DataFrame
    """
    rows = {}
    for g, d in tr.items():
        pl = d["power_law"]
        rows[g] = {"a (at 1 m/s)": pl["a"], "b": pl["b"], "b 95 % lo": pl["ci95_b"][0], "b 95 % hi": pl["ci95_b"][1],
                   "R²": pl["r2"], "p (b = 0)": d["test_b0"]["p"], "p (b = 2)": d["test_heading"]["p"],
                   "ANOVA p": d["anova"]["p"], "model": d["model"]}
    return pd.DataFrame(rows).T


@needs_data
def closed_loop(table, si: dict) -> list:
    """Closed-loop poles, dominant mode and delay margin of each run on the stand-in bicycle.

    Parameters
    ----------
    table : pandas.DataFrame
        Published gains.
    si : dict
        :func:`stand_in`.

    Returns
    -------
    list of dict
        Per run: ``run``, ``speed``, ``poles`` (complex, 1/s), ``stable``, ``dominant``
        (pole with the largest real part), ``omega_n`` (rad/s), ``zeta`` (-),
        ``delay_margin_s`` (``ident.output_error.delay_margin``), ``phase_margin_deg`` (list).
    """
    out = []
    for r in table.itertuples():
        p = si["template"].with_(v=float(r.speed_m_s))
        k = np.zeros(8)
        for g in _G4:
            k[GAIN_NAMES.index(g)] = getattr(r, g)
        poles = output_error.loop_poles(p, k)
        dom = poles[0]
        stable = bool(poles.real.max() < 0)
        dm = output_error.delay_margin(p, k) if stable else {"delay_margin_s": 0.0, "phase_margin_deg": []}
        out.append({"run": int(r.run), "speed": float(r.speed_m_s), "gains": {g: float(getattr(r, g)) for g in _G4},
                    "poles": poles, "stable": stable,
                    "dominant": complex(dom), "omega_n": float(abs(dom)),
                    "zeta": float(-dom.real / abs(dom)) if abs(dom) > 0 else 1.0,
                    "delay_margin_s": float(dm["delay_margin_s"]),
                    "phase_margin_deg": [float(x) for x in dm["phase_margin_deg"]]})
    return out


@needs_data
def closed_loop_table(cl: list) -> pd.DataFrame:
    """Display form of :func:`closed_loop`.

    Parameters
    ----------
    cl : list of dict
        :func:`closed_loop`, one dict per run.
    """
    return pd.DataFrame([{"run": c["run"], "v (m/s)": c["speed"], "stable": c["stable"],
                          "dominant pole (1/s)": f"{c['dominant'].real:.2f} {c['dominant'].imag:+.2f}j",
                          "ω_n (rad/s)": c["omega_n"], "ζ (-)": c["zeta"],
                          "delay margin (ms)": 1e3 * c["delay_margin_s"]} for c in cl]).set_index("run")


@needs_data
def open_loop_eigenvalues(si: dict, speeds) -> np.ndarray:
    """Eigenvalues (1/s) of the stand-in bicycle without rider control, shape (n, 4).

    Parameters
    ----------
    si : dict
        :func:`stand_in` (its ``bike`` is used).
    speeds : array_like, shape (n,)
        Forward speeds (m/s).
    """
    return si["bike"].eigenvalues(np.asarray(speeds, dtype=float))


@needs_data
def delay_margin_check(cl: list, si: dict, order: int = 6, factor: float = 0.03) -> dict:
    """Check ``ident.output_error.delay_margin`` against the poles of the loop with a Padé delay.

    For each stable run the closed loop with a Padé delay (``order``) of ``(1 - factor)``
    times the reported margin must be stable and with ``(1 + factor)`` times unstable.

    Parameters
    ----------
    cl : list of dict
        :func:`closed_loop`.
    si : dict
        :func:`stand_in`.
    order : int, optional
        Padé order.
    factor : float, optional
        Relative bracket.

    Returns
    -------
    dict
        ``agree`` (bool), ``n_checked``, ``failures`` (run ids).
    """
    fails, n = [], 0
    for c in cl:
        if not c["stable"] or not np.isfinite(c["delay_margin_s"]):
            continue
        n += 1
        k = np.zeros(8)
        for g, val in c["gains"].items():
            k[GAIN_NAMES.index(g)] = val
        p = si["template"].with_(v=c["speed"], delay="pade", pade_order=order)
        tau = c["delay_margin_s"]
        lo = output_error.loop_poles(p.with_(tau_d=(1 - factor) * tau), k).real.max() < 0
        hi = output_error.loop_poles(p.with_(tau_d=(1 + factor) * tau), k).real.max() < 0
        if not (lo and not hi):
            fails.append(c["run"])
    return {"agree": not fails, "n_checked": n, "failures": fails, "pade_order": order, "bracket": factor}


@needs_data
def lqr_fits(table, si: dict, sigma: dict, n_starts: int = 6) -> list:
    """Inverse optimal control per run: diagonal-Q LQR fit and Kalman's optimality test.

    Parameters
    ----------
    table : pandas.DataFrame
        Published gains.
    si : dict
        :func:`stand_in`.
    sigma : dict
        Relative uncertainty per gain (:func:`bikeid_core.ident.trends.within_group_scatter`).
    n_starts : int, optional
        Random starts of each fit.

    Returns
    -------
    list of dict
        Per run: ``run``, ``speed``, the :func:`bikeid_core.models.optimal.fit_weights` keys,
        ``kalman`` (:func:`bikeid_core.models.optimal.return_difference` of the identified
        gains with ``k_delta_p = 0``), ``passive_steer_stiffness`` (N m/rad).
    """
    out = []
    bike = si["bike"]
    for r in table.itertuples():
        v = float(r.speed_m_s)
        g = {n: float(getattr(r, n)) for n in _G4}
        fw = optimal.fit_weights(bike, v, g, sigma=sigma, seed=int(r.run), n_starts=n_starts)
        K = optimal.pid_to_state_feedback(g, v, bike)
        kal = optimal.return_difference(bike, v, K)
        kdd = float(bike.g * bike.K0[1, 1] + v**2 * bike.K2[1, 1])
        out.append({"run": int(r.run), "speed": v, **fw, "kalman": kal, "passive_steer_stiffness": kdd})
    return out


@needs_data
def lqr_table(fits: list, part: str = "gains") -> pd.DataFrame:
    """Display form of :func:`lqr_fits`, in two narrow parts.

    Parameters
    ----------
    fits : list of dict
        :func:`lqr_fits`.
    part : {"gains", "weights"}, optional
        ``"gains"``: relative errors (%) of the four gains, the LQR's implied ``k_delta_p``
        (N m/rad) and Kalman's minimum return difference; ``"weights"``: log10 q per state
        ("n.d." when not determined).

    Returns
    -------
    pandas.DataFrame
    """
    if part not in ("gains", "weights"):
        raise ValueError(f"part must be 'gains' or 'weights', got {part!r}")
    rows = []
    for f in fits:
        row = {"run": f["run"], "v (m/s)": f["speed"]}
        if part == "gains":
            row.update({f"err {g} (%)": 100 * f["rel_error"][g] for g in _G4})
            row["LQR k_delta_p"] = f["lqr_gains"]["k_delta_p"]
            row["Kalman min|1+L|"] = f["kalman"]["min"]
        else:
            row.update({f"log10 q_{s}": (f"{f['log10_q'][s]:.1f}" + ("" if f["determined"][s] else " (n.d.)"))
                        for s in optimal.STATE_NAMES})
        rows.append(row)
    return pd.DataFrame(rows).set_index("run").round(2)


def appendix_a_lqr(speeds) -> pd.DataFrame:
    """The LQR of Appendix A (Stratos with leaning rider, eq A-18..A-22) as steer-torque gains.

    Parameters
    ----------
    speeds : sequence of float
        Speeds (m/s).

    Returns
    -------
    pandas.DataFrame
        Per speed: ``k_phi_p, k_phi_d, k_delta_p, k_delta_d`` of the T_delta row in the
        rider sign convention (``u = +K y``: minus the LQR gain), N m/rad and N m s/rad.
    """
    rows = {}
    for v in speeds:
        K, _ = lit.lqr_gains(float(v))
        rows[float(v)] = {"k_phi_p": -K[0, 3], "k_phi_d": -K[0, 0], "k_delta_p": -K[0, 4], "k_delta_d": -K[0, 1]}
    return pd.DataFrame(rows).T.rename_axis("v (m/s)")


def chapter_results(table, tr: dict, cl, dm_check, lqr, appendix_a, summary, study_settings: dict,
                    run105, settings: dict) -> dict:
    """The record ``results/speed_dependence.json``.

    Parameters
    ----------
    table : pandas.DataFrame
        Published gains (as read).
    tr : dict
        Trends.
    cl : list or Unavailable
        :func:`closed_loop`.
    dm_check : dict or Unavailable
        :func:`delay_margin_check`.
    lqr : list or Unavailable
        :func:`lqr_fits`.
    appendix_a : pandas.DataFrame
        :func:`appendix_a_lqr`.
    summary : dict or Unavailable
        Validation summary (the method study moved to chapter 8, ``results/which_method.json``:
        the chapter passes a pointer).
    study_settings : dict or Unavailable or None
        Validation study settings (None: see chapter 8).
    run105 : dict or Unavailable
        :func:`run105_gains`.
    settings : dict
        Chapter settings.

    Returns
    -------
    dict
    """
    def lqr_rec(f):
        return {"run": f["run"], "speed": f["speed"], "log10_q": f["log10_q"], "se_log10_q": f["se_log10_q"],
                "determined": f["determined"], "lqr_gains": f["lqr_gains"], "rel_error": f["rel_error"],
                "kalman_min_return_difference": f["kalman"]["min"], "kalman_optimal": f["kalman"]["optimal"],
                "passive_steer_stiffness": f["passive_steer_stiffness"]}

    return {
        "published": [{c: (int(r[c]) if c == "run" else float(r[c])) for c in published.SCHWAB2013_COLUMNS}
                      for _, r in table.iterrows()],
        "trend": {g: {"model": d["model"], "parameters": {"a": d["power_law"]["a"], "b": d["power_law"]["b"]},
                      "uncertainty": {"ci95_b": d["power_law"]["ci95_b"], "se_b": d["power_law"]["se_b"],
                                      "ci95_a": d["power_law"]["ci95_a"], "s_ln": d["power_law"]["s_ln"]},
                      "p_b0": d["test_b0"]["p"], "p_b2": d["test_heading"]["p"], "anova_p": d["anova"]["p"],
                      "constant": d["constant"]} for g, d in tr.items()},
        "closed_loop": cl if not isinstance(cl, list) else
        [{"run": c["run"], "speed": c["speed"], "poles": c["poles"], "stable": c["stable"],
          "delay_margin_s": c["delay_margin_s"], "omega_n": c["omega_n"], "zeta": c["zeta"]} for c in cl],
        "delay_margin_check": dm_check,
        "lqr": lqr if not isinstance(lqr, list) else [lqr_rec(f) for f in lqr],
        "appendix_a_lqr": {str(v): row.to_dict() for v, row in appendix_a.iterrows()},
        "validation": summary,
        "validation_settings": study_settings,
        "run105": run105,
        "settings": settings,
        "errata": errata.for_chapter("speed_dependence"),
    }


def thesis_points() -> dict:
    """Thesis Table 4-1 selected models as plot markers: ``{"v": [...], gain: [...]}`` (NaN if removed)."""
    rows = selected_rows()
    out = {"v": [r["speed"] for r in rows.values()]}
    for g in _G4:
        out[g] = [r["gains"].get(g, np.nan) for r in rows.values()]
    return out


@needs_data
def run105_point(ours: dict) -> dict:
    """Run 105 (this book) as a plot marker.

    Parameters
    ----------
    ours : dict
        :func:`run105_gains` (``speed`` in m/s and ``gains``).
    """
    return {"v": [ours["speed"]], **{g: [ours["gains"].get(g, np.nan)] for g in _G4}}


@needs_data
def count_stable(cl: list) -> int:
    """Number of runs whose closed loop is stable.

    Parameters
    ----------
    cl : list of dict
        :func:`closed_loop`, one dict per run.
    """
    return int(sum(c["stable"] for c in cl))


@needs_data
def delay_margin_range(cl: list) -> str:
    """Range of the delay margins of the stable runs, as text (ms).

    Parameters
    ----------
    cl : list of dict
        :func:`closed_loop`, one dict per run.
    """
    dm = [1e3 * c["delay_margin_s"] for c in cl if c["stable"]]
    return f"{min(dm):.0f} to {max(dm):.0f} ms" if dm else "none stable"


@needs_data
def closed_loop_arrays(cl: list) -> tuple:
    """``(speeds, poles list, delay margins)`` for :func:`bikeid_core.plotting.speed.plot_closed_loop_vs_speed`.

    Parameters
    ----------
    cl : list of dict
        :func:`closed_loop`, one dict per run.
    """
    return (np.array([c["speed"] for c in cl]), [c["poles"] for c in cl],
            np.array([c["delay_margin_s"] for c in cl]))


@needs_data
def lqr_summary(fits: list) -> dict:
    """Headline numbers of the inverse optimal control.

    Parameters
    ----------
    fits : list of dict
        :func:`lqr_fits`, one dict per run.

    Returns
    -------
    dict
        ``median_abs_error_pct``, ``max_abs_error_pct`` (over gains and runs),
        ``n_kalman_optimal``, ``kalman_speeds`` (text), ``kdp_range`` (text, N m/rad).
    """
    err = np.array([abs(e) for f in fits for e in f["rel_error"].values()]) * 100.0
    opt = [f for f in fits if f["kalman"]["optimal"]]
    kdp = [f["lqr_gains"]["k_delta_p"] for f in fits]
    speeds = sorted({published.speed_group(f["speed"]) for f in opt})
    return {"median_abs_error_pct": float(np.median(err)), "max_abs_error_pct": float(err.max()),
            "n_kalman_optimal": len(opt),
            "kalman_speeds": (", ".join(f"{v:.1f}" for v in speeds) + " m/s") if speeds else "no speed",
            "kdp_range": f"{min(kdp):.0f} to {max(kdp):.0f}"}


@needs_data
def lqr_arrays(fits: list) -> tuple:
    """``(speeds, log10 q per state, determined per state)`` for the weights figure.

    Parameters
    ----------
    fits : list of dict
        :func:`lqr_fits`, one dict per run.
    """
    v = np.array([f["speed"] for f in fits])
    q = {s: np.array([f["log10_q"][s] for f in fits]) for s in optimal.STATE_NAMES}
    d = {s: np.array([f["determined"][s] for f in fits]) for s in optimal.STATE_NAMES}
    return v, q, d


@needs_data
def closed_loop_figure(cl: list, si: dict, v_open):
    """Figure of the closed-loop real parts and delay margins against speed (open loop in grey).

    Parameters
    ----------
    cl : list of dict
        :func:`closed_loop`, one dict per run.
    si : dict
        :func:`stand_in` (its ``bike`` is used).
    v_open : array_like
        Speeds (m/s) of the open-loop curve.

    Returns
    -------
    tuple of matplotlib Axes (or the ``Unavailable`` stand-in without run 105)
    """
    return splot.plot_closed_loop_vs_speed(*closed_loop_arrays(cl), v_open, open_loop_eigenvalues(si, v_open))


@needs_data
def lqr_weights_figure(fits: list):
    """Figure of the fitted LQR weights against speed (open markers: not determined).

    Parameters
    ----------
    fits : list of dict
        :func:`lqr_fits`, one dict per run.
    """
    return splot.plot_lqr_weights(*lqr_arrays(fits))


@needs_data
def lqr_weight_trend(fits: list, state: str) -> str:
    """Median determined ``log10 q`` of one state per speed group, as text.

    Parameters
    ----------
    fits : list of dict
        :func:`lqr_fits`, one dict per run.
    state : str
        One of ``models.optimal.STATE_NAMES``.
    """
    if state not in optimal.STATE_NAMES:
        raise ValueError(f"state must be one of {optimal.STATE_NAMES}, got {state!r}")
    groups = {}
    for f in fits:
        if f["determined"][state]:
            groups.setdefault(published.speed_group(f["speed"]), []).append(f["log10_q"][state])
    if not groups:
        return "not determined at any speed"
    return ", ".join(f"{np.median(q):.1f} at {v:.1f} m/s" for v, q in sorted(groups.items()))
