"""Runs that repeat and resume exactly (issue #15), with the compiled core, both schemes.

- The same case twice, the second time with busy-loop processes competing for the cores:
  bitwise equal results (``stirsph compare``: time series, lines, VTU frames, figures, summary
  less its wall times).
- Stopped by SIGTERM at three different moments (between steps, inside an event interval) and
  resumed: bitwise equal to the uninterrupted run.
- Killed by SIGKILL at ten moments drawn with a fixed seed (during steps, output writes and
  checkpoint writes alike) and resumed each time: bitwise equal at the end.
- A checkpoint this build cannot read exactly (the JSON of format 1, another format number, a
  truncated file) is refused with exit code 2 and a message that says why.
- The same case on 1 and 2 threads: bitwise equal (measured so at these sizes; the default
  weld's figures are in docs/model.md).
"""
from __future__ import annotations

import json
import math
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import tomli_w

core = pytest.importorskip("stirsph._core")
from stirsph import run as R  # noqa: E402
from stirsph.cli import main  # noqa: E402
from stirsph.compare import compare_runs  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

#: The paper's weld with the production scheme at a coarse spacing: 0.4 s with a solve every
#: 20 steps, checkpoints every 0.1 s, one line and a mixing figure.
QS_SETS = ["particles.dx=1.25e-3", "solver.end_time=0.4", "output.checkpoint_interval=0.1",
           "output.timeseries_interval=0.02", "output.vtu_interval=0.2",
           "output.mixing_times=[0.2]",
           'output.tracers=[{name = "t1", start = [0.007, 0.007]}]',
           'output.lines=[{name = "A-A", start = [0.0, 0.015], end = [0.06, 0.015], points = 13, '
           'times = [0.2, "end"]}]']

#: The explicit scheme (the defaults) on the default plate: about a thousand steps.
EXPLICIT_CASE = {
    "name": "tiny-explicit",
    "solver": {"end_time": 6e-9},
    "particles": {"dx": 1.5e-3},
    "output": {"timeseries_interval": 5e-10, "vtu_interval": 3e-9, "checkpoint_interval": 1e-9,
               "mixing_times": [3e-9],
               "lines": [{"name": "A-A", "start": [0.0, 0.01], "end": [0.05, 0.01],
                          "points": 11}]},
}


def _sets(args: list[str]) -> list[str]:
    return [x for s in args for x in ("--set", s)]


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    """{scheme: (case file, --set arguments, reference run folder)}: each reference run made
    once, uninterrupted, in this process."""
    d = tmp_path_factory.mktemp("cases")
    qs = ROOT / "cases" / "paper-validation.toml"
    explicit = d / "explicit.toml"
    explicit.write_text(tomli_w.dumps(EXPLICIT_CASE), encoding="utf-8")
    out = {}
    for scheme, path, sets in (("quasi-static", qs, _sets(QS_SETS)), ("wcsph-verlet", explicit, [])):
        ref = d / f"ref-{scheme}"
        assert main(["run", str(path), "--out", str(ref), "--quiet", *sets]) == 0
        out[scheme] = (path, sets, ref)
    return out


SCHEMES = ["quasi-static", "wcsph-verlet"]


def test_the_schemes_are_the_ones_named(cases):
    for scheme, (_, _, ref) in cases.items():
        text = (ref / "case.resolved.toml").read_text()
        assert f'scheme = "{scheme}"' in text, scheme


@pytest.mark.parametrize("scheme", SCHEMES)
def test_same_case_twice_is_bitwise_equal_on_a_loaded_machine(cases, tmp_path, scheme):
    path, sets, ref = cases[scheme]
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        out = tmp_path / "loaded"
        assert main(["run", str(path), "--out", str(out), "--quiet", *sets]) == 0
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    assert compare_runs(ref, out) == []


class _Stopping:
    """A core Simulation whose ``stop_at_call``-th advance takes one step only (a zero wall
    budget: the run stops inside an event interval) and then sends this process SIGTERM. The
    other calls run to their target whatever the wall time (the run's own calls stop after
    CHUNK_WALL_S), so that the k-th call is the k-th event interval on a loaded machine too: with
    the wall budget, two of the three stops once fell at the same moment under a load of 5."""

    def __init__(self, sim, stop_at_call: int):
        self._sim, self._calls, self._stop = sim, 0, stop_at_call

    def __getattr__(self, name):
        return getattr(self._sim, name)

    def advance(self, t_target, max_wall_s=math.inf):
        self._calls += 1
        if self._calls == self._stop:
            reached = self._sim.advance(t_target, 0.0)
            os.kill(os.getpid(), signal.SIGTERM)
            return reached
        return self._sim.advance(t_target, math.inf)


