"""The method study: how well does each identification method recover known gains?

A *study* simulates synthetic runs with known gains (:func:`bikeid_core.ident.synthetic.simulate_run`:
the bicycle, run 105's pull-force protocol, a remnant of either kind scaled to run 105's),
identifies each with each method (:func:`bikeid_core.ident.pipeline.identify` with the method's
keyword arguments, :func:`method_kwargs`) and the fixed four-gain structure of the 2013 paper, and
summarises per method, speed and gain (:func:`summarise_runs`):

* ``bias_pct`` -- ``100 (mean - truth) / |truth|``, with ``bias_se_pct`` its standard error;
* ``spread_pct`` -- ``100 std / |truth|`` (ddof 1), ``rmse_pct`` -- ``100 RMS(est - truth) / |truth|``;
* ``coverage`` -- the fraction of runs whose 95 % interval (the one the method recommends,
  ``Identification.ci95`` where the pipeline has it; see :func:`interval_of`) holds the truth,
  with ``coverage_ci95`` its Clopper-Pearson interval (:func:`coverage_interval`);
* ``median_halfwidth_pct`` -- the median half-width of those intervals;
* ``crb_sd_pct`` -- the Cramér–Rao bound's standard deviation in % of the truth
  (:func:`run_bound`: :func:`bikeid_core.ident.crb.bound` of each run's own pre-processed
  pull-force record, the true gains and the simulation's true remnant cross-spectrum,
  :func:`bound_spectrum`; the bound variance is the mean over the runs), and ``efficiency`` --
  that bound variance over the mean squared error (1: the method uses all the information the
  record holds);
* ``coverage_all_gains`` (per speed group: every gain's intervals pooled, with its
  Clopper-Pearson band) beside the pooled-over-speeds coverage of :func:`summarise`.

The runs go through :func:`bikeid_core.ident.batch.map_tasks`, the executor path of
``bikeid batch`` (in process, a process pool, or any ``concurrent.futures.Executor`` such as
dask's), one task per (run, method); :func:`study_run` is the task and never raises (a failure
is a row with its error). ``bikeid validate`` (:mod:`bikeid_core.cli`) is the command.

The cause of the two-stage method's bias is measured by :func:`window_energy` (the fraction of
the true closed-loop impulse response's energy the FIR window drops) and :func:`window_fit`
(the parametric stage fitted to the true steer response and to the true impulse response cut by
the FIR window), per speed by :func:`window_cause`.

The study of the chapter "Which method to trust": :func:`method_study` (every method, the remnant
kinds of :data:`STUDY_KINDS`, every speed, on one executor), :func:`remnant_check` (is the torque
remnant run 105's?), :func:`study_verdict` (the numbers of its conclusion and the targets) and
:func:`efficiency_verdict` (per method and speed: efficiency, mean squared error against the
direct method, whether the coverage band holds 95 %).

References
----------
Schwab, de Lange, Happee & Moore (2013); thesis sections 4-2-1, 4-2-2 and appendix D.
Clopper & Pearson (1934), Biometrika 26:404-413 (binomial interval).
"""
from __future__ import annotations

import time

import numpy as np
import scipy.stats

from bikeid_core import validate
from bikeid_core.thesis import printed
from bikeid_core.data.preprocess import preprocess
from bikeid_core.ident import batch, chain, crb, direct, fir, output_error, pipeline, synthetic
from bikeid_core.ident.problem import FitProblem
from bikeid_core.models import whipple
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES

__all__ = [
    "METHODS",
    "DIRECT_STARTS",
    "truth_by_speed",
    "available_methods",
    "method_kwargs",
    "interval_of",
    "BOUND_KINDS",
    "bound_spectrum",
    "run_bound",
    "share_bounds",
    "efficiency_verdict",
    "study_tasks",
    "study_run",
    "validation_study",
    "protocol_study",
    "summarise_runs",
    "summarise",
    "coverage_interval",
    "window_energy",
    "window_fit",
    "STUDY_KINDS",
    "method_study",
    "window_cause",
    "remnant_check",
    "study_verdict",
]

#: Identification methods the study knows: the FIR + parametric two-stage chain of the thesis, the
#: direct closed-loop output-error fit to the measured angles and the frequency-domain
#: prediction-error (Whittle) fit of the same loop weighted by the residual cross-spectrum.
METHODS = ("two-stage", "direct", "whittle")
#: Bounds a study can compute per run (``ident.crb.KINDS``: the exact finite-record bound, its
#: Whittle approximation), or ``None`` for none.
BOUND_KINDS = ("exact", "whittle")


def truth_by_speed(table, gains=FOUR_GAINS) -> dict:
    """Mean published gains per speed group: the truth of the synthetic runs.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`bikeid_core.data.published.read_schwab2013`.
    gains : sequence of str, optional
        Gain columns.

    Returns
    -------
    dict
        Nominal speed (m/s) -> {"speed": mean measured speed (m/s), "gains": {name: mean}}.

    Examples
    --------
    >>> from bikeid_core.data.published import read_schwab2013
    >>> t = truth_by_speed(read_schwab2013())
    >>> round(t[7.4]["gains"]["k_delta_i"], 2)
    578.01
    """
    out = {}
    for v, grp in table.groupby("speed_group"):
        out[float(v)] = {"speed": float(grp["speed_m_s"].mean()),
                         "gains": {g: float(grp[g].mean()) for g in gains}}
    return out


def available_methods() -> tuple:
    """The methods of :data:`METHODS` this version of the pipeline can run (``pipeline.METHODS``).

    Returns
    -------
    tuple of str

    Examples
    --------
    >>> available_methods()[:2]
    ('two-stage', 'direct')
    """
    return tuple(m for m in METHODS if m in pipeline.METHODS)


def method_kwargs(method: str, n_boot: int = 0) -> dict:
    """Keyword arguments of :func:`bikeid_core.ident.pipeline.identify` for a method.

    Parameters
    ----------
    method : {"two-stage", "direct", "whittle"}
        Identification method (one of :func:`available_methods`).
    n_boot : int, optional
        Remnant block-bootstrap replicates (0: the method's interval without a bootstrap).

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        An unknown method, or one this version of the pipeline cannot run.

    Examples
    --------
    >>> method_kwargs("two-stage", n_boot=10)["n_boot"]
    10
    """
    validate.choice("method", method, METHODS)
    if method not in pipeline.METHODS:
        raise ValueError(f"method {method!r} is not in this version of the pipeline "
                         f"(it has {', '.join(pipeline.METHODS)})")
    n_boot = validate.integer("n_boot", n_boot, lo=0)
    return {"n_boot": n_boot, "method": method}


#: Starts of the direct method in the study (``pipeline.identify``'s ``direct_start``):
#: ``"two-stage"`` -- the two-stage estimate beside the seeded starts (what issue 16 asks of the
#: method); ``"seeded"`` -- the seeded random starts alone.
DIRECT_STARTS = pipeline.DIRECT_STARTS


