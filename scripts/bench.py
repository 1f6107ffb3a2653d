"""Benchmark of the numerical kernels (``make bench``): prints timings and ratios.

Each section times one kernel the book relies on, next to the slow method it replaces
where there is one. Timings are minimum wall-clock seconds over a few repetitions on this
machine; they vary with load, ratios less so.
"""
from __future__ import annotations

import time

import numpy as np


def _best(fun, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fun()
        times.append(time.perf_counter() - t0)
    return min(times), out


def bench_whipple():
    from bikeid_core.models import whipple

    bike = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())
    v = np.linspace(0.0, 10.0, 1001)
    t_eig, _ = _best(lambda: bike.eigenvalues(v))
    t_speeds, _ = _best(lambda: (bike.weave_speed(), bike.capsize_speed()))
    return {"eigenvalues, 1001 speeds (s)": t_eig, "weave + capsize speed root finding (s)": t_speeds}


def bench_loop():
    from bikeid_core.models import loop
    from bikeid_core.models import rider
    from bikeid_core.models import whipple
    from bikeid_core.thesis import printed

    # the gains were identified on the Davis bicycle: with them the loop on the benchmark
    # bicycle is unstable, so time the simulation on the section 3-1-2 bicycle
    bike = whipple.thesis_model()
    row, _vaf = printed.selected_row(105)  # the thesis's selected tau = 0 model of run 105
    gains = rider.RiderGains(**printed.free_gains(row))
    model = rider.RiderModel(gains)
    fs, n = 200.0, 11747
    w = np.zeros(n)
    w[1000:1030] = 100.0
    t_mat, mats = _best(lambda: loop.closed_loop_matrices(bike, 3.2, model, printed.H_FW_EQ_3_1, fs=fs))
    t_sim, _ = _best(lambda: loop.simulate_matrices(*mats, w))
    sys_c = loop.closed_loop(bike, 3.2, model, printed.H_FW_EQ_3_1)
    t_ctrl, _ = _best(lambda: __import__("control").forced_response(
        __import__("control").c2d(sys_c, 1 / fs), T=np.arange(n) / fs, U=w), repeat=2)
    return {
        "closed-loop matrices, discretised (s)": t_mat,
        f"simulate {n} samples, FFT Markov (s)": t_sim,
        f"simulate {n} samples, python-control forced_response (s)": t_ctrl,
        "speed-up vs python-control": t_ctrl / t_sim,
    }


def time_fir(pre=None, repeat: int = 5, dense: bool = True) -> dict:
    """Time the FIR estimate (two outputs) by each method (:func:`bikeid_core.ident.fir.estimate_fir`).

    Parameters
    ----------
    pre : Preprocessed, optional
        Run to use; default a synthetic record of run 105's size (11747 samples).
    repeat : int, default 5
        Repetitions of the fast methods (the minimum is reported).
    dense : bool, default True
        Also time dense least squares once (a few seconds).

    Returns
    -------
    dict
        Seconds per method (``exact``, ``toeplitz``, ``dense``), ``n_samples``, and the
        relative differences of ``exact`` and ``toeplitz`` to ``dense``.
    """
    from bikeid_core.ident import fir

    if pre is None:
        rng = np.random.default_rng(105)
        n = 11747
        w = np.zeros(n)
        for s in range(1700, n - 1000, 1300):
            w[s:s + 30] = -200.0 * np.hanning(30)
        w += rng.standard_normal(n)
        y = np.column_stack([np.convolve(w, np.exp(-np.arange(400) / 80.0))[:n],
                             np.convolve(w, np.sin(np.arange(400) / 20.0))[:n]]) * 1e-4
        y += 1e-3 * rng.standard_normal(y.shape)
        fs = 200.0
    else:
        w, y, fs = pre.w, np.column_stack([pre.roll, pre.steer]), pre.fs
    out = {"n_samples": int(len(w))}
    models = {}
    for method in ("exact", "toeplitz"):
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            models[method] = fir.estimate_fir(w, y, fs, method=method)
            times.append(time.perf_counter() - t0)
        out[method] = min(times)
    if dense:
        t0 = time.perf_counter()
        models["dense"] = fir.estimate_fir(w, y, fs, method="dense")
        out["dense"] = time.perf_counter() - t0
        ref = models["dense"].g_raw
        for method in ("exact", "toeplitz"):
            out[f"reldiff_{method}"] = float(np.linalg.norm(models[method].g_raw - ref)
                                             / np.linalg.norm(ref))
    return out


