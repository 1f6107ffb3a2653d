"""The adequacy checks' false alarms and power on synthetic runs like run 105 (seeded; issue 23).

    python scripts/adequacy_study.py --matched 40 --mismatched 20 --seed 1000 --out adequacy_study.json

Matched truth: run 105's direct four-gain fit (``design.adequacy.matched_truth``) with run 105's
torque remnant; mismatched truths: the riders with f_c 1.7 / 2.8 Hz or a 30 / 45 ms delay
closest to run 105's (continuation). Prints per check the fraction of runs it flags and the
fraction of runs the verdict flags (any adequacy flag). The thresholds of ``ident.adequacy``
were calibrated on seeds 0-59 (halves, input-residual) and 0-39 (rider parameters, contrast);
measure on other seeds (default 1000) for an honest false-alarm rate.
"""
from __future__ import annotations

import argparse
import json

from bikeid_core.design import adequacy
from bikeid_core.files import write_text
from bikeid_core.ident import synthetic

TRUTHS = {"matched": {}, "f_c 1.7 Hz": {"truth_f_c": 1.7}, "f_c 2.8 Hz": {"truth_f_c": 2.8},
          "delay 30 ms": {"truth_tau_d": 0.03}, "delay 45 ms": {"truth_tau_d": 0.045}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--matched", type=int, default=40)
    ap.add_argument("--mismatched", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    tm = synthetic.torque_remnant_model()
    out = {}
    for label, kw in TRUTHS.items():
        n = args.matched if label == "matched" else args.mismatched
        s = adequacy.check_study(n, seed=args.seed, torque_model=tm, **kw)
        out[label] = s
        rates = ", ".join(f"{k} {c['n_failed']}/{n}" for k, c in s["checks"].items())
        print(f"{label}: {rates}; verdict {s['n_flagged']}/{n} ({s['time_s']:.0f} s)", flush=True)
    if args.out:
        write_text(args.out, json.dumps(out, indent=1, default=float) + "\n", overwrite=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
