"""Shared fixtures: case files in a temporary folder, and a stand-in for the compiled core; and
the CI policy on a missing core and on skipped tests.

``StandInSimulation`` implements the interface of ``stirsph._core.Simulation``
(docs/interfaces.md) with made-up, deterministic fields so the driver, the run folder and the
CLI can be tested without building the Rust core. It is a test double: it holds no physics,
and no test reads physical meaning into its numbers.

Under CI (environment variable ``CI`` = ``true``, any case; ``.ci/run`` sets it) a compiled core
that does not import ends the run at its start with a failure, and any skipped test whose reason
is not in ``EXPECTED_SKIPS`` makes the run fail (exit status 1) after it, listed in the summary:
the modules that need the core skip themselves without it (``pytest.importorskip``), which is
right on a machine without a build but would let a broken core pass CI with the physics skipped
(issue #15). Without ``CI=true`` both are only what pytest does anyway (skips are skips).
"""

from __future__ import annotations

import json
import math
import os
import signal
import sys
import types
from pathlib import Path

import numpy as np
import pytest
import tomli_w

try:  # an installed stirsph (or PYTHONPATH=python) comes first; else the checkout's sources
    import stirsph  # noqa: F401
except ImportError:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python"))


#: Skips CI accepts: the skip's reason, exactly as given to ``pytest.skip`` (pytest's "Skipped: "
#: prefix left off), with why it is expected. Empty: every skip in tests/ today is one of a
#: missing compiled core, which CI must not accept.
EXPECTED_SKIPS: dict[str, str] = {}


def _under_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() == "true"


def pytest_sessionstart(session):
    """Under CI, a compiled core that does not import fails the run before any test."""
    if not _under_ci():
        return
    try:
        import stirsph._core  # noqa: F401
    except Exception as exc:  # an ImportError, or whatever a broken extension raises
        pytest.exit(f"CI=true: the compiled core stirsph._core does not import "
                    f"({type(exc).__name__}: {exc}); the tests that need it would be skipped, "
                    "so the run fails", returncode=pytest.ExitCode.TESTS_FAILED)


_SKIPS: list[tuple[str, str]] = []  # (node id, reason) of each skip seen


def _skip_reason(report) -> str:
    longrepr = report.longrepr
    reason = longrepr[2] if isinstance(longrepr, tuple) and len(longrepr) == 3 else str(longrepr)
    return reason[len("Skipped: "):] if reason.startswith("Skipped: ") else reason


def _note_skip(report):
    if report.skipped and not hasattr(report, "wasxfail"):
        _SKIPS.append((report.nodeid, _skip_reason(report)))


def pytest_runtest_logreport(report):
    _note_skip(report)


def pytest_collectreport(report):
    _note_skip(report)


def _unexpected_skips() -> list[tuple[str, str]]:
    return [(node, reason) for node, reason in _SKIPS if reason not in EXPECTED_SKIPS]


def pytest_sessionfinish(session, exitstatus):
    """Under CI, a run that would pass with a skip not in EXPECTED_SKIPS fails instead."""
    if _under_ci() and exitstatus == pytest.ExitCode.OK and _unexpected_skips():
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    unexpected = _unexpected_skips()
    if _under_ci() and unexpected:
        terminalreporter.section("skips not expected under CI (tests/conftest.py EXPECTED_SKIPS)",
                                 red=True)
        for node, reason in unexpected:
            terminalreporter.line(f"{node}: {reason}")
        terminalreporter.line(f"CI=true: {len(unexpected)} unexpected skip(s): the run fails")


@pytest.fixture
def write_case(tmp_path):
    """``write_case(data: dict, name="case") -> Path``: a case file in tmp_path."""

    def write(data: dict, name: str = "case") -> Path:
        path = tmp_path / f"{name}.toml"
        path.write_text(tomli_w.dumps(data), encoding="utf-8")
        return path

    return write


#: A small fsw-plate case the stand-in core runs in well under a second.
SMALL_CASE = {
    "name": "small",
    "solver": {"end_time": 0.4},
    "particles": {"dx": 1.5e-3},
    "output": {
        "timeseries_interval": 0.05, "vtu_interval": 0.2, "checkpoint_interval": 0.1,
        "mixing_times": [0.2],
        "lines": [{"name": "A-A", "start": [0.0, 0.01], "end": [0.05, 0.01], "points": 21,
                   "times": [0.2, "end"]}],
    },
}


class StandInUnstable(RuntimeError):
    """Stands for ``stirsph._core.UnstableError``."""


class StandInCheckpointError(ValueError):
    """Stands for ``stirsph._core.CheckpointError``."""