def bench_fir():
    """Run 105 when the data directory holds it, else a synthetic record of its size."""
    from bikeid_core.data.loader import load_run
    from bikeid_core.data.preprocess import preprocess
    try:
        pre = preprocess(load_run(105))
    except FileNotFoundError:
        pre = None
    out = time_fir(pre, repeat=7)
    source = "run 105" if pre is not None else "synthetic"
    return {
        f"FIR, 2 outputs, {out['n_samples']} samples ({source}), exact (s)": out["exact"],
        "FIR, Toeplitz approximation (s)": out["toeplitz"],
        "FIR, dense least squares (s)": out["dense"],
        "speed-up vs dense": out["dense"] / out["exact"],
        "relative difference exact vs dense": out["reldiff_exact"],
    }


def bench_fit(run_id=105, n_boot=20):
    """The chapter-4 chain (``ident.chain.fit_chain``, its bootstrap) on a run (needs the data; limit 60 s)."""
    from bikeid_core.data.registry import available_runs
    from bikeid_core.ident import chain
    from bikeid_core.ident.problem import problem_from_run

    if run_id not in available_runs():
        return {f"skipped: run {run_id} not in the data directory": float("nan")}
    t = time.perf_counter()
    problem = problem_from_run(run_id)
    t_load = time.perf_counter() - t
    c = chain.fit_chain(problem, method="two-stage", delay="exact", reduce="all", orthogonal=True)
    t = time.perf_counter()
    chain.bootstrap(problem, {"full": c.fits["none"], "selected": c.selected_fit("none")}, n_boot=n_boot)
    out = {f"{key} (s)": value for key, value in dict(c.timings, bootstrap=time.perf_counter() - t,
                                                       load=t_load).items()}
    n_fits = len(c.seed_fits) + sum(len(s) for s in c.sequences.values())
    out[f"fits (+ 2 x {n_boot} bootstrap refits)"] = n_fits
    return out


def bench_design():
    """sympy derivation + evaluation of the three reduced models on 2**14 lines (limit 10 s)."""
    from bikeid_core.design import fisher

    return {"sensitivities, 3 models, 2**14 lines, incl. derivation (s)": fisher.time_sensitivities(2**14)}


SECTIONS = [
    ("Whipple model", bench_whipple),
    ("Closed loop", bench_loop),
    ("FIR identification", bench_fir),
    ("Parametric fitting (chapter, run 105)", bench_fit),
    ("Experiment design", bench_design),
]


def main() -> int:
    total = time.perf_counter()
    for title, fun in SECTIONS:
        print(f"\n== {title}")
        for key, value in fun().items():
            print(f"  {key:<62s} {value:12.4g}")
    print(f"\nbenchmark finished in {time.perf_counter() - total:.1f} s")
    return 0


