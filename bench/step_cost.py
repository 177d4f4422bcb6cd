"""What a quasi-static step costs outside the solves, part by part (issue #19).

    python bench/step_cost.py [--to 2.0] [--dx 5e-4] [--kernel NAME] [--threads 1 2] [--rounds 3]
                              [--reps 30] [--json FILE] [--work DIR]

The paper weld (cases/paper-validation.toml, particle spacing --dx, its Gaussian kernel or
--kernel, e.g. `cubic-spline` as `bench/throughput.py` runs it) is run once to t = --to and
its checkpoint kept in --work (remade when this build cannot read it). Children restore it, one
per thread count and round, alternating the thread counts, and time as medians over --reps calls
(`schemes/quasi_static/step_cost.rs` in the core):
* `lists`: the step's neighbour lists, as a rebuild makes them (a step rebuilds them when a
  particle has moved half the skin: at 0.5 mm, about two steps in three);
* `pair_weights`: the step's kernel weights, one kernel evaluation per listed workpiece pair;
* `heat_substep`: one sub-step of the heat (conduction over the stored coefficients, losses);
* `gather`: one pass reading the neighbour's position for every listed pair: the memory floor of
  a loop over the pairs.
Each is also given per listed pair (ns) and per particle (us). And the heat's sub-step limit
(cfl_thermal h^2 rho c_p / k) against conduction's own bound 1 / max_a d_a, d_a = |sum_b kappa_ab|
/ c_p, up to which an explicit sub-step is stable and a convex average of the neighbours.
Benchmarks record figures; they assert nothing.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
CASE = os.path.join(HERE, "..", "cases", "paper-validation.toml")
sys.path.insert(0, HERE)
from scaling import add_child_args, write_json  # noqa: E402

PARTS = ["lists_s", "pair_weights_s", "heat_substep_s", "gather_s"]


def state_path(work: str, to: float, dx: float, kernel: str | None = None) -> str:
    tag = f"_{kernel}" if kernel else ""
    return os.path.join(work, f"weld_state_dx{dx:g}_t{to:g}{tag}.bin")


def make_state(work: str, to: float, dx: float, kernel: str | None = None) -> str:
    """The weld's checkpoint at t = `to`, made once and kept (remade if this build cannot read it)."""
    from stirsph import _core
    from stirsph.case import core_json, load_case

    path = state_path(work, to, dx, kernel)
    if os.path.exists(path):
        try:
            with open(path, "rb") as f:
                _core.Simulation.restore(f.read())
            return path
        except Exception as e:  # a checkpoint of another build: make it again
            print(f"  {path}: {e}; making it again", file=sys.stderr)
    case = load_case(CASE, [f"particles.dx={dx}"] + ([f'particles.kernel="{kernel}"'] if kernel else []))
    t0 = time.perf_counter()
    sim = _core.Simulation(core_json(case))
    sim.advance(to, 1e9)
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(sim.checkpoint())
    os.replace(tmp, path)
    print(f"  the weld to t = {to} s at dx = {dx} m: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return path


def child(path: str, reps: int) -> dict:
    from stirsph import _core

    with open(path, "rb") as f:
        sim, _, _ = _core.Simulation.restore(f.read())
    c = sim.step_cost(reps)
    c["threads"] = os.environ.get("RAYON_NUM_THREADS", "all")
    return c


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--to", type=float, default=2.0, help="weld time of the timed state (s)")
    ap.add_argument("--dx", type=float, default=5e-4, help="particle spacing (m)")
    ap.add_argument("--kernel", help="the particles' kernel (default: the case's, the Gaussian)")
    add_child_args(ap, "children per thread count, alternated", 30, "where the weld's state is kept")
    args = ap.parse_args()
    if args.child:
        print(json.dumps(child(args.child[0], int(args.child[1]))))
        return 0
    os.makedirs(args.work, exist_ok=True)
    path = make_state(args.work, args.to, args.dx, args.kernel)
    runs: dict[int, list[dict]] = {t: [] for t in args.threads}
    for _ in range(args.rounds):
        for t in args.threads:
            env = dict(os.environ, RAYON_NUM_THREADS=str(t))
            p = subprocess.run([sys.executable, __file__, "--child", path, str(args.reps)], env=env, capture_output=True, text=True)
            if p.returncode != 0:
                print(p.stderr, file=sys.stderr)
                return p.returncode
            runs[t].append(json.loads(p.stdout.strip().splitlines()[-1]))
    records = []
    for t, rs in runs.items():
        rec = {k: rs[0][k] for k in ("particles", "pairs", "support_pairs", "heat_dt_limit_s", "heat_dt_gershgorin_s") if k in rs[0]}
        rec.update({"threads": t, "to_s": args.to, "dx_m": args.dx, "kernel": args.kernel or "case", "rounds": rs})
        for k in PARTS:
            m = statistics.median(r[k] for r in rs)
            rec[k] = m
            rec[k[:-2] + "_ns_per_pair"] = 1e9 * m / rec["pairs"]
            rec[k[:-2] + "_us_per_particle"] = 1e6 * m / rec["particles"]
        records.append(rec)
        print(
            f"{rec['particles']} particles, {rec['pairs']} listed pairs ({rec['support_pairs']} in the support), {t} threads: "
            + ", ".join(f"{k[:-2]} {1e3 * rec[k]:.3f} ms ({rec[k[:-2] + '_ns_per_pair']:.1f} ns/pair)" for k in PARTS),
            flush=True,
        )
        if "heat_dt_gershgorin_s" in rec:
            print(f"  heat sub-step limit {1e3 * rec['heat_dt_limit_s']:.4f} ms, conduction's own bound (1 / max_a d_a) "
                  f"{1e3 * rec['heat_dt_gershgorin_s']:.4f} ms ({rec['heat_dt_gershgorin_s'] / rec['heat_dt_limit_s']:.2f} times)", flush=True)
    if args.json:
        write_json(args.json, records)
    return 0


if __name__ == "__main__":
    sys.exit(main())
