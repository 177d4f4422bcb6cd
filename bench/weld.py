"""Time to solution of the paper-validation weld (cases/paper-validation.toml), per scheme.

    python bench/weld.py --dx 2e-4 --threads 2 --json runs/bench/weld-0.2mm.json
    python bench/weld.py --dx 5e-4 --end-time 1.0 --scheme quasi-static --scheme wcsph-verlet

Each run is `stirsph run cases/paper-validation.toml` in a child process (RAYON_NUM_THREADS set
there, --set overrides for the scheme, dx and end time), timed from outside; the child's peak
resident memory comes from wait4. From the run's summary.json it reports the step count, the
limit that bound the steps, the quasi-static solve counters and the per-part profile
(neighbour lists, operators and assembly, linear solves, heat, sampling, advection, shifting)
and the explicit scheme's stage profile, and the run's physical results (T_max, torque, heat)
so that runs can be compared. Runs are listed in the order given; the first is the baseline
the others' wall times are divided by. Benchmarks record figures; they assert nothing.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
CASE = os.path.join(HERE, "..", "cases", "paper-validation.toml")


def _num(v: str):
    try:
        return float(v)
    except ValueError:
        return v


def run_one(scheme: str, dx: float, end_time: float, threads: int, out: str, extra: list[str]) -> dict:
    sets = [f"solver.scheme=\"{scheme}\"", f"particles.dx={dx}", f"solver.end_time={end_time}"]
    if end_time < 9.0:
        # The case's lines and mixing figures are at 1, 3, 6 and 9 s.
        sets += ["output.lines=[]", f"output.mixing_times=[{end_time}]"]
    sets += extra
    cmd = [sys.executable, "-m", "stirsph", "run", CASE, "--quiet", "--out", out]
    for s in sets:
        cmd += ["--set", s]
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    output = proc.stdout.read().decode(errors="replace") if proc.stdout else ""
    rc = os.waitstatus_to_exitcode(status)
    rec = {"scheme": scheme, "dx_m": dx, "end_time_s": end_time, "threads": threads, "sets": sets, "exit_code": rc,
           "wall_s": wall, "cpu_user_s": usage.ru_utime, "cpu_sys_s": usage.ru_stime,
           "peak_rss_MiB": usage.ru_maxrss / 1024.0, "command": " ".join(cmd)}
    summary_path = os.path.join(out, "summary.json")
    if rc != 0 or not os.path.exists(summary_path):
        rec["output_tail"] = output[-2000:]
        return rec
    with open(summary_path) as f:
        s = json.load(f)
    keep = ["particles", "steps", "dt_limit_counts", "dt_median_s", "T_max_C", "energy_mismatch", "wall_time_s",
            "profile_s", "quasi_static", "Re_scaled", "inertia_scaling", "warnings"]
    rec["summary"] = {k: s[k] for k in keep if k in s}
    ts = os.path.join(out, "timeseries.csv")
    if os.path.exists(ts):
        with open(ts) as f:
            rows = [r for r in csv.DictReader(f)]
        if rows:
            rec["last_timeseries_row"] = {k: _num(v) for k, v in rows[-1].items()}
    steps = s.get("steps") or 0
    n = s.get("particles") or 0
    if steps and n and wall > 0:
        rec["particle_steps_per_s"] = n * steps / wall
    return rec


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dx", type=float, default=5e-4, help="particle spacing (m)")
    p.add_argument("--end-time", type=float, default=9.0, help="simulated time (s)")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--scheme", action="append", help="scheme to run (repeatable; the first is the baseline)")
    p.add_argument("--set", action="append", default=[], help="extra case override for every run")
    p.add_argument("--out", default=os.path.join("runs", "bench", "weld"), help="folder for the runs")
    p.add_argument("--json", help="write the records here")
    a = p.parse_args()
    schemes = a.scheme or ["quasi-static"]
    machine = {"platform": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version(),
               "load_before": os.getloadavg()}
    recs = []
    for i, scheme in enumerate(schemes):
        out = os.path.join(a.out, f"{i}-{scheme}-dx{a.dx:g}")
        rec = run_one(scheme, a.dx, a.end_time, a.threads, out, a.set)
        recs.append(rec)
        s = rec.get("summary", {})
        print(f"{scheme:14s} dx {a.dx:g} m to t = {a.end_time:g} s, {a.threads} threads: wall {rec['wall_s']:.1f} s "
              f"(exit {rec['exit_code']}), steps {s.get('steps')}, peak RSS {rec['peak_rss_MiB']:.0f} MiB, "
              f"T_max {s.get('T_max_C')}, torque {rec.get('last_timeseries_row', {}).get('torque_N_m_per_m')}", flush=True)
        if "output_tail" in rec:
            print(rec["output_tail"])
    base = recs[0]["wall_s"]
    for r in recs:
        r["wall_over_baseline"] = r["wall_s"] / base
    machine["load_after"] = os.getloadavg()
    doc = {"machine": machine, "runs": recs}
    if a.json:
        os.makedirs(os.path.dirname(os.path.abspath(a.json)), exist_ok=True)
        tmp = a.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(doc, f, indent=1)
        os.replace(tmp, a.json)
    else:
        print(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
