"""Where and how tightly the quasi-static scheme's heat limit binds the step (issue #19):

    python studies/issue19/heat_limit_binding.py END_S BIN_S [--set section.key=value ...]

Runs `cases/paper-validation.toml` (with the overrides) one step at a time from t = 0 to END_S and
prints, per bin of BIN_S seconds and per binding limit (`dt_limit`: advection or heating), the
number of steps, the median step, the median and largest change of any particle's temperature
in a step (the heat limit asks that none change by more than `heating_dT_max`), and the median
distance from the pin's surface, in dx, of the particle that changed most (the pin centre at
(tool.x0 + tool.travel_speed t, tool.y0)).
"""
from __future__ import annotations

import collections
import sys

import numpy as np

from stirsph import _core
from stirsph.case import core_json, load_case


def main(argv: list[str]) -> None:
    end, width = float(argv[0]), float(argv[1])
    overrides = [a for a in argv[2:] if a != "--set"]
    case = load_case("cases/paper-validation.toml", overrides)
    tool, dx = case["tool"], case["particles"]["dx"]
    sim = _core.Simulation(core_json(case))
    bins: dict = collections.defaultdict(list)
    while sim.time < end:
        t0, before = sim.time, sim.fields("workpiece")
        t_old = dict(zip(np.asarray(before["id"]).tolist(), np.asarray(before["T_C"]).tolist()))
        sim.advance(t0 + 1.0, 0.0)  # one step
        after = sim.fields("workpiece")
        change = np.asarray(after["T_C"]) - np.array([t_old[i] for i in np.asarray(after["id"]).tolist()])
        a = int(np.argmax(np.abs(change)))
        centre = np.array([tool["x0"] + tool["travel_speed"] * sim.time, tool["y0"]])
        depth = (np.linalg.norm(np.asarray(after["x"])[a] - centre) - tool["radius"]) / dx
        bins[(int(t0 / width), sim.diagnostics()["dt_limit"])].append((sim.time - t0, abs(change[a]), depth))
    for (k, limit), rows in sorted(bins.items()):
        r = np.array(rows)
        print(f"t in [{k * width:.2f}, {(k + 1) * width:.2f}) s, {limit:9s}: {len(r):4d} steps, dt median "
              f"{np.median(r[:, 0]) * 1e3:.3f} ms, max |dT| per step median {np.median(r[:, 1]):.2f} K "
              f"(largest {r[:, 1].max():.2f} K), at (r - R) / dx median {np.median(r[:, 2]):.2f}")


if __name__ == "__main__":
    main(sys.argv[1:])
