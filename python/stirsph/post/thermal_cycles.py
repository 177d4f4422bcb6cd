"""Probes (thermocouples fixed in the plate): their peak temperatures and the thermal-cycle
figure. A probe's rows are (t_s, T_C), T_C NaN while the point is inside the tool or off the
material (the SPH interpolation of ``Simulation.sample``)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from .figures import _new_figure, save_png


def peak(rows: Sequence[Sequence[float]]) -> dict:
    """``{"T_peak_C", "t_peak_s"}`` of a probe's rows (the first time of the highest value);
    None values when it has no finite temperature."""
    best = None
    for t, T in rows:
        if math.isfinite(T) and (best is None or T > best[1]):
            best = (t, T)
    return {"T_peak_C": best[1] if best else None, "t_peak_s": best[0] if best else None}


def thermal_cycles_figure(path: str | Path, probes: Sequence[dict],
                          rows: Sequence[Sequence[Sequence[float]]]) -> Path:
    """T against t of every probe, its peak marked; the legend gives the probe's position."""
    fig = _new_figure(7.0, 4.2)
    ax = fig.add_subplot()
    for probe, data in zip(probes, rows):
        a = np.asarray(data, dtype=float).reshape(-1, 2)
        x, y = (1e3 * float(c) for c in probe["position"])
        (line,) = ax.plot(a[:, 0], a[:, 1], label=f"{probe['name']} ({x:g}, {y:g}) mm")
        p = peak(data)
        if p["T_peak_C"] is not None:
            ax.plot([p["t_peak_s"]], [p["T_peak_C"]], "o", color=line.get_color(), ms=4)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("T (°C)")
    ax.set_title("Thermal cycles at the probes (fixed in the plate); dots: peaks")
    ax.grid(alpha=0.3)
    if probes:
        ax.legend(fontsize=8)
    return save_png(fig, path)


__all__ = ["peak", "thermal_cycles_figure"]
