"""Smoke: every case file in cases/ (and cases/verify/) resolves, builds its particle sets and
runs a few steps through the CLI with the real core, writing a run folder with a summary."""
import json
import tomllib
from pathlib import Path

import pytest

pytest.importorskip("stirsph._core")
from stirsph.cli import main  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASES = sorted(p for p in (ROOT / "cases").rglob("*.toml") if p.name != "defaults.toml")


@pytest.mark.parametrize("case", CASES, ids=[str(p.relative_to(ROOT / "cases")) for p in CASES])
def test_case_runs_a_few_steps(case, tmp_path):
    out = tmp_path / "run"
    # A tiny end time (lines and figures at later times are moved to "end" by the override of
    # every output time) keeps this to a few steps at the case's own resolution.
    rc = main(["run", str(case), "--out", str(out), "--quiet", "--set", "solver.max_steps=20",
               "--set", "solver.end_time=1e-12", "--set", "output.mixing_times=[]",
               "--set", "output.lines=[]", "--set", "output.figures=false"])
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] >= 1
    assert summary["particles"] > 0
    for name in ("case.resolved.toml", "timeseries.csv"):
        assert (out / name).exists()
    # A weld's summary carries the pin's wall layer (post/wall_layer.py); after a few steps the
    # first layer still moves slower than the rim, in the pin's sense.
    layer = summary.get("pin_wall_layer")
    if tomllib.loads((out / "case.resolved.toml").read_text())["domain"]["kind"] == "fsw-plate":
        assert layer is not None and layer["wall_shear_Pa"] > 0.0, summary
        assert 0.0 < layer["first_layer_speed"] < 1.0 and layer["l_wall_m"] > 0.0, layer
    else:
        assert layer is None


def test_unstable_run_exits_3_with_a_diagnosis(tmp_path, capsys):
    """Time steps 8 times the viscous limit blow the explicit scheme up: exit 3, a diagnosis
    naming a particle, and a summary that says so."""
    out = tmp_path / "run"
    rc = main(["run", str(ROOT / "cases/paper-validation.toml"), "--out", str(out), "--quiet",
               "--set", 'solver.scheme="wcsph-verlet"',
               "--set", "particles.dx=1e-3", "--set", "solver.cfl_viscous=1.0",
               "--set", "solver.cfl_acoustic=1.0", "--set", "solver.cfl_force=1.0",
               "--set", "output.figures=false", "--set", "output.vtu_interval=0"])
    assert rc == 3
    err = capsys.readouterr().err
    assert "particle id" in err
    assert (out / "checkpoint.bin").exists()


def test_two_lines_at_the_same_time_are_both_written(tmp_path):
    """Regression: every sampling line due at a time gets its CSV (a late-binding generator once
    gave all lines the last line's index)."""
    out = tmp_path / "run"
    lines = ('[{name="AA", start=[0.0, 0.01], end=[0.05, 0.01], points=11, times=["end"]},'
             ' {name="BB", start=[0.025, 0.0], end=[0.025, 0.02], points=11, times=["end"]}]')
    rc = main(["run", str(ROOT / "cases/paper-validation.toml"), "--out", str(out), "--quiet",
               "--set", "particles.dx=1e-3", "--set", "solver.end_time=0.002",
               "--set", "output.mixing_times=[]", "--set", f"output.lines={lines}",
               "--set", "output.figures=false", "--set", "output.vtu_interval=0"])
    assert rc == 0
    for name in ("AA", "BB"):
        text = (out / f"line_{name}.csv").read_text().splitlines()
        assert text[0].startswith("t_s,x_m,y_m,T_C")
        assert len(text) == 1 + 11
