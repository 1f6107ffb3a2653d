"""How often the adequacy checks cry wolf, and how often they catch a wrong model.

The thresholds of :mod:`bikeid_core.ident.adequacy` are calibrated on *matched* synthetic runs:
the direct four-gain model identified on run 105 (its gains, its mean speed, its length)
simulated with run 105's torque remnant (``ident.synthetic.simulate_run(...,
remnant_kind="torque")``, remnant scale 1) and identified by the chain
(``ident.pipeline.identify``, direct method, four gains). Under that truth every failed check
is a false alarm; :func:`check_study` counts them. With a *mismatched* truth -- a rider whose
neuromuscular frequency (``truth_f_c``, Hz) or delay (``truth_tau_d``, s, Pade order 4) is not
the fitted model's -- a failed check is a detection: the study's power.

:func:`check_study` returns, per check, the statistics of every run, the fraction that failed
(``rate``), and the fraction of runs with at least one adequacy flag (``verdict_rate``).

Measured (``scripts/adequacy_study.py --matched 40 --mismatched 20 --seed 1000``, seeds other than
the calibration's, direct method, four gains, one seeded start beside the two-stage one):

=====================  ======  ========  ========  ========  ==========  ==========  =======
truth                  runs    halves    rider     contrast  roll resid  steer res.  verdict
=====================  ======  ========  ========  ========  ==========  ==========  =======
matched (false alarm)  40      1         1         0         0           0           2 (5 %)
f_c 1.7 Hz             20      0         17        20        5           9           20
f_c 2.8 Hz             20      2         18        20        1           6           20
delay 30 ms            20      0         17        6         5           10          17
delay 45 ms            20      2         14        5         7           8           17
=====================  ======  ========  ========  ========  ==========  ==========  =======

(runs flagged by each check; every check's false-alarm rate is at most 2.5 %, the verdict flags
85-100 % of the mismatched runs.)

References
----------
Ljung (1999), System Identification, section 16.6 (model validation).

Examples
--------
>>> s = check_study(0, seed=0)             # doctest: +SKIP
"""
from __future__ import annotations

import time

import numpy as np

from bikeid_core import validate
from bikeid_core.data.loader import load_run
from bikeid_core.data.preprocess import preprocess
from bikeid_core.ident import adequacy, direct, pipeline, rider_parameters, synthetic
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES

__all__ = ["ADEQUACY_FLAGS", "TRUTH_PADE_ORDER", "CONTINUATION_STEPS", "matched_truth", "check_study",
           "validation_record"]

#: The quality flags the adequacy checks raise (``ident.quality.CHECK_FLAGS``' values).
ADEQUACY_FLAGS = ("not_stationary", "input_residual_correlation", "model_inadequate")
#: Pade order of a delayed synthetic truth (close to the exact delay at the loop's bandwidth).
TRUTH_PADE_ORDER = 4
#: Steps of the continuation from eq 2-17's rider to a mismatched truth's (:func:`matched_truth`).
CONTINUATION_STEPS = 8