def interval_of(res) -> tuple[dict, str]:
    """The 95 % interval an identification recommends, and how it was computed.

    ``res.ci95`` / ``res.ci95_kind`` when the result has them; otherwise the remnant block
    bootstrap's percentile interval when every free gain has one, else the Jacobian interval.

    Parameters
    ----------
    res : bikeid_core.ident.pipeline.Identification
        An identification.

    Returns
    -------
    ci95 : dict
        Gain -> (low, high), in the gain's unit.
    kind : str
        E.g. ``"bootstrap"``, ``"jacobian"``.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> r = SimpleNamespace(ci95_jacobian={"k": (0.9, 1.1)}, ci95_bootstrap={"k": (None, None)})
    >>> interval_of(r)
    ({'k': (0.9, 1.1)}, 'jacobian')
    """
    ci = getattr(res, "ci95", None)
    if ci:
        return {g: (float(a), float(b)) for g, (a, b) in ci.items()}, str(getattr(res, "ci95_kind", "method"))
    boot = getattr(res, "ci95_bootstrap", None) or {}
    if boot and all(a is not None and b is not None for a, b in boot.values()):
        return {g: (float(a), float(b)) for g, (a, b) in boot.items()}, "bootstrap"
    return {g: (float(a), float(b)) for g, (a, b) in res.ci95_jacobian.items()}, "jacobian"


# --------------------------------------------------------------------------------------------
# The Cramér–Rao bound of the study's own runs, and what it says of each method (issue 22)

def bound_spectrum(speed, gains: dict, *, remnant_kind: str = "torque", remnant_scale: float = 1.0,
                   bicycle: str = "run105", torque_model=None) -> tuple[np.ndarray, np.ndarray]:
    """The true remnant cross-spectrum of the study's synthetic runs at one speed (the bound's input).

    ``"torque"``: :func:`bikeid_core.ident.synthetic.simulated_remnant_spectrum` (the torque
    remnant through this speed's loop with these gains, plus the sensors' share outside
    ``synthetic.TORQUE_BAND_HZ``); ``"output"``: run 105's roll and steer remnant PSDs
    (``synthetic.remnant_model``), independent channels; both times ``remnant_scale**2``.

    Parameters
    ----------
    speed : float
        Forward speed (m/s).
    gains : dict
        True gains by name.
    remnant_kind : {"torque", "output"}, optional
        Where the remnant enters (``ident.synthetic``).
    remnant_scale : float, optional
        Remnant relative to run 105's (> 0).
    bicycle : {"run105", "benchmark"}, optional
        Bicycle of the runs.
    torque_model : dict, optional
        ``synthetic.torque_remnant_model()`` (computed when needed and not given).

    Returns
    -------
    f : ndarray, shape (n_f,)
        Frequencies (Hz), 0 to 100.
    S : ndarray, complex, shape (n_f, 2, 2)
        One-sided cross-spectral density of the roll and steer remnant (rad^2/Hz).

    Examples
    --------
    >>> g = {"k_phi_p": 32.4, "k_phi_d": 28.3, "k_delta_i": 77.1, "k_delta_d": -3.05}
    >>> f, S = bound_spectrum(3.2, g)          # doctest: +SKIP
    >>> S.shape[1:]                            # doctest: +SKIP
    (2, 2)
    """
    validate.choice("remnant_kind", remnant_kind, synthetic.REMNANT_KINDS)
    remnant_scale = validate.real("remnant_scale", remnant_scale, 0.0, 10.0, lo_open=True)
    if remnant_kind == "torque":
        tm = synthetic.torque_remnant_model() if torque_model is None else torque_model
        return synthetic.simulated_remnant_spectrum(speed, gains, tm, bicycle=bicycle, remnant_scale=remnant_scale)
    f, psd = synthetic.remnant_model()
    S = np.zeros((f.size, 2, 2), dtype=complex)
    S[:, 0, 0], S[:, 1, 1] = psd[:, 0], psd[:, 1]
    return f, remnant_scale ** 2 * S


def run_bound(run, gains: dict, psd, free=FOUR_GAINS, *, kind: str = "whittle", speed=None) -> dict:
    """The Cramér–Rao bound of one run's free gains: its own pre-processed force record, the true gains.

    The record is the one every method fits (``data.preprocess.preprocess`` of the run), the
    model the direct criterion's (``ident.direct.problem_from_preprocessed``: the run's bicycle,
    ``H_fw``, the neuromuscular lag, no delay), the bound :func:`bikeid_core.ident.crb.bound`
    (Gaussian remnant with the known spectrum ``psd``, matched model; its assumptions there).

    Parameters
    ----------
    run : bikeid_core.data.loader.Run
        A synthetic run (``ident.synthetic.simulate_run``).
    gains : dict
        True gains by name (missing ones are 0).
    psd : (ndarray, ndarray)
        ``(f, S)`` of :func:`bound_spectrum` (Hz; rad^2/Hz).
    free : sequence of str, optional
        Gains the methods identify.
    kind : {"exact", "whittle"}, optional
        Exact finite-record bound or its Whittle approximation.
    speed : float, optional
        Forward speed (m/s); default the run's mean speed.

    Returns
    -------
    dict
        ``sd`` (gain -> standard deviation, gain units), ``sd_pct`` (gain -> % of the gain),
        ``kind``, ``time_s`` (s).

    Examples
    --------
    >>> from bikeid_core.ident import synthetic
    >>> g = {"k_phi_p": 32.4, "k_phi_d": 28.3, "k_delta_i": 77.1, "k_delta_d": -3.05}
    >>> run = synthetic.simulate_run(3.2, g, remnant_kind="torque", duration=30.0)   # doctest: +SKIP
    >>> b = run_bound(run, g, bound_spectrum(3.2, g))                                 # doctest: +SKIP
    >>> sorted(b["sd"]) == sorted(g)                                                  # doctest: +SKIP
    True
    """
    validate.choice("kind", kind, BOUND_KINDS)
    t = time.perf_counter()
    pre = preprocess(run)
    problem = direct.problem_from_preprocessed(pre, run.parameters,
                                               speed=pre.mean_speed if speed is None else float(speed))
    theta = np.array([float(gains.get(g, 0.0)) for g in GAIN_NAMES])
    b = crb.bound(problem, theta, psd, tuple(free), kind=kind)
    return {"sd": {g: float(v) for g, v in b["sd"].items()}, "sd_pct": {g: float(v) for g, v in b["sd_pct"].items()},
            "kind": kind, "time_s": time.perf_counter() - t}


def share_bounds(rows) -> list:
    """Hand each run's bound (computed once, by its first method's task) to every method's row of it.

    Rows are matched by ``(speed_group, seed)``; pass the rows of one study (one remnant kind).

    Parameters
    ----------
    rows : list of dict
        :func:`study_run` rows.

    Returns
    -------
    list of dict
        The same rows (updated in place), each with ``crb_sd`` and ``crb_kind`` when its run has a bound.

    Examples
    --------
    >>> r = share_bounds([{"speed_group": 3.2, "seed": 0, "crb_sd": {"k": 0.1}, "crb_kind": "whittle"},
    ...                   {"speed_group": 3.2, "seed": 0}])
    >>> r[1]["crb_sd"], r[1]["crb_kind"]
    ({'k': 0.1}, 'whittle')
    """
    found = {(r["speed_group"], r["seed"]): r for r in rows if r.get("crb_sd")}
    for r in rows:
        b = found.get((r["speed_group"], r["seed"]))
        if b is not None and r is not b:
            r.update(crb_sd=dict(b["crb_sd"]), crb_kind=b["crb_kind"])
    return rows


def _bound_row(run, task: dict) -> dict:
    """The bound columns of a study row (never raises: a failure is ``crb_error``)."""
    try:
        b = run_bound(run, task["gains"], task["bound_psd"], task.get("model", FOUR_GAINS), kind=task["bound"],
                      speed=task["speed"])
        return {"crb_sd": b["sd"], "crb_kind": b["kind"], "crb_time_s": b["time_s"], "crb_error": None}
    except Exception as exc:   # the row keeps its fit; the bound's failure is recorded
        return {"crb_sd": None, "crb_kind": task["bound"], "crb_time_s": None, "crb_error": batch.one_line(exc)}


