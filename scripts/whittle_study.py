"""Coverage and error of the Whittle method's intervals against the direct method's, on synthetic runs.

Per speed group (the 2013 table's rows, ``design.validation.truth_by_speed``) and seed: a synthetic
run with run 105's torque remnant (``synthetic.simulate_run(..., remnant_kind="torque")``), the
four-gain direct fit (``direct.fit_gains`` from the truth) and the Whittle fit begun at it
(``whittle.fit_from_prefit``), each method's intervals; one JSON line per run. ``--analyse`` prints
per speed group and method the bias, spread, root mean squared error (% of the truth) and the
coverage of each interval kind with its Clopper-Pearson 95 % band.

    OPENBLAS_NUM_THREADS=1 python scripts/whittle_study.py --speeds 3.2,7.4 --seeds 0:24 --out w.jsonl
    python scripts/whittle_study.py --analyse w.jsonl
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np
import scipy.stats

from bikeid_core.models.rider import FOUR_GAINS


def run_study(speeds, seeds, remnant, out, kind="torque", bound=False, smoothing_hz=None):
    from bikeid_core.data.preprocess import preprocess
    from bikeid_core.data.published import read_schwab2013
    from bikeid_core.design.validation import truth_by_speed
    from bikeid_core.ident import crb, direct, synthetic, whittle

    truth = truth_by_speed(read_schwab2013())
    tm = synthetic.torque_remnant_model() if kind == "torque" else None
    if kind == "output":      # independent roll and steer noise with run 105's remnant PSDs: a known spectrum
        f_o, psd_o = synthetic.remnant_model()
        S_o = np.zeros((f_o.size, 2, 2), complex)
        S_o[:, 0, 0], S_o[:, 1, 1] = remnant**2 * psd_o[:, 0], remnant**2 * psd_o[:, 1]
    idx = [direct.GAIN_INDEX[n] for n in FOUR_GAINS]
    with open(out, "a") as fh:
        for key in speeds:
            t = truth[key]
            true = np.array([t["gains"].get(n, 0.0) for n in direct.GAIN_NAMES])
            for seed in seeds:
                run = synthetic.simulate_run(t["speed"], t["gains"], remnant_scale=remnant, seed=seed,
                                             remnant_kind=kind, torque_model=tm)
                pre = preprocess(run)
                p = whittle.problem_from_preprocessed(pre, run.parameters, speed=pre.mean_speed,
                                                      smoothing_hz=smoothing_hz or whittle.SMOOTHING_HZ)
                rec = {"speed": key, "seed": seed, "truth": true[idx].tolist()}
                t0 = time.perf_counter()
                rd = direct.fit_gains(p.as_direct(), true, FOUR_GAINS)
                t1 = time.perf_counter()
                rw = whittle.fit_from_prefit(p, rd)
                t2 = time.perf_counter()
                pd = p.as_direct().with_(noise_std=rd.noise_std)
                rec["direct"] = {"gains": rd.gains[idx].tolist(), "t": t1 - t0,
                                 "spectral": [direct.intervals(pd, rd, "spectral")["stderr"][n] for n in FOUR_GAINS]}
                pw = p.with_(noise_spectrum=rw.noise_spectrum)
                rec["whittle"] = {"gains": rw.gains[idx].tolist(), "t": t2 - t1, "vaf": rw.vaf_fir}
                for ik in whittle.INTERVAL_KINDS:
                    rec["whittle"][ik] = [whittle.intervals(pw, rw, ik)["stderr"][n] for n in FOUR_GAINS]
                if bound and kind == "output":
                    for bk in ("whittle", "exact"):
                        b = crb.bound(p.as_direct(), true, (f_o, S_o), FOUR_GAINS, kind=bk)
                        rec[f"crb_{bk}"] = [b["sd"][n] for n in FOUR_GAINS]
                fh.write(json.dumps(rec) + "\n")
                fh.flush()
                print(key, seed, round(t1 - t0, 2), round(t2 - t1, 2), flush=True)


def clopper_pearson(k, n, level=0.95):
    a = 1 - level
    lo = scipy.stats.beta.ppf(a / 2, k, n - k + 1) if k > 0 else 0.0
    hi = scipy.stats.beta.ppf(1 - a / 2, k + 1, n - k) if k < n else 1.0
    return float(lo), float(hi)


def analyse(paths):
    rows = [json.loads(line) for p in paths for line in open(p)]
    by = {}
    for r in rows:
        by.setdefault(r["speed"], []).append(r)
    for v, rs in sorted(by.items()):
        truth = np.array(rs[0]["truth"])
        print(f"\n=== {v} m/s, {len(rs)} runs; truth {np.round(truth, 2).tolist()} ({', '.join(FOUR_GAINS)})")
        for m, kinds in (("direct", ("spectral",)), ("whittle", ("fisher", "sandwich"))):
            g = np.array([r[m]["gains"] for r in rs])
            rel = 100 * (g - truth) / np.abs(truth)
            print(f"  {m}: time median {np.median([r[m]['t'] for r in rs]):.2f} s")
            print("    bias %  ", np.round(rel.mean(0), 2))
            print("    sd %    ", np.round(rel.std(0, ddof=1), 2))
            print("    rmse %  ", np.round(np.sqrt(np.mean(rel**2, axis=0)), 2))
            for bk in ("crb_exact", "crb_whittle"):
                if bk in rs[0]:
                    sd_b = np.sqrt(np.mean(np.array([r[bk] for r in rs]) ** 2, axis=0))
                    mse = np.mean((g - truth) ** 2, axis=0)
                    print(f"    {bk} sd % {np.round(100 * sd_b / np.abs(truth), 2).tolist()}  efficiency "
                          f"(bound var / MSE) {np.round(sd_b**2 / mse, 2).tolist()}")
            for kind in kinds:
                se = np.array([r[m][kind] for r in rs])
                hit = np.abs(g - truth) <= 1.959964 * se
                k, n = int(hit.sum()), hit.size
                lo, hi = clopper_pearson(k, n)
                print(f"    {kind:9s} coverage {k}/{n} = {k / n:.3f} [{lo:.3f}, {hi:.3f}]  per gain "
                      f"{np.round(hit.mean(0), 2).tolist()}  se/sd {np.round((se.mean(0) / g.std(0, ddof=1)), 2).tolist()}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", default="3.2,7.4", help="speed groups (m/s), comma-separated")
    ap.add_argument("--seeds", default="0:24", help="seed range a:b")
    ap.add_argument("--remnant", type=float, default=1.0, help="remnant scale (run 105's level: 1)")
    ap.add_argument("--kind", default="torque", choices=["torque", "output"], help="remnant kind")
    ap.add_argument("--smoothing", type=float, default=None, help="Daniell smoothing of the weighting (Hz)")
    ap.add_argument("--bound", action="store_true", help="also the Cramer-Rao bound (output kind: known spectrum)")
    ap.add_argument("--out", default="whittle_study.jsonl", help="JSON lines file (appended)")
    ap.add_argument("--analyse", nargs="+", metavar="FILE", help="analyse JSON lines files instead")
    a = ap.parse_args(argv)
    if a.analyse:
        analyse(a.analyse)
        return 0
    lo, hi = map(int, a.seeds.split(":"))
    run_study([float(s) for s in a.speeds.split(",")], range(lo, hi), a.remnant, a.out, a.kind, a.bound, a.smoothing)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