# ---------------------------------------------------------------- bikeid identify / batch
def bench_identify():
    """``bikeid identify`` on a copy of run 105 by each method (reduced model, tau = 0, the method's default intervals;
    limit 20 s on 2 cores): the command as a process (start-up included) and the pipeline alone.
    CPU seconds are printed too: on a shared machine the wall time also counts the others' work."""
    import os
    import resource
    import shutil
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    from bikeid_core.config import repo_root
    from bikeid_core.data import registry
    from bikeid_core.ident import pipeline

    if 105 not in registry.available_runs():
        return {"skipped: run 105 not in the data directory": float("nan")}
    with tempfile.TemporaryDirectory() as d:
        src = Path(d) / "copy_of_105.mat"
        shutil.copyfile(registry.run_path(105), src)
        env = dict(os.environ, PYTHONPATH=str(repo_root()))
        out, cmd = {}, {}
        for method in pipeline.METHODS:   # each method with its default intervals
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "bikeid_core", "identify", str(src), "--out", str(Path(d) / method),
                            "--method", method], check=True, capture_output=True, env=env)
            t_cmd = time.perf_counter() - t0
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cmd[method] = (r1.ru_utime + r1.ru_stime) - (r0.ru_utime + r0.ru_stime)
            c0 = time.process_time()
            res = pipeline.identify(src, method=method)
            cpu = time.process_time() - c0
            out.update({f"bikeid identify --method {method} run 105, whole command, wall (s)": t_cmd,
                        f"bikeid identify --method {method} run 105, whole command, CPU (s)": cmd[method],
                        f"pipeline.identify(method={method!r}) run 105, wall (s)": res.timings["total"],
                        f"pipeline.identify(method={method!r}) run 105, CPU (s)": cpu})
            out.update({f"  {method}: of which {k} (s)": v for k, v in res.timings.items() if k != "total"})
        out["bikeid identify CPU, direct / two-stage"] = cmd["direct"] / cmd["two-stage"]
        if "whittle" in cmd:
            out["bikeid identify CPU, whittle / direct"] = cmd["whittle"] / cmd["direct"]
    return out


def bench_batch(n_files: int = 4):
    """Batch throughput on ``n_files`` copies of run 105 (default settings), 1 and 2 jobs."""
    import shutil
    import tempfile
    from pathlib import Path

    from bikeid_core.data import registry
    from bikeid_core.ident import batch

    if 105 not in registry.available_runs():
        return {"skipped: run 105 not in the data directory": float("nan")}
    out = {}
    with tempfile.TemporaryDirectory() as d:
        files = []
        for i in range(n_files):
            files.append(Path(d) / f"copy_{i}.mat")
            shutil.copyfile(registry.run_path(105), files[-1])
        for jobs in (1, 2):
            t0 = time.perf_counter()
            table = batch.identify_many(files, jobs=jobs, progress=False)
            elapsed = time.perf_counter() - t0
            if not (table["status"] == "ok").all():
                raise RuntimeError(f"batch bench: a run failed: {table['error'].tolist()}")
            out[f"batch, {n_files} runs, {jobs} job(s): runs per minute"] = 60.0 * n_files / elapsed
    return out


SECTIONS.append(("bikeid identify (run 105)", bench_identify))
SECTIONS.append(("bikeid batch (copies of run 105)", bench_batch))


def bench_speed_dependence():
    """Speed-dependence chapter: inverse LQR of the 15 runs (needs run 105)."""
    from bikeid_core.data import published
    from bikeid_core.data import loader, registry
    from bikeid_core.ident import stability, trends

    if 105 not in registry.available_runs():
        return {"skipped: run 105 not in the data directory": float("nan")}
    table = published.read_schwab2013()
    si = stability.stand_in(loader.load_run(105))
    t0 = time.perf_counter()
    trends.inverse_lqr(table, si["bike"], trends.within_group_scatter(table))
    return {"inverse LQR, 15 runs (s)": time.perf_counter() - t0}


def bench_validate(n_runs: int = 12):
    """The method study's throughput (chapter 8, ``bikeid validate``): runs per minute by method, 1 and 2 jobs.

    ``n_runs`` torque-remnant synthetic runs at 3.2 m/s (the group's mean gains), one start per fit,
    each method alone, through the executor path of ``bikeid batch`` (``ident.batch.map_tasks``). The
    torque-remnant model is fitted once beforehand and the 2-job pool is started (and its workers
    have imported the package) before the clock starts: the steady throughput; starting a pool
    costs a few seconds more.
    """
    import concurrent.futures as cf
    import multiprocessing

    from bikeid_core.data import published, registry
    from bikeid_core.design import validation
    from bikeid_core.ident import synthetic

    if 105 not in registry.available_runs():
        return {"skipped: run 105 not in the data directory": float("nan")}
    truth = {3.2: validation.truth_by_speed(published.read_schwab2013())[3.2]}
    full = synthetic.torque_remnant_model()
    tm = {k: full[k] for k in ("f", "S_n", "S_out", "band", "gains", "speed", "run_id")}
    out, rate = {}, {}
    with cf.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        list(pool.map(validation.coverage_interval, [1, 1], [1, 1]))   # start both workers, import
        for method in validation.available_methods():
            for jobs in (1, 2):
                study = validation.validation_study(truth, methods=(method,), n_runs=n_runs, n_starts=1,
                                                    torque_model=tm, executor=pool if jobs == 2 else None)
                if any(r["status"] != "ok" for r in study["runs"]):
                    raise RuntimeError(f"validate bench: a run failed: {[r['error'] for r in study['runs']]}")
                rate[method, jobs] = 60.0 * n_runs / study["time_s"]
                out[f"{method}, {n_runs} runs, {jobs} job(s): runs per minute"] = rate[method, jobs]
    for jobs in (1, 2):
        out[f"direct / two-stage throughput, {jobs} job(s)"] = rate["direct", jobs] / rate["two-stage", jobs]
    return out


