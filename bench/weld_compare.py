"""Differences between runs of the paper-validation weld, as a markdown table.

    python bench/weld_compare.py --reference runs/bench/qs-1mm run-a run-b ...

For each run folder (written by `stirsph run`, e.g. through bench/weld.py): T_max over the run
(summary.json), the temperature along the lines A-A and B-B at their last time (line_AA.csv,
line_BB.csv; points outside the material are skipped) and the mean over the last second of the
torque, the heat and the tool power (timeseries.csv), each against the reference run: mean and
largest |T - T_ref| along each line, and the relative differences of the loads. Prints the table;
asserts nothing.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os


def read_csv(path: str) -> list[dict]:
    with open(path) as f:
        return list(csv.DictReader(f))


def line_temps(run: str, name: str) -> list[float] | None:
    path = os.path.join(run, f"line_{name}.csv")
    if not os.path.exists(path):
        return None
    rows = read_csv(path)
    t_last = max(float(r["t_s"]) for r in rows)
    return [float(r["T_C"]) if r["T_C"] not in ("", "nan") else math.nan for r in rows if float(r["t_s"]) == t_last]


def last_second_mean(run: str, key: str) -> float:
    rows = read_csv(os.path.join(run, "timeseries.csv"))
    t_end = float(rows[-1]["t_s"])
    vals = [float(r[key]) for r in rows if float(r["t_s"]) >= t_end - 1.0 and r.get(key) not in (None, "")]
    return sum(vals) / len(vals) if vals else math.nan


def describe(run: str) -> dict:
    with open(os.path.join(run, "summary.json")) as f:
        s = json.load(f)
    return {"T_max": s.get("T_max_C"), "AA": line_temps(run, "AA"), "BB": line_temps(run, "BB"),
            "torque": last_second_mean(run, "torque_N_m_per_m"), "heat": last_second_mean(run, "heat_W_per_m"),
            "power": last_second_mean(run, "power_W_per_m"), "wall": s.get("wall_time_s"), "steps": s.get("steps")}


def line_diff(a, b) -> tuple[float, float]:
    if a is None or b is None or len(a) != len(b):
        return math.nan, math.nan
    d = [abs(x - y) for x, y in zip(a, b) if not (math.isnan(x) or math.isnan(y))]
    return (sum(d) / len(d), max(d)) if d else (math.nan, math.nan)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--reference", required=True, help="run folder the others are compared with")
    p.add_argument("--label", action="append", default=[], help="label of each run (in order)")
    p.add_argument("runs", nargs="+")
    a = p.parse_args()
    ref = describe(a.reference)
    print("| run | T_max (C) | A-A mean / max dT (K) | B-B mean / max dT (K) | torque (N m/m) | d torque | heat (W/m) | d heat | wall (s) | steps |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for i, run in enumerate([a.reference] + a.runs):
        d = describe(run)
        label = "reference: " + os.path.basename(run.rstrip("/")) if i == 0 else (a.label[i - 1] if i - 1 < len(a.label) else os.path.basename(run.rstrip("/")))
        aa, bb = line_diff(d["AA"], ref["AA"]), line_diff(d["BB"], ref["BB"])
        rel = lambda k: (d[k] - ref[k]) / abs(ref[k]) if ref[k] else math.nan  # noqa: E731
        print(f"| {label} | {d['T_max']:.1f} | {aa[0]:.1f} / {aa[1]:.1f} | {bb[0]:.1f} / {bb[1]:.1f} | "
              f"{d['torque']:.4g} | {rel('torque'):+.1%} | {d['heat']:.4g} | {rel('heat'):+.1%} | {d['wall'] or math.nan:.0f} | {d['steps']} |")


if __name__ == "__main__":
    main()
