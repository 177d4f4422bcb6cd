"""The shear layer at the pin of a weld, from its last state: is it resolved by the spacing?

A weld's shear concentrates next to the pin, where the material is hottest and softest; where
that layer is thinner than the particle spacing, the particles next to the pin turn well below
the rim speed (an apparent slip). Every weld's summary.json carries these figures
(``pin_wall_layer``, :mod:`stirsph.run`), and the V8-qs report quotes them (its fine-run study,
docs/validation.md: the layer is unresolved at every spacing run, yet it is not what makes that
case's energy residual grow with dx).

With M the torque per unit thickness on a pin of radius R (the time series' last row), the mean
shear stress on the pin is tau_w = |M| / (2 pi R^2) (2D: the moment of a uniform traction on a
circle). A layer of viscosity mu next to the pin shears at tau_w / mu, so the length over which
that gradient changes the velocity by the rim speed U = |omega| R is

    l = U mu / tau_w.

With mu the smallest viscosity among the particles within dx of the pin this is the run's own
wall length l_wall; with mu the viscosity law's floor (reached at the wall once it gets to
T_melt) it is l_floor. The gradient at the wall is resolved only where dx is well below l; the
first particle layer's mean tangential speed, as a fraction of U, says how much of the rim speed
is lost between the tool particles and the first workpiece layer (1 for a resolved no-slip wall).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from .. import io as sio


@dataclasses.dataclass
class WallLayer:
    """The pin's wall layer at the run's last frame (SI units)."""

    t: float
    dx: float
    rim_speed: float
    wall_shear: float
    #: Mean tangential velocity of the first workpiece layer (r - R <= dx) in the tool's frame
    #: of translation, over the rim speed.
    first_layer_speed: float
    #: Smallest viscosity and largest temperature (C) in the first layer.
    mu_first: float
    T_first_C: float
    #: U mu_first / tau_w and U mu_floor / tau_w (nan without a floor).
    l_wall: float
    l_floor: float

    def as_json(self) -> dict:
        """The summary.json entry ``pin_wall_layer`` (SI; lengths in m)."""
        return {"t_s": self.t, "first_layer_speed": self.first_layer_speed,
                "wall_shear_Pa": self.wall_shear, "mu_first_layer_Pa_s": self.mu_first,
                "T_first_layer_max_C": self.T_first_C, "l_wall_m": self.l_wall,
                "dx_over_l_wall": self.dx / self.l_wall if self.l_wall > 0 else math.inf,
                "l_floor_m": self.l_floor if math.isfinite(self.l_floor) else None}

    def text(self) -> str:
        floor = "" if not math.isfinite(self.l_floor) else (
            f", {self.l_floor * 1e3:.3g} mm with the law's floor (dx / l = {self.dx / self.l_floor:.3g})")
        return (f"at t = {self.t:g} s the first particle layer turns at "
                f"{100 * self.first_layer_speed:.0f}% of the rim speed (T up to {self.T_first_C:.1f} C, "
                f"mu down to {self.mu_first:.3g} Pa s); wall shear stress {self.wall_shear:.3g} Pa, "
                f"wall length U mu / tau_w {self.l_wall * 1e3:.3g} mm with the first layer's mu "
                f"(dx / l = {self.dx / self.l_wall:.3g}){floor}")


def layer_from_fields(x: np.ndarray, v: np.ndarray, mu: np.ndarray, T_C: np.ndarray, *,
                      centre, radius: float, omega: float, travel: np.ndarray, dx: float,
                      torque: float, t: float, mu_floor: float | None) -> WallLayer:
    """The :class:`WallLayer` of the workpiece fields ``x``, ``v`` (n x 2), ``mu``, ``T_C`` around a
    pin of ``radius`` at ``centre`` turning at ``omega`` (rad/s) and moving at ``travel`` (m/s),
    with ``torque`` (N m per m) on it."""
    r = np.asarray(x, float)[:, :2] - np.asarray(centre, float)
    rr = np.hypot(r[:, 0], r[:, 1])
    rel = np.asarray(v, float)[:, :2] - np.asarray(travel, float)
    u_t = (r[:, 0] * rel[:, 1] - r[:, 1] * rel[:, 0]) / np.where(rr > 0, rr, 1.0)
    first = (rr > radius) & (rr <= radius + dx)
    if not first.any():
        raise ValueError(f"no workpiece particle within dx = {dx:g} m of the pin (radius {radius:g} m)")
    U = abs(omega) * radius
    tau_w = abs(torque) / (2.0 * math.pi * radius ** 2)
    mu1 = float(np.min(np.asarray(mu)[first]))
    length = (lambda m: U * m / tau_w) if tau_w > 0 else (lambda m: math.inf)
    return WallLayer(
        t=t, dx=dx, rim_speed=U, wall_shear=tau_w,
        first_layer_speed=float(np.mean(u_t[first]) * math.copysign(1.0, omega)) / U,
        mu_first=mu1, T_first_C=float(np.max(np.asarray(T_C)[first])),
        l_wall=length(mu1), l_floor=length(mu_floor) if mu_floor else math.nan)


def wall_layer(run_dir: Path, case: dict) -> WallLayer:
    """The pin's wall layer of the weld run in ``run_dir`` (its last workpiece frame and the last
    time-series row); ``case`` is the resolved case. The tool moves along +x from (x0, y0)."""
    import meshio

    run_dir = Path(run_dir)
    frames = sio.read_pvd(run_dir / "workpiece.pvd")
    if not frames:
        raise FileNotFoundError(f"{run_dir}: no workpiece frame (workpiece.pvd)")
    t, rel = frames[-1]
    m = meshio.read(run_dir / rel)
    header, rows = sio.read_csv(run_dir / "timeseries.csv")
    col = {k: np.array([sio.cell_float(r[header.index(k)]) for r in rows]) for k in ("t_s", "torque_N_m_per_m")}
    i = int(np.argmin(np.abs(col["t_s"] - t)))
    return case_layer(case, m.points, m.point_data["v"], m.point_data["mu"], m.point_data["T_C"],
                      torque=float(col["torque_N_m_per_m"][i]), t=t)


def law_floor(case: dict) -> float | None:
    """The viscosity law's floor (Pa s): mu_min_fraction x A of the linear-temperature law, mu_min
    of the Sheppard-Wright law; None for the others."""
    mat = case["material"]
    law = mat.get("viscosity_law")
    if law == "linear-temperature":
        lt = mat["linear_temperature"]
        return lt["mu_min_fraction"] * lt["A"]
    if law == "sheppard-wright":
        return mat["sheppard_wright"]["mu_min"]
    return None


def case_layer(case: dict, x, v, mu, T_C, *, torque: float, t: float) -> WallLayer:
    """:func:`layer_from_fields` with the tool of the resolved ``case`` at time ``t`` (the pin
    moves along +x from (x0, y0))."""
    tool = case["tool"]
    return layer_from_fields(
        x, v, mu, T_C, centre=(tool["x0"] + tool["travel_speed"] * t, tool["y0"]),
        radius=tool["radius"], omega=tool["angular_velocity"],
        travel=np.array([tool["travel_speed"], 0.0]), dx=case["particles"]["dx"], torque=torque,
        t=t, mu_floor=law_floor(case))
