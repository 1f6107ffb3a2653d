"""The bias-variance trade of the FIR window length in the two-stage method, on runs of known gains.

The two-stage method (thesis section 4-2) fits the parametric loop to the FIR estimate of
the steer response, and the FIR keeps lags to 3.84 s (:data:`bikeid_core.ident.fir.LAGS`).
A loop that rings longer than that is cut by the window, and the parametric stage fits the
cut response: the gains are biased even without noise. A longer window keeps more of the
response but estimates more coefficients from the same record, so the FIR, and the gains
fitted to it, are noisier.

:func:`two_stage_fit` identifies a run with a given window (a length in seconds, the
thesis's, or ``"auto"``: the window that follows the identified loop's decay,
:func:`bikeid_core.ident.fir.adapt_window`, the pipeline's loop, iterated from the thesis's
window until it stops changing); :func:`window_trade` simulates synthetic runs with known gains
(:func:`bikeid_core.ident.synthetic.simulate_run`) at a few speeds, noise-free and with
run 105's remnant for several seeds, and reports per speed, window and gain the noise-free
bias and the bias and spread over the seeds (percent of the truth).

Every fit starts at the true gains, so the study measures the estimator, not the search for
a start; the fixed structure is the paper's four gains (:data:`FOUR_GAINS`), no delay.

References
----------
Thesis section 4-2-1 (the FIR window) and 4-2-2 (the parametric stage); Schwab, de Lange,
Happee & Moore (2013) for the truth per speed (:func:`bikeid_core.design.validation.truth_by_speed`).
"""
from __future__ import annotations

import time

import numpy as np

from bikeid_core import validate
from bikeid_core.data.preprocess import preprocess
from bikeid_core.ident import fir, output_error, synthetic
from bikeid_core.ident.problem import problem_from_fir, problem_from_run
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES

__all__ = ["WINDOWS", "two_stage_fit", "window_trade"]

#: Windows of the study: the thesis's (3.84 s), two longer fixed lengths (s), and "auto".
WINDOWS = ("thesis", 6.0, 10.0, "auto")


def _fixed_window(window, fs):
    if isinstance(window, str):
        validate.choice("window", window, ("thesis", "auto"))
        return fir.FIRWindow(lags=fir.LAGS, taper=fir.TAPER, fs=fs, decay_time=float("nan"), capped=False)
    return fir.window_of_length(window, fs)


def two_stage_fit(run, window="thesis", start=None, free=FOUR_GAINS, rounds: int = fir.ADAPT_ROUNDS,
                  rel_change: float = fir.ADAPT_REL_CHANGE) -> dict:
    """Identify a run by the two-stage method with a chosen FIR window.

    Parameters
    ----------
    run : bikeid_core.data.loader.Run
        A run (e.g. :func:`bikeid_core.ident.synthetic.simulate_run`).
    window : {"thesis", "auto"} or float, default "thesis"
        ``"thesis"``: lags -256..768 with the thesis's taper; a float: a window of that
        length (s) and the thesis's shape (:func:`bikeid_core.ident.fir.window_of_length`);
        ``"auto"``: the pipeline's automatic window, :func:`bikeid_core.ident.fir.adapt_window`
        from the thesis's window, each refit started at the gains of the fit before.
    start : array_like, shape (8,), optional
        Start of the fit (GAIN_NAMES order); default zero gains except
        ``k_phi_p = k_phi_d = 20``, ``k_delta_i = 20``, ``k_delta_d = -2``.
    free : sequence of str, default the paper's four gains
        Gains fitted; the others stay at ``start``.
    rounds : int, default :data:`bikeid_core.ident.fir.ADAPT_ROUNDS`
        Most refits for ``"auto"`` (>= 1).
    rel_change : float, default :data:`bikeid_core.ident.fir.ADAPT_REL_CHANGE`
        Stopping tolerance of ``"auto"`` on the relative change of the last lag.

    Returns
    -------
    dict
        ``gains`` (name -> value), ``window`` (:class:`bikeid_core.ident.fir.FIRWindow`
        used last), ``windows_s`` (last lag of each window tried, s), ``poles`` (of the
        fitted loop, 1/s), ``truncation`` (:func:`bikeid_core.ident.fir.window_truncation`
        of the fitted loop and the window used), ``vaf`` (percent).

    Examples
    --------
    >>> from bikeid_core.ident import synthetic
    >>> true = {"k_phi_p": 43.8, "k_phi_d": 27.8, "k_delta_i": 578.0, "k_delta_d": -5.69}
    >>> run = synthetic.simulate_run(7.34, true, remnant_scale=0.0, duration=30.0)  # doctest: +SKIP
    >>> r = two_stage_fit(run, "auto", start=[43.8, 0, 27.8, 0, 0, 578.0, -5.69, 0])  # doctest: +SKIP
    >>> round(r["gains"]["k_delta_i"])                                              # doctest: +SKIP
    578
    """
    rounds = validate.integer("rounds", rounds, lo=1)
    x0 = (np.array([20.0, 0.0, 20.0, 0.0, 0.0, 20.0, -2.0, 0.0]) if start is None
          else validate.finite_array("start", start, shape=(8,)))
    pre = preprocess(run)
    fs = float(pre.fs)

    def fit(win, previous):
        problem = problem_from_fir(fir.identify_run(pre, lags=win.lags, taper=win.taper), run.parameters,
                                   speed=pre.mean_speed)
        r = output_error.fit_gains(problem, x0 if previous is None else previous.gains, free)
        return r, output_error.loop_poles(problem, r.gains)

    first = _fixed_window(window, fs)
    a = fir.adapt_window(fit, fs, pre.n_samples, first=first, rounds=rounds if window == "auto" else 0,
                         rel_change=rel_change)
    win, r = a.window, a.result
    return {"gains": dict(zip(GAIN_NAMES, map(float, r.gains))), "window": win,
            "windows_s": [w.length for w in a.windows], "poles": a.poles,
            "truncation": fir.window_truncation(a.poles, win.lags, fs, win.taper), "vaf": float(r.vaf_fir)}


