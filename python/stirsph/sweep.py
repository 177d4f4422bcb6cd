"""Process windows: every combination of a grid of case values run as an ordinary run folder, on
Dask, with a table and maps of what a welding engineer chooses a process from.

    stirsph sweep CASE --grid tool.angular_velocity=20,40,60 --grid tool.travel_speed=1e-3,2e-3
                  [--set section.key=value ...] [--scheduler ADDRESS] [--workers N] [--out DIR]

or from Python, :func:`sweep`. Each cell of the grid is the run folder
``DIR/KEY=VALUE,KEY=VALUE`` (``tool.angular_velocity=40,tool.travel_speed=0.002``), made exactly
as ``stirsph run CASE --out FOLDER --set ... --set KEY=VALUE ... --quiet`` makes it: each cell is a
Dask task that runs that command as a subprocess (``python -m stirsph``), with
``RAYON_NUM_THREADS=1`` unless the sweep's own environment sets ``RAYON_NUM_THREADS`` (then that
value), so that the cells on one machine share its cores instead of oversubscribing them, and a
cell's results are bitwise those of the same run made alone on as many threads (the thread count
is in its summary.json and case.resolved.toml). The tasks run on a ``distributed.LocalCluster``
of the machine's cores (one single-threaded worker process per core, or ``workers``), or on the
existing Dask scheduler at ``scheduler``: a cluster whose workers see the same file system (the
case file and DIR at the same absolute paths) and have stirsph installed runs the same sweep
unchanged.

Resumable: a cell whose folder holds a ``summary.json`` with ``"status": "done"`` and a
``case.resolved.toml`` whose body (past its comment header) is the case that cell would run is
kept and not run again; a cell whose folder holds that case and a ``checkpoint.bin`` but is not
done is continued (``stirsph resume FOLDER --quiet``); any other cell is run from the start (a
folder of another case is replaced, as ``stirsph run`` replaces it). A cell that fails (non-zero
exit code) is reported with its exit code and the last lines of its stderr, and the others go on.

Outputs in DIR (default ``runs/sweep-<case name>/``):

- ``sweep.csv``: one row per cell (rewritten as cells finish; ``pending`` until then): the swept
  keys' values as the cell's resolved case has them; ``status`` (the run's: ``done``,
  ``unstable``, ``interrupted``, or ``failed`` when it wrote no summary of this case);
  ``exit_code``; ``action`` (``kept``: done before, not run; ``resumed``; ``ran``); ``folder``
  (relative to DIR); ``T_max_C``; the loads ``torque_N_m_per_m``, ``power_W_per_m``,
  ``heat_input_J_per_mm``, ``force_x_N_per_m``, ``force_y_N_per_m`` (each from the summary's
  ``loads`` where it has it, else the mean over the last 10 % of the run's time in
  ``timeseries.csv``, the heat input then ``power x thermal.thickness / |tool.travel_speed|``
  in J/mm, empty at zero travel speed); ``T_peak_C_NAME`` for each probe of the summary's
  ``probes``; and ``melt_reached`` (``T_max_C >= material.T_melt_C - 0.5``).
- ``map_COLUMN.png`` for T_max, each probe's peak temperature, torque, power and heat input: on a
  grid of two keys a colour-coded cell grid with the value in each cell and the cells that
  reached the melting temperature hatched; on one key a line plot with those points marked; on
  three or more keys no maps. Only done cells are drawn.
"""

from __future__ import annotations

import contextlib
import os
import uuid
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from .case import CaseError

# The sweep's parts, and the names its users import from here (run_cell stays a top-level
# function of stirsph.sweep_cells, which the Dask workers import).
from .sweep_cells import (CHECKPOINT_BIN, LOAD_KEYS, MELT_MARGIN_K, RESOLVED_CASE,
                          STDERR_LINES, SUMMARY, SWEEP_CSV, TAIL_FRACTION, TIMESERIES,
                          SweepStopped, _client, _count, _sigterm_stops, _stop_children,
                          _threads, cell_row, cell_state, heat_input_J_per_mm, run_cell,
                          tail_means, write_csv)
from .sweep_grid import MAX_NAME, Cell, cell_name, parse_grid, plan, split_values


def __getattr__(name: str) -> Any:
    """:func:`stirsph.post.sweep_maps.write_maps`, imported when asked for (the maps import
    numpy and matplotlib, which ``import stirsph`` does not)."""
    if name == "write_maps":
        from .post.sweep_maps import write_maps

        return write_maps
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# --------------------------------------------------------------------------------------------
# The sweep
# --------------------------------------------------------------------------------------------


def _print(message: str) -> None:
    print(message, flush=True)


def _report_failure(log: Callable[[str], None], prefix: str, result: Mapping[str, Any]) -> None:
    log(f"{prefix}: FAILED with exit code {result.get('exit_code')}"
        + (f" on {result['host']}" if result.get("host") else "")
        + ("; last lines of its stderr:" if result.get("stderr_tail") else ""))
    for line in result.get("stderr_tail", []):
        log(f"    {line}")


