"""Run-folder files: atomic writes, CSV, VTU/PVD, checkpoints; and the driver writing a whole run
folder (run, resume, unstable, interrupted) with the stand-in core of conftest.py."""

from __future__ import annotations

import copy
import json
import math
import os
import signal
import types
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from conftest import SMALL_CASE
from stirsph import io as sio
from stirsph import run as R
from stirsph.case import load_case, resolve_case
from stirsph.cli import main
from stirsph.compare import compare_runs


def leftovers(folder):
    """Temporary files left in a folder tree."""
    return [p for p in folder.rglob("*") if p.name.endswith(".tmp") or ".vtu." in p.name]


# ---- atomic writes ---------------------------------------------------------------------------


def test_atomic_write_replaces_and_leaves_no_temp_file(tmp_path):
    path = tmp_path / "sub" / "a.txt"
    sio.atomic_write_text(path, "one")
    sio.atomic_write_text(path, "two")
    assert path.read_text() == "two"
    assert sorted(p.name for p in path.parent.iterdir()) == ["a.txt"]
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask  # as open() would, not mkstemp's 0600


def test_atomic_write_never_leaves_a_partial_file(tmp_path, monkeypatch):
    path = tmp_path / "a.bin"
    sio.atomic_write_bytes(path, b"old contents")

    def broken_fsync(fd):
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="disk full"):
        sio.atomic_write_bytes(path, b"new contents that never land")
    assert path.read_bytes() == b"old contents"
    assert [p.name for p in tmp_path.iterdir()] == ["a.bin"]


# ---- CSV and JSON ----------------------------------------------------------------------------


def test_csv_nan_is_empty_and_round_trips(tmp_path):
    path = tmp_path / "t.csv"
    sio.write_csv(path, ["t_s", "T_C", "label"], [[0.0, math.nan, "viscous"],
                                                  {"t_s": 0.1, "T_C": 25.5}, [np.float64(0.2),
                                                  np.int32(3), None]])
    assert path.read_text() == "t_s,T_C,label\n0.0,,viscous\n0.1,25.5,\n0.2,3,\n"
    header, rows = sio.read_csv(path)
    assert header == ["t_s", "T_C", "label"]
    assert math.isnan(sio.cell_float(rows[0][1])) and sio.cell_float(rows[1][1]) == 25.5
    assert sio.read_csv(tmp_path / "missing.csv") == ([], [])


def test_floats_keep_full_precision(tmp_path):
    x = 0.1 + 0.2
    sio.write_csv(tmp_path / "p.csv", ["x"], [[x]])
    assert float(sio.read_csv(tmp_path / "p.csv")[1][0][0]) == x


def test_json_is_strict(tmp_path):
    sio.write_json(tmp_path / "s.json", {"a": math.nan, "b": np.float32(1.5), "c": np.arange(2),
                                         "d": math.inf})
    assert json.loads((tmp_path / "s.json").read_text()) == {"a": None, "b": 1.5, "c": [0, 1],
                                                             "d": None}


# ---- VTU and PVD -----------------------------------------------------------------------------


def test_vtu_written_and_read_back(tmp_path):
    n = 7
    x = np.random.default_rng(1).random((n, 2))
    data = {"id": np.arange(n, dtype=np.uint64), "T_C": np.linspace(25, 400, n),
            "v": np.ones((n, 2)), "side": np.array([0, 1] * 3 + [0], dtype=np.int32)}
    sio.write_vtu(tmp_path / "f.vtu", x, data)
    mesh = meshio.read(tmp_path / "f.vtu")
    np.testing.assert_allclose(mesh.points[:, :2], x)
    assert np.all(mesh.points[:, 2] == 0)
    assert mesh.cells[0].type == "vertex" and len(mesh.cells[0].data) == n
    np.testing.assert_allclose(mesh.point_data["T_C"], data["T_C"])
    assert mesh.point_data["v"].shape == (n, 3)
    assert mesh.point_data["id"].dtype == np.uint64
    np.testing.assert_array_equal(mesh.point_data["side"], data["side"])
    assert not leftovers(tmp_path)


