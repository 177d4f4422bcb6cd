"""A sweep's cells (:mod:`stirsph.sweep`): a cell's folder (whether it is kept, resumed or run;
its sweep.csv row, the loads as means over the tail of its timeseries.csv; sweep.csv itself) and
the Dask task (:func:`run_cell`, stopping the running cells, SIGTERM as :class:`SweepStopped`, the
Dask client).

:func:`run_cell` and :func:`_stop_children` run on the Dask workers, which import them by name:
they stay top-level functions of this module, sharing its ``_CHILDREN``."""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
import tomllib
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from .case import format_value
from .sweep_grid import Cell, _case_body

SWEEP_CSV = "sweep.csv"
RESOLVED_CASE = "case.resolved.toml"
SUMMARY = "summary.json"
CHECKPOINT_BIN = "checkpoint.bin"
TIMESERIES = "timeseries.csv"
#: The loads of each row, in this order; the summary's ``loads`` has the same keys.
LOAD_KEYS = ("torque_N_m_per_m", "power_W_per_m", "heat_input_J_per_mm", "force_x_N_per_m",
             "force_y_N_per_m")
#: Without the summary's ``loads``, the loads are the means over this last fraction of the run.
TAIL_FRACTION = 0.1
#: A cell reached the melting temperature where T_max_C >= material.T_melt_C - this (K).
MELT_MARGIN_K = 0.5
#: Lines of a failed cell's stderr that are reported.
STDERR_LINES = 15


# --------------------------------------------------------------------------------------------
# A cell's folder
# --------------------------------------------------------------------------------------------


def _read_json(path: Path) -> dict | None:
    """As :func:`stirsph.io.read_json_dict`, which this module cannot import: ``import stirsph``
    imports it, and stirsph.io loads numpy and meshio."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _holds_case(folder: Path, cell: Cell) -> bool:
    """The folder's case.resolved.toml is the case of ``cell`` (past the comment header)."""
    try:
        return _case_body((folder / RESOLVED_CASE).read_text(encoding="utf-8")) == cell.body
    except (OSError, UnicodeDecodeError):
        return False


def cell_state(folder: Path, cell: Cell) -> str:
    """``"kept"`` (done with this case), ``"resume"`` (this case with a checkpoint, not done) or
    ``"run"``."""
    if not _holds_case(folder, cell):
        return "run"
    summary = _read_json(folder / SUMMARY)
    if summary is not None and summary.get("status") == "done":
        return "kept"
    return "resume" if (folder / CHECKPOINT_BIN).is_file() else "run"


def _finite(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    x = float(value)
    return x if math.isfinite(x) else None


def heat_input_J_per_mm(power_W_per_m: float | None, case: dict) -> float | None:
    """Heat input per unit weld length for the plate's thickness, in J/mm: the power per unit
    thickness x ``thermal.thickness`` / ``|tool.travel_speed|`` / 1000; None without a power or
    at zero travel speed."""
    v = abs(float(case["tool"]["travel_speed"]))
    if power_W_per_m is None or v == 0.0:
        return None
    return power_W_per_m * float(case["thermal"]["thickness"]) / v / 1000.0


def tail_means(folder: Path, case: dict,
               fraction: float = TAIL_FRACTION) -> dict[str, float | None]:
    """The loads of :data:`LOAD_KEYS` as means over the rows of the run's ``timeseries.csv`` in
    the last ``fraction`` of its time (``t_s >= (1 - fraction) t_end``, t_end the last row's
    time); empty cells are left out of a mean, a column the file lacks gives None."""
    from . import io as sio

    header, rows = sio.read_csv(folder / TIMESERIES)
    out: dict[str, float | None] = dict.fromkeys(LOAD_KEYS)
    if "t_s" not in header or not rows:
        return out
    col = {name: i for i, name in enumerate(header)}

    def cell(row: list[str], name: str) -> float:
        i = col[name]
        try:
            return sio.cell_float(row[i]) if i < len(row) else math.nan
        except ValueError:
            return math.nan

    t = [cell(r, "t_s") for r in rows]
    t_end = max((x for x in t if math.isfinite(x)), default=math.nan)
    if not math.isfinite(t_end):
        return out
    t_from = (1.0 - fraction) * t_end - 1e-12 * abs(t_end)
    window = [r for r, x in zip(rows, t) if math.isfinite(x) and x >= t_from]
    for name in LOAD_KEYS:
        if name in col:
            values = [x for x in (cell(r, name) for r in window) if math.isfinite(x)]
            out[name] = math.fsum(values) / len(values) if values else None
    out["heat_input_J_per_mm"] = heat_input_J_per_mm(out["power_W_per_m"], case)
    return out


def _folder_case(folder: Path, cell: Cell) -> dict:
    """The cell's case as its case.resolved.toml has it (the planned one when it is missing)."""
    try:
        with (folder / RESOLVED_CASE).open("rb") as f:
            return tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError):
        return cell.case


