"""The run driver: steps the core from output event to output event and writes the run folder.

A run folder holds:

- ``case.resolved.toml``: the case with every key resolved (``stirsph run`` accepts it again);
- ``run.log``: what happened, with times;
- ``timeseries.csv``: one row of ``sim.diagnostics()`` per ``output.timeseries_interval``;
- ``loads_revolution.csv``: the loads and the heat rate averaged over one revolution at every
  row from the first revolution on (from the ledger's time integrals; what a torque sensor with
  a revolution average reads), with every summary;
- ``line_NAME.csv``: the sampling lines, one block of rows per sampling time;
- ``probe_NAME.csv``: each probe of ``output.probes`` (a thermocouple fixed in the plate),
  ``t_s,T_C`` at every time-series row (T_C empty while the point is inside the tool);
- ``tracer_NAME.csv``: each seeded tracer of ``output.tracers`` (the material point that started
  nearest its start point), ``t_s,x_m,y_m,T_C,strain_rate_1_per_s`` at every time-series row,
  its path also drawn over the mixing figures with the advancing and retreating sides named;
- ``particles.pvd``: the ParaView series of every particle set (one block per set: part 0
  workpiece, 1 tool, 2 wall, 3 tracer), and ``workpiece.pvd``, ``tool.pvd``, ``wall.pvd``
  (``tracer.pvd`` where the scheme has tracers) for one set alone; frames in
  ``vtu/SET_NNNNNN.vtu``;
- ``checkpoint.bin``: the last checkpoint, for ``stirsph resume``: the core's whole state and
  caches and the driver's record, in one binary file written atomically (``checkpoint.rs`` of
  the core gives the layout), so that a resumed run's outputs are bitwise those of the
  uninterrupted run; ``checkpoint.json`` is a readable copy of its header (time, steps,
  format, build), read by nothing;
- ``summary.json``: the core's summary, the version, the core's build and thread count (what
  repeats the run bit for bit), the wall time, warnings and the status;
  for a weld (``domain.kind = "fsw-plate"``) that ends, also ``pin_wall_layer``, the shear layer
  at the pin at the end (:mod:`stirsph.post.wall_layer`): ``first_layer_speed`` (mean tangential
  speed of the particles within dx of the pin over the rim speed), ``wall_shear_Pa`` (torque /
  (2 pi R^2)), ``mu_first_layer_Pa_s``, ``T_first_layer_max_C``, ``l_wall_m`` (rim speed x
  that mu / wall shear: where dx is well above it, the wall layer is thinner than the spacing),
  ``dx_over_l_wall`` and ``l_floor_m`` (the same with the viscosity law's floor);
- ``figures/``: ``mixing_t1.0s.png`` etc. at ``output.mixing_times``; at the end the smooth
  fields ``temperature_end.png``, ``velocity_end.png`` and ``strain_rate_end.png`` (near the
  tool), ``peak_temperature_end.png`` (each material point's peak temperature at its final
  position, contours at ``material.zone_thresholds_C``), ``grain_size_end.png`` (the stir-zone
  grain size estimate, where the material has grain-size constants), ``line_NAME.png`` and
  ``thermal_cycles.png`` (the probes);
- ``report.html``: the run at a glance, self-contained (figures embedded; :mod:`stirsph.post.report`),
  rewritten with every summary.

``summary.json`` also quotes the loads as engineers do (``loads``: means over the last
``output.load_window`` of the solved fields, per unit thickness and for the plate's thickness,
the heat input per weld length; :mod:`stirsph.post.loads`) and each probe's peak temperature
and its time (``probes``), and the zones' extents across the weld at each line of constant x
(``zones``, :mod:`stirsph.post.zones`).

VTU layout: each particle set has its own frames (not one file with a ``set`` field), because
the sets carry different fields and sizes; ``particles.pvd`` gathers them as the parts of one
series. Every field of ``sim.fields(SET)`` but ``x`` (the points) is a point field, (n, 2)
vectors padded with z = 0, particles as VTK_VERTEX cells.

Every file is written atomically; the time series and lines are rewritten at each checkpoint
and at the end, so a run killed at any moment leaves valid files.

Same input, same output: a run's results are a function of the case, the core's build and its
thread count, never of the machine's load or of when the driver regains control (the core's
steps do not depend on where ``advance`` returns). A resumed run keeps the outputs up to its
checkpoint and writes the rest as the uninterrupted run would have, bit for bit.
"""