def _collect(client, case: Path, out: Path, keys: list[str], cells: list[Cell], todo: list[Cell],
             states: dict[str, str], rows: dict[str, dict], futures: dict,
             say: Callable[[str], None]) -> None:
    """Submits a task per cell of ``todo`` (into ``futures``) and fills ``rows`` as they end,
    rewriting sweep.csv after each."""
    from distributed import as_completed

    threads = _threads()
    for c in todo:
        folder = out / c.name
        if states[c.name] == "resume":
            argv = ["resume", str(folder), "--quiet"]
        else:
            argv = ["run", str(case), "--out", str(folder)]
            argv += [x for item in c.overrides for x in ("--set", item)] + ["--quiet"]
        future = client.submit(run_cell, argv, threads, str(out), pure=False,
                               key=f"stirsph-cell-{c.name}-{uuid.uuid4().hex[:8]}")
        futures[future] = c
    say(f"{_count(len(todo), 'cell')} submitted, on RAYON_NUM_THREADS={threads} each")
    for done, future in enumerate(as_completed(list(futures)), start=1):
        c = futures[future]
        action = "resumed" if states[c.name] == "resume" else "ran"
        try:
            result = future.result()
        except Exception as e:  # the task itself failed (its worker lost, ...)
            result = {"exit_code": None,
                      "stderr_tail": [f"the Dask task failed: {type(e).__name__}: {e}"]}
        row = cell_row(out, c, action, result.get("exit_code"))
        rows[c.name] = row
        write_csv(out, keys, [rows[x.name] for x in cells])
        prefix = f"[{done}/{len(todo)}] {c.name}"
        if row["status"] == "done":
            T = row["T_max_C"]
            say(f"{prefix}: done ({action})"
                + (f", T_max {T:.1f} C" if T is not None else "")
                + (" (T_melt reached)" if row["melt_reached"] else "")
                + (f", {result['wall_s']:.1f} s" if "wall_s" in result else ""))
        else:
            _report_failure(say, f"{prefix} ({row['status']})", result)


def sweep(case: str | Path, grid: Mapping[str, Sequence[Any]], out: str | Path | None = None,
          overrides: Iterable[str] = (), scheduler: str | None = None,
          workers: int | None = None, *,
          log: Callable[[str], None] | None = _print) -> list[dict[str, Any]]:
    """Runs every combination of ``grid`` (``{"tool.angular_velocity": [20, 40, 60], ...}``:
    Python values, as a case file has them) of the case file ``case`` with the ``--set``
    ``overrides``, each as a run folder under ``out`` (default ``runs/sweep-<case name>/``), as
    Dask tasks on the scheduler at ``scheduler`` or on a local cluster of ``workers`` (default:
    ``os.cpu_count()``) processes; writes sweep.csv and the maps; returns the rows of sweep.csv
    (values typed: floats, ints, bools, None for empty). ``log`` gets each progress line
    (default: print; None: silent). Everything the module's docstring says holds.

    :class:`CaseError` for bad input, before anything is run or written. A failed cell does not
    raise: its row says so (``status`` other than ``"done"``, ``exit_code``). SIGTERM (in the
    main thread) or Ctrl-C stops the running cells with a checkpoint and raises
    :class:`SweepStopped` or KeyboardInterrupt; the same call again resumes them.

    The local cluster's workers are started as new Python processes ("spawn"): a script that
    calls this must do so under ``if __name__ == "__main__":``, as for any multiprocessing.
    """
    say = log or (lambda message: None)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise CaseError(f"--workers {workers}: allowed an integer >= 1")
    case = Path(case).resolve()
    cells = plan(case, grid, overrides)
    keys = list(grid)
    out = Path(out) if out is not None else Path("runs") / f"sweep-{cells[0].case['name']}"
    out = out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    states = {c.name: cell_state(out / c.name, c) for c in cells}
    todo = [c for c in cells if states[c.name] != "kept"]
    rows = {c.name: cell_row(out, c, "kept" if states[c.name] == "kept" else "pending",
                             0 if states[c.name] == "kept" else None) for c in cells}
    kept = len(cells) - len(todo)
    resumes = sum(states[c.name] == "resume" for c in todo)
    say(f"sweep of {cells[0].case['name']} over {' x '.join(f'{k} ({len(grid[k])})' for k in keys)}"
        f": {_count(len(cells), 'cell')}, {kept} done before (kept), {resumes} to resume, "
        f"{len(todo) - resumes} to run; in {out}")
    write_csv(out, keys, [rows[c.name] for c in cells])
    if todo:
        n_workers = min(workers or os.cpu_count() or 1, len(todo))
        with _sigterm_stops(), _client(scheduler, n_workers, say) as client:
            if scheduler and workers:
                say(f"--workers {workers} is for the local cluster; the scheduler's workers run "
                    "the cells")
            futures: dict = {}
            try:
                _collect(client, case, out, keys, cells, todo, states, rows, futures, say)
            except BaseException as e:
                # Stop what still runs: each cell checkpoints on SIGTERM and stops, and the same
                # sweep again resumes it.
                with contextlib.suppress(BaseException):
                    client.cancel(list(futures))
                with contextlib.suppress(BaseException):
                    stopped = sum(client.run(_stop_children).values())
                    say(f"stopped ({type(e).__name__} {e}): {stopped} running cells stopped "
                        "with a checkpoint; the same sweep again resumes them")
                with contextlib.suppress(BaseException):
                    write_csv(out, keys, [rows[x.name] for x in cells])
                raise
    final = [rows[c.name] for c in cells]
    csv_path = write_csv(out, keys, final)
    from .post.sweep_maps import write_maps  # (numpy and matplotlib: only when drawn)

    maps = write_maps(out, keys, cells, final, say)
    failed = [r for r in final if r["status"] != "done"]
    say(f"wrote {csv_path}" + (f" and {len(maps)} maps" if maps else "")
        + (f"; {len(failed)} of {len(final)} cells not done: "
           + ", ".join(f"{r['folder']} ({r['status']}, exit code {r['exit_code']})"
                       for r in failed) if failed else "; every cell done"))
    return final


__all__ = ["Cell", "LOAD_KEYS", "SweepStopped", "cell_name", "cell_row", "cell_state",
           "heat_input_J_per_mm", "parse_grid", "plan", "run_cell", "split_values", "sweep",
           "tail_means", "write_maps"]
