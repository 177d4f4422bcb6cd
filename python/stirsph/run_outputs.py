"""What a run writes besides its time series: the sampling lines and the seeded tracers' rows,
the figures of the run folder and the engineer's summary (loads as engineers quote them, probe
peaks, grain size, zones, the pin's wall layer), as the methods of :class:`DriverOutputs`, which
the run driver (:class:`stirsph.run.Driver`) inherits. They read the driver's case, simulation
and recorded rows; the file layout is in `run.py`."""

from __future__ import annotations

import numpy as np

from . import io as sio

LINE_COLUMNS = ("t_s", "x_m", "y_m", "T_C", "vx_m_s", "vy_m_s", "p_Pa", "mu_Pa_s")
SAMPLE_KEYS = LINE_COLUMNS[3:]
LOADS_REVOLUTION = "loads_revolution.csv"
FIGURES = "figures"


def _time_label(t: float) -> str:
    return repr(float(t))


def _line_points(line: dict) -> np.ndarray:
    return np.linspace(np.asarray(line["start"], float), np.asarray(line["end"], float),
                       int(line["points"]))


class DriverOutputs:
    """Lines, tracers, figures and the engineer's summary of a run (mixed into
    :class:`stirsph.run.Driver`)."""

    def _tracer_set(self) -> str:
        """The set whose particles are material points: the quasi-static scheme's passive tracers,
        else the workpiece (the explicit scheme's particles are material points)."""
        return "tracer" if len(self.sim.fields("tracer").get("x", ())) else "workpiece"

    def record_tracers(self, t: float) -> None:
        """A row of each seeded tracer: the material point that started nearest its start point
        (found by its start position x0, so a resumed run follows the same one), its position,
        T there (the SPH interpolation; where that has too little support, a point next to the pin
        at a coarse spacing, the nearest workpiece particle's T: a material point always has one)
        and the strain rate of the nearest workpiece particle."""
        from scipy.spatial import cKDTree

        f = self.sim.fields(self._tracer_set())
        ids = np.asarray(f["id"])
        if self._tracer_ids is None:
            starts = np.array([tr["start"] for tr in self.tracers], dtype=float)
            _, k = cKDTree(np.asarray(f["x0"])).query(starts)
            self._tracer_ids = ids[np.atleast_1d(k)]
        order = np.argsort(ids)
        at = order[np.searchsorted(ids[order], self._tracer_ids)]
        points = np.asarray(f["x"])[at]
        T = np.asarray(self.sim.sample(points)["T_C"], dtype=float)
        w = self.sim.fields("workpiece")
        _, near = cKDTree(np.asarray(w["x"])).query(points)
        near = np.atleast_1d(near)
        rate = np.asarray(w["strain_rate"])[near]
        T = np.where(np.isfinite(T), T, np.asarray(w["T_C"], dtype=float)[near])
        for i in range(len(self.tracers)):
            self.tracer_rows[i].append([t, float(points[i, 0]), float(points[i, 1]), float(T[i]),
                                        float(rate[i])])

    def sample_line(self, i: int) -> None:
        """Samples line ``i`` at the current time and rewrites its CSV."""
        line = self.case["output"]["lines"][i]
        points = _line_points(line)
        values = self.sim.sample(points)
        t = float(self.sim.time)
        cols = [np.asarray(values[k], dtype=float) for k in SAMPLE_KEYS]
        for j, (x, y) in enumerate(points):
            self.lines[i].append([t, float(x), float(y)] + [float(c[j]) for c in cols])
        self.write_line(i)

    def write_line(self, i: int) -> None:
        name = self.case["output"]["lines"][i]["name"]
        sio.write_csv(self.out_dir / f"line_{name}.csv", LINE_COLUMNS, self.lines[i])

    def _tool_drawing(self, t: float) -> dict:
        """Arguments that draw the pin and the boundary particles at time ``t``."""
        tool, kind = self.case["tool"], self.case["domain"]["kind"]
        boundary = [np.asarray(self.sim.fields(s)["x"]).reshape(-1, 2) for s in ("tool", "wall")]
        drawing = {"boundary_x": np.concatenate(boundary), "dx": self.case["particles"]["dx"]}
        if kind not in ("channel", "box"):
            drawing["tool_centre"] = (tool["x0"] + tool["travel_speed"] * t, tool["y0"])
            drawing["tool_radius"] = tool["radius"]
        return drawing

    def mixing_figure(self) -> None:
        """Material points by starting side (tracers where the scheme has them)."""
        from .post.figures import mixing_figure

        t = float(self.sim.time)
        fields = self.sim.fields("tracer")
        if not len(fields.get("x", ())):
            fields = self.sim.fields("workpiece")
        domain = self.case["domain"]
        joint = domain["joint_y"] if domain["kind"] == "fsw-plate" else None
        path = self.out_dir / FIGURES / f"mixing_t{_time_label(t)}s.png"
        tool = self.case["tool"]
        omega, speed = tool["angular_velocity"], tool["travel_speed"]
        # Below the pin its surface moves at +omega R along x: the advancing side where that is
        # the direction of travel.
        advancing_below = (omega > 0) == (speed > 0) if omega and speed and joint is not None \
            else None
        paths = [(tr["name"], np.asarray(rows, dtype=float).reshape(-1, 5)[:, 1:3])
                 for tr, rows in zip(self.tracers, self.tracer_rows)]
        coupling = self.case.get("coupling", {})
        zone = coupling.get("zone_radius") if coupling.get("enabled") else None
        mixing_figure(path, fields["x"], fields["side"], t=t, joint_y=joint, paths=paths,
                      advancing_below=advancing_below, zone_radius=zone, **self._tool_drawing(t))

    def end_figures(self) -> None:
        """The temperature field and the temperature along each line."""
        from .post.figures import line_figure, temperature_figure

        t = float(self.sim.time)
        w = self.sim.fields("workpiece")
        drawing = self._tool_drawing(t)
        figs = self.out_dir / FIGURES
        temperature_figure(figs / "temperature_end.png", w["x"], w["T_C"], t=t, **drawing)
        from .post.fields import strain_rate_figure, velocity_figure

        velocity_figure(figs / "velocity_end.png", w["x"], w["v"], t=t, **drawing)
        if "T_peak_C" in w:
            from .post.fields import peak_temperature_figure

            peak_temperature_figure(figs / "peak_temperature_end.png", w["x"], w["T_peak_C"],
                                    self.case["material"]["zone_thresholds_C"], t=t, **drawing)
        grain = np.asarray(w.get("grain_size_um", ()), dtype=float)
        if grain.size and np.isfinite(grain).sum() >= 3:
            from .post.grain_size import grain_size_figure

            grain_size_figure(figs / "grain_size_end.png", w["x"], grain, t=t, **drawing)
        rate = np.asarray(w.get("strain_rate", ()), dtype=float)
        # Laws that do not depend on the strain rate leave it unset (0) in the explicit scheme.
        if rate.size and (np.isfinite(rate) & (rate > 0)).any():
            strain_rate_figure(figs / "strain_rate_end.png", w["x"], rate, t=t, **drawing)
        for line, rows in zip(self.case["output"]["lines"], self.lines):
            data = np.asarray(rows, dtype=float).reshape(-1, len(LINE_COLUMNS))
            curves = [(tt, data[data[:, 0] == tt, 1:3], data[data[:, 0] == tt, 3])
                      for tt in dict.fromkeys(data[:, 0])]
            line_figure(self.out_dir / FIGURES / f"line_{line['name']}.png", line["name"],
                        line["start"], line["end"], curves)
        if self.probes:
            from .post.thermal_cycles import thermal_cycles_figure

            thermal_cycles_figure(self.out_dir / FIGURES / "thermal_cycles.png", self.probes,
                                  self.probe_rows)

    def engineering_summary(self) -> dict:
        """``loads`` (window means of the solved loads, heat input; :mod:`stirsph.post.loads`)
        and ``probes`` (each probe's peak temperature and its time), ``grain_size`` (the stir-zone
        grain size estimate or why there is none, :mod:`stirsph.post.grain_size`)."""
        from .post.loads import REVOLUTION_COLUMNS, revolution_means, window_loads
        from .post.thermal_cycles import peak

        out: dict = {}
        loads = window_loads(self.rows, self.case)
        if loads is not None:
            out["loads"] = loads
        revolution = revolution_means(self.rows, float(self.case["tool"]["angular_velocity"]))
        if revolution:
            sio.write_csv(self.out_dir / LOADS_REVOLUTION, REVOLUTION_COLUMNS, revolution)
        if self.probes:
            out["probes"] = {p["name"]: peak(rows) for p, rows in zip(self.probes,
                                                                      self.probe_rows)}
        w = self.sim.fields("workpiece")
        from .post.grain_size import grain_size_summary

        out["grain_size"] = grain_size_summary(self.case, w, self.sim.summary().get("strain_history"))
        thresholds = self.case["material"]["zone_thresholds_C"]
        if "T_peak_C" in w and thresholds and len(w["x"]):
            from .post.zones import zone_widths

            out["zones"] = zone_widths(w["x"], w["T_peak_C"], thresholds,
                                       self.case["output"]["lines"], self.case["particles"]["dx"])
        return out

    def pin_wall_layer(self):
        """The pin's wall layer at the end (:mod:`stirsph.post.wall_layer`) of a weld (domain
        fsw-plate) whose last row has the torque; None otherwise."""
        if self.case["domain"]["kind"] != "fsw-plate" or not self.rows:
            return None
        from .post.wall_layer import case_layer

        torque = self.rows[-1].get("torque_N_m_per_m")
        f = self.sim.fields("workpiece")
        try:
            return case_layer(self.case, np.asarray(f["x"]), np.asarray(f["v"]),
                              np.asarray(f["mu"]), np.asarray(f["T_C"]),
                              torque=sio.cell_float(str(torque)), t=float(self.sim.time))
        except (KeyError, ValueError):
            return None