class _CoreWith:
    """The core module with its Simulation wrapped by ``_Stopping``."""

    def __init__(self, stop_at_call: int):
        self._stop = stop_at_call

    def __getattr__(self, name):
        return getattr(core, name)

    def Simulation(self, case_json):  # noqa: N802 (the core's class name)
        return _Stopping(core.Simulation(case_json), self._stop)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_sigterm_at_three_moments_then_resume_is_bitwise_equal(cases, tmp_path, monkeypatch,
                                                               scheme):
    path, sets, ref = cases[scheme]
    stopped_at = []
    for k in ((2, 9, 17) if scheme == "quasi-static" else (2, 5, 8)):
        out = tmp_path / f"stop{k}"
        monkeypatch.setattr(R, "core", lambda k=k: _CoreWith(k))
        assert main(["run", str(path), "--out", str(out), "--quiet", *sets]) == 128 + signal.SIGTERM
        monkeypatch.undo()
        stopped = json.loads((out / "summary.json").read_text())
        assert stopped["status"] == "interrupted"
        stopped_at.append(stopped["t_s"])
        assert main(["resume", str(out), "--quiet"]) == 0
        assert compare_runs(ref, out) == [], f"stopped at t = {stopped['t_s']} s"
    assert len(set(stopped_at)) == 3, stopped_at


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "stirsph", *args]


@pytest.mark.parametrize("scheme", SCHEMES)
def test_sigkill_at_ten_random_moments_then_resume_is_bitwise_equal(cases, tmp_path, scheme):
    """Ten kills, each at a moment drawn uniformly over what remains of the run (fixed seed),
    so that they hit steps, output writes and checkpoint writes alike; after each, ``stirsph
    resume`` goes on from the last complete checkpoint (``stirsph run`` starts again when none
    was written yet). A run that ends before its next kill is compared and the kills go on in a
    new folder; each folder is resumed to the end and compared with the uninterrupted run."""
    path, sets, ref = cases[scheme]
    env = dict(os.environ, RAYON_NUM_THREADS=str(core.threads()))
    # The start-up (imports, case) and the run's own time of an uninterrupted run in a child
    # process, to spread the kills over the part of the run still to go.
    t0 = time.monotonic()
    subprocess.run(_cli("run", str(path), "--out", str(tmp_path / "timed"), "--quiet", *sets),
                   env=env, check=True, capture_output=True)
    compute = json.loads((tmp_path / "timed" / "summary.json").read_text())["wall_time_s"]
    startup = max(time.monotonic() - t0 - compute, 0.0)
    end = json.loads((ref / "summary.json").read_text())["t_s"]
    rng = random.Random(int(os.environ.get("STIRSPH_KILL_SEED", "15")))  # fixed; other seeds by hand
    folders, kills, launches = [], 0, 0
    while kills < 10 and launches < 40:
        out = tmp_path / f"killed{len(folders)}"
        folders.append(out)
        while kills < 10 and launches < 40:
            launches += 1
            has_checkpoint = (out / "checkpoint.bin").is_file()
            done = (json.loads((out / "checkpoint.json").read_text())["time_s"] / end
                    if has_checkpoint else 0.0)
            cmd = _cli("resume", str(out), "--quiet") if has_checkpoint else \
                _cli("run", str(path), "--out", str(out), "--quiet", *sets)
            child = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True)
            try:
                _, err = child.communicate(
                    timeout=startup + rng.uniform(0.0, 1.0) * (1.0 - done) * compute)
            except subprocess.TimeoutExpired:
                child.send_signal(signal.SIGKILL)
                child.communicate()
                kills += 1
                continue
            assert child.returncode == 0, err
            # This folder's run ended before its kill: go on in a new one, with the kills drawn
            # over a shorter span (the machine got faster than the timed run).
            compute *= 0.7
            break
    assert kills == 10, f"{kills} kills in {launches} launches"
    for out in folders:
        last = subprocess.run(_cli("resume", str(out), "--quiet"), env=env, capture_output=True,
                              text=True)
        assert last.returncode == 0, last.stderr
        assert compare_runs(ref, out) == [], out.name


