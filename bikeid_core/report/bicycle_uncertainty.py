"""What the page "The bicycle's share of the uncertainty" shows: run 105 through two parameter sets
of its bicycle, the gains' sensitivities to the parameters, and the total intervals.

The science is :mod:`bikeid_core.ident.bicycle_uncertainty` (sensitivities, refits, Monte Carlo)
and :mod:`bikeid_core.data.bicycle_file` (BicycleParameters' files); this module runs them on run
105 and builds the page's tables. The helpers that use run 105 pass a missing run's stand-in
through (``report.missing.needs_data``).

Examples
--------
>>> round(share(3.0, 4.0), 6)
0.64
"""
from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pandas as pd

from bikeid_core.data import bicycle_file
from bikeid_core.ident import bicycle_uncertainty as bu
from bikeid_core.ident import pipeline
from bikeid_core.models.rider import FOUR_GAINS
from bikeid_core.models.whipple import PARAMETER_NAMES
from bikeid_core.report.missing import is_missing, needs_data
from bikeid_core.report.prose import fmt

__all__ = ["SETTINGS", "share", "identify_stored", "other_bicycle", "parameters_table", "gains_table",
           "sensitivity_table", "first_order_check", "shares_table", "monte_carlo_check", "mc_ratios", "cost_table",
           "interval_inputs", "prose_values", "chapter_results"]

#: The page's settings: the four-gain structure, the direct method, BicycleParameters' bicycle, the
#: Monte Carlo's draws and seed.
SETTINGS = {"free": list(FOUR_GAINS), "method": "direct", "bicycle": "Rigid", "mc_draws": 8, "mc_seed": 105,
            "sensitivity_kind": "newton"}


def share(se_sampling: float, se_bicycle: float) -> float:
    """The bicycle's share of the total variance, ``s_b^2 / (s_s^2 + s_b^2)``.

    Parameters
    ----------
    se_sampling, se_bicycle : float
        Standard errors (gain units) from the remnant (sampling) and from the bicycle.

    Returns
    -------
    float
        Between 0 and 1.
    """
    vs, vb = float(se_sampling) ** 2, float(se_bicycle) ** 2
    return vb / (vs + vb) if vs + vb > 0 else math.nan


@needs_data
def identify_stored(run) -> dict:
    """Run 105 identified with its stored parameters: without the bicycle's uncertainty (``off``,
    today's record) and with the standard uncertainties BicycleParameters' ``RigidBenchmark.txt``
    states.

    Parameters
    ----------
    run : Run
        Run 105 (or its stand-in).

    Returns
    -------
    dict
        ``off``, ``on`` (``Identification``), ``stated`` (parameter -> sigma, SI units),
        ``sensitivities`` (``bu.Sensitivities`` of the fit).
    """
    stated = bicycle_file.read_shipped(SETTINGS["bicycle"]).uncertainties
    off = pipeline.identify(run.path, model=FOUR_GAINS, bicycle_uncertainty="off", keep_traces=False)
    on = pipeline.identify(run.path, model=FOUR_GAINS, bicycle_uncertainty=stated)
    rec = on.bicycle_uncertainty
    sens = bu.Sensitivities(free=on.free, names=PARAMETER_NAMES,
                            theta=np.array([on.gains[g] for g in on.free]),
                            p=np.array([on.fit_state["parameters"][n] for n in PARAMETER_NAMES]),
                            dtheta_dp=np.array([[rec["dtheta_dp"][g][n] for n in PARAMETER_NAMES] for g in on.free]),
                            time_s=rec["time_s"], kind=rec["sensitivity_kind"])
    return {"off": off, "on": on, "stated": stated, "sensitivities": sens}