def _efficiency(rows, g: str, truth: float, est) -> dict:
    """``crb_sd_pct`` and ``efficiency`` of one gain over the identified rows that carry a bound."""
    ok = [r for r in rows if r["status"] == "ok" and r.get("crb_sd") and r["crb_sd"].get(g) is not None]
    if not ok:
        return {"crb_sd_pct": None, "efficiency": None, "n_bound": 0}
    var = float(np.mean([r["crb_sd"][g] ** 2 for r in ok]))
    err = np.array([r["gains"][g] - truth for r in ok], dtype=float)
    mse = float(np.mean(err ** 2))
    return {"crb_sd_pct": 100.0 * np.sqrt(var) / abs(truth), "efficiency": var / mse if mse > 0 else None,
            "n_bound": len(ok)}


def efficiency_verdict(summary: dict, reference: str = "direct", efficiency_target: float = 0.7) -> dict:
    """Per method and speed: the lowest efficiency, the MSE against a reference method, the coverage band.

    The measures of issue 22: efficiency >= ``efficiency_target`` for every gain at every speed,
    a mean squared error no larger than the reference method's, and a per-speed coverage whose
    Clopper-Pearson band contains 95 %.

    Parameters
    ----------
    summary : dict
        :func:`summarise` of one study (one remnant kind) with bounds.
    reference : str, optional
        Method the mean squared errors are compared with.
    efficiency_target : float, optional
        The efficiency asked for.

    Returns
    -------
    dict
        ``methods``: method -> ``by_speed`` (speed -> ``min_efficiency``, ``max_efficiency``, ``mse_ratio`` (gain ->
        MSE / the reference's MSE), ``max_mse_ratio``, ``coverage``, ``coverage_ci95``,
        ``coverage_holds_95``), ``min_efficiency``, ``max_mse_ratio``, ``coverage_holds_95_everywhere``,
        ``targets_met``; and ``reference``, ``efficiency_target``.

    Examples
    --------
    >>> def m(eff, rmse, k):
    ...     g = {"efficiency": eff, "rmse_pct": rmse}
    ...     return {"by_speed": {"3.2": {"gains": {"k": g}, "coverage_all_gains":
    ...             {"coverage": k / 40, "coverage_ci95": list(coverage_interval(k, 40)), "n": 40}}}}
    >>> v = efficiency_verdict({"methods": {"direct": m(0.2, 4.0, 30), "whittle": m(0.9, 2.0, 38)}})
    >>> v["methods"]["whittle"]["targets_met"]
    {'efficiency': True, 'mse': True, 'coverage': True}
    >>> v["methods"]["direct"]["coverage_holds_95_everywhere"], v["methods"]["direct"]["max_mse_ratio"]
    (False, 1.0)
    """
    M = summary["methods"]
    ref = M.get(reference)
    out = {}
    for m, sm in M.items():
        by = {}
        for v, s in sm["by_speed"].items():
            eff = [e["efficiency"] for e in s["gains"].values() if e.get("efficiency") is not None]
            ratio = {}
            if ref is not None and v in ref["by_speed"]:
                for g, e in s["gains"].items():
                    r0 = ref["by_speed"][v]["gains"][g].get("rmse_pct")
                    if e.get("rmse_pct") is not None and r0:
                        ratio[g] = (e["rmse_pct"] / r0) ** 2
            c = s.get("coverage_all_gains") or {}
            band = c.get("coverage_ci95")
            by[v] = {"min_efficiency": min(eff) if eff else None, "max_efficiency": max(eff) if eff else None,
                     "mse_ratio": ratio,
                     "max_mse_ratio": max(ratio.values()) if ratio else None,
                     "coverage": c.get("coverage"), "coverage_ci95": band,
                     "coverage_holds_95": None if band is None else bool(band[0] <= 0.95 <= band[1])}
        effs = [b["min_efficiency"] for b in by.values() if b["min_efficiency"] is not None]
        ratios = [b["max_mse_ratio"] for b in by.values() if b["max_mse_ratio"] is not None]
        holds = [b["coverage_holds_95"] for b in by.values() if b["coverage_holds_95"] is not None]
        e_min = min(effs) if effs else None
        r_max = max(ratios) if ratios else None
        out[m] = {"by_speed": by, "min_efficiency": e_min, "max_mse_ratio": r_max,
                  "coverage_holds_95_everywhere": bool(holds) and all(holds),
                  "targets_met": {"efficiency": e_min is not None and e_min >= efficiency_target,
                                  "mse": r_max is not None and r_max <= 1.0,
                                  "coverage": bool(holds) and all(holds)}}
    return {"methods": out, "reference": reference, "efficiency_target": efficiency_target}


def study_tasks(truth: dict, *, methods=("two-stage",), n_runs: int = 10, seed: int = 0,
                remnant_kind: str = "torque", remnant_scale: float = 1.0, bicycle: str = "run105",
                duration: float = 60.0, n_boot: int = 0, model=FOUR_GAINS, torque_model=None,
                n_starts: int | None = None, direct_start: str = "two-stage", bound: str | None = None) -> list:
    """The tasks of a study: one per speed, run and method (arguments of :func:`study_run`).

    Run ``i`` at a speed has the simulation and identification seed ``seed + i``; every method
    identifies the same simulated runs (a paired comparison). With ``bound`` the first method's
    task of each run also computes the run's Cramér–Rao bound (:func:`run_bound`; the bound
    belongs to the run, not the method: :func:`share_bounds` hands it to the other methods' rows).

    Parameters
    ----------
    truth : dict
        Speed key -> ``{"speed": m/s, "gains": {name: value}}`` (:func:`truth_by_speed`).
    methods : sequence of str, optional
        Methods (:data:`METHODS`).
    n_runs : int, optional
        Synthetic runs per speed.
    seed : int, optional
        First seed.
    remnant_kind : {"output", "torque"}, optional
        Where the remnant enters (``ident.synthetic``).
    remnant_scale : float, optional
        Remnant relative to run 105's (0: noise-free).
    bicycle : {"run105", "benchmark"}, optional
        Bicycle of the synthetic runs.
    duration : float, optional
        Record length (s).
    n_boot : int, optional
        Bootstrap replicates per identification.
    model : sequence of str, optional
        Gains identified (a fixed structure).
    torque_model : dict, optional
        ``synthetic.torque_remnant_model()`` (computed once here when needed and not given).
    n_starts : int, optional
        Starts per identification (default: each method's own default).
    direct_start : {"two-stage", "seeded"}, optional
        Starts of the direct method (:data:`DIRECT_STARTS`).
    bound : {"exact", "whittle"}, optional
        Kind of bound per run (:data:`BOUND_KINDS`); None (default) or a noise-free study: none.

    Returns
    -------
    list of dict

    Examples
    --------
    >>> t = study_tasks({3.2: {"speed": 3.2, "gains": {"k_phi_p": 1.0}}}, n_runs=2, remnant_scale=0.0)
    >>> [(x["seed"], x["method"]) for x in t]
    [(0, 'two-stage'), (1, 'two-stage')]
    """
    methods = tuple(validate.nonempty("methods", methods))
    kw = {m: method_kwargs(m, n_boot) for m in methods}
    n_runs = validate.integer("n_runs", n_runs, lo=1)
    seed = validate.integer("seed", seed, lo=0)
    validate.choice("remnant_kind", remnant_kind, synthetic.REMNANT_KINDS)
    remnant_scale = validate.real("remnant_scale", remnant_scale, 0.0, 10.0)
    validate.choice("bicycle", bicycle, synthetic.BICYCLES)
    duration = validate.real("duration", duration, 2 * synthetic.QUIET_S + 1.0, 600.0, unit="s")
    model = tuple(validate.nonempty("model", model))
    validate.choice("direct_start", direct_start, DIRECT_STARTS)
    if n_starts is not None:
        n_starts = validate.integer("n_starts", n_starts, lo=1)
        kw = {m: dict(k, n_starts=n_starts) for m, k in kw.items()}
    if bound is not None:
        validate.choice("bound", bound, BOUND_KINDS)
    if remnant_kind == "torque" and remnant_scale > 0 and torque_model is None:
        torque_model = synthetic.torque_remnant_model()
    psd = {}
    if bound is not None and remnant_scale > 0:
        psd = {key: bound_spectrum(spec["speed"], spec["gains"], remnant_kind=remnant_kind, remnant_scale=remnant_scale,
                                   bicycle=bicycle, torque_model=torque_model) for key, spec in truth.items()}
    if torque_model is not None:   # what the simulation needs: the tasks stay small
        torque_model = {k: torque_model[k] for k in ("f", "S_n", "S_out", "band", "gains", "speed", "run_id")}
    tasks = []
    for key, spec in truth.items():
        for i in range(n_runs):
            for j, m in enumerate(methods):
                tasks.append({"speed_group": float(key), "speed": float(spec["speed"]),
                              "gains": dict(spec["gains"]), "seed": seed + i, "method": m,
                              "identify_kw": dict(kw[m], model=model, seed=seed + i),
                              "remnant_kind": remnant_kind, "remnant_scale": remnant_scale,
                              "bicycle": bicycle, "duration": duration, "direct_start": direct_start,
                              "torque_model": torque_model if remnant_kind == "torque" else None,
                              "bound": bound if (j == 0 and key in psd) else None,
                              "bound_psd": psd.get(key) if j == 0 else None, "model": model})
    return tasks


