"""The run's event schedule: when the driver writes a time-series row, a VTU frame, a sampling
line, a mixing figure or a checkpoint, as one time-ordered stream (:func:`events`), equal times
merged, so that a run and a resumed run handle the same events at the same times."""

from __future__ import annotations

import dataclasses
import heapq
import itertools
from typing import Iterator

from .case import line_times

#: Significant digits to which event times are rounded, so that 60 * 0.05 and 3.0 coincide.
_TIME_DIGITS = 12


def _round_time(t: float) -> float:
    return float(f"{t:.{_TIME_DIGITS}g}")


@dataclasses.dataclass
class Event:
    """What to do when the simulation reaches time ``t``."""

    t: float
    row: bool = False
    frame: bool = False
    mixing: bool = False
    checkpoint: bool = False
    end: bool = False
    lines: list[int] = dataclasses.field(default_factory=list)


def _grid(interval: float, end: float, first: int = 0) -> Iterator[float]:
    """``k * interval`` for k = first, first + 1, ... up to ``end``."""
    for k in itertools.count(first):
        t = _round_time(k * interval)
        if t > end:
            return
        yield t


def events(case: dict, after: float | None = None) -> Iterator[Event]:
    """The run's events in time order, those at equal times merged; only those later than
    ``after`` when given (a resumed run)."""
    out, end = case["output"], case["solver"]["end_time"]
    streams = [
        ((t, "row", -1) for t in itertools.chain(_grid(out["timeseries_interval"], end), [end])),
        ((t, "frame", -1) for t in (_grid(out["vtu_interval"], end) if out["vtu_interval"] > 0
                                    else iter(()))),
        # A checkpoint at t = 0 too, after that time's row, frame and lines (an unstable start
        # still leaves a good checkpoint, and a run killed before its next checkpoint resumes
        # with the t = 0 outputs on disk: a checkpoint is always taken after its time's events).
        ((t, "checkpoint", -1) for t in itertools.chain([0.0], _grid(out["checkpoint_interval"],
                                                                     end, first=1))),
        ((t, "mixing", -1) for t in sorted(_round_time(t) for t in out["mixing_times"])),
        iter([(end, "frame", -1), (end, "checkpoint", -1), (end, "end", -1)]),
    ]
    for i, line in enumerate(out["lines"]):
        # A list, not a generator: a generator would read `i` lazily, after the loop has ended.
        streams.append([(_round_time(t), "line", i) for t in line_times(line, end)])
    merged = heapq.merge(*streams)
    for t, group in itertools.groupby(merged, key=lambda item: item[0]):
        if after is not None and t <= after:
            continue
        event = Event(t)
        for _, kind, index in group:
            if kind == "line":
                if index not in event.lines:
                    event.lines.append(index)
            else:
                setattr(event, kind, True)
        yield event


__all__ = ["Event", "events"]
