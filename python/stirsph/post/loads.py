"""Loads and energy as engineers quote them: means over a window at the end of the run.

The quasi-static scheme solves the flow every few steps; between solves its rows' torque, power
and forces are the last solve's scaled by the heating (``schemes/quasi_static/mod.rs``). The
window means are therefore taken over the solved fields only: each solve seen in the window
(columns ``solve_t_s`` and ``solve_*``, one per distinct solve time) counts once. The heat
generation rate is the ledger's, (heat_J(t1) - heat_J(t0)) / (t1 - t0), exact for the scheme's
integration, and so is the tool's work rate (``tool_work_rate_W_per_m``, from ``work_J``):
between solves the scheme scales the solve's power by the heating, so the solved power's mean
is above it where the material softens between solves (16% on the coarse 1.5-mm weld over
[8.5, 9] s, 2026-12-20). The heat input per unit weld length is power / travel speed (J per m
of weld, per m of thickness), and for the plate's ``thermal.thickness`` in J/mm, the unit of
welding procedure specifications.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

#: (summary key, time-series column of the solved field) of each load.
SOLVED_LOADS = (("torque_N_m_per_m", "solve_torque_N_m_per_m"),
                ("power_W_per_m", "solve_power_W_per_m"),
                ("force_x_N_per_m", "solve_force_x_N_per_m"),
                ("force_y_N_per_m", "solve_force_y_N_per_m"))


def _f(value) -> float:
    """A row's value as a float: numbers as they are, CSV text parsed, empty as NaN (the rows of
    a resumed run up to its checkpoint are read back from timeseries.csv as text)."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return math.nan
    return float(value)


def window_loads(rows: Sequence[Mapping], case: Mapping) -> dict | None:
    """The loads of ``rows`` (time-series rows as mappings) over the last ``output.load_window``
    seconds, None without rows. Keys: ``window_s`` [t0, t1], ``solves`` (distinct solved fields
    averaged), the per-unit-thickness means (``torque_N_m_per_m``, ``power_W_per_m``,
    ``force_x_N_per_m`` traverse, ``force_y_N_per_m`` lateral; ``heat_W_per_m`` and
    ``tool_work_rate_W_per_m`` from the ledger), the same for
    the plate's thickness (``thickness_m``, ``torque_N_m``, ``power_W``, ``force_x_N``,
    ``force_y_N``), the heat input (``heat_input_J_per_m_per_m``, ``heat_input_J_per_mm``;
    absent without travel) and the process parameters as quoted (``rpm``,
    ``travel_speed_mm_per_min``)."""
    if not rows:
        return None
    t1 = _f(rows[-1]["t_s"])
    t0 = max(t1 - float(case["output"]["load_window"]), 0.0)
    window = [r for r in rows if _f(r["t_s"]) >= t0 - 1e-12 * max(abs(t1), 1.0)]
    solves: dict[float, Mapping] = {}
    for r in window:
        key = _f(r.get("solve_t_s", r["t_s"]))
        solves.setdefault(key, r)
    out: dict = {"window_s": [t0, t1], "solves": len(solves)}
    for name, column in SOLVED_LOADS:
        values = [_f(r.get(column, r.get(name))) for r in solves.values()]
        values = [v for v in values if math.isfinite(v)]
        out[name] = sum(values) / len(values) if values else math.nan
    first, last = window[0], window[-1]
    span = _f(last["t_s"]) - _f(first["t_s"])
    # The ledger's rates over the window: heat generated and tool work (between solves the
    # latter is the solve's power scaled by the heating, so it can differ from the solved mean).
    for name, column, rate in (("heat_W_per_m", "heat_J_per_m", "heat_W_per_m"),
                               ("tool_work_rate_W_per_m", "work_J_per_m", "power_W_per_m")):
        if span > 0 and column in last and column in first:
            out[name] = (_f(last[column]) - _f(first[column])) / span
        else:
            out[name] = _f(last.get(rate))
    thickness = float(case["thermal"]["thickness"])
    out["thickness_m"] = thickness
    out["torque_N_m"] = out["torque_N_m_per_m"] * thickness
    out["power_W"] = out["power_W_per_m"] * thickness
    out["force_x_N"] = out["force_x_N_per_m"] * thickness
    out["force_y_N"] = out["force_y_N_per_m"] * thickness
    tool = case["tool"]
    speed = abs(float(tool["travel_speed"]))
    if speed > 0:
        out["heat_input_J_per_m_per_m"] = out["power_W_per_m"] / speed
        out["heat_input_J_per_mm"] = out["power_W"] / speed / 1000.0
    out["rpm"] = float(tool["angular_velocity"]) * 60.0 / (2.0 * math.pi)
    out["travel_speed_mm_per_min"] = float(tool["travel_speed"]) * 1000.0 * 60.0
    return out


__all__ = ["SOLVED_LOADS", "window_loads"]
