"""Validation of the identification pipeline across speeds with synthetic runs of known gains.

For each speed group of Schwab et al. (2013) the truth is the group's mean published gains
(:func:`truth_by_speed`). :func:`validation_study` simulates ``n_seeds`` synthetic runs per
speed (the stand-in bicycle of run 105, run 105's pull-force protocol, a remnant scaled to
run 105's), identifies each with the same pipeline and the fixed four-gain structure of the
paper, and :func:`summarise` reports per speed and gain the bias and spread of the recovered
gains (percent of the truth) and how often the pipeline's 95 % intervals (Jacobian and
bootstrap) contain the truth, with the Clopper-Pearson interval of that coverage.

The simulation and identification functions are the package's one pipeline,
``bikeid_core.ident.synthetic.simulate_run`` and ``bikeid_core.ident.pipeline.identify``; the
study can be given other functions with the same signatures (e.g. for a test).

References
----------
Schwab, de Lange, Happee & Moore (2013); thesis chapter 4-2-2 and appendix D (uncertainty).
Clopper & Pearson (1934), Biometrika 26:404-413 (binomial interval).
"""
from __future__ import annotations

import time

import numpy as np
import scipy.stats

from bikeid_core import validate
from bikeid_core.ident import synthetic
from bikeid_core.ident import pipeline

__all__ = [
    "STUDY_GAINS",
    "truth_by_speed",
    "pipeline_functions",
    "validation_study",
    "summarise",
    "coverage_interval",
]

#: The fixed structure identified in the study (the paper's four gains).
STUDY_GAINS = ("k_phi_p", "k_phi_d", "k_delta_i", "k_delta_d")


def truth_by_speed(table, gains=STUDY_GAINS) -> dict:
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


def pipeline_functions() -> dict:
    """The simulate / identify pair the study uses by default.

    Returns
    -------
    dict
        ``simulate`` (``ident.synthetic.simulate_run``), ``identify``
        (``ident.pipeline.identify``) and ``source`` (``"package"``).

    Examples
    --------
    >>> pipeline_functions()["source"]
    'package'
    """
    return {"simulate": synthetic.simulate_run, "identify": pipeline.identify, "source": "package"}


