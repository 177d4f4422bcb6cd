"""Process windows (issue #17, item 7): ``stirsph sweep`` on a local Dask cluster.

A 2 x 2 sweep of the paper's weld at a coarse spacing and 0.2 s (about 3 s a cell) on a local
cluster of 2 workers: every cell is done, sweep.csv has a row per cell with finite T_max, the
maps decode as PNG, and each cell is bitwise the same run made alone with ``stirsph run`` on as
many threads (``compare_runs``), its sweep.csv figures those of the run alone. A second sweep
keeps all four without running anything. A 1-key sweep then keeps a done cell, resumes one whose
summary says it was interrupted and reports one that fails (exit code 3, the others done).
Bad input is refused with exit code 2 before anything is written.
"""
from __future__ import annotations

import csv
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from matplotlib.image import imread

from stirsph import sweep
from stirsph.case import CaseError, load_schema
from stirsph.cli import main
from stirsph.compare import compare_runs
from stirsph.sweep import LOAD_KEYS, cell_name, heat_input_J_per_mm, parse_grid, tail_means

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "paper-validation.toml"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

#: The paper's weld, coarse and short: 0.2 s at dx = 1.5 mm, no lines, no figures.
SETS = ["particles.dx=1.5e-3", "solver.end_time=0.2", "output.lines=[]",
        "output.mixing_times=[]", "output.figures=false"]
if "output.load_window" in load_schema().keys:  # the loads' window must fit in the 0.2 s
    SETS.append("output.load_window=0.02")
OMEGAS = ["20", "30"]
SPEEDS = ["1e-3", "2e-3"]
GRID = {"tool.angular_velocity": [20.0, 30.0], "tool.travel_speed": [1e-3, 2e-3]}


def _sets(items):
    return [x for s in items for x in ("--set", s)]


def _name(omega: float, speed: float) -> str:
    return f"tool.angular_velocity={omega:g},tool.travel_speed={speed:g}"


def _csv(path: Path) -> list[dict]:
    with path.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def _float(text: str) -> float:
    return float(text) if text.strip() else math.nan