def test_pvd_series(tmp_path):
    series = sio.VtuSeries(tmp_path, "workpiece")
    for t in (0.0, 0.5, 1.0):
        series.add(t, {"x": np.zeros((3, 2)) + t, "T_C": np.full(3, 25.0 + t)})
    root = ET.parse(tmp_path / "workpiece.pvd").getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    entries = sio.read_pvd(tmp_path / "workpiece.pvd")
    assert entries == [(0.0, "vtu/workpiece_000000.vtu"), (0.5, "vtu/workpiece_000001.vtu"),
                       (1.0, "vtu/workpiece_000002.vtu")]
    for t, rel in entries:
        mesh = meshio.read(tmp_path / rel)
        assert mesh.point_data["T_C"][0] == 25.0 + t
    resumed = sio.VtuSeries(tmp_path, "workpiece")
    resumed.load(0.5)
    assert len(resumed.entries) == 2


def test_pvd_escapes_file_names(tmp_path):
    sio.write_pvd(tmp_path / "a.pvd", [(0.0, 'odd "name" & <x>.vtu')])
    assert sio.read_pvd(tmp_path / "a.pvd") == [(0.0, 'odd "name" & <x>.vtu')]


def test_checkpoint_file_and_its_readable_header(tmp_path):
    sio.write_checkpoint(tmp_path, b"\x00state", {"time_s": 1.5, "steps": 10})
    assert sio.read_checkpoint(tmp_path) == b"\x00state"
    assert json.loads((tmp_path / "checkpoint.json").read_text()) == {"time_s": 1.5, "steps": 10}
    with pytest.raises(FileNotFoundError):
        sio.read_checkpoint(tmp_path / "none")


def test_stale_temporaries_of_a_killed_write_are_removed(tmp_path):
    """The temporary files an atomic write leaves when killed before its rename go; the run's
    own files stay."""
    (tmp_path / "vtu").mkdir()
    stale = [tmp_path / ".timeseries.csv.k2j3.tmp", tmp_path / "vtu" / ".work_000001.vtu.x1.vtu"]
    kept = [tmp_path / "timeseries.csv", tmp_path / "vtu" / "work_000001.vtu"]
    for p in stale + kept:
        p.write_text("x")
    assert sorted(sio.remove_stale_temporaries(tmp_path)) == sorted(stale)
    assert all(p.exists() for p in kept) and not any(p.exists() for p in stale)


# ---- the event schedule ----------------------------------------------------------------------


def test_events_merge_equal_times_and_cover_every_output():
    case = resolve_case(copy.deepcopy(SMALL_CASE))
    events = list(R.events(case))
    times = [e.t for e in events]
    assert times == sorted(set(times))
    assert times[0] == 0.0 and times[-1] == 0.4
    assert [e.t for e in events if e.row] == [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4]
    assert [e.t for e in events if e.frame] == [0.0, 0.2, 0.4]
    assert [e.t for e in events if e.checkpoint] == [0.0, 0.1, 0.2, 0.3, 0.4]
    assert [e.t for e in events if e.mixing] == [0.2]
    assert [e.t for e in events if e.lines] == [0.2, 0.4]
    assert events[-1].end and not any(e.end for e in events[:-1])
    assert [e.t for e in R.events(case, after=0.3)] == [0.35, 0.4]


def test_last_frame_only_when_vtu_interval_is_zero():
    case = resolve_case({"output": {"vtu_interval": 0.0}})
    assert [e.t for e in R.events(case) if e.frame] == [1.0]


# ---- the driver with the stand-in core -------------------------------------------------------


def small_case():
    return resolve_case(copy.deepcopy(SMALL_CASE))