def study_run(task: dict) -> dict:
    """Simulate one synthetic run and identify it by one method; never raises.

    Parameters
    ----------
    task : dict
        One item of :func:`study_tasks`.

    Returns
    -------
    dict
        ``speed_group``, ``speed``, ``seed``, ``method``, ``true_gains``, ``status``
        (``"ok"`` or ``"failed"``), ``gains``, ``ci95`` (gain -> [low, high]), ``ci95_kind``,
        ``error`` (one line, or None), ``time_s`` and ``cpu_s`` (identification wall and CPU
        time of the worker, s); with a ``bound`` task also ``crb_sd`` (gain -> the bound's
        standard deviation, gain units), ``crb_kind``, ``crb_time_s`` and ``crb_error``.

    Examples
    --------
    >>> row = study_run({"speed_group": 3.0, "speed": 3.0, "gains": {"k_phi_p": 1e9}, "seed": 0,
    ...                  "method": "two-stage", "identify_kw": {"n_boot": 0}, "remnant_kind": "output",
    ...                  "remnant_scale": 0.0, "bicycle": "benchmark", "duration": 20.0})
    >>> row["status"], row["error"].startswith("ValueError")
    ('failed', True)
    """
    row = {"speed_group": task["speed_group"], "speed": task["speed"], "seed": task["seed"],
           "method": task["method"], "true_gains": dict(task["gains"]), "status": "failed",
           "gains": None, "ci95": None, "ci95_kind": None, "error": None, "time_s": None, "cpu_s": None}
    run = None
    try:
        run = synthetic.simulate_run(task["speed"], task["gains"], bicycle=task["bicycle"],
                                     remnant_scale=task["remnant_scale"], seed=task["seed"],
                                     duration=task["duration"], remnant_kind=task["remnant_kind"],
                                     torque_model=task.get("torque_model"))
        t, c = time.perf_counter(), time.process_time()
        kw = dict(task["identify_kw"])
        res = pipeline.identify(run, keep_traces=False, direct_start=task.get("direct_start", "two-stage"), **kw)
        row["time_s"], row["cpu_s"] = time.perf_counter() - t, time.process_time() - c
        ci, kind = interval_of(res)
        row.update(status="ok", gains=dict(res.gains), ci95={g: list(v) for g, v in ci.items()}, ci95_kind=kind)
    except Exception as exc:  # a study records every failure and goes on
        row["error"] = batch.one_line(exc)
    if task.get("bound") and run is not None:      # the run's bound, whatever its fit did
        row.update(_bound_row(run, task))
    return row


def validation_study(truth: dict, *, methods=("two-stage",), n_runs: int = 10, seed: int = 0,
                     remnant_kind: str = "torque", remnant_scale: float = 1.0, bicycle: str = "run105",
                     duration: float = 60.0, n_boot: int = 0, model=FOUR_GAINS, jobs: int = 1,
                     executor=None, progress: bool = False, torque_model=None, n_starts: int | None = None,
                     direct_start: str = "two-stage", bound: str | None = None) -> dict:
    """Simulate ``n_runs`` synthetic runs per speed and identify each with each method.

    Parameters
    ----------
    truth : dict
        Speed key -> ``{"speed": m/s, "gains": {...}}`` (:func:`truth_by_speed`).
    methods, n_runs, seed, remnant_kind, remnant_scale, bicycle, duration, n_boot, model, torque_model, n_starts, direct_start, bound
        See :func:`study_tasks`.
    jobs : int, optional
        Worker processes when no executor is given (:func:`bikeid_core.ident.batch.map_tasks`).
    executor : concurrent.futures.Executor, optional
        Where to run the tasks.
    progress : bool, optional
        Show a progress bar.

    Returns
    -------
    dict
        ``runs`` (list of :func:`study_run` rows), ``settings`` (everything above, plus the
        interval kinds used), ``time_s`` (wall time, s).

    Examples
    --------
    >>> s = validation_study({3.0: {"speed": 3.0, "gains": {"k_phi_p": 1e9}}}, n_runs=1,
    ...                      remnant_scale=0.0, bicycle="benchmark", duration=20.0)
    >>> s["runs"][0]["status"]
    'failed'
    """
    t0 = time.perf_counter()
    tasks = study_tasks(truth, methods=methods, n_runs=n_runs, seed=seed, remnant_kind=remnant_kind,
                        remnant_scale=remnant_scale, bicycle=bicycle, duration=duration, n_boot=n_boot,
                        model=model, torque_model=torque_model, n_starts=n_starts, direct_start=direct_start,
                        bound=bound)
    rows = share_bounds(map_rows(tasks, jobs=jobs, executor=executor, progress=progress))
    settings = {"bound": bound if remnant_scale > 0 else None, "methods": list(dict.fromkeys(t["method"] for t in tasks)), "n_runs": n_runs, "seed": seed,
                "remnant_kind": remnant_kind, "remnant_scale": remnant_scale, "bicycle": bicycle,
                "duration_s": duration, "n_boot": n_boot, "model": list(model), "jobs": jobs, "n_starts": n_starts,
                "direct_start": direct_start,
                "speeds": {str(k): v["speed"] for k, v in truth.items()},
                "ci95_kinds": sorted({r["ci95_kind"] for r in rows if r["ci95_kind"]})}
    return {"runs": rows, "settings": settings, "time_s": time.perf_counter() - t0}