def _alone(out: Path, extra_sets: list[str]) -> subprocess.Popen:
    """``stirsph run`` of the case alone, on one thread as the cells run."""
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    return subprocess.Popen([sys.executable, "-m", "stirsph", "run", str(CASE), "--out", str(out),
                             *_sets(SETS + extra_sets), "--quiet"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """The 2 x 2 sweep (through the CLI) and the four runs made alone (two at a time)."""
    base = tmp_path_factory.mktemp("sweep")
    out = base / "sweep"
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv("RAYON_NUM_THREADS", raising=False)  # the cells then run on 1 thread
        t0 = time.monotonic()
        rc = main(["sweep", str(CASE), "--grid", "tool.angular_velocity=" + ",".join(OMEGAS),
                   "--grid", "tool.travel_speed=" + ",".join(SPEEDS), *_sets(SETS),
                   "--workers", "2", "--out", str(out)])
        wall = time.monotonic() - t0
    alone = {}
    cells = [(w, v) for w in GRID["tool.angular_velocity"] for v in GRID["tool.travel_speed"]]
    for pair in (cells[:2], cells[2:]):
        procs = []
        for w, v in pair:
            folder = base / "alone" / _name(w, v)
            procs.append((folder, _alone(folder, [f"tool.angular_velocity={w!r}",
                                                  f"tool.travel_speed={v!r}"])))
        for folder, proc in procs:
            _, err = proc.communicate()
            assert proc.returncode == 0, err
            alone[folder.name] = folder
    return {"rc": rc, "out": out, "alone": alone, "base": base, "wall": wall}


def test_every_cell_done_with_a_row_each(swept):
    out = swept["out"]
    assert swept["rc"] == 0
    rows = _csv(out / "sweep.csv")
    assert len(rows) == 4
    assert [(float(r["tool.angular_velocity"]), float(r["tool.travel_speed"])) for r in rows] == [
        (20.0, 1e-3), (20.0, 2e-3), (30.0, 1e-3), (30.0, 2e-3)]
    for r in rows:
        assert r["status"] == "done" and r["exit_code"] == "0" and r["action"] == "ran", r
        assert r["folder"] == _name(float(r["tool.angular_velocity"]),
                                    float(r["tool.travel_speed"]))
        assert math.isfinite(_float(r["T_max_C"]))
        for key in ("torque_N_m_per_m", "power_W_per_m", "heat_input_J_per_mm"):
            assert math.isfinite(_float(r[key])), (key, r)
        assert r["melt_reached"] in ("true", "false")
        summary = json.loads((out / r["folder"] / "summary.json").read_text())
        assert summary["status"] == "done" and summary["threads"] == 1


def test_maps_decode_as_png(swept):
    out = swept["out"]
    header = _csv(out / "sweep.csv")[0].keys()
    probes = [c for c in header if c.startswith("T_peak_C_")]
    names = ["T_max_C", "torque_N_m_per_m", "power_W_per_m", "heat_input_J_per_mm", *probes]
    for name in names:
        path = out / f"map_{name}.png"
        assert path.read_bytes()[:8] == PNG_MAGIC, path
        image = imread(path)
        assert image.ndim == 3 and image.shape[0] > 200 and image.shape[1] > 200
    assert sorted(p.name for p in out.glob("map_*.png")) == sorted(f"map_{n}.png" for n in names)


def test_each_cell_is_the_run_made_alone(swept):
    """Bitwise the same results (compare_runs: time series, VTU frames, summary less wall
    times, the resolved case) and the same figures in sweep.csv as the summary of the run
    alone."""
    out, alone = swept["out"], swept["alone"]
    rows = {r["folder"]: r for r in _csv(out / "sweep.csv")}
    assert sorted(rows) == sorted(alone)
    for name, folder in alone.items():
        assert compare_runs(out / name, folder) == [], name
        summary = json.loads((folder / "summary.json").read_text())
        assert float(rows[name]["T_max_C"]) == summary["T_max_C"]
        for key, value in summary.get("loads", {}).items():
            if key in LOAD_KEYS:
                assert float(rows[name][key]) == value, key
        for probe, peak in summary.get("probes", {}).items():
            assert float(rows[name][f"T_peak_C_{probe}"]) == peak["T_peak_C"]


def test_a_second_sweep_keeps_every_cell(swept):
    """Through the Python API: nothing is run (no cluster is started), the folders untouched."""
    out = swept["out"]
    summaries = sorted(out.glob("*/summary.json"))
    assert len(summaries) == 4
    before = {p: p.stat().st_mtime_ns for p in summaries}
    lines: list[str] = []
    t0 = time.monotonic()
    rows = sweep(CASE, GRID, out=out, overrides=SETS, workers=2, log=lines.append)
    elapsed = time.monotonic() - t0
    assert [r["action"] for r in rows] == ["kept"] * 4
    assert all(r["status"] == "done" and r["exit_code"] == 0 for r in rows)
    assert {p: p.stat().st_mtime_ns for p in summaries} == before
    assert not any("Dask" in line for line in lines), lines
    assert elapsed < swept["wall"], (elapsed, swept["wall"])
    first = _csv(out / "sweep.csv")
    assert [r["T_max_C"] for r in first] == [repr(r["T_max_C"]) for r in rows]


def test_a_sweep_resumes_and_reports_a_failed_cell(swept, capsys):
    """One key (line maps): a done cell copied in is kept, one whose summary says interrupted is
    resumed from its checkpoint, and one whose folder is a file fails with its exit code; the
    sweep goes on and ends with exit code 3."""
    base, src = swept["base"], swept["out"]
    out = base / "resume"
    out.mkdir()
    shutil.copytree(src / _name(20.0, 1e-3), out / "tool.angular_velocity=20")
    resumed = out / "tool.angular_velocity=30"
    shutil.copytree(src / _name(30.0, 1e-3), resumed)
    summary = json.loads((resumed / "summary.json").read_text())
    summary["status"] = "interrupted"
    (resumed / "summary.json").write_text(json.dumps(summary))
    (out / "tool.angular_velocity=40").write_text("not a folder\n")
    kept_mtime = (out / "tool.angular_velocity=20" / "summary.json").stat().st_mtime_ns
    capsys.readouterr()
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv("RAYON_NUM_THREADS", raising=False)
        rc = main(["sweep", str(CASE), "--grid", "tool.angular_velocity=20,30,40",
                   *_sets(SETS + ["tool.travel_speed=1e-3"]), "--workers", "2",
                   "--out", str(out)])
    captured = capsys.readouterr()
    assert rc == 3, captured
    rows = {r["folder"]: r for r in _csv(out / "sweep.csv")}
    assert rows["tool.angular_velocity=20"]["action"] == "kept"
    assert rows["tool.angular_velocity=20"]["status"] == "done"
    assert (out / "tool.angular_velocity=20" / "summary.json").stat().st_mtime_ns == kept_mtime
    assert rows["tool.angular_velocity=30"]["action"] == "resumed"
    assert rows["tool.angular_velocity=30"]["status"] == "done"
    assert compare_runs(resumed, swept["alone"][_name(30.0, 1e-3)]) == []
    failed = rows["tool.angular_velocity=40"]
    assert failed["status"] == "failed" and failed["exit_code"] == "1"
    assert "tool.angular_velocity=40" in captured.out and "exit code 1" in captured.out
    assert "Error" in captured.out  # the tail of the cell's stderr (its traceback)
    assert "tool.angular_velocity=40" in captured.err  # the CLI's closing line
    for name in ("T_max_C", "torque_N_m_per_m", "power_W_per_m", "heat_input_J_per_mm"):
        assert imread(out / f"map_{name}.png").ndim == 3


@pytest.mark.parametrize("grid, key", [
    (["tool.angular_velocity"], "tool.angular_velocity"),             # no '='
    (["tool.angular_velocity="], "tool.angular_velocity"),            # no values
    (["tool.angular_velocty=20,30"], "tool.angular_velocty"),         # unknown key
    (["tool.travel_speed=1e-3,1.0"], "tool.travel_speed"),            # refused by the case
    (["solver.scheme=quasi-static,quasi"], "solver.scheme"),          # not one of the choices
    (["tool.angular_velocity=20", "tool.angular_velocity=30"], "tool.angular_velocity"),  # twice
    (["tool.angular_velocity=20,20"], "tool.angular_velocity"),       # the same cell twice
])
def test_bad_input_is_refused_before_anything_runs(grid, key, tmp_path, capsys):
    out = tmp_path / "never"
    rc = main(["sweep", str(CASE), *[x for g in grid for x in ("--grid", g)], *_sets(SETS),
               "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert key in err and "Traceback" not in err, err
    assert not out.exists()


def test_bad_input_through_the_api():
    with pytest.raises(CaseError, match="tool.angular_velocty"):
        sweep(CASE, {"tool.angular_velocty": [20.0]}, overrides=SETS)
    with pytest.raises(CaseError, match="no values"):
        sweep(CASE, {"tool.angular_velocity": []}, overrides=SETS)
    with pytest.raises(CaseError, match="tool.angular_velocity"):
        sweep(CASE, {"tool.angular_velocity": [20.0]},
              overrides=SETS + ["tool.angular_velocity=30"])


def test_grid_values_and_folder_names():
    assert parse_grid(["tool.angular_velocity=20,40", "tool.travel_speed=1e-3,2e-3"]) == {
        "tool.angular_velocity": [20, 40], "tool.travel_speed": [1e-3, 2e-3]}
    assert parse_grid(["thermal.initial_centre=[0.0, 0.01],[0.0, 0.02]"]) == {
        "thermal.initial_centre": [[0.0, 0.01], [0.0, 0.02]]}
    assert cell_name({"tool.angular_velocity": 40.0, "tool.travel_speed": 0.002}) == (
        "tool.angular_velocity=40,tool.travel_speed=0.002")
    odd = cell_name({"name": "a/b c"})
    assert "/" not in odd and " " not in odd and odd != cell_name({"name": "a_b_c"})


def test_loads_from_the_time_series_without_summary_loads(tmp_path):
    """Without the summary's loads: means over the last 10 % of the run's time; the heat input
    from the power, thermal.thickness and the travel speed; empty without a power column."""
    rows = ["t_s,torque_N_m_per_m,power_W_per_m,force_x_N_per_m,force_y_N_per_m"]
    rows += [f"{t},{10 * t},{1000 * t},{-t},{2 * t}" for t in (0.0, 0.5, 0.85, 0.9, 0.95, 1.0)]
    (tmp_path / "timeseries.csv").write_text("\n".join(rows) + "\n")
    case = {"tool": {"travel_speed": 2e-3}, "thermal": {"thickness": 5e-3}}
    got = tail_means(tmp_path, case)
    assert got["torque_N_m_per_m"] == pytest.approx(9.5)
    assert got["power_W_per_m"] == pytest.approx(950.0)
    assert got["force_x_N_per_m"] == pytest.approx(-0.95)
    assert got["heat_input_J_per_mm"] == pytest.approx(950.0 * 5e-3 / 2e-3 / 1000)
    assert heat_input_J_per_mm(950.0, {"tool": {"travel_speed": 0.0},
                                       "thermal": {"thickness": 5e-3}}) is None
    (tmp_path / "timeseries.csv").write_text("t_s,torque_N_m_per_m\n0.0,1.0\n1.0,3.0\n")
    got = tail_means(tmp_path, case)
    assert got["torque_N_m_per_m"] == 3.0
    assert got["power_W_per_m"] is None and got["heat_input_J_per_mm"] is None


def test_importing_the_package_does_not_import_dask():
    code = ("import sys; from stirsph import sweep; assert callable(sweep); "
            "print(sorted(m for m in ('dask', 'distributed') if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    assert result.stdout.strip() == "[]"
