"""Compare two results/ folders number by number (timings aside).

Usage: python scripts/compare_results.py BEFORE_DIR AFTER_DIR [--rtol 1e-9]

Every numeric leaf of every ``<chapter>.json`` in BEFORE must be in AFTER and agree to
``rtol`` (relative, with an absolute floor of ``rtol`` for values near zero); strings and
booleans must be equal. Keys naming a timing (``elapsed``, ``timing``, ``bench_``, ``_wall``,
``runtime``, ``*time_s``, ``*cpu_s``) are skipped with everything below them. Keys only in AFTER are listed
(new results), not failed. Exit status 1 on any difference.
"""
from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

TIMING = re.compile(r"(elapsed|timing|bench|wall|runtime|time_s$|cpu_s$)", re.I)


def _walk(a, b, path, out, rtol, numbers_only=False):
    if TIMING.search(path.rsplit("/", 1)[-1].split("[")[0]):
        return
    if isinstance(a, dict):
        if not isinstance(b, dict):
            out.append(f"{path}: dict became {type(b).__name__}")
            return
        for k in a:
            if k not in b:
                out.append(f"{path}/{k}: missing after")
            else:
                _walk(a[k], b[k], f"{path}/{k}", out, rtol, numbers_only)
        return
    if isinstance(a, list):
        if not isinstance(b, list) or len(a) != len(b):
            out.append(f"{path}: list of {len(a)} became {type(b).__name__} "
                       f"{len(b) if isinstance(b, list) else ''}")
            return
        for i, (x, y) in enumerate(zip(a, b)):
            _walk(x, y, f"{path}[{i}]", out, rtol, numbers_only)
        return
    if isinstance(a, str) and numbers_only:
        return
    if isinstance(a, bool) or isinstance(a, str) or a is None:
        if a != b:
            out.append(f"{path}: {a!r} -> {b!r}")
        return
    if isinstance(b, bool) or not isinstance(b, (int, float)):
        out.append(f"{path}: {a!r} -> {b!r}")
        return
    if not math.isclose(a, b, rel_tol=rtol, abs_tol=rtol):
        out.append(f"{path}: {a!r} -> {b!r} (rel {abs(a - b) / max(abs(a), 1e-300):.2e})")


def compare(before: Path, after: Path, rtol: float = 1e-9, numbers_only: bool = False) -> list[str]:
    """Return the differences between two results folders (empty list: identical)."""
    out = []
    for f in sorted(before.glob("*.json")):
        g = after / f.name
        if not g.exists():
            out.append(f"{f.name}: missing after")
            continue
        _walk(json.loads(f.read_text()), json.loads(g.read_text()), f.stem, out, rtol, numbers_only)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--rtol", type=float, default=1e-9)
    ap.add_argument("--numbers-only", action="store_true", help="ignore changed strings (prose)")
    args = ap.parse_args(argv)
    diffs = compare(args.before, args.after, args.rtol, args.numbers_only)
    for d in diffs:
        print(d)
    new = sorted(p.name for p in args.after.glob("*.json") if not (args.before / p.name).exists())
    if new:
        print("new results files:", ", ".join(new))
    print(f"{len(diffs)} difference(s)")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