class StandInSimulation:
    """The interface of ``stirsph._core.Simulation`` with deterministic made-up values.

    Class attributes steer a test: ``fail_at`` raises the unstable error once the time would
    pass it; ``signal_at`` sends this process SIGINT once the time passes it; ``refuse`` makes
    the constructor raise ValueError as the core does for a bad case.
    """

    fail_at: float | None = None
    signal_at: float | None = None
    refuse: bool = False
    DT = 0.01
    STEPS_PER_CALL = 4

    def __init__(self, case_json: str):
        if self.refuse:
            raise ValueError("domain.width = 0.02: refused by the stand-in core (unit m)")
        self.case = json.loads(case_json)
        assert "output" not in self.case
        self.time, self.steps = 0.0, 0
        d, dx = self.case["domain"], self.case["particles"]["dx"]
        xs, ys = np.meshgrid(np.arange(dx / 2, d["length"], dx), np.arange(dx / 2, d["width"], dx))
        x = np.column_stack([xs.ravel(), ys.ravel()])
        self.x0 = x[np.linalg.norm(x - self._centre(0.0), axis=1) > self.case["tool"]["radius"]]

    @classmethod
    def restore(cls, state: bytes) -> "tuple[StandInSimulation, str, str]":
        """(simulation, driver record, build), as the core's; StandInCheckpointError for bytes
        that are not the stand-in's checkpoint."""
        try:
            data = json.loads(state)
        except ValueError:
            raise StandInCheckpointError("not a stand-in checkpoint") from None
        sim = cls(data["case"])
        sim.time, sim.steps = data["time"], data["steps"]
        return sim, data.get("driver", ""), "stand-in"

    def checkpoint(self, driver: str = "") -> bytes:
        return json.dumps({"case": json.dumps(self.case), "time": self.time,
                           "steps": self.steps, "driver": driver}).encode()

    def _centre(self, t: float) -> np.ndarray:
        tool = self.case["tool"]
        return np.array([tool["x0"] + tool["travel_speed"] * t, tool["y0"]])

    def _temperature(self, x: np.ndarray) -> np.ndarray:
        r = np.linalg.norm(x - self._centre(self.time), axis=1)
        return self.case["thermal"]["T0_C"] + 100.0 * self.time * np.exp(-r / 5e-3)

    def advance(self, t_target: float, max_wall_s: float = math.inf) -> bool:
        for _ in range(self.STEPS_PER_CALL):
            if self.time >= t_target:
                return True
            step = min(self.DT, t_target - self.time)
            if self.fail_at is not None and self.time + step > self.fail_at:
                raise StandInUnstable(f"NaN in T_C of workpiece particle 7 at t = {self.time:g} s "
                                      "(limit: viscous)")
            self.time = t_target if step == t_target - self.time else self.time + step
            self.steps += 1
            if self.signal_at is not None and self.time > self.signal_at:
                StandInSimulation.signal_at = None
                os.kill(os.getpid(), signal.SIGINT)
        return self.time >= t_target

    def fields(self, name: str) -> dict:
        if name == "workpiece":
            n = len(self.x0)
            x = self.x0.copy()
            return {"id": np.arange(n, dtype=np.uint64), "x": x, "x0": self.x0.copy(),
                    "v": np.zeros((n, 2)), "rho": np.full(n, 2780.0), "p": np.zeros(n),
                    "T_C": self._temperature(x), "mu": np.full(n, 1e5),
                    "mass": np.full(n, 2780.0 * self.case["particles"]["dx"] ** 2),
                    "side": (self.x0[:, 1] > self.case["domain"]["joint_y"]).astype(np.int32)}
        if name == "tool":
            a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
            r = 0.8 * self.case["tool"]["radius"]
            x = self._centre(self.time) + r * np.column_stack([np.cos(a), np.sin(a)])
            return {"id": np.arange(24, dtype=np.uint64), "x": x, "v": np.zeros((24, 2)),
                    "T_C": np.full(24, 25.0)}
        return {"id": np.zeros(0, dtype=np.uint64), "x": np.zeros((0, 2))}

    def diagnostics(self) -> dict:
        T = self._temperature(self.x0)
        return {"t_s": self.time, "T_max_C": float(T.max()), "heat_W_per_m": 10.0 * self.time,
                "loss_W_per_m": 0.0, "stored_J_per_m": 5.0 * self.time ** 2,
                "torque_N_m_per_m": 1.0, "force_x_N_per_m": -2.0, "force_y_N_per_m": 0.5,
                "power_W_per_m": 11.0, "energy_mismatch": 0.0, "dt_s": self.DT,
                "dt_limit": "viscous"}

    def summary(self) -> dict:
        return {"particles": len(self.x0), "steps": self.steps, "dt_limit": "viscous",
                "dt_limit_counts": {"viscous": self.steps}, "dt_median_s": self.DT,
                "inertia_scaling": 1.0, "Re_scaled": 1e-6, "Mach": 0.01,
                "sound_speed_m_s": 5000.0, "wave_speed_m_s": 5000.0,
                "T_max_C": float(self._temperature(self.x0).max()), "energy_mismatch": 0.0,
                "warnings": []}

    def sample(self, points: np.ndarray) -> dict:
        points = np.asarray(points, dtype=float)
        r = np.linalg.norm(points - self._centre(self.time), axis=1)
        inside = r < self.case["tool"]["radius"]
        T = np.where(inside, np.nan, self._temperature(points))
        n = len(points)
        nan = np.where(inside, np.nan, 0.0)
        return {"T_C": T, "vx_m_s": nan.copy(), "vy_m_s": nan.copy(), "p_Pa": nan.copy(),
                "mu_Pa_s": np.where(inside, np.nan, np.full(n, 1e5))}

    def stages(self) -> list[str]:
        return ["neighbour search", "density", "forces", "heat", "integrate"]


@pytest.fixture
def stand_in_core(monkeypatch):
    """Makes ``stirsph.run.core()`` return a module with the stand-in Simulation; resets the
    stand-in's switches after the test."""
    import stirsph.run as run

    module = types.SimpleNamespace(Simulation=StandInSimulation, UnstableError=StandInUnstable,
                                   CheckpointError=StandInCheckpointError)
    monkeypatch.setattr(run, "core", lambda: module)
    yield StandInSimulation
    StandInSimulation.fail_at = None
    StandInSimulation.signal_at = None
    StandInSimulation.refuse = False
