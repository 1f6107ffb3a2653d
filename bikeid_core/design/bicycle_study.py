"""What the bicycle's uncertainty does to a protocol: synthetic runs whose bicycle is drawn from the
parameters' uncertainty, identified with the nominal bicycle.

Each run ``i`` of :func:`bicycle_study`: a bicycle drawn from independent normal errors of the
given standard uncertainties around the nominal parameters
(``ident.bicycle_uncertainty.draw_parameters``, seed ``seed + i``), a synthetic run simulated with
it (``ident.synthetic.simulate_run(parameters=...)``, seed ``seed + i``), and the run identified
with the *nominal* parameters, as a user who knows only those would, with the uncertainties
carried into ``ci95_total`` (``ident.pipeline.identify(bicycle_uncertainty=sigma)``). The summary
per gain: the bias of the estimates (%, with its standard error), their spread, and the coverage
of ``ci95`` (the remnant only) and of ``ci95_total`` with Clopper-Pearson intervals
(``design.validation.coverage_interval``).

References
----------
Clopper & Pearson (1934), Biometrika 26:404-413.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np

from bikeid_core import validate
from bikeid_core.design.validation import coverage_interval
from bikeid_core.ident import bicycle_uncertainty as bu
from bikeid_core.ident import pipeline, synthetic

__all__ = ["bicycle_study", "summarise"]


def bicycle_study(speed, gains: dict, sigma: dict, *, n_runs: int = 40, seed: int = 0, bicycle: str = "run105",
                  duration: float = 60.0, remnant_scale: float = 1.0, remnant_kind: str = "output",
                  identify_kw: dict | None = None, progress=None) -> dict:
    """Synthetic runs with drawn bicycles, identified with the nominal one (see the module docstring).

    Parameters
    ----------
    speed : float
        Forward speed (m/s).
    gains : dict
        True rider gains by name (the structure fitted, ``model=tuple(gains)``).
    sigma : dict
        Standard uncertainties of the parameters (SI units), the draws' and ``ci95_total``'s.
    n_runs : int, optional
        Number of runs.
    seed : int, optional
        Run ``i`` draws its bicycle and its run with seed ``seed + i``.
    bicycle : {"run105", "benchmark"}, optional
        The nominal bicycle (``synthetic.bicycle_parameters``).
    duration : float, optional
        Record length (s).
    remnant_scale : float, optional
        Remnant relative to run 105's.
    remnant_kind : {"output", "torque"}, optional
        Remnant model of the simulation.
    identify_kw : dict, optional
        More keyword arguments of ``pipeline.identify`` (default ``n_starts=1``,
        ``direct_start="seeded"``).
    progress : callable, optional
        Called with ``(i, n_runs)`` after each run.

    Returns
    -------
    dict
        ``runs`` (per run: ``seed``, ``gains``, ``ci95``, ``ci95_total`` or an ``error``),
        ``summary`` (:func:`summarise`), ``true_gains``, ``sigma``, ``settings``, ``time_s``.

    Examples
    --------
    >>> g = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}
    >>> rec = bicycle_study(3.0, g, {"c": 0.002}, n_runs=1, bicycle="benchmark", duration=20.0,
    ...                     remnant_scale=0.5)   # doctest: +SKIP
    >>> rec["summary"]["k_phi_p"]["n_runs"]      # doctest: +SKIP
    1
    """
    t0 = time.perf_counter()
    n_runs = validate.integer("n_runs", n_runs, lo=1)
    seed = validate.integer("seed", seed, lo=0)
    nominal = synthetic.bicycle_parameters(bicycle)
    sigma = {k: validate.real(f"sigma[{k!r}]", v, 0.0) for k, v in sigma.items()}
    if not any(v > 0 for v in sigma.values()):
        raise ValueError("sigma states no uncertainty above 0: nothing to draw the bicycles from")
    kw = {"n_starts": 1, "direct_start": "seeded", **(identify_kw or {})}
    torque_model = synthetic.torque_remnant_model() if remnant_kind == "torque" and remnant_scale > 0 else None
    runs = []
    for i in range(n_runs):
        s = seed + i
        rec = {"seed": s}
        try:
            drawn = bu.draw_parameters(nominal, sigma, 1, seed=s)[0]
            sim = synthetic.simulate_run(speed, gains, bicycle=bicycle, remnant_scale=remnant_scale, seed=s,
                                         duration=duration, remnant_kind=remnant_kind, parameters=drawn,
                                         torque_model=torque_model)
            res = pipeline.identify(dataclasses.replace(sim, parameters=nominal), model=tuple(gains),
                                    bicycle_uncertainty=sigma, keep_traces=False, **kw)
            rec.update(gains=res.gains, ci95=res.ci95, ci95_total=res.ci95_total,
                       time_s=res.timings["total"])
        except ValueError as exc:   # an unstable drawn loop, a failed fit: recorded, not hidden
            rec["error"] = str(exc)
        runs.append(rec)
        if progress is not None:
            progress(i + 1, n_runs)
    return {"runs": runs, "summary": summarise(runs, gains), "true_gains": dict(gains), "sigma": sigma,
            "settings": {"speed": speed, "n_runs": n_runs, "seed": seed, "bicycle": bicycle, "duration": duration,
                         "remnant_scale": remnant_scale, "remnant_kind": remnant_kind, "identify": kw},
            "time_s": time.perf_counter() - t0}


def summarise(runs: list, gains: dict) -> dict:
    """Bias, spread and the two coverages per gain.

    Parameters
    ----------
    runs : list of dict
        :func:`bicycle_study`'s ``runs``.
    gains : dict
        True gains.

    Returns
    -------
    dict
        Gain -> ``n_runs``, ``n_failed``, ``truth``, ``bias_pct`` (mean estimate / truth - 1, %),
        ``bias_se_pct``, ``spread_pct`` (standard deviation / ``abs(truth)``, %), ``coverage`` and
        ``coverage_ci95`` of ``ci95``, ``coverage_total`` and ``coverage_total_ci95`` of
        ``ci95_total``.

    Examples
    --------
    >>> runs = [{"gains": {"k": 1.1}, "ci95": {"k": (1.0, 1.2)}, "ci95_total": {"k": (0.9, 1.3)}},
    ...         {"gains": {"k": 0.95}, "ci95": {"k": (0.9, 0.99)}, "ci95_total": {"k": (0.8, 1.1)}}]
    >>> s = summarise(runs, {"k": 1.0})["k"]
    >>> round(s["bias_pct"], 6), s["coverage"], s["coverage_total"]
    (2.5, 0.5, 1.0)
    """
    ok = [r for r in runs if "error" not in r]
    out = {}
    for g, truth in gains.items():
        est = np.array([r["gains"][g] for r in ok])
        n = est.size
        entry = {"n_runs": n, "n_failed": len(runs) - n, "truth": float(truth)}
        if n:
            entry["bias_pct"] = float(100 * (est.mean() / truth - 1))
            entry["bias_se_pct"] = float(100 * est.std(ddof=1) / np.sqrt(n) / abs(truth)) if n > 1 else None
            entry["spread_pct"] = float(100 * est.std(ddof=1) / abs(truth)) if n > 1 else None
            for key, name in (("ci95", "coverage"), ("ci95_total", "coverage_total")):
                k = sum(1 for r in ok if r[key][g][0] is not None and r[key][g][0] <= truth <= r[key][g][1])
                entry[name] = k / n
                entry[f"{name}_ci95"] = list(coverage_interval(k, n))
        out[g] = entry
    return out
