#!/usr/bin/env python3
"""Compares run.json files with their "perf" and "version" blocks removed (wall times and the
build differ between two runs of one scenario and seed; nothing else may).

  compare_runs.py A/run.json B/run.json      two runs
  compare_runs.py DIR_A DIR_B                every run.json under DIR_A with the same path in DIR_B

Prints each differing file with the first differing keys; exit 0 when all are equal, 1 when some
differ or are missing.
"""
import json
import pathlib
import sys


def load(path):
    with open(path) as f:
        run = json.load(f)
    run.pop("perf", None)
    run.pop("version", None)
    return run


def differences(a, b, where="", out=None, limit=10):
    """Paths (dotted) where a and b differ, at most `limit`."""
    out = [] if out is None else out
    if len(out) >= limit:
        return out
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in {'second' if k not in a else 'first'}")
            else:
                differences(a[k], b[k], f"{where}.{k}", out, limit)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: length {len(a)} vs {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            differences(x, y, f"{where}[{i}]", out, limit)
    elif a != b:
        out.append(f"{where}: {a!r} vs {b!r}")
    return out[:limit]


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    a, b = pathlib.Path(argv[1]), pathlib.Path(argv[2])
    pairs = [(a, b)] if a.is_file() else [(p, b / p.relative_to(a)) for p in sorted(a.rglob("run.json"))]
    if not pairs:
        print(f"no run.json under {a}", file=sys.stderr)
        return 1
    bad = 0
    for x, y in pairs:
        if not y.exists():
            print(f"MISSING {y}")
            bad += 1
            continue
        diff = differences(load(x), load(y))
        if diff:
            bad += 1
            print(f"DIFFERS {x} {y}")
            for d in diff:
                print(f"  {d}")
    print(f"{len(pairs) - bad} of {len(pairs)} run.json identical (perf and version aside)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