def _resume_code(run_dir: Path, capsys) -> tuple[int, str]:
    code = main(["resume", str(run_dir), "--quiet"])
    return code, capsys.readouterr().err


def test_a_checkpoint_the_build_cannot_read_exactly_is_refused(cases, tmp_path, capsys):
    import shutil

    _, _, ref = cases["wcsph-verlet"]
    good = (ref / "checkpoint.bin").read_bytes()
    assert good[:8] == b"STIRSPH\x01"
    run = tmp_path / "run"
    shutil.copytree(ref, run)
    # An old (format 1) JSON checkpoint.
    (run / "checkpoint.bin").write_text(json.dumps({"case": {}, "state": {}, "ledger": {}}))
    code, err = _resume_code(run, capsys)
    assert code == 2 and "checkpoint format 1" in err and "rerun the case" in err, err
    # Another format number.
    (run / "checkpoint.bin").write_bytes(good[:8] + (99).to_bytes(4, "little") + good[12:])
    code, err = _resume_code(run, capsys)
    assert code == 2 and "checkpoint format 99" in err, err
    # A truncated file.
    (run / "checkpoint.bin").write_bytes(good[: len(good) // 2])
    code, err = _resume_code(run, capsys)
    assert code == 2 and "damaged checkpoint" in err, err
    # Not a checkpoint at all.
    (run / "checkpoint.bin").write_bytes(b"\x89PNG\r\n\x1a\n" + good[8:])
    code, err = _resume_code(run, capsys)
    assert code == 2 and "not a stirsph checkpoint" in err, err
    # The folder's results are untouched by the refusals.
    assert compare_runs(ref, run) == []


def test_the_checkpoint_does_not_grow_with_the_run(cases, tmp_path):
    """The checkpoint is the current state, not the history: the same case run twice as long
    has a checkpoint no larger (within 5%). It can be smaller: the checkpoint keeps the matrices
    of the linear solver's kept factorisations (`solver.rs`), an LU's A besides the LDL^T's S
    when the last solves went to the LU, so its size follows the last solve's path, not the step
    count (2026-12-20, coarse weld with the heating trigger: 867005 bytes at 0.4 s, 518645 at
    0.8 s)."""
    path, sets, ref = cases["quasi-static"]
    longer = tmp_path / "longer"
    assert main(["run", str(path), "--out", str(longer), "--quiet", *sets,
                 "--set", "solver.end_time=0.8"]) == 0
    a, b = ((d / "checkpoint.bin").stat().st_size for d in (ref, longer))
    steps = [json.loads((d / "summary.json").read_text())["steps"] for d in (ref, longer)]
    # Twice the time; the start-up's steps are shorter (235 to 0.4 s, 420 to 0.8 s with the wall
    # layer, 2026-12-21), so the step count less than doubles.
    assert steps[1] > 1.5 * steps[0]
    assert b / a < 1.05, (a, b)


def test_summary_and_resolved_case_name_the_build_and_threads(cases):
    _, _, ref = cases["quasi-static"]
    summary = json.loads((ref / "summary.json").read_text())
    assert summary["build"] == core.BUILD and summary["threads"] == core.threads() >= 1
    head = (ref / "case.resolved.toml").read_text().splitlines()[:3]
    assert any(core.BUILD in line for line in head)
    assert any(f"RAYON_NUM_THREADS={core.threads()}" in line for line in head)


def test_one_and_two_threads_give_the_same_bits(cases, tmp_path):
    """Measured bitwise equal at this size (2026-12-20); the default weld: docs/model.md."""
    path, sets, ref = cases["quasi-static"]
    runs = {}
    for n in (1, 2):
        runs[n] = tmp_path / f"threads{n}"
        env = dict(os.environ, RAYON_NUM_THREADS=str(n))
        subprocess.run(_cli("run", str(path), "--out", str(runs[n]), "--quiet", *sets), env=env,
                       check=True, capture_output=True)
    diffs = compare_runs(runs[1], runs[2])
    assert diffs == ["summary.json threads: 1 against 2"], diffs