from __future__ import annotations

import importlib
import json
import shutil
import signal
import time as _time
from pathlib import Path

import numpy as np

from . import __version__
from . import io as sio
from .case import CaseError, core_json, load_case, resolved_toml
from .run_outputs import FIGURES, LINE_COLUMNS, LOADS_REVOLUTION, DriverOutputs, _time_label  # noqa: F401
from .run_support import RunLog, StopSignals, progress_bar
from .schedule import Event, events

TIMESERIES_COLUMNS = ("t_s", "T_max_C", "heat_W_per_m", "loss_W_per_m", "stored_J_per_m",
                      "torque_N_m_per_m", "force_x_N_per_m", "force_y_N_per_m")
PROBE_COLUMNS = ("t_s", "T_C")
TRACER_COLUMNS = ("t_s", "x_m", "y_m", "T_C", "strain_rate_1_per_s")
PARTICLE_SETS = ("workpiece", "tool", "wall", "tracer")
ALL_SETS_PVD = "particles.pvd"
RESOLVED_CASE = "case.resolved.toml"
TIMESERIES = "timeseries.csv"
#: The loads averaged over a revolution (:func:`stirsph.post.loads.revolution_means`).
SUMMARY = "summary.json"
REPORT = "report.html"
LOG = "run.log"
#: Wall-clock seconds per call of ``sim.advance``: how often the driver regains control to
#: update the progress bar and notice SIGINT/SIGTERM (the step sequence does not depend on it).
CHUNK_WALL_S = 0.25


class CoreMissing(RuntimeError):
    """The compiled core ``stirsph._core`` cannot be imported."""


def core():
    """The compiled core module; :class:`CoreMissing` with a build hint when it is not built."""
    try:
        return importlib.import_module("stirsph._core")
    except ImportError as e:
        raise CoreMissing(
            f"the compiled core stirsph._core is not available ({e}); build it with "
            "`pip install .` or `maturin develop --release`"
        ) from None


def core_build() -> str | None:
    """The core's build (version + git commit), None for a core that does not say."""
    return getattr(core(), "BUILD", None)


def core_threads() -> int | None:
    """The number of threads the core runs on."""
    threads = getattr(core(), "threads", None)
    return int(threads()) if callable(threads) else None


def new_simulation(case: dict):
    """A core Simulation of a resolved case; a case the core refuses is a :class:`CaseError`."""
    try:
        return core().Simulation(core_json(case))
    except ValueError as e:
        raise CaseError(f"the core refused the case: {e}") from None


# --------------------------------------------------------------------------------------------
# The driver
# --------------------------------------------------------------------------------------------


