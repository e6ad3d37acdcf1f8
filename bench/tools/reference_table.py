#!/usr/bin/env python3
"""The README's reference table from a suite's summary.json (statistics.per_method), so that the
table is regenerated, never retyped:

    python3 bench/tools/reference_table.py results/reference/summary.json

One row per scenario and method: goal rate with its Wilson 95% interval, then each metric's mean
with its 95% bootstrap interval (omitted where the interval is a single value), the collisions
in bold where the mean is at least 0.5.
"""
import json
import sys

METRICS = [("time_s", "time s", 1), ("collisions", "collisions", 2),
           ("wheel_strikes", "wheel strikes", 1), ("hazard_cells_entered", "hazard cells", 1),
           ("vibration_rms", "vibration m/s²", 2), ("recoveries", "recoveries", 2),
           ("score", "BARN", 2), ("map_quality.auc", "map AUC", 3),
           ("map_quality.spearman", "Spearman", 2)]


def cell(metric, digits, bold=False):
    if not metric or metric.get("n", 0) == 0 or metric.get("mean") is None:
        return ""
    mean, (lo, hi) = metric["mean"], metric["mean_ci"]
    text = f"{mean:.{digits}f}"
    if round(lo, digits) != round(hi, digits):
        text += f" [{lo:.{digits}f}, {hi:.{digits}f}]"
    return f"**{text}**" if bold else text


def main(path):
    stats = json.load(open(path))["statistics"]["per_method"]
    header = ["scenario", "method", "goal (95%)"] + [m[1] for m in METRICS]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    last = None
    for row in stats:
        scenario = row["scenario"]
        if scenario == "all":
            continue
        goal = row["goal"]
        lo, hi = goal["wilson"]
        cells = [scenario if scenario != last else "", row["method"],
                 f"{goal['k']}/{goal['n']} ({lo:.2f}-{hi:.2f})"]
        last = scenario
        for key, _, digits in METRICS:
            m = row["metrics"].get(key)
            bold = key == "collisions" and m and m.get("mean") is not None and m["mean"] >= 0.5
            cells.append(cell(m, digits, bold))
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/reference/summary.json")