@needs_data
def other_bicycle(run, stored: dict) -> dict:
    """Run 105 identified with BicycleParameters' parameters of its bicycle.

    The wheel ships the Rigid bicycle without its rider (``RigidBenchmark.txt``); the rider's
    measurements (Yeadon) are not in it, so the rear frame with the rider (``B``) is run 105's
    stored one (``bu.with_rear_frame``): the comparison is of the bicycle's geometry, wheels and
    front assembly. Identified from scratch (the chain), refitted from the stored fit, and
    predicted to first order.

    Parameters
    ----------
    run : Run
        Run 105.
    stored : dict
        :func:`identify_stored`.

    Returns
    -------
    dict
        ``parameters`` (the other set), ``identified`` (``Identification``), ``refit`` (gain ->
        value), ``predicted`` (gain -> value), ``time_s``.
    """
    t = time.perf_counter()
    rigid = bicycle_file.read_shipped(SETTINGS["bicycle"])
    par = bu.with_rear_frame(rigid.parameters, run.parameters)
    identified = pipeline.identify(dataclasses.replace(run, parameters=par), model=FOUR_GAINS,
                                   bicycle_uncertainty="off", keep_traces=False)
    fs = stored["on"].fit_state
    refit = bu.refit_gains(fs["problem"], fs["fit"], par)["gains"]
    return {"parameters": par, "identified": identified, "refit": refit,
            "predicted": stored["sensitivities"].predict(par), "time_s": time.perf_counter() - t}


@needs_data
def parameters_table(run, other: dict, stated: dict) -> pd.DataFrame:
    """The parameters that differ between run 105's stored set and BicycleParameters' one.

    Parameters
    ----------
    run : Run
        Run 105 (its stored ``parameters``).
    other : dict
        :func:`other_bicycle`.
    stated : dict
        The stated standard uncertainties.

    Returns
    -------
    pandas.DataFrame
        One row per differing parameter: stored, BicycleParameters, difference, stated sigma and
        the difference in stated sigmas.
    """
    rows = []
    for n, d in bu.difference_as_sigma(run.parameters, other["parameters"]).items():
        s = stated.get(n, 0.0)
        rows.append({"parameter": n, "stored (run 105)": run.parameters[n],
                     "BicycleParameters": other["parameters"][n],
                     "difference": other["parameters"][n] - run.parameters[n], "stated sigma": s,
                     "difference / sigma": d / s if s > 0 else math.nan})
    return pd.DataFrame(rows).set_index("parameter")


@needs_data
def gains_table(stored: dict, other: dict) -> pd.DataFrame:
    """Run 105's gains with the two parameter sets, the change, its first-order prediction.

    Parameters
    ----------
    stored : dict
        :func:`identify_stored`.
    other : dict
        :func:`other_bicycle`.

    Returns
    -------
    pandas.DataFrame
        One row per gain.
    """
    on, ident = stored["on"], other["identified"]
    rows = []
    for g in on.free:
        lo, hi = on.ci95[g]
        rows.append({"gain": g, "stored": on.gains[g], "BicycleParameters": ident.gains[g],
                     "change (%)": 100 * (ident.gains[g] / on.gains[g] - 1),
                     "refit from stored (%)": 100 * (other["refit"][g] / on.gains[g] - 1),
                     "first order (%)": 100 * (other["predicted"][g] / on.gains[g] - 1),
                     "change / ci95 half-width": (ident.gains[g] - on.gains[g]) / (0.5 * (hi - lo))})
    return pd.DataFrame(rows).set_index("gain")


def sensitivity_table(sens, sigma: dict, top: int = 10, per: str = "elasticity") -> pd.DataFrame:
    """The parameters that move the gains most: elasticities (% per %) or % per one sigma.

    Parameters
    ----------
    sens : bikeid_core.ident.bicycle_uncertainty.Sensitivities
        The fit's sensitivities.
    sigma : dict
        Standard uncertainties (for the ``per="sigma"`` table).
    top : int, optional
        How many parameters (those with the largest ``|value|`` over the gains).
    per : {"elasticity", "sigma"}, optional
        Elasticity, or per cent of the gain per one standard uncertainty.

    Returns
    -------
    pandas.DataFrame
        Rows: parameters; columns: gains.
    """
    if is_missing(sens):
        return sens
    M = sens.elasticity if per == "elasticity" else 100.0 * sens.per_sigma(sigma)
    order = np.argsort(-np.max(np.abs(M), axis=0))[:top]
    return pd.DataFrame(M[:, order].T, index=[sens.names[j] for j in order], columns=list(sens.free))


