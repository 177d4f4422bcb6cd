"""Peak-temperature zones as a macrograph shows them: for each zone threshold T_k of
``material.zone_thresholds_C`` and each sampling line across the weld (a line of constant x,
such as the paper's B-B), the extent in y of the material whose peak temperature reached T_k,
read off the peak-temperature field gridded at the particles' final positions (the plate is fixed,
so these are plate coordinates; :func:`stirsph.post.fields.grid_field`): from the lowest to the
highest point of the column at x where T_peak >= T_k (the pin's hole, where a line crosses it,
lies inside that extent)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .fields import grid_field


def zone_widths(x: np.ndarray, T_peak_C: np.ndarray, thresholds_C: Sequence[float],
                lines: Sequence[dict], dx: float) -> dict:
    """``{"LINE": {"x_m": x, "zones": {"T_C": {"y_from_m", "y_to_m", "width_m"}}}}`` for each
    line of constant x; a zone the column does not reach has None values."""
    out: dict = {}
    x = np.asarray(x, dtype=float).reshape(-1, 2)
    for line in lines:
        (xa, ya), (xb, yb) = line["start"], line["end"]
        if xa != xb:
            continue
        lo, hi = min(ya, yb), max(ya, yb)
        window = (xa - 2 * dx, xa + 2 * dx, lo, hi)
        X, Y, V = grid_field(x, T_peak_C, dx, window=window, step=dx / 8.0, mask_tool=False)
        j = int(np.argmin(np.abs(X[0] - xa)))
        column, ys = V[:, j], Y[:, j]
        zones = {}
        for T in thresholds_C:
            hot = ys[np.isfinite(column) & (column >= T)]
            if hot.size:
                zones[f"{T:g}"] = {"y_from_m": float(hot.min()), "y_to_m": float(hot.max()),
                                   "width_m": float(hot.max() - hot.min())}
            else:
                zones[f"{T:g}"] = {"y_from_m": None, "y_to_m": None, "width_m": None}
        out[line["name"]] = {"x_m": float(X[0, j]), "zones": zones}
    return out


__all__ = ["zone_widths"]