SECTIONS.append(("Speed dependence (chapter 7)", bench_speed_dependence))
SECTIONS.append(("Method study (chapter 8, bikeid validate)", bench_validate))


def bench_direct(repeat: int = 3):
    """The direct method's fit next to the two-stage fit on run 105 (synthetic stand-in without
    the data): four gains (k_phi_p, k_phi_d, k_delta_i, k_delta_d) from the same seeded start."""
    from bikeid_core.data import registry
    from bikeid_core.data.loader import load_run
    from bikeid_core.data.preprocess import preprocess
    from bikeid_core.models.rider import FOUR_GAINS
    from bikeid_core.ident import direct, fir, output_error, problem, synthetic

    if 105 in registry.available_runs():
        run, source = load_run(105), "run 105"
    else:
        run = synthetic.simulate_run(3.2, {"k_phi_p": 32.4, "k_phi_d": 28.3, "k_delta_i": 77.1,
                                           "k_delta_d": -3.05}, bicycle="benchmark", remnant_scale=0.0)
        source = "synthetic"
    pre = preprocess(run)
    t_fir, res_fir = _best(lambda: fir.identify_run(pre), repeat)
    p2 = problem.problem_from_fir(res_fir, run.parameters, speed=pre.mean_speed)
    pd = direct.problem_from_preprocessed(pre, run.parameters, speed=pre.mean_speed)
    g0 = direct.initial_gains(pd, 0, FOUR_GAINS)
    t_two, _ = _best(lambda: output_error.fit_gains(p2, g0, FOUR_GAINS), repeat)
    t_dir, fit = _best(lambda: direct.fit_gains(pd, g0, FOUR_GAINS), repeat)
    out = {f"two-stage: FIR ({source}) (s)": t_fir,
           "two-stage: output-error fit, 4 gains (s)": t_two,
           "direct: fit to roll and steer, 4 gains, 2 weighting passes (s)": t_dir,
           "direct fit / (FIR + two-stage fit)": t_dir / (t_fir + t_two)}
    for kind in direct.INTERVAL_KINDS:
        out[f"direct: intervals, {kind} (s)"] = _best(lambda: direct.intervals(pd, fit, kind), repeat)[0]
    return out


SECTIONS.append(("Direct method vs two-stage (fit kernels)", bench_direct))


# ---------------------------------------------------------------- the command's start-up
def bench_cli_startup(repeat: int = 5):
    """``bikeid --help`` and a refused argument against the bare ``python -c "import argparse, numpy"``
    (issue 25: parsing imports no science, at most 2x the bare import), each the best of ``repeat``
    processes started in the same run."""
    import os
    import subprocess
    import sys

    from bikeid_core.config import repo_root

    env = dict(os.environ, PYTHONPATH=str(repo_root()))

    def run(args):
        return _best(lambda: subprocess.run([sys.executable, *args], capture_output=True, env=env),
                     repeat=repeat)[0]

    bare = run(["-c", "import argparse, numpy"])
    helps = run(["-m", "bikeid_core", "--help"])
    sub = run(["-m", "bikeid_core", "validate", "--help"])
    refused = run(["-m", "bikeid_core", "simulate", "--speed", "fast", "--gains", "k_phi_p=1", "-o", "x.mat"])
    return {"python -c 'import argparse, numpy' (s)": bare,
            "bikeid --help (s)": helps,
            "bikeid validate --help (s)": sub,
            "bikeid simulate --speed fast (refused) (s)": refused,
            "bikeid --help / bare import (at most 2)": helps / bare}