def window_trade(truth: dict, speeds=(2.2, 7.4), windows=WINDOWS, seeds=(1, 2, 3),
                 remnant_scale: float = 1.0, duration: float = 60.0, noise_free_seed: int = 0) -> dict:
    """Bias and spread of the two-stage gains against the FIR window length, known truth.

    Parameters
    ----------
    truth : dict
        :func:`bikeid_core.design.validation.truth_by_speed` (nominal speed -> ``speed``
        and ``gains``).
    speeds : sequence of float, default (2.2, 7.4)
        Nominal speeds (m/s), keys of ``truth``.
    windows : sequence, default :data:`WINDOWS`
        Windows as :func:`two_stage_fit` takes them.
    seeds : sequence of int, default (1, 2, 3)
        Seeds of the runs with remnant (pulse train and remnant).
    remnant_scale : float, default 1.0
        Remnant relative to run 105's for the seeded runs.
    duration : float, default 60.0
        Record length (s).
    noise_free_seed : int, default 0
        Seed of the pulse train of the noise-free run.

    Returns
    -------
    dict
        ``by_speed``: nominal speed (str) -> ``speed`` (m/s), ``truth`` (gains),
        ``true_decay_s`` (:func:`bikeid_core.ident.fir.decay_time` of the true loop),
        ``true_energy_beyond_thesis`` (:func:`bikeid_core.ident.fir.window_truncation`
        of the true loop and the thesis's window) and ``windows``: window label ->
        ``length_s`` (last lag of the noise-free run's window), ``identified_decay_s`` and
        ``identified_energy_beyond`` (from the noise-free fit's poles), and per gain
        ``bias_noise_free_pct``, ``bias_pct`` (mean over seeds), ``spread_pct`` (standard
        deviation over seeds, ddof 1), all percent of ``abs(truth)``; ``settings``;
        ``time_s`` (wall) and ``cpu_s`` (processor time of this process), s.

    Examples
    --------
    >>> from bikeid_core.data.published import read_schwab2013
    >>> from bikeid_core.design.validation import truth_by_speed
    >>> t = window_trade(truth_by_speed(read_schwab2013()), speeds=(7.4,), windows=("thesis",),
    ...                  seeds=(1, 2), duration=30.0)                       # doctest: +SKIP
    >>> sorted(t["by_speed"]["7.4"]["windows"])                           # doctest: +SKIP
    ['thesis']
    """
    remnant_scale = validate.real("remnant_scale", remnant_scale, 0.0, 10.0)
    duration = validate.positive("duration", duration, unit="s")
    seeds = [validate.integer("seed", s, lo=0) for s in seeds]
    if len(seeds) < 2:
        raise ValueError("window_trade needs at least 2 seeds for a spread")
    t0, c0 = time.perf_counter(), time.process_time()
    out = {}
    for vg in speeds:
        if float(vg) not in truth:
            raise ValueError(f"speed {vg} m/s is not a speed group of the truth ({sorted(truth)})")
        spec = truth[float(vg)]
        g_true = spec["gains"]
        x_true = np.array([g_true.get(n, 0.0) for n in GAIN_NAMES])
        runs = {"noise_free": synthetic.simulate_run(spec["speed"], g_true, remnant_scale=0.0,
                                                     seed=noise_free_seed, duration=duration)}
        for s in seeds:
            runs[s] = synthetic.simulate_run(spec["speed"], g_true, remnant_scale=remnant_scale, seed=s,
                                             duration=duration)
        problem = problem_from_run(runs["noise_free"])
        true_poles = output_error.loop_poles(problem, x_true)
        row = {"speed": float(spec["speed"]), "truth": dict(g_true),
               "true_decay_s": fir.decay_time(true_poles),
               "true_energy_beyond_thesis": fir.window_truncation(true_poles, fir.LAGS, problem.fs,
                                                                  fir.TAPER).energy_beyond,
               "windows": {}}
        for window in windows:
            label = window if isinstance(window, str) else f"{float(window):g} s"
            nf = two_stage_fit(runs["noise_free"], window, start=x_true)
            noisy = [two_stage_fit(runs[s], window, start=x_true)["gains"] for s in seeds]
            entry = {"length_s": nf["window"].length, "identified_decay_s": fir.decay_time(nf["poles"]),
                     "identified_energy_beyond": nf["truncation"].energy_beyond}
            for g in FOUR_GAINS:
                scale = 100.0 / abs(g_true[g])
                vals = np.array([r[g] for r in noisy])
                entry[g] = {"bias_noise_free_pct": (nf["gains"][g] - g_true[g]) * scale,
                            "bias_pct": (float(vals.mean()) - g_true[g]) * scale,
                            "spread_pct": float(vals.std(ddof=1)) * scale}
            row["windows"][label] = entry
        out[f"{float(vg):g}"] = row
    return {"by_speed": out, "time_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
            "settings": {"speeds": [float(v) for v in speeds],
                         "windows": [w if isinstance(w, str) else float(w) for w in windows],
                         "seeds": seeds, "noise_free_seed": noise_free_seed, "remnant_scale": remnant_scale,
                         "duration_s": duration, "model": list(FOUR_GAINS), "start": "true gains",
                         "auto": "fir.window_for_poles of the fitted loop, iterated from the thesis window, "
                                 "capped at a quarter of the record",
                         "auto_rounds": fir.ADAPT_ROUNDS, "auto_rel_change": fir.ADAPT_REL_CHANGE}}
