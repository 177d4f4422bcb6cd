"""Throughput of a scheme's step: particle-steps per second at a given size.

    python bench/throughput.py --particles 100000 --threads 1 --json [--scheme quasi-static]

`--scheme` names the scheme timed: `wcsph-verlet` (the default, the paper's explicit step) or
`quasi-static` (the production scheme: its steps include the velocity solves, one every 20 steps
or sooner, so a block of steps is timed whole and the stage profile says how much of it the
solves take, and the step outside the solves per particle is reported apart). The scheme is set on the case explicitly: cases/paper-validation.toml itself runs
the quasi-static scheme since 2026-12-14, and before `--scheme` existed this benchmark timed that
scheme while calling it the explicit step.

Builds the paper-validation plate (50 x 20 mm, pin, clamped walls) with dx chosen so that the
workpiece holds about --particles particles (h = 1.3 dx: about 21 neighbours in 2D), takes a few
warm-up steps, then times --steps steps, --repeats times, and reports the median. The thread count
is set through RAYON_NUM_THREADS in a child process (rayon reads it once per process). Also
reports, measured in the same run, the baseline with the neighbour lists rebuilt every step
(interleaved with the measured blocks), the stage profile over all timed steps (where the time
goes) and the peak resident memory. Benchmarks record figures; they assert nothing.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time


# The quasi-static profile's parts that every step makes (the rest belong to the solves).
STEP_PARTS = ("step_neighbours_s", "heat_s", "sampling_s", "advection_s", "shifting_s")


def time_steps(sim, steps: int, repeats: int) -> list[float]:
    """Seconds per step of `repeats` blocks of `steps` steps."""
    walls = []
    for _ in range(repeats):
        s0 = sim.steps
        t_start = time.perf_counter()
        while sim.steps - s0 < steps:
            # advance() lands exactly on its target; ask for a far target and no wall budget so
            # that it returns after one step, then count the steps taken.
            sim.advance(1.0, 0.0)
        walls.append((time.perf_counter() - t_start) / (sim.steps - s0))
    return walls


def measure(particles: int, steps: int, repeats: int, scheme: str) -> dict:
    from stirsph import _core
    from stirsph.case import core_json, load_case

    here = os.path.dirname(os.path.abspath(__file__))
    case_path = os.path.join(here, "..", "cases", "paper-validation.toml")
    area = 0.05 * 0.02 - 3.14159 * 2.5e-3**2
    dx = (area / particles) ** 0.5
    case = load_case(case_path, [f"particles.dx={dx}", "particles.kernel=\"cubic-spline\"", "solver.end_time=9.0",
                                 f"solver.scheme=\"{scheme}\""])
    sim = _core.Simulation(core_json(case))
    n = sim.summary()["particles"]
    total = n + sim.summary()["tool_particles"] + sim.summary()["wall_particles"]
    walls, base = [], []
    if scheme == "wcsph-verlet":
        # Warm-up: a few steps (the first steps also reorder the particles in cell order).
        dt_guess = 1e-9
        sim.advance(sim.time + dt_guess * 5)
        # Interleave the engine's default (neighbour lists cached with a Verlet skin) and the
        # baseline (lists rebuilt every step) so both see the same machine load.
        for _ in range(repeats):
            sim.set_neighbor_skin(0.0)
            base += time_steps(sim, steps, 1)
            sim.set_neighbor_skin(0.1)
            walls += time_steps(sim, steps, 1)
    else:
        # The first solve was made at construction; a few steps past the start.
        time_steps(sim, 2, 1)
        q0 = sim.summary()["quasi_static"]
        walls = time_steps(sim, steps, repeats)
    per_step = statistics.median(walls)
    summ = sim.summary()
    prof = summ.get("profile_s") or {}
    timed = {}
    if scheme == "quasi-static":
        # Its stage profile (s, summed over the run): solves and steps.
        prof = {k: v for k, v in summ["quasi_static"]["profile"].items() if k.endswith("_s")}
        # The timed steps alone: each part's seconds per step, and the step outside the solves
        # (the parts every step makes: lists, heat, sampling, advection, shifting) per particle.
        q1 = summ["quasi_static"]
        k = steps * repeats
        per = {key: (q1["profile"][key] - q0["profile"][key]) / k for key in prof}
        outside = sum(per[key] for key in STEP_PARTS)
        timed = {
            "timed_solves": q1["solves"] - q0["solves"],
            "timed_krylov_iterations": q1["krylov_iterations"] - q0["krylov_iterations"],
            "timed_seconds_per_step_by_part": per,
            "outside_solves_seconds_per_step": outside,
            "outside_solves_us_per_particle": 1e6 * outside / n,
        }
    tot = sum(prof.values())
    return {
        "scheme": scheme,
        "particles": n,
        "particles_with_boundaries": total,
        "dx_m": dx,
        "steps_timed": steps * repeats,
        "repeats": repeats,
        "seconds_per_step_median": per_step,
        "seconds_per_step_all": walls,
        # The quasi-static blocks differ by their solves (a fresh factorisation costs several
        # times a reused one): the mean is its time per step over the blocks.
        "seconds_per_step_mean": statistics.mean(walls),
        "particle_steps_per_s": n / per_step,
        # The explicit scheme only (the quasi-static step's lists have a fixed skin).
        "baseline_rebuild_every_step_particle_steps_per_s": n / statistics.median(base) if base else None,
        "speedup_over_baseline": statistics.median(base) / per_step if base else None,
        "profile_fraction": {k: v / tot for k, v in prof.items()} if tot > 0 else {},
        "peak_rss_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        **timed,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=100_000)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scheme", choices=("wcsph-verlet", "quasi-static"), default="wcsph-verlet",
                    help="the scheme timed (default: wcsph-verlet, the explicit step)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if not a.child:
        env = dict(os.environ, RAYON_NUM_THREADS=str(a.threads))
        cmd = [sys.executable, os.path.abspath(__file__), "--child", "--particles", str(a.particles), "--steps", str(a.steps), "--repeats", str(a.repeats), "--scheme", a.scheme]
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
        if proc.returncode != 0:
            sys.stderr.write(proc.stderr)
            return proc.returncode
        out = proc.stdout
        res = json.loads(out)
        res.update({"threads": a.threads, "machine": f"{platform.node()} {platform.processor() or platform.machine()} ({os.cpu_count()} cpus)", "command": " ".join(["python", "bench/throughput.py"] + (argv if argv is not None else sys.argv[1:]))})
        if a.json:
            print(json.dumps(res))
        else:
            for k, v in res.items():
                print(f"{k}: {v}")
        return 0
    print(json.dumps(measure(a.particles, a.steps, a.repeats, a.scheme)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