def cell_row(out: Path, cell: Cell, action: str, exit_code: int | None) -> dict[str, Any]:
    """The sweep.csv row of a cell from its folder (figures only from a summary of this case)."""
    folder = out / cell.name
    row: dict[str, Any] = dict(cell.values)
    summary = _read_json(folder / SUMMARY) if _holds_case(folder, cell) else None
    if action == "pending":
        summary, status = None, "pending"
    elif summary is None:
        status = "failed"
    else:
        status = str(summary.get("status", "failed"))
        if status == "done" and exit_code not in (0, None):
            status = "failed"
    row.update(status=status, exit_code=exit_code, action=action, folder=cell.name)
    row["T_max_C"] = _finite(summary.get("T_max_C")) if summary else None
    loads: dict[str, float | None] = dict.fromkeys(LOAD_KEYS)
    case = _folder_case(folder, cell)
    if summary is not None:
        given = summary.get("loads") if isinstance(summary.get("loads"), dict) else {}
        missing = [k for k in LOAD_KEYS if k not in given]
        computed = tail_means(folder, case) if missing else {}
        for k in LOAD_KEYS:
            loads[k] = _finite(given[k]) if k in given else computed.get(k)
    row.update(loads)
    probes = summary.get("probes") if summary else None
    if isinstance(probes, dict):
        for name, probe in probes.items():
            peak = probe.get("T_peak_C") if isinstance(probe, dict) else None
            row[f"T_peak_C_{name}"] = _finite(peak)
    T_max, T_melt = row["T_max_C"], _finite(case.get("material", {}).get("T_melt_C"))
    row["melt_reached"] = (None if T_max is None or T_melt is None
                           else T_max >= T_melt - MELT_MARGIN_K)
    return row


def _columns(keys: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> list[str]:
    probes = list(dict.fromkeys(c for r in rows for c in r if c.startswith("T_peak_C_")))
    return (list(keys) + ["status", "exit_code", "action", "folder", "T_max_C"] + list(LOAD_KEYS)
            + probes + ["melt_reached"])


def write_csv(out: Path, keys: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> Path:
    """``sweep.csv`` (atomically); every row gets every column (empty where it has none)."""
    from . import io as sio

    columns = _columns(keys, rows)
    table = [[format_value(r.get(c)) if isinstance(r.get(c), (list, dict)) else r.get(c)
              for c in columns] for r in rows]
    return sio.write_csv(out / SWEEP_CSV, columns, table)


# --------------------------------------------------------------------------------------------
# The Dask task
# --------------------------------------------------------------------------------------------

#: The cells' subprocesses running in this (worker) process.
_CHILDREN: set[subprocess.Popen] = set()


def run_cell(argv: Sequence[str], threads: str, cwd: str) -> dict[str, Any]:
    """A Dask task: ``python -m stirsph ARGV`` with ``RAYON_NUM_THREADS=threads``, on the
    worker's own Python; returns its exit code, the last lines of its stderr, the wall time and
    the host."""
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "stirsph", *argv], cwd=cwd, env=env,
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, errors="replace")
    _CHILDREN.add(proc)
    try:
        stdout, stderr = proc.communicate()
    finally:
        _CHILDREN.discard(proc)
    tail = [line for line in (stderr or "").splitlines() if line.strip()][-STDERR_LINES:]
    return {"exit_code": proc.returncode, "stderr_tail": tail,
            "wall_s": time.monotonic() - t0, "host": socket.gethostname()}


def _stop_children(timeout_s: float = 60.0) -> int:
    """SIGTERM to the cells running in this worker, then waits (up to ``timeout_s``) for them to
    end: each writes its outputs and a checkpoint and stops, and a later sweep resumes it.
    Returns the number signalled."""
    running = [p for p in list(_CHILDREN) if p.poll() is None]
    for proc in running:
        with contextlib.suppress(OSError):
            proc.send_signal(signal.SIGTERM)
    deadline = time.monotonic() + timeout_s
    for proc in running:
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=max(deadline - time.monotonic(), 0.0))
    return len(running)


class SweepStopped(KeyboardInterrupt):
    """The sweep was stopped by a signal (SIGTERM): the running cells were stopped with a
    checkpoint, and the same sweep again resumes them."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextlib.contextmanager
def _sigterm_stops():
    """SIGTERM raises :class:`SweepStopped` in the main thread (so that the cells are stopped
    and the cluster closed), as SIGINT raises KeyboardInterrupt."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handle(signum, frame):
        raise SweepStopped(signum)

    old = signal.signal(signal.SIGTERM, handle)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _threads() -> str:
    """The cells' RAYON_NUM_THREADS: the sweep's own environment's, else 1."""
    value = os.environ.get("RAYON_NUM_THREADS", "").strip()
    return value or "1"


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else ("es" if noun.endswith("ss") else "s"))


@contextlib.contextmanager
def _client(scheduler: str | None, workers: int, log: Callable[[str], None]):
    """A Dask client of the scheduler at ``scheduler``, else of a LocalCluster of ``workers``
    single-threaded worker processes (closed on exit)."""
    import importlib.util
    import logging

    from distributed import Client, LocalCluster

    with contextlib.ExitStack() as stack:
        if scheduler:
            client = stack.enter_context(Client(scheduler))
            n = len(client.scheduler_info().get("workers", {}))
            log(f"on the Dask scheduler at {scheduler} ({_count(n, 'worker')} now)")
        else:
            dashboard = ":0" if importlib.util.find_spec("bokeh") else None
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True,
                dashboard_address=dashboard, silence_logs=logging.ERROR))
            client = stack.enter_context(Client(cluster))
            log(f"on a local Dask cluster of {_count(workers, 'single-threaded worker process')}"
                + (f" (dashboard {client.dashboard_link})" if dashboard else ""))
        yield client