def matched_truth(run=105, *, f_c: float | None = None, tau_d: float | None = None, free=FOUR_GAINS) -> dict:
    """A truth like run 105: its direct four-gain fit, mean speed and length.

    With ``f_c`` and/or ``tau_d`` given, the gains are those that fit the run with that rider
    (neuromuscular frequency ``f_c`` Hz, Pade delay ``tau_d`` s of order
    :data:`TRUTH_PADE_ORDER`, held fixed), found by continuation from the four-gain fit (the
    rider parameters moved in :data:`CONTINUATION_STEPS` steps, each fit started from the
    previous one): a mismatched truth as close to run 105 as its structure allows (run 105's own
    gains do not stabilise a rider with f_c = 1.7 Hz or a delay of 30 ms).

    Parameters
    ----------
    run : int or Run or path, optional
        The measured run (default run 105; needs the file).
    f_c : float, optional
        Neuromuscular frequency (Hz) of the truth; None: eq 2-17's.
    tau_d : float, optional
        Delay (s) of the truth; None: none.
    free : sequence of str, optional
        The gains of the structure (default the four gains).

    Returns
    -------
    dict
        ``gains`` (name -> value), ``speed`` (m/s), ``duration`` (s, the kept record), ``f_c``,
        ``tau_d``.
    """
    if isinstance(run, int):
        run = load_run(run)
    free = tuple(free)
    res = pipeline.identify(run, model=free, n_boot=0, keep_traces=False, adequacy_checks=False)
    i0, i1 = res.metadata["kept_samples"]
    gains = dict(res.gains)
    if f_c is not None or tau_d is not None:
        pre = preprocess(run)
        p = direct.problem_from_preprocessed(pre, run.parameters, speed=pre.mean_speed)
        g = np.array([gains.get(n, 0.0) for n in GAIN_NAMES])
        f0 = p.omega_c / (2.0 * np.pi)
        # continuation from eq 2-17's rider: the rider parameters move in CONTINUATION_STEPS steps,
        # each refit from the previous optimum, so the truth stays on the branch of run 105's rider
        for a in np.linspace(0.0, 1.0, CONTINUATION_STEPS + 1)[1:]:
            values = {}
            if f_c is not None:
                values["f_c"] = f0 + a * (f_c - f0)
            if tau_d is not None:
                values["tau_d"] = a * tau_d
            pa = rider_parameters.problem_with(p, values)
            if tau_d is not None:
                pa = pa.with_(pade_order=TRUTH_PADE_ORDER)
            fit = direct.fit_gains(pa, g, free)
            if not fit.stable:
                raise ValueError(f"no stable four-gain rider fits the run with f_c={f_c}, tau_d={tau_d}")
            g = fit.gains
        gains = {n: float(g[GAIN_NAMES.index(n)]) for n in free}
    return {"gains": gains, "speed": float(res.speed), "duration": float((i1 - i0) / res.metadata["fs"]),
            "f_c": f_c, "tau_d": tau_d}


def check_study(n_runs: int, *, seed: int = 0, truth: dict | None = None, truth_f_c: float | None = None,
                truth_tau_d: float | None = None, torque_model: dict | None = None, n_starts: int = 1) -> dict:
    """The adequacy checks on ``n_runs`` synthetic runs of one truth (seeds ``seed, seed + 1, ...``).

    Parameters
    ----------
    n_runs : int
        Number of runs (0: nothing simulated).
    seed : int, optional
        First seed.
    truth : dict, optional
        :func:`matched_truth` (computed when None, with ``truth_f_c`` and ``truth_tau_d``).
    truth_f_c : float, optional
        The synthetic rider's neuromuscular frequency (Hz); None: eq 2-17's (matched).
    truth_tau_d : float, optional
        The synthetic rider's delay (s, Pade); None: no delay (matched).
    torque_model : dict, optional
        ``synthetic.torque_remnant_model()`` (computed when None).
    n_starts : int, optional
        Seeded starts of each identification (beside the two-stage start).

    Returns
    -------
    dict
        ``n_runs``, ``seeds``, ``truth`` (gains, speed, duration, f_c, tau_d), ``checks`` (name ->
        ``{"threshold", "statistics", "n_failed", "rate"}``), ``n_flagged`` and ``verdict_rate``
        (runs with at least one adequacy flag), ``gains`` (list per run), ``time_s``.
    """
    n_runs = validate.integer("n_runs", n_runs, lo=0)
    seed = validate.integer("seed", seed, lo=0)
    t0 = time.perf_counter()
    truth = matched_truth(f_c=truth_f_c, tau_d=truth_tau_d) if truth is None else truth
    if n_runs and torque_model is None:
        torque_model = synthetic.torque_remnant_model()
    delay = "none" if truth_tau_d is None else "pade"
    stats = {n: [] for n in adequacy.CHECKS}
    thresholds = {}
    flagged, gains = 0, []
    for i in range(n_runs):
        run = synthetic.simulate_run(truth["speed"], truth["gains"], remnant_scale=1.0, seed=seed + i,
                                     duration=truth["duration"], remnant_kind="torque", torque_model=torque_model,
                                     f_c=truth_f_c, delay=delay, tau_d=truth_tau_d, pade_order=TRUTH_PADE_ORDER)
        res = pipeline.identify(run, model=tuple(truth["gains"]), n_boot=0, keep_traces=False, n_starts=n_starts,
                                seed=seed + i)
        for n, c in res.quality["checks"].items():
            stats.setdefault(n, []).append(c["statistic"])
            thresholds[n] = c["threshold"]
        flagged += any(f["code"] in ADEQUACY_FLAGS for f in res.quality["flags"])
        gains.append(dict(res.gains))
    checks = {}
    for n, v in stats.items():
        x = np.array([np.inf if s is None else s for s in v], dtype=float)
        failed = int(np.sum(x > thresholds.get(n, np.inf)))
        checks[n] = {"threshold": thresholds.get(n), "statistics": [float(s) for s in x], "n_failed": failed,
                     "rate": failed / n_runs if n_runs else None,
                     "quantile95": float(np.quantile(x, 0.95)) if n_runs else None}
    return {"n_runs": n_runs, "seeds": [seed, seed + n_runs - 1] if n_runs else [],
            "truth": {**truth, "f_c": truth_f_c, "tau_d": truth_tau_d},
            "checks": checks, "n_flagged": int(flagged), "verdict_rate": flagged / n_runs if n_runs else None,
            "gains": gains, "time_s": time.perf_counter() - t0}