SECTIONS.insert(0, ("The command's start-up", bench_cli_startup))


# ---------------------------------------------------------------- the Whittle method
def bench_whittle(repeat: int = 3):
    """The Whittle method next to the direct method on run 105 (synthetic stand-in without the
    data): one four-gain fit from the same seeded start, the four-gain pipeline fit (its seeded
    starts, n_boot 0), and the Cramer-Rao bound (exact and Whittle) with the fit's residual spectrum."""
    from bikeid_core.data import registry
    from bikeid_core.data.loader import load_run
    from bikeid_core.data.preprocess import preprocess
    from bikeid_core.models.rider import FOUR_GAINS
    from bikeid_core.ident import crb, direct, pipeline, synthetic, whittle

    if 105 in registry.available_runs():
        run, source = load_run(105), "run 105"
    else:
        run = synthetic.simulate_run(3.2, {"k_phi_p": 32.4, "k_phi_d": 28.3, "k_delta_i": 77.1,
                                           "k_delta_d": -3.05}, bicycle="benchmark", remnant_scale=0.0)
        source = "synthetic"
    pre = preprocess(run)
    pw = whittle.problem_from_preprocessed(pre, run.parameters, speed=pre.mean_speed)
    pd = pw.as_direct()
    g0 = direct.initial_gains(pd, 0, FOUR_GAINS)
    t_dir, fd = _best(lambda: direct.fit_gains(pd, g0, FOUR_GAINS), repeat)
    t_wh, fw = _best(lambda: whittle.fit_gains(pw, g0, FOUR_GAINS), repeat)
    t_pre, _ = _best(lambda: whittle.fit_from_prefit(pw, fd), repeat)
    t_pd, rd = _best(lambda: pipeline.identify(run, method="direct", model=FOUR_GAINS, n_boot=0, keep_traces=False), 1)
    t_pw, rw = _best(lambda: pipeline.identify(run, method="whittle", model=FOUR_GAINS, n_boot=0, keep_traces=False), 1)
    f = np.fft.rfftfreq(pw.n_samples, 1 / pw.fs)
    S = fw.noise_spectrum * 2.0 / pw.fs
    S[0] = S[1]
    t_cw, _ = _best(lambda: crb.bound(pd, fw.gains, (f, S), FOUR_GAINS, kind="whittle"), repeat)
    t_ce, be = _best(lambda: crb.bound(pd, fw.gains, (f, S), FOUR_GAINS, kind="exact"), 1)
    return {f"direct: one fit, 4 gains ({source}) (s)": t_dir,
            "whittle: one fit, 4 gains, with its first (direct) fit (s)": t_wh,
            "whittle: one fit begun at the direct optimum (s)": t_pre,
            "whittle one fit / direct one fit": t_wh / t_dir,
            "pipeline 4-gain fit, direct (timings fit, s)": rd.timings["fit"],
            "pipeline 4-gain fit, whittle (timings fit, s)": rw.timings["fit"],
            "pipeline 4-gain fit, whittle / direct (target <= 1.5)": rw.timings["fit"] / rd.timings["fit"],
            "whittle: intervals, fisher (s)": _best(lambda: whittle.intervals(pw.with_(noise_spectrum=fw.noise_spectrum), fw, "fisher"), repeat)[0],
            "Cramer-Rao bound, Whittle form (s)": t_cw,
            "Cramer-Rao bound, exact (PCG) (s)": t_ce,
            "Cramer-Rao bound, exact: CG iterations": be["cg_iterations"]}


SECTIONS.append(("Whittle method vs direct (fit kernels, Cramer-Rao bound)", bench_whittle))


if __name__ == "__main__":
    raise SystemExit(main())