class Driver(DriverOutputs):
    """Steps ``sim`` through the events of ``case`` and writes the run folder ``out_dir``.

    ``resumed`` is the checkpoint info of a resumed run (None for a fresh one): the outputs
    already in the folder are kept up to the restored time and later ones are redone.
    """

    def __init__(self, case: dict, out_dir: Path, sim, log: RunLog, resumed: dict | None = None):
        self.build, self.threads = core_build(), core_threads()
        self.case, self.out_dir, self.sim, self.log = case, out_dir, sim, log
        self.columns = list(TIMESERIES_COLUMNS)
        self.rows: list[dict] = []
        self.lines: list[list[list[float]]] = [[] for _ in case["output"]["lines"]]
        self.probes: list[dict] = list(case["output"].get("probes", []))
        self.probe_rows: list[list[list[float]]] = [[] for _ in self.probes]
        self.tracers: list[dict] = list(case["output"].get("tracers", []))
        self.tracer_rows: list[list[list[float]]] = [[] for _ in self.tracers]
        self._tracer_ids: np.ndarray | None = None
        self.series = {name: sio.VtuSeries(out_dir, name) for name in PARTICLE_SETS}
        self.warnings: list[str] = []
        self.melt_warned = False
        self.wall_before = 0.0
        self.start_time = float(sim.time)
        self.resumed = resumed is not None
        if resumed is not None:
            self._load(resumed)
        self._t0 = _time.monotonic()
        self._steps0 = int(sim.steps)

    # ---- resuming ----------------------------------------------------------------------------

    def _load(self, info: dict) -> None:
        """Keeps the outputs of the folder up to the restored time."""
        t_c = self.start_time
        header, rows = sio.read_csv(self.out_dir / TIMESERIES)
        if header:
            self.columns = header + [c for c in TIMESERIES_COLUMNS if c not in header]
            self.rows = [dict(zip(header, r)) for r in rows if sio.cell_float(r[0]) <= t_c]
        for i, line in enumerate(self.case["output"]["lines"]):
            _, rows = sio.read_csv(self.out_dir / f"line_{line['name']}.csv")
            self.lines[i] = [[sio.cell_float(c) for c in r] for r in rows
                             if sio.cell_float(r[0]) <= t_c]
        for i, probe in enumerate(self.probes):
            _, rows = sio.read_csv(self.out_dir / f"probe_{probe['name']}.csv")
            self.probe_rows[i] = [[sio.cell_float(c) for c in r] for r in rows
                                  if sio.cell_float(r[0]) <= t_c]
        for i, tracer in enumerate(self.tracers):
            _, rows = sio.read_csv(self.out_dir / f"tracer_{tracer['name']}.csv")
            self.tracer_rows[i] = [[sio.cell_float(c) for c in r] for r in rows
                                   if sio.cell_float(r[0]) <= t_c]
        for series in self.series.values():
            series.load(t_c)
        self.warnings = list(info.get("warnings", []))
        self.melt_warned = bool(info.get("melt_warned", False))
        self.wall_before = float(info.get("wall_time_s", 0.0))

    # ---- events ------------------------------------------------------------------------------

    def record_row(self) -> None:
        """A row of the time series from ``sim.diagnostics()``; warns once above the solidus."""
        row = dict(self.sim.diagnostics())
        self.columns.extend(k for k in row if k not in self.columns)
        self.rows.append(row)
        if self.probes:
            points = np.array([p["position"] for p in self.probes], dtype=float)
            T = np.asarray(self.sim.sample(points)["T_C"], dtype=float)
            t = float(row.get("t_s", self.sim.time))
            for i in range(len(self.probes)):
                self.probe_rows[i].append([t, float(T[i])])
        if self.tracers:
            self.record_tracers(float(row.get("t_s", self.sim.time)))
        T_max, T_melt = row.get("T_max_C"), self.case["material"]["T_melt_C"]
        if T_max is not None and T_max > T_melt:
            self.warn_melt(float(T_max), float(row.get("t_s", self.sim.time)))

    def warn_melt(self, T_max: float, t: float) -> None:
        if not self.melt_warned:
            self.melt_warned = True
            self.warn(f"T_max_C = {T_max:.1f} C exceeds material.T_melt_C = "
                      f"{self.case['material']['T_melt_C']:g} C (first at t = {t:g} s): "
                      "the model has left the solid state it describes")

    def warn(self, message: str) -> None:
        if message not in self.warnings:
            self.warnings.append(message)
            self.log.warning(message)

    def write_frames(self) -> None:
        """A VTU frame of each non-empty particle set."""
        t = float(self.sim.time)
        for name, series in self.series.items():
            fields = self.sim.fields(name)
            if len(fields.get("x", ())):
                series.add(t, fields)
        entries = [(t, f, part) for part, series in enumerate(self.series.values())
                   for t, f in series.entries]
        sio.write_pvd(self.out_dir / ALL_SETS_PVD, sorted(entries, key=lambda e: (e[0], e[2])))

    def flush(self) -> None:
        """Rewrites the time series and the probes (atomically)."""
        sio.write_csv(self.out_dir / TIMESERIES, self.columns, self.rows)
        for probe, rows in zip(self.probes, self.probe_rows):
            sio.write_csv(self.out_dir / f"probe_{probe['name']}.csv", PROBE_COLUMNS, rows)
        for tracer, rows in zip(self.tracers, self.tracer_rows):
            sio.write_csv(self.out_dir / f"tracer_{tracer['name']}.csv", TRACER_COLUMNS, rows)

    def checkpoint(self) -> None:
        """Flushes the outputs, then writes the core's state with the driver's record in it (one
        atomic file: a run killed at any moment has a complete checkpoint whose record matches
        its state)."""
        self.flush()
        info = {"time_s": float(self.sim.time), "steps": int(self.sim.steps),
                "wall_time_s": self.wall_time(), "warnings": self.warnings,
                "melt_warned": self.melt_warned, "version": __version__,
                "threads": self.threads}
        state = self.sim.checkpoint(json.dumps(info))
        header = {"time_s": info["time_s"], "steps": info["steps"], "version": __version__,
                  "build": self.build, "threads": self.threads,
                  "format": getattr(core(), "CHECKPOINT_FORMAT", None)}
        sio.write_checkpoint(self.out_dir, state, header)
        self.log.info(f"checkpoint at t = {self.sim.time:g} s ({self.sim.steps} steps)")

    def wall_time(self) -> float:
        return self.wall_before + (_time.monotonic() - self._t0)

    # ---- figures -----------------------------------------------------------------------------

    # ---- the loop ----------------------------------------------------------------------------

    def _advance(self, t: float, stop: StopSignals, bar, task) -> bool:
        """Steps to ``t``; False when a stop signal arrived first."""
        while True:
            if stop.signum is not None:
                return False
            reached = self.sim.advance(t, CHUNK_WALL_S)
            elapsed = max(_time.monotonic() - self._t0, 1e-9)
            rate = (int(self.sim.steps) - self._steps0) / elapsed
            bar.update(task, completed=float(self.sim.time), rate=f"{rate:,.0f} steps/s")
            if reached:
                return True

    def _handle(self, event: Event) -> None:
        figures = self.case["output"]["figures"]
        if event.row:
            self.record_row()
        if event.frame:
            self.write_frames()
        for i in event.lines:
            self.sample_line(i)
        if event.mixing and figures:
            self.mixing_figure()
        if event.checkpoint:
            self.checkpoint()

    def run(self, progress: bool = True) -> dict:
        """Runs to ``solver.end_time``; returns the summary (``status`` ``"done"``,
        ``"unstable"`` or ``"interrupted"``)."""
        unstable = core().UnstableError
        end = self.case["solver"]["end_time"]
        after = self.start_time if self.resumed else None
        with StopSignals() as stop, progress_bar(progress, end) as bar:
            task = bar.add_task(self.case["name"], total=end, completed=self.start_time, rate="")
            try:
                for event in events(self.case, after):
                    if not self._advance(event.t, stop, bar, task):
                        return self._interrupted(stop.signum)
                    self._handle(event)
            except unstable as e:
                return self._unstable(str(e))
            # Still under the signal handlers: a SIGTERM or SIGINT now (the run has reached its
            # end checkpoint) lets the final figures, report and summary be written.
            return self._done()

    # ---- endings -----------------------------------------------------------------------------

    def summary(self, status: str, **extra) -> dict:
        """``sim.summary()`` with the version, wall time, warnings and status; written to
        summary.json."""
        core_summary = dict(self.sim.summary())
        T_max = core_summary.get("T_max_C")
        if T_max is not None and T_max > self.case["material"]["T_melt_C"]:
            self.warn_melt(float(T_max), float(self.sim.time))
        warnings = list(dict.fromkeys(list(core_summary.pop("warnings", [])) + self.warnings))
        summary = {"version": __version__, "build": self.build, "threads": self.threads,
                   "status": status, "t_s": float(self.sim.time),
                   "wall_time_s": self.wall_time(), **core_summary, "warnings": warnings, **extra}
        sio.write_json(self.out_dir / SUMMARY, summary)
        # report.html: the run at a glance, self-contained (post/report.py); a report that cannot
        # be written is a warning in the log, never a failed run.
        from .post.report import write_report

        try:
            write_report(self.out_dir)
        except Exception as e:  # noqa: BLE001
            self.log.warning(f"report.html not written: {e}")
        return summary

    def _done(self) -> dict:
        self.flush()
        if self.case["output"]["figures"]:
            self.end_figures()
        extra = self.engineering_summary()
        layer = self.pin_wall_layer()
        if layer is not None:
            extra["pin_wall_layer"] = layer.as_json()
            self.log.info(f"pin wall layer: {layer.text()}")
        summary = self.summary("done", **extra)
        self.log.info(f"done at t = {self.sim.time:g} s: {self.sim.steps} steps, "
                      f"{summary['wall_time_s']:.1f} s wall time")
        return summary

    def _unstable(self, diagnosis: str) -> dict:
        """The state is the last good one: its row and frame are written, the last checkpoint
        is kept as it was."""
        self.log.error(f"unstable after t = {self.sim.time:g} s: {diagnosis}")
        t = float(self.sim.time)
        if not self.rows or sio.cell_float(str(self.rows[-1].get("t_s", ""))) < t:
            self.record_row()
        if all(not s.entries or s.entries[-1][0] < t for s in self.series.values()):
            self.write_frames()
        self.flush()
        return self.summary("unstable", diagnosis=diagnosis)

    def _interrupted(self, signum: int) -> dict:
        name = signal.Signals(signum).name
        self.log.warning(f"{name} at t = {self.sim.time:g} s: outputs flushed, checkpoint written")
        self.checkpoint()
        return self.summary("interrupted", signal=name)


