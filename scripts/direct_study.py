"""Known-truth study of the direct method (``ident.direct``) next to the two-stage pipeline.

Synthetic runs (``ident.synthetic.simulate_run``, run 105's bicycle and remnant, 60 s) with the
2013 paper's speed-group mean gains (``design.validation.truth_by_speed``) are identified by the
direct method (four gains k_phi_p, k_phi_d, k_delta_i, k_delta_d; best of ``--starts`` seeded
starts by ``FitResult.cost``; every interval kind) and, with ``--two-stage``, by
``pipeline.identify(run, model=FOUR_GAINS, n_boot=0)``. One JSON line per run goes to ``--out``
(appended); ``--analyse FILE...`` prints bias, spread, coverage per interval kind (with a
Clopper-Pearson band for the pooled coverage; the four gains of one run are not independent, so
the band is optimistic) and timings.

Usage::

    python scripts/direct_study.py --speeds 2.2,4.3,7.4 --seeds 0:20 --two-stage --out study.jsonl
    python scripts/direct_study.py --analyse study.jsonl
"""
from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict

import numpy as np

from bikeid_core.models.rider import FOUR_GAINS



def run_study(speeds, seeds, starts, weightings, two_stage, n_boot, remnant, out):
    from bikeid_core.data.preprocess import preprocess
    from bikeid_core.data.published import read_schwab2013
    from bikeid_core.design.validation import truth_by_speed
    from bikeid_core.ident import direct, pipeline, synthetic

    truth = truth_by_speed(read_schwab2013())
    idx = [direct.GAIN_INDEX[n] for n in FOUR_GAINS]
    with open(out, "a") as fh:
        for key in speeds:
            t = truth[key]
            true = np.array([t["gains"].get(n, 0.0) for n in direct.GAIN_NAMES])
            for seed in seeds:
                run = synthetic.simulate_run(t["speed"], t["gains"], remnant_scale=remnant, seed=seed)
                pre = preprocess(run)
                p0 = direct.problem_from_preprocessed(pre, run.parameters, speed=pre.mean_speed)
                rec = {"speed": key, "seed": seed, "truth": true[idx].tolist()}
                g0s = [direct.initial_gains(p0, seed + 1000 * j, FOUR_GAINS) for j in range(starts)]
                for wt in weightings:
                    p = p0   # one weighting: channel (the spectral one is the Whittle method)
                    t0 = time.perf_counter()
                    fits = [direct.fit_gains(p, g0, FOUR_GAINS) for g0 in g0s]
                    r = min(fits, key=lambda f: f.cost)
                    d = {"gains": r.gains[idx].tolist(), "t_fit": (time.perf_counter() - t0) / starts,
                         "vaf_steer": r.vaf_fir, "vaf_roll": r.vaf_roll,
                         "n_distinct": len({round(f.cost, 3) for f in fits})}
                    pw = p.with_(noise_std=r.noise_std)
                    for kind in direct.INTERVAL_KINDS:
                        d[kind] = {"se": [direct.intervals(pw, r, kind)["stderr"][n] for n in FOUR_GAINS]}
                    if n_boot:
                        b = direct.block_bootstrap(pw, r, n_boot=n_boot, block_length=400, seed=seed + 2011)
                        d["bootstrap"] = {"ci": [b["ci95"][n] for n in FOUR_GAINS], "n_unstable": b["n_unstable"]}
                    rec[wt] = d
                if two_stage:
                    t1 = time.perf_counter()
                    try:
                        res = pipeline.identify(run, model=FOUR_GAINS, n_boot=0, keep_traces=False)
                        rec["two_stage"] = {"gains": [res.gains[n] for n in FOUR_GAINS],
                                            "se": [res.stderr_jacobian[n] for n in FOUR_GAINS],
                                            "t": time.perf_counter() - t1}
                    except ValueError as exc:
                        rec["two_stage"] = {"error": str(exc)}
                fh.write(json.dumps(rec) + "\n")
                fh.flush()
                print(key, seed, flush=True)