def test_run_writes_the_run_folder(tmp_path, stand_in_core):
    out = tmp_path / "run"
    summary = R.run_case(small_case(), out, progress=False)
    assert summary["status"] == "done"
    for key in ("version", "wall_time_s", "steps", "particles", "dt_limit", "dt_median_s",
                "inertia_scaling", "Re_scaled", "Mach", "T_max_C", "energy_mismatch", "warnings"):
        assert key in summary, key
    assert json.loads((out / "summary.json").read_text())["steps"] == summary["steps"]
    assert load_case(out / "case.resolved.toml") == small_case()

    header, rows = sio.read_csv(out / "timeseries.csv")
    assert header[:8] == list(R.TIMESERIES_COLUMNS)
    assert header[8:] == ["power_W_per_m", "energy_mismatch", "dt_s", "dt_limit"]
    assert [float(r[0]) for r in rows] == [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4]

    header, rows = sio.read_csv(out / "line_A-A.csv")
    assert header == list(R.LINE_COLUMNS)
    assert len(rows) == 2 * 21 and {r[0] for r in rows} == {"0.2", "0.4"}
    inside = [r for r in rows if r[3] == ""]
    assert inside and all(c == "" for r in inside for c in r[3:])

    for name in ("workpiece", "tool"):
        entries = sio.read_pvd(out / f"{name}.pvd")
        assert [t for t, _ in entries] == [0.0, 0.2, 0.4]
        mesh = meshio.read(out / entries[-1][1])
        assert "T_C" in mesh.point_data
    assert not (out / "wall.pvd").exists()  # the stand-in has no wall particles
    combined = sio.read_pvd(out / "particles.pvd", parts=True)
    assert [(t, part) for t, _, part in combined] == [(0.0, 0), (0.0, 1), (0.2, 0), (0.2, 1),
                                                      (0.4, 0), (0.4, 1)]

    figures = sorted(p.name for p in (out / "figures").iterdir())
    assert figures == ["line_A-A.png", "mixing_t0.2s.png", "temperature_end.png",
                       "velocity_end.png"]
    assert (out / "report.html").is_file()
    assert json.loads((out / "checkpoint.json").read_text())["time_s"] == 0.4
    assert "done at t = 0.4 s" in (out / "run.log").read_text()
    assert not leftovers(out)


def test_rerun_replaces_an_earlier_run(tmp_path, stand_in_core):
    out = tmp_path / "run"
    R.run_case(small_case(), out, progress=False)
    (out / "notes.txt").write_text("mine")
    case = small_case()
    case["output"]["lines"] = []
    case["output"]["mixing_times"] = []
    R.run_case(case, out, progress=False)
    assert not (out / "line_A-A.csv").exists()
    assert not (out / "figures" / "mixing_t0.2s.png").exists()
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "run.log").read_text().count("stirsph") == 1


def test_temperature_above_the_solidus_warns(tmp_path, stand_in_core):
    case = small_case()
    case["material"]["T_melt_C"] = 40.0
    summary = R.run_case(case, tmp_path / "hot", progress=False)
    assert any("exceeds material.T_melt_C" in w for w in summary["warnings"])
    assert "WARNING T_max_C" in (tmp_path / "hot" / "run.log").read_text()


def test_unstable_run_keeps_last_good_checkpoint_and_exits_3(tmp_path, stand_in_core,
                                                             write_case, capsys):
    stand_in_core.fail_at = 0.25
    out = tmp_path / "unstable"
    assert main(["run", str(write_case(SMALL_CASE)), "--out", str(out), "--quiet"]) == 3
    err = capsys.readouterr().err
    assert "NaN in T_C of workpiece particle 7" in err and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "unstable" and "particle 7" in summary["diagnosis"]
    assert json.loads((out / "checkpoint.json").read_text())["time_s"] == 0.2
    _, rows = sio.read_csv(out / "timeseries.csv")
    assert [float(r[0]) for r in rows] == [0.0, 0.05, 0.1, 0.15, 0.2, 0.25]
    assert sio.read_pvd(out / "workpiece.pvd")[-1][0] == 0.25


def test_interrupt_then_resume_equals_an_uninterrupted_run(tmp_path, stand_in_core, write_case,
                                                           capsys):
    path = write_case(SMALL_CASE)
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert main(["run", str(path), "--out", str(whole), "--quiet"]) == 0

    stand_in_core.signal_at = 0.23
    assert main(["run", str(path), "--out", str(parts), "--quiet"]) == 130
    assert "continue with `stirsph resume" in capsys.readouterr().err
    stopped = json.loads((parts / "summary.json").read_text())
    assert stopped["status"] == "interrupted" and 0.23 < stopped["t_s"] < 0.4
    assert json.loads((parts / "checkpoint.json").read_text())["time_s"] == stopped["t_s"]
    assert not (parts / "figures" / "temperature_end.png").exists()

    assert main(["resume", str(parts), "--quiet"]) == 0
    for name in ("timeseries.csv", "line_A-A.csv", "workpiece.pvd", "tool.pvd", "particles.pvd"):
        assert (parts / name).read_text() == (whole / name).read_text(), name
    a, b = (json.loads((d / "summary.json").read_text()) for d in (whole, parts))
    assert a["steps"] == b["steps"] and b["status"] == "done"
    assert (parts / "figures" / "temperature_end.png").exists()
    assert "resume 'small' at t = " in (parts / "run.log").read_text()
    assert not leftovers(parts)