# --------------------------------------------------------------------------------------------
# Entry points
# --------------------------------------------------------------------------------------------


def _clear_previous(out_dir: Path) -> None:
    """Removes the files an earlier run wrote in ``out_dir`` (only stirsph's own file names)."""
    for name in (RESOLVED_CASE, LOG, TIMESERIES, SUMMARY, REPORT, sio.CHECKPOINT_BIN,
                 sio.CHECKPOINT_JSON):
        (out_dir / name).unlink(missing_ok=True)
    for pattern in ["line_*.csv", "probe_*.csv", "tracer_*.csv", ALL_SETS_PVD] + [f"{s}.pvd" for s in PARTICLE_SETS]:
        for path in out_dir.glob(pattern):
            path.unlink()
    for s in PARTICLE_SETS:
        for path in (out_dir / "vtu").glob(f"{s}_*.vtu"):
            path.unlink()
    for pattern in ("mixing_t*s.png", "temperature_end.png", "line_*.png", "thermal_cycles.png",
                    "velocity_end.png", "strain_rate_end.png", "peak_temperature_end.png",
                    "grain_size_end.png"):
        for path in (out_dir / FIGURES).glob(pattern):
            path.unlink()
    for folder in (out_dir / "vtu", out_dir / FIGURES):
        if folder.is_dir() and not any(folder.iterdir()):
            shutil.rmtree(folder)


