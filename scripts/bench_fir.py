"""Time the FIR estimate of one run (two outputs): fast methods vs dense least squares.

Usage: ``python scripts/bench_fir.py [--no-dense] [--strict]``. Uses run 105 when
``bikeid_core.config.data_dir()`` holds it, else a synthetic record of the same size.
``--strict`` exits with status 1 when the exact fast method takes more than 20 ms.
"""
import argparse
import sys

from bikeid_core import data, fir


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-dense", action="store_true", help="skip dense least squares")
    parser.add_argument("--strict", action="store_true", help="fail above 20 ms")
    args = parser.parse_args(argv)
    try:
        pre, source = data.preprocess(data.load_run(105)), "run 105"
    except FileNotFoundError:
        pre, source = None, "synthetic record"
    out = fir.bench_fir(pre, repeat=7, dense=not args.no_dense)
    print(f"FIR estimate, two outputs, {out['n_samples']} samples, 1025 lags ({source}):")
    for method in ("exact", "toeplitz", "dense"):
        if method in out:
            extra = (f"  rel. diff to dense {out[f'reldiff_{method}']:.1e}"
                     if f"reldiff_{method}" in out else "")
            print(f"  {method:9s} {1e3 * out[method]:9.1f} ms{extra}")
    if args.strict and out["exact"] > 0.020:
        print("exact method slower than 20 ms", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