def protocol_study(speed, gains: dict, *, methods=None, n_runs: int = 10, seed: int = 0,
                   remnant_kind: str = "torque", remnant_scale: float = 1.0, bicycle: str = "run105",
                   duration: float = 60.0, n_boot: int = 0, jobs: int = 1, executor=None,
                   progress: bool = False, n_starts: int | None = None, direct_start: str = "two-stage",
                   bound: str | None = "exact") -> dict:
    """The study of one protocol (one speed, one rider): what ``bikeid validate`` computes.

    The gains given (non-zero) are the true rider and the structure each method identifies.

    Parameters
    ----------
    speed : float
        Forward speed (m/s), 0.5 to 12.
    gains : dict
        True gains by name (``GAIN_NAMES``); the non-zero ones are identified.
    methods : sequence of str, optional
        Default: every available method (:func:`available_methods`).
    n_runs, seed, remnant_kind, remnant_scale, bicycle, duration, n_boot, n_starts, direct_start
        See :func:`study_tasks`.
    bound : {"exact", "whittle"} or None, optional
        The Cramér–Rao bound of each run (:func:`run_bound`; default the exact finite-record
        bound, a few CPU seconds per run); None: no bound, no efficiency.
    jobs, executor, progress
        See :func:`validation_study`.

    Returns
    -------
    dict
        ``speed``, ``true_gains``, ``methods`` (method -> :func:`summarise_runs`: ``gains.<gain>``
        with ``truth``, ``mean``, ``bias_pct``, ``spread_pct``, ``rmse_pct``, ``coverage``,
        ``coverage_ci95``, ``median_halfwidth_pct``, ``crb_sd_pct``, ``efficiency``, ``n_runs``;
        ``coverage_all_gains``, ``n_failed``, ``failures``),
        ``settings``, ``runs`` (one row per run and method), ``time_s``.

    Raises
    ------
    ValueError
        Bad arguments, or gains that do not stabilise the loop at this speed.

    Examples
    --------
    >>> r = protocol_study(3.0, {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0},
    ...                    n_runs=1, remnant_scale=0.0, bicycle="benchmark", duration=20.0)  # doctest: +SKIP
    >>> abs(r["methods"]["two-stage"]["gains"]["k_phi_d"]["bias_pct"]) < 5                     # doctest: +SKIP
    True
    """
    speed = validate.real("speed", speed, 0.5, 12.0, unit="m/s")
    if not isinstance(gains, dict) or not gains:
        raise ValueError("gains must be a non-empty dict name -> value")
    model = tuple(g for g in GAIN_NAMES if float(gains.get(g, 0.0)) != 0.0)
    unknown = sorted(set(gains) - set(GAIN_NAMES))
    if unknown or not model:
        raise ValueError(f"gains must name non-zero gains of {', '.join(GAIN_NAMES)}; got {sorted(gains)}")
    methods = available_methods() if methods is None else tuple(validate.nonempty("methods", methods))
    for m in methods:
        method_kwargs(m)
    # a stable rider? (one clear error instead of n_runs failures)
    synthetic.simulate_run(speed, gains, bicycle=bicycle, remnant_scale=0.0, duration=duration)
    truth = {speed: {"speed": speed, "gains": {g: float(gains[g]) for g in model}}}
    study = validation_study(truth, methods=methods, n_runs=n_runs, seed=seed, remnant_kind=remnant_kind,
                             remnant_scale=remnant_scale, bicycle=bicycle, duration=duration, n_boot=n_boot,
                             model=model, jobs=jobs, executor=executor, progress=progress, n_starts=n_starts,
                             direct_start=direct_start, bound=bound)
    out = {m: summarise_runs([r for r in study["runs"] if r["method"] == m], model) for m in methods}
    return {"speed": speed, "true_gains": truth[speed]["gains"], "methods": out,
            "settings": study["settings"], "runs": study["runs"], "time_s": study["time_s"]}


def map_rows(tasks, *, jobs: int = 1, executor=None, progress: bool = False) -> list:
    """Run :func:`study_run` on each task through ``batch.map_tasks`` (a dead worker is a failed row).

    Parameters
    ----------
    tasks : list of dict
        :func:`study_tasks`.
    jobs : int, optional
        Worker processes when no executor is given.
    executor : concurrent.futures.Executor, optional
        Where to run.
    progress : bool, optional
        Show a progress bar.

    Returns
    -------
    list of dict

    Examples
    --------
    >>> map_rows([])
    []
    """
    def dead(i, exc):
        t = tasks[i]
        return {"speed_group": t["speed_group"], "speed": t["speed"], "seed": t["seed"], "method": t["method"],
                "true_gains": dict(t["gains"]), "status": "failed", "gains": None, "ci95": None,
                "ci95_kind": None, "error": batch.one_line(exc), "time_s": None}

    return batch.map_tasks(study_run, tasks, executor=executor, jobs=jobs, progress=progress,
                           desc="bikeid validate", unit="fit", on_error=dead)