def test_resume_after_a_kill_redoes_outputs_past_the_checkpoint(tmp_path, stand_in_core):
    """A run killed after writing outputs past its last checkpoint: resume drops them, redoes
    them from the checkpoint, and ends with the files of an uninterrupted run."""
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    R.run_case(small_case(), whole, progress=False)
    R.run_case(small_case(), killed, progress=False)
    # Put the folder back to its checkpoint at t = 0.2 with the later outputs still present.
    state = json.loads((killed / "checkpoint.bin").read_bytes())
    state["time"], state["steps"] = 0.2, 20
    sio.write_checkpoint(killed, json.dumps(state).encode(), {"time_s": 0.2, "steps": 20})
    assert R.resume(killed, progress=False)["status"] == "done"
    for name in ("timeseries.csv", "line_A-A.csv", "workpiece.pvd"):
        assert (killed / name).read_text() == (whole / name).read_text(), name


# ---- the driver with the compiled core -------------------------------------------------------

#: A few hundred explicit steps of the paper's weld at a coarse spacing (the viscous limit keeps
#: dt near 5e-12 s): checks the driver against the real interface, not the physics.
TINY_CASE = {
    "name": "tiny",
    "solver": {"end_time": 2e-9},
    "particles": {"dx": 1.5e-3},
    "output": {"timeseries_interval": 2.5e-10, "vtu_interval": 1e-9, "checkpoint_interval": 5e-10,
               "mixing_times": [1e-9],
               "lines": [{"name": "A-A", "start": [0.0, 0.01], "end": [0.05, 0.01],
                          "points": 11}]},
}


class Interrupting:
    """Wraps a core Simulation; its ``stop_at_call``-th advance takes one step only (a zero wall
    budget, so the run stops between two events) and sends SIGINT, as a user pressing Ctrl-C."""

    stop_at_call = 5

    def __init__(self, sim):
        self._sim, self._calls = sim, 0

    def __getattr__(self, name):
        return getattr(self._sim, name)

    def advance(self, t_target, max_wall_s=math.inf):
        self._calls += 1
        if self._calls == self.stop_at_call:
            reached = self._sim.advance(t_target, 0.0)
            os.kill(os.getpid(), signal.SIGINT)
            return reached
        return self._sim.advance(t_target, max_wall_s)


def test_real_core_run_interrupt_and_resume(tmp_path, monkeypatch, write_case):
    core = pytest.importorskip("stirsph._core")
    path = write_case(TINY_CASE, "tiny")
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert main(["run", str(path), "--out", str(whole), "--quiet"]) == 0
    summary = json.loads((whole / "summary.json").read_text())
    assert summary["status"] == "done" and summary["steps"] > 0
    assert sorted(p.name for p in (whole / "figures").iterdir()) == [
        "line_A-A.png", "mixing_t1e-09s.png", "peak_temperature_end.png", "temperature_end.png",
        "velocity_end.png"]
    assert [t for t, _ in sio.read_pvd(whole / "wall.pvd")] == [0.0, 1e-9, 2e-9]

    wrapped = types.SimpleNamespace(Simulation=lambda js: Interrupting(core.Simulation(js)),
                                    UnstableError=core.UnstableError)
    monkeypatch.setattr(R, "core", lambda: wrapped)
    assert main(["run", str(path), "--out", str(parts), "--quiet"]) == 130
    monkeypatch.undo()
    assert main(["resume", str(parts), "--quiet"]) == 0
    # The checkpoint holds the whole state exactly (binary): the resumed run's results are the
    # uninterrupted run's, bit for bit (time series, line, VTU frames, figures, summary).
    assert compare_runs(whole, parts) == []
    a, b = (json.loads((d / "summary.json").read_text()) for d in (whole, parts))
    assert a["steps"] == b["steps"]
