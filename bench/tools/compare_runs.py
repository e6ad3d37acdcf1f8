#!/usr/bin/env python3
"""Compares run.json files ignoring the "perf" and "version" blocks.

  bench/tools/compare_runs.py A/run.json B/run.json        one pair
  bench/tools/compare_runs.py DIR_A DIR_B                  every run.json under DIR_A against DIR_B's
Exit 0 when all equal, 1 otherwise (differing keys are printed)."""
import json, os, sys

def load(path):
    with open(path) as f:
        d = json.load(f)
    d.pop("perf", None)
    d.pop("version", None)
    return d

def diff(a, b, where=""):
    if type(a) != type(b):
        return [f"{where}: {a!r} != {b!r}"]
    if isinstance(a, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in one")
            else:
                out += diff(a[k], b[k], f"{where}.{k}")
        return out
    if isinstance(a, list):
        if len(a) != len(b):
            return [f"{where}: length {len(a)} != {len(b)}"]
        out = []
        for i, (x, y) in enumerate(zip(a, b)):
            out += diff(x, y, f"{where}[{i}]")
        return out
    return [] if a == b else [f"{where}: {a!r} != {b!r}"]

def pairs(a, b):
    if os.path.isfile(a):
        return [(a, b)]
    out = []
    for root, _, files in os.walk(a):
        for f in files:
            if f == "run.json":
                p = os.path.join(root, f)
                out.append((p, os.path.join(b, os.path.relpath(p, a))))
    return sorted(out)

ok = True
ps = pairs(sys.argv[1], sys.argv[2])
for pa, pb in ps:
    if not os.path.exists(pb):
        print(f"MISSING {pb}"); ok = False; continue
    d = diff(load(pa), load(pb))
    if d:
        ok = False
        print(f"DIFF {pa} vs {pb}:")
        for line in d[:20]:
            print("   ", line)
    else:
        print(f"same {os.path.relpath(pa, sys.argv[1]) if os.path.isdir(sys.argv[1]) else pa}")
print(f"{len(ps)} run.json compared: {'ALL IDENTICAL' if ok else 'DIFFERENCES'}")
sys.exit(0 if ok else 1)