def coverage_interval(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Clopper-Pearson interval of a coverage ``k / n``.

    Parameters
    ----------
    k : int
        Intervals containing the truth.
    n : int
        Intervals (>= 1).
    level : float, optional
        Confidence level.

    Returns
    -------
    (float, float)

    Examples
    --------
    >>> lo, hi = coverage_interval(15, 15)
    >>> round(lo, 3), hi
    (0.782, 1.0)
    """
    k = validate.integer("k", k, 0)
    n = validate.integer("n", n, 1)
    if k > n:
        raise ValueError(f"k must be <= n, got k={k}, n={n}")
    a = 1.0 - validate.real("level", level, 0.0, 1.0, lo_open=True, hi_open=True)
    lo = 0.0 if k == 0 else float(scipy.stats.beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(scipy.stats.beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


def summarise_runs(rows, gains=None) -> dict:
    """Bias, spread, RMSE and coverage per gain of a set of runs (one method, one truth).

    Parameters
    ----------
    rows : list of dict
        :func:`study_run` rows of one method and one speed.
    gains : sequence of str, optional
        Gains to summarise (default: the truth's keys of the first row).

    Returns
    -------
    dict
        ``gains``: gain -> ``truth``, ``mean``, ``bias_pct``, ``bias_se_pct`` (standard error of
        the bias; None for one run), ``spread_pct`` (None for one run), ``rmse_pct``,
        ``coverage`` (None without intervals), ``coverage_ci95`` (Clopper-Pearson),
        ``median_halfwidth_pct``, ``n_runs`` (identified runs), ``n_intervals``, ``crb_sd_pct``
        (the bound's standard deviation, % of the truth, from the mean bound variance of the
        identified runs; None without bounds), ``efficiency`` (that variance over the mean squared
        error), ``n_bound``; and ``n_runs``, ``n_failed``, ``failures`` (seed and error of each
        failed run), ``coverage_all_gains`` (every gain's intervals pooled: ``coverage``,
        ``coverage_ci95``, ``n``; the gains of one run are not independent, so the band is
        somewhat narrower than it should be), ``crb_kinds``, ``ci95_kinds``, ``median_time_s``.

    Examples
    --------
    >>> rows = [{"status": "ok", "true_gains": {"k": 1.0}, "gains": {"k": g}, "ci95": {"k": [g - .2, g + .2]},
    ...          "ci95_kind": "jacobian", "seed": i, "time_s": 1.0} for i, g in enumerate((0.9, 1.3))]
    >>> e = summarise_runs(rows)["gains"]["k"]
    >>> round(e["bias_pct"], 6), e["coverage"], e["n_runs"]
    (10.0, 0.5, 2)
    """
    rows = list(rows)
    if not rows:
        raise ValueError("no runs to summarise")
    gains = tuple(rows[0]["true_gains"]) if gains is None else tuple(gains)
    ok = [r for r in rows if r["status"] == "ok"]
    out = {}
    for g in gains:
        truth = float(rows[0]["true_gains"][g])
        scale = abs(truth)
        est = np.array([r["gains"][g] for r in ok], dtype=float)
        e = {"truth": truth, "n_runs": int(est.size), "mean": None, "bias_pct": None, "bias_se_pct": None,
             "spread_pct": None, "rmse_pct": None, "coverage": None, "coverage_ci95": None,
             "median_halfwidth_pct": None, "n_intervals": 0}
        if est.size:
            sd = float(est.std(ddof=1)) if est.size > 1 else None
            e.update(mean=float(est.mean()), bias_pct=100.0 * (float(est.mean()) - truth) / scale,
                     spread_pct=None if sd is None else 100.0 * sd / scale,
                     bias_se_pct=None if sd is None else 100.0 * sd / np.sqrt(est.size) / scale,
                     rmse_pct=100.0 * float(np.sqrt(np.mean((est - truth) ** 2))) / scale)
        iv = [r["ci95"][g] for r in ok if r.get("ci95") and g in r["ci95"]]
        iv = [(a, b) for a, b in iv if a is not None and b is not None and np.isfinite(a) and np.isfinite(b)]
        if iv:
            hits = int(sum(a <= truth <= b for a, b in iv))
            e.update(coverage=hits / len(iv), coverage_ci95=list(coverage_interval(hits, len(iv))),
                     median_halfwidth_pct=100.0 * float(np.median([(b - a) / 2 for a, b in iv])) / scale,
                     n_intervals=len(iv), n_covered=hits)
        e.update(_efficiency(ok, g, truth, est))
        out[g] = e
    k_all = sum(e.get("n_covered", 0) for e in out.values())
    n_all = sum(e["n_intervals"] for e in out.values())
    times = [r["time_s"] for r in ok if r.get("time_s") is not None]
    return {"gains": out, "n_runs": len(ok), "n_failed": len(rows) - len(ok),
            "coverage_all_gains": {"coverage": k_all / n_all if n_all else None,
                                   "coverage_ci95": list(coverage_interval(k_all, n_all)) if n_all else None,
                                   "n": n_all},
            "crb_kinds": sorted({r["crb_kind"] for r in ok if r.get("crb_sd") and r.get("crb_kind")}),
            "failures": [{"seed": r["seed"], "error": r["error"]} for r in rows if r["status"] != "ok"],
            "ci95_kinds": sorted({r["ci95_kind"] for r in ok if r.get("ci95_kind")}),
            "median_time_s": float(np.median(times)) if times else None}


def summarise(study: dict, gains=FOUR_GAINS) -> dict:
    """Per method: :func:`summarise_runs` per speed, and coverage pooled over speeds.

    Parameters
    ----------
    study : dict
        :func:`validation_study` output.
    gains : sequence of str, optional
        Gains to summarise.

    Returns
    -------
    dict
        ``methods``: method -> ``by_speed`` (speed key ``"%.1f"`` -> :func:`summarise_runs`),
        ``pooled`` (gain -> ``coverage``, ``coverage_ci95``, ``n``; and ``"all"``: every gain and
        speed pooled), ``n_runs``, ``n_failed``.

    Examples
    --------
    >>> rows = [{"speed_group": 3.2, "method": "m", "status": "ok", "true_gains": {"k": 1.0},
    ...          "gains": {"k": 1.1}, "ci95": {"k": [0.9, 1.3]}, "ci95_kind": "j", "seed": 0, "time_s": 1.0}]
    >>> summarise({"runs": rows}, gains=("k",))["methods"]["m"]["pooled"]["all"]["coverage"]
    1.0
    """
    out = {}
    methods = list(dict.fromkeys(r["method"] for r in study["runs"]))
    for m in methods:
        runs = [r for r in study["runs"] if r["method"] == m]
        speeds = sorted({r["speed_group"] for r in runs})
        by_speed = {f"{v:.1f}": summarise_runs([r for r in runs if r["speed_group"] == v], gains) for v in speeds}
        pooled = {}
        tot_k = tot_n = 0
        for g in gains:
            k = sum(s["gains"][g].get("n_covered", 0) for s in by_speed.values())
            n = sum(s["gains"][g]["n_intervals"] for s in by_speed.values())
            tot_k, tot_n = tot_k + k, tot_n + n
            pooled[g] = {"coverage": k / n if n else None, "coverage_ci95": list(coverage_interval(k, n)) if n else None,
                         "n": n}
        pooled["all"] = {"coverage": tot_k / tot_n if tot_n else None,
                         "coverage_ci95": list(coverage_interval(tot_k, tot_n)) if tot_n else None, "n": tot_n}
        out[m] = {"by_speed": by_speed, "pooled": pooled,
                  "n_runs": sum(s["n_runs"] for s in by_speed.values()),
                  "n_failed": sum(s["n_failed"] for s in by_speed.values())}
    return {"methods": out}


#: The three studies of the chapter "Which method to trust": name -> (remnant kind, scale).
STUDY_KINDS = {"torque": ("torque", 1.0), "output": ("output", 1.0), "noise-free": ("output", 0.0)}


def method_study(truth: dict, *, n_runs: int | dict = 10, jobs: int = 2, seed: int = 0, n_starts: int = 1,
                 methods=None, kinds=STUDY_KINDS, torque_model=None, bound: str | None = "whittle") -> dict:
    """Every method, both remnant kinds and noise-free runs at every speed, on one executor.

    Parameters
    ----------
    truth : dict
        :func:`truth_by_speed`.
    n_runs : int or dict, optional
        Runs per speed, method and remnant kind, or kind name -> runs (a kind not named gets
        10); one noise-free run per speed and method.
    jobs : int, optional
        Worker processes (``ident.batch.map_tasks``).
    seed : int, optional
        First seed.
    n_starts : int, optional
        Seeded starts per identification.
    methods : sequence of str, optional
        Methods (default :func:`available_methods`).
    kinds : dict, optional
        Study name -> (remnant kind, remnant scale); a scale of 0 is one noise-free run.
    torque_model : dict, optional
        :func:`bikeid_core.ident.synthetic.torque_remnant_model` (default: fitted to run 105).
    bound : {"exact", "whittle"} or None, optional
        The Cramér–Rao bound of each noisy run (:func:`run_bound`); default the Whittle
        approximation (milliseconds per run; the exact bound costs seconds).

    Returns
    -------
    dict
        ``summary`` (kind -> :func:`summarise`), ``settings``, ``time_s`` (wall), ``fit_time_s``
        and ``fit_cpu_s`` (method -> median wall and CPU time of one identification, s),
        ``cpu_s`` (CPU time of all identifications, s), ``bound_time_s`` (wall time of all bounds, s).

    Examples
    --------
    >>> g = {"k_phi_p": 1e9, "k_phi_d": 1.0, "k_delta_i": 1.0, "k_delta_d": 1.0}   # no rider balances that
    >>> s = method_study({3.0: {"speed": 3.0, "gains": g}}, jobs=1, methods=("two-stage",),
    ...                  kinds={"noise-free": ("output", 0.0)})
    >>> s["summary"]["noise-free"]["methods"]["two-stage"]["n_failed"], s["settings"]["n_fits"]
    (1, 1)
    """
    t0 = time.perf_counter()
    methods = available_methods() if methods is None else tuple(validate.nonempty("methods", methods))
    per_kind = {k: 1 if scale == 0 else (n_runs.get(k, 10) if isinstance(n_runs, dict) else n_runs)
                for k, (_, scale) in kinds.items()}
    tasks, label = [], []
    for kind, (rk, scale) in kinds.items():
        t = study_tasks(truth, methods=methods, n_runs=per_kind[kind], seed=seed,
                        remnant_kind=rk, remnant_scale=scale, n_starts=n_starts, torque_model=torque_model,
                        bound=bound)
        tasks += t
        label += [kind] * len(t)
    rows = map_rows(tasks, jobs=jobs)
    summary = {kind: summarise({"runs": share_bounds([r for r, k in zip(rows, label) if k == kind])})
               for kind in kinds}

    def median(key, m):
        x = [r[key] for r in rows if r["method"] == m and r.get(key) is not None]
        return float(np.median(x)) if x else None

    return {"summary": summary, "time_s": time.perf_counter() - t0,
            "fit_time_s": {m: median("time_s", m) for m in methods},
            "fit_cpu_s": {m: median("cpu_s", m) for m in methods},
            "cpu_s": float(sum(r["cpu_s"] for r in rows if r.get("cpu_s") is not None)),
            "bound_time_s": float(sum(r["crb_time_s"] for r in rows if r.get("crb_time_s") is not None)),
            "settings": {"bound": bound, "n_runs": n_runs, "n_runs_by_kind": per_kind, "n_noise_free": 1, "jobs": jobs, "seed": seed, "n_starts": n_starts,
                         "methods": list(methods), "kinds": {k: {"remnant_kind": a, "remnant_scale": b}
                                                             for k, (a, b) in kinds.items()},
                         "n_fits": len(tasks), "model": list(FOUR_GAINS),
                         "truth": {str(k): v for k, v in truth.items()}}}


def window_cause(truth: dict, seeds=(0,)) -> dict:
    """The FIR window's share of the true impulse response and the bias it causes, per speed.

    Parameters
    ----------
    truth : dict
        :func:`truth_by_speed` (or a study's ``settings["truth"]``, keyed by the speed as text).
    seeds : sequence of int, optional
        Seeds of the random starts of :func:`window_fit`.

    Returns
    -------
    dict
        Speed key ``"%.1f"`` -> ``energy`` (:func:`window_energy`) and ``fit`` (:func:`window_fit`).

    Examples
    --------
    >>> g = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}
    >>> c = window_cause({3.0: {"speed": 3.0, "gains": g}})  # doctest: +SKIP
    >>> list(c), sorted(c["3.0"])                            # doctest: +SKIP
    (['3.0'], ['energy', 'fit'])
    """
    return {f"{float(k):.1f}": {"energy": window_energy(v["speed"], v["gains"]),
                                "fit": window_fit(v["speed"], v["gains"], seeds=tuple(seeds))}
            for k, v in sorted(truth.items(), key=lambda kv: float(kv[0]))}


def remnant_check(run, torque_model=None, seed: int = 0, duration: float = 120.0, band=(0.2, 4.0)) -> dict:
    """A run's angle remnant beside that of a torque-remnant synthetic run of the run's loop.

    The synthetic run has the reference rider of the torque model
    (:func:`bikeid_core.ident.synthetic.torque_remnant_model`: the four gains fitted to the run) at
    the run's speed; both remnants are the FIR remnants (eq 4-37) of the pipeline's
    pre-processing and FIR stage.

    Parameters
    ----------
    run : bikeid_core.data.Run
        The measured run (run 105).
    torque_model : dict, optional
        :func:`bikeid_core.ident.synthetic.torque_remnant_model` of ``run`` (fitted here if not given).
    seed : int, optional
        Seed of the synthetic run.
    duration : float, optional
        Its length (s).
    band : (float, float), optional
        Band (Hz) of the reported ratios.

    Returns
    -------
    dict
        ``f`` (Hz), ``psd_105`` and ``psd_sim`` ((n_f, 2), rad^2/Hz), ``coherence_105`` and
        ``coherence_sim`` (squared roll-steer coherence, (n_f,)), ``ratio`` (roll, steer: ratio
        of the remnant variances in ``band``, simulated / measured), ``band``.

    Examples
    --------
    >>> from bikeid_core.data.loader import load_run
    >>> c = remnant_check(load_run(105))          # doctest: +SKIP
    >>> 0.5 < c["ratio"][1] < 2.0                  # doctest: +SKIP
    True
    """
    tm = synthetic.torque_remnant_model(run) if torque_model is None else torque_model
    gains = {g: v for g, v in tm["gains"].items() if v != 0.0}
    sim = synthetic.simulate_run(tm["speed"], gains, remnant_kind="torque", torque_model=tm, seed=seed,
                                 duration=duration)
    out = {}
    for key, r in (("105", run), ("sim", sim)):
        res = fir.identify_run(preprocess(r))
        f, S = synthetic.cross_spectrum(np.column_stack([res.remnant_roll, res.remnant_steer]), res.fs)
        out[f"psd_{key}"] = np.real(np.stack([S[:, 0, 0], S[:, 1, 1]], axis=1))
        out[f"coherence_{key}"] = np.abs(S[:, 0, 1]) ** 2 / (out[f"psd_{key}"][:, 0] * out[f"psd_{key}"][:, 1])
    inside = (f >= band[0]) & (f <= band[1])
    out.update(f=f, band=list(band), ratio=[float(out["psd_sim"][inside, i].sum() / out["psd_105"][inside, i].sum())
                                            for i in range(2)])
    return out


def study_verdict(study: dict, cause: dict) -> dict:
    """The numbers of the method study's conclusion and the verdict on its targets.

    Targets: the direct method's noise-free bias below 0.5 % at every speed; its pooled 95 %
    coverage between 90 and 98 % with the torque remnant; its spread no worse than the two-stage
    method's at any speed (every gain, torque remnant).

    Parameters
    ----------
    study : dict
        :func:`method_study` (the direct and two-stage methods at least, the kinds of :data:`STUDY_KINDS`).
    cause : dict
        :func:`window_cause` (its 2.2 m/s entry is reported).

    Returns
    -------
    dict
        ``noise_free_max_bias_pct`` (method -> %), ``pooled_coverage_torque`` (method ->
        [coverage, Clopper-Pearson interval, n]), ``pooled_coverage_output_direct``,
        ``spread_ratio_direct_over_two_stage`` (speed -> gain -> ratio), ``worst_spread_ratio``
        ([speed, gain, ratio]), ``max_rmse_pct_torque``, ``targets_met``, ``n_failed``
        (kind -> method -> count), ``ci95_kinds`` and ``outside_window_2_2`` (roll, steer).

    Examples
    --------
    >>> def m(b):
    ...     g = {"bias_pct": b, "spread_pct": 1.0, "rmse_pct": 1.0}
    ...     return {"by_speed": {"2.2": {"gains": {"k": g}, "ci95_kinds": ["j"]}}, "n_failed": 0,
    ...             "pooled": {"all": {"coverage": 0.95, "coverage_ci95": [0.9, 0.98], "n": 40}}}
    >>> S = {k: {"methods": {"direct": m(0.1), "two-stage": m(5.0)}} for k in STUDY_KINDS}
    >>> v = study_verdict({"summary": S}, {"2.2": {"energy": {"outside_roll": 0.2, "outside_steer": 0.1}}})
    >>> v["targets_met"], v["noise_free_max_bias_pct"]
    ({'noise_free_bias': True, 'coverage': True, 'spread': True}, {'direct': 0.1, 'two-stage': 5.0})
    """
    S = study["summary"]

    def max_abs_bias(kind, m):
        return max(abs(e["bias_pct"]) for s in S[kind]["methods"][m]["by_speed"].values()
                   for e in s["gains"].values() if e["bias_pct"] is not None)

    def pooled(kind, m):
        p = S[kind]["methods"][m]["pooled"]["all"]
        return [p["coverage"], p["coverage_ci95"], p["n"]]

    ratio = {}
    for v, s in S["torque"]["methods"]["direct"]["by_speed"].items():
        t = S["torque"]["methods"]["two-stage"]["by_speed"][v]["gains"]
        ratio[v] = {g: s["gains"][g]["spread_pct"] / t[g]["spread_pct"] for g in s["gains"]
                    if s["gains"][g]["spread_pct"] is not None and t[g]["spread_pct"]}
    worst = max(((v, g, r) for v, d in ratio.items() for g, r in d.items()), key=lambda x: x[2])
    rmse = {m: max(e["rmse_pct"] for s in S["torque"]["methods"][m]["by_speed"].values()
                   for e in s["gains"].values() if e["rmse_pct"] is not None) for m in S["torque"]["methods"]}
    cov_d = pooled("torque", "direct")
    nf_d = max_abs_bias("noise-free", "direct")
    out22 = cause["2.2"]["energy"]
    return {"noise_free_max_bias_pct": {"direct": nf_d, "two-stage": max_abs_bias("noise-free", "two-stage")},
            "pooled_coverage_torque": {"direct": cov_d, "two-stage": pooled("torque", "two-stage")},
            "pooled_coverage_output_direct": pooled("output", "direct")[:2],
            "spread_ratio_direct_over_two_stage": ratio, "worst_spread_ratio": list(worst),
            "max_rmse_pct_torque": rmse,
            "targets_met": {"noise_free_bias": nf_d < 0.5, "coverage": 0.90 <= cov_d[0] <= 0.98,
                            "spread": worst[2] <= 1.0},
            "n_failed": {kind: {m: S[kind]["methods"][m]["n_failed"] for m in S[kind]["methods"]} for kind in S},
            "ci95_kinds": {m: sorted({k for s in S["torque"]["methods"][m]["by_speed"].values()
                                      for k in s["ci95_kinds"]}) for m in S["torque"]["methods"]},
            "outside_window_2_2": [out22["outside_roll"], out22["outside_steer"]]}


def _stand_in_problem(speed: float, gains: dict, bicycle: str, duration: float, seed: int):
    """A noise-free synthetic run's pre-processed force and the fit problem on its bicycle."""
    run = synthetic.simulate_run(speed, gains, bicycle=bicycle, remnant_scale=0.0, seed=seed, duration=duration)
    pre = preprocess(run)
    bike = whipple.WhippleModel.from_parameters(run.parameters)
    return FitProblem(bike=bike, v=float(speed), H_fw=printed.H_FW_EQ_3_1, w=pre.w, target=np.zeros(pre.w.size),
                      fs=pre.fs), pre


def window_energy(speed, gains, *, bicycle: str = "run105", seconds: float = 60.0) -> dict:
    """How much of the true closed-loop impulse response the FIR window keeps.

    The FIR stage keeps the causal lags with the half-cosine taper ``fir.TAPER``
    (``fir.fir_window``; nothing beyond the taper's end). For the true loop's impulse response ``h`` (roll and steer,
    ``output_error.impulse_response`` over ``seconds``), the energy outside is
    ``1 - sum (W h)^2 / sum h^2``.

    Parameters
    ----------
    speed : float
        Forward speed (m/s).
    gains : dict
        Rider gains by name.
    bicycle : {"run105", "benchmark"}, optional
        Bicycle parameters.
    seconds : float, optional
        Length of the true impulse response (s); long enough for it to decay.

    Returns
    -------
    dict
        ``outside_roll``, ``outside_steer`` (fractions), ``window_s`` (last lag the FIR
        estimates, s), ``taper_s`` (taper start, end, s), ``slowest_pole`` ([re, im], 1/s),
        ``decay_1pct_s`` (time for the slowest mode to decay to 1 %, s).

    Examples
    --------
    >>> g = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}
    >>> e = window_energy(3.0, g, bicycle="benchmark", seconds=20.0)
    >>> 0.0 <= e["outside_steer"] <= 1.0
    True
    """
    theta = np.array([float(gains.get(n, 0.0)) for n in GAIN_NAMES])
    par = synthetic.bicycle_parameters(bicycle)
    bike = whipple.WhippleModel.from_parameters(par)
    fs = 200.0
    n = int(round(validate.positive("seconds", seconds, unit="s") * fs))
    problem = FitProblem(bike=bike, v=float(speed), H_fw=printed.H_FW_EQ_3_1, w=np.zeros(n), target=np.zeros(n), fs=fs)
    h = output_error.impulse_response(problem, theta, n)[:, :2]
    win = fir.fir_window(np.arange(n), fir.TAPER)
    kept = np.sum((win[:, None] * h) ** 2, axis=0) / np.sum(h ** 2, axis=0)
    poles = output_error.loop_poles(problem, theta)
    slow = poles[np.argmax(poles.real)]
    return {"outside_roll": float(1 - kept[0]), "outside_steer": float(1 - kept[1]),
            "window_s": fir.LAGS[1] / fs, "taper_s": [fir.TAPER[0] / fs, fir.TAPER[1] / fs],
            "slowest_pole": [float(slow.real), float(abs(slow.imag))],
            "decay_1pct_s": float(np.log(100.0) / -slow.real) if slow.real < 0 else None}


def window_fit(speed, gains, *, bicycle: str = "run105", duration: float = 60.0, seed: int = 0,
               free=FOUR_GAINS, seeds=(0, 1, 2)) -> dict:
    """The parametric stage fitted to the true steer response and to the window-cut one.

    A noise-free synthetic run (seed ``seed``) is pre-processed as the pipeline does; the
    parametric stage's criterion (eq 4-40) is then fitted (best of seeded starts,
    ``ident.chain.best_of_starts``) to two targets: the steer response of the *true* closed-loop
    impulse response to the pre-processed force (all lags) and that of the true response
    multiplied by the FIR window (``fir.fir_window``: the taper ``fir.TAPER``, nothing beyond):
    what a perfect, noise-free FIR estimate would hand to the parametric stage.

    Parameters
    ----------
    speed : float
        Forward speed (m/s).
    gains : dict
        True rider gains by name.
    bicycle : {"run105", "benchmark"}, optional
        Bicycle parameters.
    duration : float, optional
        Record length (s).
    seed : int, optional
        Seed of the synthetic run's pulses.
    free : sequence of str, optional
        Gains fitted.
    seeds : sequence of int, optional
        Seeds of the random starts.

    Returns
    -------
    dict
        ``true`` and ``cut``: gain -> bias (percent of the truth) of the fit to that target.

    Examples
    --------
    >>> g = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}
    >>> r = window_fit(3.0, g, bicycle="benchmark", duration=20.0, seeds=(0,))  # doctest: +SKIP
    >>> abs(r["true"]["k_phi_p"]) < 0.1                                          # doctest: +SKIP
    True
    """
    theta = np.array([float(gains.get(n, 0.0)) for n in GAIN_NAMES])
    problem, pre = _stand_in_problem(speed, gains, bicycle, duration, seed)
    n = pre.w.size
    h = output_error.impulse_response(problem, theta, n)[:, 1]
    win = fir.fir_window(np.arange(n), fir.TAPER)
    y_true = output_error.simulate_steer(problem.with_(target=np.zeros(n)), theta)
    out = {}
    # the cut target: the true response minus the part of it the window drops
    for name, target in (("true", y_true), ("cut", y_true - np.convolve(pre.w, h * (1.0 - win))[:n] / pre.fs)):
        best, _ = chain.best_of_starts(problem.with_(target=target, measured=target), tuple(seeds), tuple(free))
        out[name] = {f: 100.0 * (float(best.gains[GAIN_NAMES.index(f)]) - float(gains[f])) / abs(float(gains[f]))
                     for f in free}
    return out
