"""V8-qs against the spacing, with the pin's wall layer of each run: how the residual of the
quasi-static energy balance moves with dx, the viscosity floor and the solve interval.

    python studies/v8qs_wall_layer.py [--dx 1e-3 8e-4 ...] [--floor 1e-3 3e-3 1e-2] [--refresh N]
        [--out runs/studies/v8qs]

Runs cases/verify/energy-balance.toml with ``solver.scheme = "quasi-static"`` (the runs of
``stirsph verify energy-balance-qs``) at each spacing and each floor of the viscosity law
(``material.linear_temperature.mu_min_fraction``; 1e-3 is the case's), with ``--refresh N`` a
velocity solve every N steps (``solver.quasi_static.refresh_every``; the default's 20 without
it), then prints one markdown
row per run: heat / (beta x tool work) - 1 over [1, 2] s (V8's metric, signed) and its standard
error from five batches (``cases_energy.batch_standard_error``), the stabilisation's
share of the tool power (``pressure_work.rs``), and the wall layer of the last frame
(:mod:`stirsph.post.wall_layer`): the first layer's speed over the rim speed, the wall
length l = U mu_floor / tau_w and dx / l. Existing run folders are reused (delete them to
rerun). Asserts nothing; the numbers it printed are in docs/validation.md (V8-qs).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from stirsph.case import load_case
from stirsph.run import run_case
from stirsph.verify.base import read_timeseries
from stirsph.verify.cases_energy import EnergyBalanceQS, batch_standard_error, second_half_ratio
from stirsph.post.wall_layer import wall_layer


def row(run_dir: Path, case: dict) -> str:
    ts = read_timeseries(run_dir)
    i, ratio, _ = second_half_ratio(ts, case["material"]["beta"])
    w = slice(i, None)
    s = float(np.mean(ts["stabilisation_power_W_per_m"][w]) / np.mean(ts["power_W_per_m"][w]))
    lay = wall_layer(run_dir, case)
    summary = json.loads((run_dir / "summary.json").read_text())
    return (f"| {case['particles']['dx'] * 1e3:g} | {case['material']['linear_temperature']['mu_min_fraction']:g} "
            f"| {ratio - 1:+.2e} | {batch_standard_error(ts, case['material']['beta']):.1e} | {s:+.2e} | {summary['T_max_C']:.1f} | {100 * lay.first_layer_speed:.0f}% "
            f"| {lay.mu_first:.3g} | {lay.wall_shear:.3g} | {lay.l_floor * 1e3:.3g} | {lay.dx / lay.l_floor:.2f} "
            f"| {summary['quasi_static']['solves']} | {summary['wall_time_s']:.0f} |")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dx", type=float, nargs="+", default=[1e-3, 8e-4, 6.25e-4, 5e-4, 3.5e-4, 2.5e-4])
    p.add_argument("--floor", type=float, nargs="+", default=[1e-3, 3e-3, 1e-2])
    p.add_argument("--refresh", type=int, default=None, help="solver.quasi_static.refresh_every")
    p.add_argument("--out", type=Path, default=Path("runs/studies/v8qs"))
    a = p.parse_args()
    vc = EnergyBalanceQS()
    print("| dx (mm) | floor / A | heat / (beta work) - 1 | batch SE | S / P | T_max (C) | first layer "
          "| mu first layer (Pa s) | tau_w (Pa) | l_floor (mm) | dx / l_floor | solves | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for floor in a.floor:
        for dx in a.dx:
            extra = [] if a.refresh is None else [f"solver.quasi_static.refresh_every={a.refresh}"]
            case = load_case(vc.case_file, list(vc.overrides) + [
                f"particles.dx={dx!r}", f"material.linear_temperature.mu_min_fraction={floor!r}", *extra])
            tag = "" if a.refresh is None else f"-refresh{a.refresh}"
            out = a.out / f"floor{floor:g}-dx{dx:g}{tag}"
            if not (out / "summary.json").is_file():
                run_case(case, out, progress=False, source=vc.case_file)
            print(row(out, case), flush=True)
    sys.stdout.flush()


if __name__ == "__main__":
    main()
