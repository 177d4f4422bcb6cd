"""What the driver needs besides the schedule: the run log, the stop signals and the progress
bar."""

from __future__ import annotations

import signal
import threading
import time as _time
from pathlib import Path
from typing import Any

class RunLog:
    """``run.log``: timestamped lines, appended (a resumed run continues the same log)."""

    def __init__(self, path: Path):
        self._file = open(path, "a", encoding="utf-8", buffering=1)

    def _write(self, level: str, message: str) -> None:
        stamp = _time.strftime("%Y-%m-%d %H:%M:%S")
        self._file.write(f"{stamp} {level} {message}\n")

    def info(self, message: str) -> None:
        self._write("INFO", message)

    def warning(self, message: str) -> None:
        self._write("WARNING", message)

    def error(self, message: str) -> None:
        self._write("ERROR", message)

    def close(self) -> None:
        self._file.close()


class StopSignals:
    """Turns SIGINT and SIGTERM into a request to stop that the driver honours between steps
    (outputs flushed, a checkpoint written). A second signal acts at once. Installed only in the
    main thread (elsewhere Python does not allow it)."""

    def __init__(self):
        self.signum: int | None = None
        self._old: dict[int, Any] = {}

    def _handle(self, signum, frame) -> None:
        self.signum = signum
        signal.signal(signum, signal.default_int_handler if signum == signal.SIGINT
                      else signal.SIG_DFL)

    def __enter__(self) -> "StopSignals":
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


def progress_bar(enabled: bool, end_time: float):
    """A rich progress bar on stderr (simulated time, steps/s, time remaining), or a disabled
    one when ``enabled`` is False or stderr is not a terminal."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    console = Console(stderr=True)
    return Progress(
        TextColumn("[bold]{task.description}"), BarColumn(),
        TextColumn("t = {task.completed:.4g} / {task.total:.4g} s"),
        TextColumn("{task.fields[rate]}"), TimeRemainingColumn(),
        console=console, disable=not (enabled and console.is_terminal), transient=False,
    )


__all__ = ["RunLog", "StopSignals", "progress_bar"]