def validation_record(speed: float, gains: dict, *, n_runs: int, seed: int = 0, duration: float = 60.0,
                      truth_f_c: float | None = None, truth_tau_d: float | None = None) -> dict:
    """What ``bikeid validate`` records of the adequacy checks: false alarms and power.

    The false-alarm rates are measured on ``n_runs`` runs of the given truth (torque remnant at
    run 105's level, run 105's bicycle); with ``truth_f_c`` and/or ``truth_tau_d`` the power on
    ``n_runs`` runs of a mismatched truth: the rider of that structure closest to the given one
    (:func:`matched_truth` on a noise-free synthetic run of the given truth, same seeds).

    Parameters
    ----------
    speed : float
        Forward speed (m/s).
    gains : dict
        The true gains (their names are the identified structure).
    n_runs : int
        Runs per truth (>= 1).
    seed : int, optional
        Run i has seed ``seed + i``.
    duration : float, optional
        Record length (s).
    truth_f_c, truth_tau_d : float, optional
        The mismatched truth's neuromuscular frequency (Hz) and delay (s, Pade).

    Returns
    -------
    dict
        ``false_alarm`` (:func:`check_study` of the given truth) and, with a mismatched truth,
        ``power``; each with per check ``threshold``, ``rate``, ``n_failed``, ``statistics``,
        and the ``verdict_rate``; ``target`` (0.05 false alarms per check, 0.8 of the mismatched
        runs flagged).
    """
    n_runs = validate.integer("n_runs", n_runs, lo=1)
    gains = {n: float(v) for n, v in gains.items() if v != 0.0}
    truth = {"gains": gains, "speed": float(speed), "duration": float(duration)}
    tm = synthetic.torque_remnant_model()
    out = {"target": {"false_alarm_per_check": 0.05, "power_verdict": 0.8},
           "false_alarm": _summary(check_study(n_runs, seed=seed, truth=truth, torque_model=tm))}
    if truth_f_c is not None or truth_tau_d is not None:
        base = synthetic.simulate_run(speed, gains, remnant_scale=0.0, seed=seed, duration=duration)
        wrong = matched_truth(base, f_c=truth_f_c, tau_d=truth_tau_d, free=tuple(gains))
        wrong["duration"] = float(duration)
        out["power"] = _summary(check_study(n_runs, seed=seed, truth=wrong, torque_model=tm, truth_f_c=truth_f_c,
                                            truth_tau_d=truth_tau_d))
    return out


def _summary(study: dict) -> dict:
    keep = ("n_runs", "seeds", "truth", "checks", "n_flagged", "verdict_rate", "time_s")
    return {k: study[k] for k in keep}