@needs_data
def first_order_check(stored: dict, names=("w", "lam", "xH", "zB", "c"), rel_change: float = 0.005) -> pd.DataFrame:
    """The first-order sensitivities against refits: each parameter of ``names`` changed by
    ``rel_change``, the gains refitted from the stored optimum, beside the full (Newton) and the
    Gauss-Newton predictions of the change.

    Parameters
    ----------
    stored : dict
        :func:`identify_stored`.
    names : sequence of str, optional
        Parameters to change.
    rel_change : float, optional
        Relative change of each.

    Returns
    -------
    pandas.DataFrame
        Rows ``(parameter, gain)``: ``refit``, ``newton``, ``gauss_newton`` (change of the gain,
        gain units) and each prediction's error in per cent of the refit's change.
    """
    on, sens = stored["on"], stored["sensitivities"]
    fs = on.fit_state
    par = fs["parameters"]
    gn = bu.sensitivities(fs["problem"], fs["fit"], par, names=tuple(names), kind="gauss_newton")
    rows = []
    for n in names:
        new = dict(par, **{n: par[n] * (1.0 + rel_change)})
        refit = bu.refit_gains(fs["problem"], fs["fit"], new)["gains"]
        full, gauss = sens.predict(new), gn.predict(new)
        for g in on.free:
            d = refit[g] - on.gains[g]
            rows.append({"parameter": n, "gain": g, "refit": d, "newton": full[g] - on.gains[g],
                         "gauss_newton": gauss[g] - on.gains[g],
                         "newton error (% of change)": 100 * (full[g] - refit[g]) / d,
                         "gauss_newton error (% of change)": 100 * (gauss[g] - refit[g]) / d})
    return pd.DataFrame(rows).set_index(["parameter", "gain"])


@needs_data
def shares_table(stored: dict, difference_sigma: dict) -> pd.DataFrame:
    """Per gain: the sampling and the bicycle's standard errors, the bicycle's share of the
    variance and the total intervals, for the stated uncertainties and for the stored-vs-
    BicycleParameters difference read as one sigma (an assumption).

    Parameters
    ----------
    stored : dict
        :func:`identify_stored`.
    difference_sigma : dict
        ``bu.difference_as_sigma`` of the two sets.

    Returns
    -------
    pandas.DataFrame
        One row per gain.
    """
    on, sens = stored["on"], stored["sensitivities"]
    se_diff = dict(zip(sens.free, sens.stderr(difference_sigma)))
    total_diff = bu.total_interval(on.ci95, on.gains, se_diff)
    rows = []
    for g in on.free:
        s_s = on.bicycle_uncertainty["stderr_sampling"][g]
        s_b = on.bicycle_uncertainty["stderr_bicycle"][g]
        rows.append({"gain": g, "estimate": on.gains[g], "ci95 low": on.ci95[g][0], "ci95 high": on.ci95[g][1],
                     "se remnant": s_s, "se bicycle (stated)": s_b,
                     "bicycle share (stated, %)": 100 * share(s_s, s_b),
                     "ci95_total low (stated)": on.ci95_total[g][0], "ci95_total high (stated)": on.ci95_total[g][1],
                     "se bicycle (difference)": se_diff[g],
                     "bicycle share (difference, %)": 100 * share(s_s, se_diff[g]),
                     "ci95_total low (difference)": total_diff[g][0],
                     "ci95_total high (difference)": total_diff[g][1]})
    return pd.DataFrame(rows).set_index("gain")


@needs_data
def monte_carlo_check(stored: dict, difference_sigma: dict) -> dict:
    """Monte Carlo over the parameters with re-identification against the first-order standard
    errors, for both uncertainty sets (``SETTINGS["mc_draws"]`` draws each, seeded).

    Parameters
    ----------
    stored : dict
        :func:`identify_stored`.
    difference_sigma : dict
        ``bu.difference_as_sigma`` of the two sets.

    Returns
    -------
    dict
        Per set (``stated``, ``difference``): ``std`` (gain -> Monte Carlo standard deviation),
        ``first_order`` (gain -> standard error), ``ratio`` (gain -> std / first order),
        ``n_unstable``, ``n_restarted``, ``time_s`` (all draws), ``time_per_draw_s``.
    """
    on, sens = stored["on"], stored["sensitivities"]
    fs = on.fit_state
    out = {}
    for label, sigma in (("stated", stored["stated"]), ("difference", difference_sigma)):
        mc = bu.monte_carlo_gains(fs["problem"], fs["fit"], fs["parameters"], sigma,
                                  n_draws=SETTINGS["mc_draws"], seed=SETTINGS["mc_seed"])
        first = dict(zip(sens.free, map(float, sens.stderr(sigma))))
        out[label] = {"std": mc["std"], "first_order": first,
                      "ratio": {g: mc["std"][g] / first[g] for g in sens.free},
                      "n_unstable": mc["n_unstable"], "n_restarted": mc["n_restarted"], "time_s": mc["time_s"],
                      "time_per_draw_s": mc["time_s"] / SETTINGS["mc_draws"]}
    return out