def run_case(case: dict, out_dir: str | Path, progress: bool = True,
             source: str | Path | None = None) -> dict:
    """Runs a resolved case into ``out_dir`` and returns the summary (also in summary.json).

    The core's Simulation is built before anything is written, so a case the core refuses
    (:class:`CaseError`) leaves the disk untouched. An earlier run's files in ``out_dir`` are
    replaced. ``source`` is the case file, named in case.resolved.toml.
    """
    out_dir = Path(out_dir)
    try:
        sim = new_simulation(case)
    except core().UnstableError as e:
        # The first velocity solve failed (e.g. the Picard iteration unconverged at t = 0): no
        # state to keep; the summary names the diagnosis, exit code 3.
        out_dir.mkdir(parents=True, exist_ok=True)
        _clear_previous(out_dir)
        summary = {"status": "unstable", "diagnosis": str(e), "t_s": 0.0, "version": __version__}
        sio.write_json(out_dir / SUMMARY, summary)
        return summary
    out_dir.mkdir(parents=True, exist_ok=True)
    _clear_previous(out_dir)
    sio.atomic_write_text(out_dir / RESOLVED_CASE, resolved_toml(case, __version__, source,
                                                                 core_build(), core_threads()))
    log = RunLog(out_dir / LOG)
    try:
        log.info(f"stirsph {__version__}: run {case['name']!r}"
                 + (f" from {source}" if source else "") + f" into {out_dir}")
        log.info("stages: " + ", ".join(sim.stages()))
        return Driver(case, out_dir, sim, log).run(progress)
    finally:
        log.close()


