"""What one BiCGSTAB iteration of the quasi-static solve costs, part by part (issue #19).

    python bench/iteration_cost.py [--sizes 1e4] [--threads 1 2] [--rounds 3] [--reps 50]
                                   [--json FILE] [--work DIR]

The weld's system of `bench/scaling.py` (the paper weld's viscosity field of t = 2 s on a lattice
of the size; --work keeps that field, shared with scaling.py) is built once per child process, one
per thread count and round, alternating the thread counts. Each child times, as medians over
--reps calls (`system_export::iteration_cost` in the core):
* `precond`: one application of the LDL^T preconditioner, i.e. a forward and a backward sweep over
  the supernodal factor (faer's kernels, the subtrees of the elimination tree at once,
  `ldlt_sweeps.rs`); an iteration makes two; `top_fraction` is the factor's share swept alone,
  `span_fraction` its share on the critical path (each level's heaviest task and the top);
* `matvec`: one product with A (the block operator); an iteration makes two;
* `stream`: one pass over the factor's values, summed with eight accumulators: what reading
  the factor once costs on this machine, the memory floor of one sweep.
From these, `iteration_floor` = 2 x 2 x stream + 2 x matvec is what an iteration would cost if
the sweeps ran at streaming speed. Benchmarks record figures; they assert nothing.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import scaling  # noqa: E402  (the weld's system, built as scaling.py builds it)


def child(size: float, reps: int, work: str) -> dict:
    fs, dx, what = scaling.build("weld", size, work)
    c = fs.iteration_cost(reps)
    c.update({"unknowns": fs.n, "dx_m": dx, "system": what, "threads": os.environ.get("RAYON_NUM_THREADS", "all")})
    return c


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=float, nargs="+", default=[1e4], help="unknowns (3 per particle)")
    scaling.add_child_args(ap, "children per size and thread count, alternated", 50, "where the weld's field is kept")
    args = ap.parse_args()
    if args.child:
        print(json.dumps(child(float(args.child[0]), int(args.child[1]), args.work)))
        return 0
    os.makedirs(args.work, exist_ok=True)
    scaling.weld_field(args.work)
    records = []
    for size in args.sizes:
        runs: dict[int, list[dict]] = {t: [] for t in args.threads}
        for _ in range(args.rounds):
            for t in args.threads:
                env = dict(os.environ, RAYON_NUM_THREADS=str(t))
                p = subprocess.run([sys.executable, __file__, "--work", args.work, "--child", str(size), str(args.reps)],
                                   capture_output=True, text=True, env=env)
                if p.returncode != 0:
                    tail = (p.stderr.strip().splitlines() or ["(no output)"])[-1]
                    print(f"{size:.0e} unknowns, {t} threads: failed (exit {p.returncode}): {tail}")
                    continue
                runs[t].append(json.loads(p.stdout.strip().splitlines()[-1]))
        for t, rs in runs.items():
            if not rs:
                continue
            med = {k: statistics.median(r[k] for r in rs) for k in ("precond_s", "matvec_s", "stream_s")}
            r0 = rs[0]
            rec = {"unknowns": r0["unknowns"], "threads": t, "rounds": len(rs), "nnz_l": r0["nnz_l"], "blocks": r0["blocks"],
                   "top_fraction": r0.get("top_fraction"), "span_fraction": r0.get("span_fraction"), **med,
                   "iteration_floor_s": 4 * med["stream_s"] + 2 * med["matvec_s"],
                   "iteration_parts_s": 2 * med["precond_s"] + 2 * med["matvec_s"],
                   "sweep_gb_s": 2 * 8 * r0["nnz_l"] / med["precond_s"] / 1e9, "stream_gb_s": 8 * r0["nnz_l"] / med["stream_s"] / 1e9,
                   "all": rs}
            records.append(rec)
            print(f"n={rec['unknowns']:8d} threads {t}: nnz(L) {rec['nnz_l']:.3e} ({100 * (rec['top_fraction'] or 1):.0f}% swept alone, {100 * (rec['span_fraction'] or 1):.0f}% on the critical path), precond {1e3 * med['precond_s']:.2f} ms "
                  f"({rec['sweep_gb_s']:.1f} GB/s over two sweeps), matvec {1e3 * med['matvec_s']:.3f} ms, "
                  f"stream {1e3 * med['stream_s']:.2f} ms ({rec['stream_gb_s']:.1f} GB/s); iteration "
                  f"{1e3 * rec['iteration_parts_s']:.1f} ms against a floor of {1e3 * rec['iteration_floor_s']:.1f} ms", flush=True)
    if args.json:
        scaling.write_json(args.json, records)
    return 0


if __name__ == "__main__":
    sys.exit(main())