@needs_data
def mc_ratios(mc: dict) -> pd.DataFrame:
    """Monte Carlo standard deviation / first-order standard error, per set and gain.

    Parameters
    ----------
    mc : dict
        :func:`monte_carlo_check`.

    Returns
    -------
    pandas.DataFrame
        Rows: uncertainty sets; columns: gains.
    """
    return pd.DataFrame({k: v["ratio"] for k, v in mc.items()}).T


@needs_data
def cost_table(stored: dict, mc: dict) -> pd.DataFrame:
    """Wall times (s): run 105 identified without and with ``ci95_total``, the sensitivities, one
    Monte Carlo draw.

    Parameters
    ----------
    stored : dict
        :func:`identify_stored`.
    mc : dict
        :func:`monte_carlo_check`.

    Returns
    -------
    pandas.DataFrame
        One column ``seconds``.
    """
    on, off = stored["on"], stored["off"]
    return pd.DataFrame({"seconds": {"identify, --bicycle-uncertainty off": off.timings["total"],
                                     "identify, with ci95_total": on.timings["total"],
                                     "of which the sensitivities": on.timings["bicycle_uncertainty"],
                                     "one Monte Carlo draw (refit)": mc["stated"]["time_per_draw_s"]}})


@needs_data
def interval_inputs(shares: pd.DataFrame, other: dict) -> dict:
    """The arguments of ``plotting.bicycle_uncertainty.intervals_figure`` for run 105.

    Parameters
    ----------
    shares : pandas.DataFrame
        :func:`shares_table`.
    other : dict
        :func:`other_bicycle`.

    Returns
    -------
    dict
        ``gains``, ``estimates``, ``intervals``, ``points``.
    """
    return {"gains": list(shares.index), "estimates": shares["estimate"].to_numpy(),
            "intervals": {"ci95 (remnant)": shares[["ci95 low", "ci95 high"]].to_numpy(),
                          "ci95_total (stated)": shares[["ci95_total low (stated)",
                                                         "ci95_total high (stated)"]].to_numpy(),
                          "ci95_total (difference as sigma)": shares[["ci95_total low (difference)",
                                                                      "ci95_total high (difference)"]].to_numpy()},
            "points": {"BicycleParameters' set": [other["identified"].gains[g] for g in shares.index]}}


def prose_values(params, gains, shares, mc, cost, check) -> dict:
    """The numbers the page's prose quotes, formatted (``n/a`` for a missing run).

    Parameters
    ----------
    params, gains, shares : pandas.DataFrame
        :func:`parameters_table`, :func:`gains_table`, :func:`shares_table`.
    mc : dict
        :func:`monte_carlo_check`.
    cost : pandas.DataFrame
        :func:`cost_table`.
    check : pandas.DataFrame
        :func:`first_order_check`.

    Returns
    -------
    dict of str
    """
    keys = ("max_sigmas", "c_stored", "c_bp", "change_lo", "change_hi", "ratio_hi", "refit_diff",
            "share_stated_lo", "share_stated_hi", "share_diff_lo", "share_diff_hi", "n_draws", "ratio_lo",
            "ratio_hi_mc", "mc_per_draw", "cost_ratio", "sens_s", "min_geo_sigmas", "mc_std_unc",
            "newton_err", "gn_err", "gn_err_param")
    if any(is_missing(x) for x in (params, gains, shares, mc, cost, check)):
        return {k: fmt(params if is_missing(params) else gains) for k in keys}
    r = mc_ratios(mc).to_numpy()
    c = cost["seconds"]
    big = check["refit"].abs() > 1e-3 * check["refit"].abs().max()   # changes large enough to compare
    ne, ge = check.loc[big, "newton error (% of change)"].abs(), check.loc[big, "gauss_newton error (% of change)"].abs()
    return {"min_geo_sigmas": fmt(params.loc[["w", "lam", "rR", "rF"], "difference / sigma"].min(), ".0f"),
            "mc_std_unc": fmt(100.0 / math.sqrt(2 * (SETTINGS["mc_draws"] - 1)), ".0f"),
            "newton_err": fmt(ne.max(), ".1f"), "gn_err": fmt(ge.max(), ".0f"),
            "gn_err_param": ge.idxmax()[0],"max_sigmas": fmt(params["difference / sigma"].max(), ".0f"),
            "c_stored": fmt(params.loc["c", "stored (run 105)"], ".4f"),
            "c_bp": fmt(params.loc["c", "BicycleParameters"], ".4f"),
            "change_lo": fmt(gains["change (%)"].min(), ".1f"), "change_hi": fmt(gains["change (%)"].max(), ".1f"),
            "ratio_hi": fmt(gains["change / ci95 half-width"].abs().max(), ".1f"),
            "refit_diff": fmt((gains["refit from stored (%)"] - gains["change (%)"]).abs().max(), ".1e"),
            "share_stated_lo": fmt(shares["bicycle share (stated, %)"].min(), ".0f"),
            "share_stated_hi": fmt(shares["bicycle share (stated, %)"].max(), ".0f"),
            "share_diff_lo": fmt(shares["bicycle share (difference, %)"].min(), ".0f"),
            "share_diff_hi": fmt(shares["bicycle share (difference, %)"].max(), ".0f"),
            "n_draws": fmt(SETTINGS["mc_draws"], "d"), "ratio_lo": fmt(r.min(), ".2f"),
            "ratio_hi_mc": fmt(r.max(), ".2f"), "mc_per_draw": fmt(c["one Monte Carlo draw (refit)"], ".1f"),
            "cost_ratio": fmt(c["identify, with ci95_total"] / c["identify, --bicycle-uncertainty off"], ".2f"),
            "sens_s": fmt(c["of which the sensitivities"], ".1f")}


