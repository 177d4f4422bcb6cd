"""The quasi-static velocity solve alone, at sizes from 1e4 to 1e6 unknowns (issue #19).

    python bench/scaling.py [--sizes 1e4 1e5 1e6] [--systems weld taylor-couette]
                            [--solvers production block-amg] [--json FILE] [--work DIR]

For each system, size and solver, a child process builds the system, solves it once from x = 0
to the production tolerance (relative residual 1e-10, accepted below 1e-9) and reports the time,
the iterations, the true residual and the memory the solve added (peak resident memory during
the solve minus the resident memory before it, read from /proc/self/status after resetting the
peak with /proc/self/clear_refs), per unknown. Benchmarks record figures; they assert nothing.

Systems (built by the core, `schemes/quasi_static/system_export.rs`, through
`stirsph._core.flow_system_of_case`):
* `weld`: cases/paper-validation.toml with its viscosity field at t = 2 s, when the soft layer
  round the pin has formed (mu from 3e5 to 2e8 Pa s, a contrast of about 700). The weld is run
  once at its default dx = 0.5 mm to 2 s (about 80 s; kept in --work); its viscosity is carried
  to the lattice of each size by linear interpolation of ln mu, the tool placed where it is at
  2 s (x0 = 11 mm). At the default dx that is the weld's own system, up to the particles'
  positions (the run's have moved, the lattice's have not).
* `taylor-couette`: cases/verify/taylor-couette-variable-mu.toml (mu = mu1 (r / R1)^-2) with the
  quasi-static scheme and the outer radius at sqrt(1000) R1, so that mu falls by 1e3 across the
  gap. With R2 / R1 = 31.6 the pin is resolved by R1 / dx = 3.3 / 10 particles at 1e5 / 1e6
  unknowns only: at 1e4 unknowns it would be one particle across, so the smallest size of this
  system is 1e5 unknowns (the size list's smaller entries are skipped for it, and say so).

Solvers:
* `production`: the scheme's own solve (`solver.rs`, `ldlt-bicgstab`: BiCGSTAB right-
  preconditioned by the LDL^T of the symmetric part of the scaled system), fresh: no kept
  factorisation, as a solve after the neighbour lists changed.
* `block-amg`: the candidate of issue #19, built here from PyAMG (a well-kept library: `pip
  install pyamg`; not a dependency of the package). The system A = [F Bt; B Cm] (velocities,
  pressures) is preconditioned from the right by the block upper triangular [F Bt; 0 S], with
  F^-1 one V-cycle of smoothed-aggregation AMG on F (2 x 2 nodal blocks, rigid translations as
  near-null space, strength theta 0.1) and S the SIMPLE approximation of the Schur complement,
  Cm - B diag(F)^-1 Bt (it keeps the stabilisation block; the 1/mu weighting comes in through
  diag(F)), inverted by one V-cycle of smoothed aggregation (theta 0.25); GMRES(50) outside.
  Its time is Python-driven (PyAMG's kernels are compiled, the cycle and GMRES are not): its
  iteration counts are the figure that carries over to a compiled implementation.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
CASES = os.path.join(HERE, "..", "cases")
WELD_T = 2.0
WELD_X0 = 0.011  # the pin centre at t = 2 s: x0 7 mm + 2 mm/s x 2 s
TC_CONTRAST = 1000.0
TOL = 1e-10


def status_bytes(key: str) -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key):
                return int(line.split()[1]) * 1024
    raise KeyError(key)


def reset_peak() -> int:
    """Resets the peak resident memory to the current one; returns the current one (bytes)."""
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
    return status_bytes("VmRSS:")


def weld_field(work: str) -> str:
    """The viscosity field of the paper weld at t = 2 s (dx = 0.5 mm), run once and kept."""
    path = os.path.join(work, f"weld_field_t{WELD_T}.npz")
    if os.path.exists(path):
        return path
    import numpy as np
    from stirsph import _core
    from stirsph.case import core_json, load_case

    case = load_case(os.path.join(CASES, "paper-validation.toml"), [])
    t0 = time.perf_counter()
    sim = _core.Simulation(core_json(case))
    sim.advance(WELD_T, 1e9)
    f = sim.fields("workpiece")
    tmp = path + ".tmp.npz"
    np.savez(tmp, x=f["x"], mu=f["mu"])
    os.replace(tmp, path)
    print(f"  the weld to t = {WELD_T} s at dx = 0.5 mm: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return path


def build(system: str, unknowns: float, work: str):
    """(FlowSystem, dx, description) of `system` with about `unknowns` unknowns."""
    import numpy as np
    from stirsph import _core
    from stirsph.case import core_json, load_case

    if system == "weld":
        area = 0.05 * 0.02 - np.pi * 2.5e-3**2
        dx = float((area / (unknowns / 3.0)) ** 0.5)
        case = load_case(os.path.join(CASES, "paper-validation.toml"), [f"particles.dx={dx}", f"tool.x0={WELD_X0}"])
        cj = core_json(case)
        x = _core.flow_system_of_case(cj).arrays()["x"]
        from scipy.interpolate import LinearNDInterpolator, NearestNDInterpolator

        z = np.load(weld_field(work))
        lm = LinearNDInterpolator(z["x"], np.log(z["mu"]))(x)
        out = np.isnan(lm)
        lm[out] = NearestNDInterpolator(z["x"], np.log(z["mu"]))(x[out])
        return _core.flow_system_of_case(cj, np.exp(lm).tolist()), dx, "paper weld, mu of t = 2 s"
    r1 = 2.5e-3
    r2 = r1 * TC_CONTRAST**0.5
    dx = float((np.pi * (r2**2 - r1**2) / (unknowns / 3.0)) ** 0.5)
    case = load_case(os.path.join(CASES, "verify", "taylor-couette-variable-mu.toml"),
                     ["solver.scheme=\"quasi-static\"", f"particles.dx={dx}", f"domain.outer_radius={r2}"])
    return _core.flow_system_of_case(core_json(case)), dx, f"Taylor-Couette, mu ~ r^-2, R2/R1 = {r2 / r1:.1f}"


def block_amg(a: dict):
    """(x, iterations, setup s, solve s) of the block-triangular AMG candidate (module doc)."""
    import numpy as np
    import pyamg
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    n = len(a["rhs"])
    A = sp.csr_matrix((a["data"], a["indices"], a["indptr"]), shape=(n, n))
    b = a["rhs"]
    m = n // 3
    vi = np.sort(np.r_[3 * np.arange(m), 3 * np.arange(m) + 1])
    pi = 3 * np.arange(m) + 2
    t0 = time.perf_counter()
    Av = A[vi]
    F, Bt = Av[:, vi].tocsr(), Av[:, pi].tocsr()
    del Av
    Ap = A[pi]
    B, Cm = Ap[:, vi].tocsr(), Ap[:, pi].tocsr()
    del Ap
    S = (Cm - B @ sp.diags(1.0 / F.diagonal()) @ Bt).tocsr()
    del B, Cm
    near_null = np.kron(np.ones((m, 1)), np.eye(2))
    ml_f = pyamg.smoothed_aggregation_solver(F.tobsr(blocksize=(2, 2)), symmetry="nonsymmetric", B=near_null,
                                             strength=("symmetric", {"theta": 0.1}), max_coarse=300)
    del F
    ml_s = pyamg.smoothed_aggregation_solver(-S, symmetry="nonsymmetric", strength=("symmetric", {"theta": 0.25}),
                                             max_coarse=300)
    del S
    pf, ps = ml_f.aspreconditioner(cycle="V"), ml_s.aspreconditioner(cycle="V")
    setup = time.perf_counter() - t0

    def apply(r):
        yp = -ps.matvec(r[pi])
        y = np.empty(n)
        y[vi] = pf.matvec(r[vi] - Bt @ yp)
        y[pi] = yp
        return y

    its = [0]

    def count(_):
        its[0] += 1

    t1 = time.perf_counter()
    x, _ = spla.gmres(A, b, M=spla.LinearOperator((n, n), matvec=apply), rtol=TOL, restart=50, maxiter=40,
                      callback=count, callback_type="pr_norm")
    return x, its[0], setup, time.perf_counter() - t1, {"complexity_F": ml_f.operator_complexity(),
                                                        "complexity_S": ml_s.operator_complexity(),
                                                        "levels_F": len(ml_f.levels), "levels_S": len(ml_s.levels)}


def child(system: str, unknowns: float, solver: str, work: str) -> dict:
    import numpy as np
    import scipy.sparse as sp

    t0 = time.perf_counter()
    fs, dx, what = build(system, unknowns, work)
    build_s = time.perf_counter() - t0
    n = fs.n
    a = fs.arrays()
    a["indptr"] = a["indptr"].astype(np.int64)
    a["indices"] = a["indices"].astype(np.int64)
    nnz = len(a["data"])
    mu = a["mu"]
    rec = {"system": system, "what": what, "solver": solver, "dx_m": dx, "unknowns": n, "nnz": nnz,
           "nnz_per_row": nnz / n, "mu_contrast": float(mu.max() / mu.min()), "build_s": build_s,
           "matrix_bytes_per_unknown": (nnz * 12 + (n + 1) * 8) / n}
    if solver == "production":
        del a["data"], a["indices"]
        rss0 = reset_peak()
        r = fs.solve("ldlt-bicgstab")
        peak = status_bytes("VmHWM:") - rss0
        x = r["x"]
        rec.update({"setup_s": None, "solve_s": r["wall_s"], "iterations": r["krylov_iterations"],
                    "ldlt_factorisations": r["ldlt_factorisations"], "lu_fallbacks": r["lu_fallbacks"]})
        a = fs.arrays()
    else:
        rss0 = reset_peak()
        x, its, setup, solve, extra = block_amg(a)
        peak = status_bytes("VmHWM:") - rss0
        rec.update({"setup_s": setup, "solve_s": setup + solve, "iterations": its, **extra})
    A = sp.csr_matrix((a["data"], a["indices"].astype(np.int64), a["indptr"].astype(np.int64)), shape=(n, n))
    rec["residual"] = float(np.linalg.norm(a["rhs"] - A @ x) / np.linalg.norm(a["rhs"]))
    rec["solve_memory_bytes"] = peak
    rec["us_per_unknown"] = 1e6 * rec["solve_s"] / n
    rec["solve_bytes_per_unknown"] = peak / n
    return rec


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=float, nargs="+", default=[1e4, 1e5, 1e6], help="unknowns (3 per particle)")
    ap.add_argument("--systems", nargs="+", default=["weld", "taylor-couette"], choices=["weld", "taylor-couette"])
    ap.add_argument("--solvers", nargs="+", default=["production", "block-amg"], choices=["production", "block-amg"])
    ap.add_argument("--json", help="write the records to this file")
    ap.add_argument("--work", default=os.path.join(HERE, ".scaling"), help="where the weld's field is kept")
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(child(args.child[0], float(args.child[1]), args.child[2], args.work)))
        return 0
    os.makedirs(args.work, exist_ok=True)
    if "weld" in args.systems:
        weld_field(args.work)
    records = []
    for system in args.systems:
        for size in args.sizes:
            if system == "taylor-couette" and size < 1e5:
                print(f"{system} at {size:.0e} unknowns: skipped (the pin would be unresolved; module doc)")
                continue
            for solver in args.solvers:
                p = subprocess.run([sys.executable, __file__, "--work", args.work, "--child", system, str(size), solver],
                                   capture_output=True, text=True)
                if p.returncode != 0:
                    tail = (p.stderr.strip().splitlines() or ["(no output)"])[-1]
                    print(f"{system} {size:.0e} {solver}: failed (exit {p.returncode}): {tail}")
                    records.append({"system": system, "unknowns_target": size, "solver": solver,
                                    "failed": f"exit {p.returncode}: {tail}"})
                    continue
                r = json.loads(p.stdout.strip().splitlines()[-1])
                records.append(r)
                setup = f"{r['setup_s']:.2f}" if r["setup_s"] is not None else "-"
                print(f"{system:15s} n={r['unknowns']:8d} {solver:10s} solve {r['solve_s']:8.2f} s (setup {setup}) "
                      f"its {r['iterations']:4d} res {r['residual']:.1e} {r['us_per_unknown']:6.1f} us/unk "
                      f"{r['solve_bytes_per_unknown'] / 1e3:6.2f} KB/unk (matrix {r['matrix_bytes_per_unknown'] / 1e3:.2f})",
                      flush=True)
    if args.json:
        write_json(args.json, records, threads=os.environ.get("RAYON_NUM_THREADS", "all"))
    return 0


def add_child_args(ap, rounds_help: str, reps: int, work_help: str) -> None:
    """The options `iteration_cost.py` and `step_cost.py` share: thread counts, rounds of child
    processes alternating them, calls per timed part, the JSON file, the kept state's folder."""
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--rounds", type=int, default=3, help=rounds_help)
    ap.add_argument("--reps", type=int, default=reps, help="calls per timed part in a child (median)")
    ap.add_argument("--json", help="write the records to this file")
    ap.add_argument("--work", default=os.path.join(HERE, ".scaling"), help=work_help)
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)


def write_json(path: str, records: list, **meta) -> None:
    """Writes the records with the machine, the command and the date to `path`, atomically."""
    meta = {"machine": platform.node(), "cpu": platform.processor(), "cores": os.cpu_count(), **meta,
            "command": " ".join(sys.argv), "date": time.strftime("%Y-%m-%d %H:%M")}
    with open(path + ".tmp", "w") as f:
        json.dump({"meta": meta, "records": records}, f, indent=1)
    os.replace(path + ".tmp", path)


if __name__ == "__main__":
    sys.exit(main())