def analyse(files):
    from scipy.stats import beta

    recs = [json.loads(line) for f in files for line in open(f)]
    by = defaultdict(list)
    for r in recs:
        by[r["speed"]].append(r)
    pooled = defaultdict(lambda: [0, 0])
    for v, rs in sorted(by.items()):
        truth = np.array(rs[0]["truth"])
        print(f"\n=== speed group {v} m/s, {len(rs)} runs; truth {np.round(truth, 2).tolist()} ({', '.join(FOUR_GAINS)})")
        for wt in ("channel",):
            ok = [r[wt] for r in rs if wt in r and "gains" in r[wt]]
            if not ok:
                continue
            g = np.array([d["gains"] for d in ok])
            rel = 100 * (g - truth) / truth
            print(f"  direct ({wt} weighting): n={len(ok)}, time per start median {np.median([d['t_fit'] for d in ok]):.2f} s")
            print("    bias %   ", np.round(rel.mean(0), 2), "+-", np.round(rel.std(0, ddof=1) / np.sqrt(len(ok)), 2))
            print("    spread % ", np.round(rel.std(0, ddof=1), 2))
            for kind in ("gauss_newton", "newey_west", "spectral", "bootstrap"):
                ds = [(d, gg) for d, gg in zip(ok, g) if kind in d]
                if not ds:
                    continue
                if kind == "bootstrap":
                    cov = np.array([[lo <= t <= hi for (lo, hi), t in zip(d[kind]["ci"], truth)] for d, _ in ds])
                    hw = np.array([[(hi - lo) / 2 for lo, hi in d[kind]["ci"]] for d, _ in ds])
                else:
                    se = np.array([d[kind]["se"] for d, _ in ds])
                    cov = np.abs(np.array([gg for _, gg in ds]) - truth) <= 1.959964 * se
                    hw = 1.959964 * se
                pooled[(wt, kind)][0] += int(cov.sum())
                pooled[(wt, kind)][1] += cov.size
                print(f"    coverage {kind:12s} {np.round(cov.mean(0), 2)}  median half-width % "
                      f"{np.round(100 * np.median(hw / np.abs(truth), 0), 2)}")
        ts = [r["two_stage"] for r in rs if "gains" in r.get("two_stage", {})]
        if ts:
            g = np.array([d["gains"] for d in ts])
            rel = 100 * (g - truth) / truth
            cov = np.abs(g - truth) <= 1.959964 * np.array([d["se"] for d in ts])
            print(f"  two-stage: n={len(ts)}, pipeline.identify median {np.median([d['t'] for d in ts]):.2f} s")
            print("    bias %   ", np.round(rel.mean(0), 2))
            print("    spread % ", np.round(rel.std(0, ddof=1), 2))
            print("    coverage jacobian", np.round(cov.mean(0), 2))
    print("\npooled coverage (all speeds, all gains):")
    for (wt, kind), (k, n) in sorted(pooled.items()):
        lo = beta.ppf(0.025, k, n - k + 1) if k > 0 else 0.0
        hi = beta.ppf(0.975, k + 1, n - k) if k < n else 1.0
        print(f"  {wt:9s} {kind:13s} {k}/{n} = {k / n:.3f}  Clopper-Pearson [{lo:.3f}, {hi:.3f}]")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", default="2.2,4.3,7.4", help="speed groups (m/s), comma-separated")
    ap.add_argument("--seeds", default="0:20", help="seed range a:b")
    ap.add_argument("--starts", type=int, default=2, help="seeded starts per fit")
    ap.add_argument("--weightings", default="channel", choices=["channel"],
                    help="channel (the spectral weighting is the Whittle method, ident.whittle)")
    ap.add_argument("--two-stage", action="store_true", help="also identify by the two-stage pipeline")
    ap.add_argument("--n-boot", type=int, default=0, help="bootstrap replicates per run (0: none)")
    ap.add_argument("--remnant", type=float, default=1.0, help="remnant scale")
    ap.add_argument("--out", default="direct_study.jsonl", help="JSON lines file (appended)")
    ap.add_argument("--analyse", nargs="+", metavar="FILE", help="analyse JSON lines files instead")
    a = ap.parse_args(argv)
    if a.analyse:
        analyse(a.analyse)
        return 0
    lo, hi = map(int, a.seeds.split(":"))
    run_study([float(s) for s in a.speeds.split(",")], range(lo, hi), a.starts, a.weightings.split(","),
              a.two_stage, a.n_boot, a.remnant, a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