def chapter_results(stored: dict, other: dict, params: pd.DataFrame, gains: pd.DataFrame,
                    elasticity: pd.DataFrame, per_sigma: pd.DataFrame, shares: pd.DataFrame, mc: dict,
                    check: pd.DataFrame, timings: dict) -> dict:
    """The page's results for ``results/bicycle_uncertainty.json``.

    Parameters
    ----------
    stored, other : dict
        :func:`identify_stored`, :func:`other_bicycle`.
    params, gains, elasticity, per_sigma, shares : pandas.DataFrame
        :func:`parameters_table`, :func:`gains_table`, :func:`sensitivity_table` (both kinds),
        :func:`shares_table`.
    mc : dict
        :func:`monte_carlo_check`.
    check : pandas.DataFrame
        :func:`first_order_check`.
    timings : dict
        Wall times (s).

    Returns
    -------
    dict
    """
    if is_missing(stored):   # the no-data build records which run it needed
        return {"missing_runs": list(stored.missing), "settings": dict(SETTINGS)}
    on, off = stored["on"], stored["off"]
    sens = stored["sensitivities"]
    return {"gains_stored": on.gains, "gains_bicycleparameters": other["identified"].gains,
            "gains_refit": other["refit"], "gains_first_order": other["predicted"],
            "gains_off": off.gains, "ci95": on.ci95, "ci95_off": off.ci95, "ci95_total": on.ci95_total,
            "ci95_total_kind": on.ci95_total_kind,
            "stderr_bicycle_stated": on.bicycle_uncertainty["stderr_bicycle"],
            "stderr_sampling": on.bicycle_uncertainty["stderr_sampling"],
            "parameters_bicycleparameters": other["parameters"], "sigma_stated": stored["stated"],
            "parameters_differing": params.to_dict(orient="index"),
            "gains_table": gains.to_dict(orient="index"),
            "elasticity_top": elasticity.to_dict(orient="index"),
            "per_sigma_top": per_sigma.to_dict(orient="index"),
            "elasticity": {g: dict(zip(sens.names, map(float, row))) for g, row in zip(sens.free, sens.elasticity)},
            "dtheta_dp": on.bicycle_uncertainty["dtheta_dp"],
            "shares": shares.to_dict(orient="index"), "monte_carlo": mc,
            "first_order_check": {f"{p} {g}": row for (p, g), row in check.to_dict(orient="index").items()},
            "cost": {"identify_off_s": off.timings["total"], "identify_on_s": on.timings["total"],
                     "sensitivities_s": on.timings["bicycle_uncertainty"],
                     "ratio_on_off": on.timings["total"] / off.timings["total"]},
            "settings": dict(SETTINGS), "timings": timings}