def validation_study(truth: dict, *, n_seeds: int = 3, n_boot: int = 10, remnant_scale: float = 1.0,
                     duration: float = 60.0, simulate=None, identify=None, progress=None) -> dict:
    """Simulate and identify ``n_seeds`` synthetic runs per speed.

    Parameters
    ----------
    truth : dict
        :func:`truth_by_speed` output (nominal speed -> speed and gains).
    n_seeds : int, optional
        Synthetic runs per speed (seeds ``0 .. n_seeds - 1``); the study's size.
    n_boot : int, optional
        Bootstrap replicates per identification (>= 2 for bootstrap intervals).
    remnant_scale : float, optional
        Remnant relative to run 105's.
    duration : float, optional
        Record length (s).
    simulate, identify : callable, optional
        Default :func:`pipeline_functions`.
    progress : callable, optional
        Called with a short string after each run.

    Returns
    -------
    dict
        ``runs``: list of dict per synthetic run (``speed_group``, ``seed``, ``status``,
        ``gains``, ``ci95_jacobian``, ``ci95_bootstrap``, ``error``); ``settings``;
        ``time_s``.
    """
    n_seeds = validate.integer("n_seeds", n_seeds, 1)
    n_boot = validate.integer("n_boot", n_boot, 0)
    remnant_scale = validate.real("remnant_scale", remnant_scale, 0.0, 10.0)
    duration = validate.positive("duration", duration, unit="s")
    fns = pipeline_functions()
    simulate = simulate or fns["simulate"]
    identify = identify or fns["identify"]
    source = fns["source"] if (simulate is fns["simulate"] and identify is fns["identify"]) else "given"
    t0 = time.perf_counter()
    rows = []
    for vg, spec in sorted(truth.items()):
        for seed in range(n_seeds):
            row = {"speed_group": float(vg), "speed": spec["speed"], "seed": seed, "true_gains": spec["gains"]}
            try:
                run = simulate(spec["speed"], spec["gains"], remnant_scale=remnant_scale, seed=seed,
                               duration=duration)
                res = identify(run, model=STUDY_GAINS, seed=seed, n_boot=n_boot)
                row.update(status="ok", gains=dict(res.gains), ci95_jacobian=dict(res.ci95_jacobian),
                           ci95_bootstrap=dict(res.ci95_bootstrap or {}), error=None)
            except (ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
                row.update(status="failed", gains=None, ci95_jacobian=None, ci95_bootstrap=None,
                           error=f"{type(exc).__name__}: {exc}")
            rows.append(row)
            if progress is not None:
                progress(f"v = {vg} m/s, seed {seed}: {row['status']}")
    return {"runs": rows, "time_s": time.perf_counter() - t0,
            "settings": {"n_seeds": n_seeds, "n_boot": n_boot, "remnant_scale": remnant_scale,
                         "duration_s": duration, "model": list(STUDY_GAINS), "functions": source}}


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


def summarise(study: dict, gains=STUDY_GAINS) -> dict:
    """Bias, spread and coverage per speed and gain, and pooled over speeds.

    Parameters
    ----------
    study : dict
        :func:`validation_study` output.
    gains : sequence of str, optional
        Gains to summarise.

    Returns
    -------
    dict
        ``by_speed``: nominal speed (str) -> gain -> ``truth``, ``mean``, ``bias_pct``
        (``100 (mean - truth) / abs(truth)``), ``spread_pct`` (``100 std / abs(truth)``, ddof 1; None
        for one run), ``bias_within_se`` (``abs(bias)`` <= 2 standard errors of the mean),
        ``coverage_jacobian``, ``coverage_bootstrap`` (fractions; None without intervals),
        ``n_runs``, ``n_failed``; ``pooled``: gain -> ``coverage_jacobian``,
        ``coverage_bootstrap`` with ``n`` and Clopper-Pearson 95 % intervals;
        ``n_runs``, ``n_failed``, ``failures`` (speed, seed, error of each failed run).

    Examples
    --------
    >>> s = {"runs": [{"speed_group": 3.2, "status": "ok", "true_gains": {"k": 1.0}, "gains": {"k": 1.1},
    ...                "ci95_jacobian": {"k": (0.9, 1.3)}, "ci95_bootstrap": {}}]}
    >>> summarise(s, gains=("k",))["by_speed"]["3.2"]["k"]["coverage_jacobian"]
    1.0
    """
    by_speed, pooled_hits = {}, {g: {"jacobian": [], "bootstrap": []} for g in gains}
    speeds = sorted({r["speed_group"] for r in study["runs"]})
    for vg in speeds:
        runs = [r for r in study["runs"] if r["speed_group"] == vg]
        ok = [r for r in runs if r["status"] == "ok"]
        out = {}
        for g in gains:
            truth = runs[0]["true_gains"][g]
            est = np.array([r["gains"][g] for r in ok], dtype=float)
            entry = {"truth": truth, "n_runs": len(ok), "n_failed": len(runs) - len(ok)}
            if est.size:
                mean = float(est.mean())
                sd = float(est.std(ddof=1)) if est.size > 1 else None
                entry.update(mean=mean, bias_pct=100.0 * (mean - truth) / abs(truth),
                             spread_pct=None if sd is None else 100.0 * sd / abs(truth),
                             bias_within_se=None if sd is None else bool(abs(mean - truth) <= 2.0 * sd / np.sqrt(est.size)))
            for kind in ("jacobian", "bootstrap"):
                intervals = [r[f"ci95_{kind}"].get(g) for r in ok if r[f"ci95_{kind}"]]
                hits = [iv[0] <= truth <= iv[1] for iv in intervals
                        if iv is not None and iv[0] is not None and iv[1] is not None]
                entry[f"coverage_{kind}"] = float(np.mean(hits)) if hits else None
                pooled_hits[g][kind] += hits
            out[g] = entry
        by_speed[f"{vg:.1f}"] = out
    pooled = {}
    for g in gains:
        pooled[g] = {}
        for kind, hits in pooled_hits[g].items():
            n = len(hits)
            pooled[g][f"coverage_{kind}"] = float(np.mean(hits)) if n else None
            pooled[g][f"coverage_{kind}_ci95"] = coverage_interval(int(sum(hits)), n) if n else None
            pooled[g][f"n_{kind}"] = n
    failures = [{"speed_group": r["speed_group"], "seed": r["seed"], "error": r["error"]}
                for r in study["runs"] if r["status"] != "ok"]
    return {"by_speed": by_speed, "pooled": pooled, "n_runs": len(study["runs"]) - len(failures),
            "n_failed": len(failures), "failures": failures}