def resume(run_dir: str | Path, progress: bool = True) -> dict:
    """Continues the run in ``run_dir`` from its last checkpoint to ``solver.end_time`` of its
    case.resolved.toml, keeping the outputs up to the checkpoint and appending the rest.
    :class:`CaseError` when the folder holds no resolved case or no checkpoint."""
    run_dir = Path(run_dir)
    if not (run_dir / RESOLVED_CASE).is_file():
        raise CaseError(f"{run_dir}: not a run folder (no {RESOLVED_CASE})")
    case = load_case(run_dir / RESOLVED_CASE)
    try:
        state = sio.read_checkpoint(run_dir)
    except FileNotFoundError:
        raise CaseError(f"{run_dir}: no {sio.CHECKPOINT_BIN} to resume from") from None
    c = core()
    try:
        sim, record, build = c.Simulation.restore(state)
    except c.CheckpointError as e:
        raise CaseError(f"{run_dir / sio.CHECKPOINT_BIN}: {e}") from None
    info = json.loads(record) if record else {}
    sio.remove_stale_temporaries(run_dir)
    log = RunLog(run_dir / LOG)
    try:
        log.info(f"stirsph {__version__}: resume {case['name']!r} at t = {sim.time:g} s "
                 f"({sim.steps} steps) on {core_threads()} threads")
        driver = Driver(case, run_dir, sim, log, resumed=info)
        if build != driver.build:
            driver.warn(f"resumed by core build {driver.build} from a checkpoint of build {build}: "
                        "the continuation may differ from an uninterrupted run of either build")
        threads = info.get("threads")
        if threads is not None and threads != driver.threads:
            driver.warn(f"resumed on {driver.threads} threads a run that ran on {threads}: the "
                        "continuation is bitwise that of an uninterrupted run only on as many")
        return driver.run(progress)
    finally:
        log.close()


def exit_code(summary: dict) -> int:
    """The CLI's exit code for a run's summary: 0 done, 3 unstable, 128 + signal interrupted."""
    status = summary.get("status")
    if status == "done":
        return 0
    if status == "unstable":
        return 3
    if status == "interrupted":
        return 128 + int(signal.Signals[summary["signal"]])
    return 1


__all__ = ["CoreMissing", "Driver", "Event", "core", "events", "exit_code", "new_simulation",
           "resume", "run_case"]
