"""Bitwise comparison of two run folders: what ``stirsph compare A B`` reports.

Two runs of the same case with the same build and thread count give the same results bit for
bit, and so does a run stopped and resumed (issue #15). This module checks that: every result
file of one folder against the other's, byte for byte, and ``summary.json`` key by key with
the figures that measure the machine rather than the weld left out (:data:`TIMING_KEYS`: wall
times and the per-part profiles).

Compared: ``timeseries.csv``, ``line_*.csv``, ``probe_*.csv``, the ``.pvd`` series and every ``vtu/*.vtu``
frame, the PNG figures, ``case.resolved.toml`` past its comment header, and ``summary.json``
less the timing keys. Not compared: ``run.log`` (it has clock times), ``checkpoint.*`` (a
resumed run's last checkpoint is bitwise that of the uninterrupted run only if both stopped at
the same step; the end checkpoint is compared through the results it leads to).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

#: summary.json keys (at any depth) that measure the machine, not the run: wall times and the
#: per-part profiles (which also count the neighbour-list builds, redone once after a resume).
TIMING_KEYS = frozenset({"wall_time_s", "profile_s", "profile", "solve_wall_s", "wall_s",
                         "operators_s", "linear_solve_s", "loads_s"})
#: Results that must be equal byte for byte.
RESULT_PATTERNS = ("timeseries.csv", "line_*.csv", "probe_*.csv", "tracer_*.csv", "*.pvd", "vtu/*.vtu", "figures/*.png")


def strip_timing(value: Any) -> Any:
    """``value`` (a summary) without the :data:`TIMING_KEYS`, at any depth."""
    if isinstance(value, dict):
        return {k: strip_timing(v) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [strip_timing(v) for v in value]
    return value


def _case_body(path: Path) -> str:
    """case.resolved.toml without its comment header (it names the source file)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    while lines and (lines[0].startswith("#") or not lines[0].strip()):
        lines.pop(0)
    return "\n".join(lines)


def _first_difference(a: bytes, b: bytes) -> str:
    """Where two texts first differ: line number and the two lines."""
    la, lb = a.decode("utf-8", "replace").splitlines(), b.decode("utf-8", "replace").splitlines()
    for i, (x, y) in enumerate(zip(la, lb)):
        if x != y:
            return f"line {i + 1}: {x[:120]!r} against {y[:120]!r}"
    return f"{len(la)} against {len(lb)} lines"


def _summary_differences(a: Any, b: Any, where: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"summary.json {where}{k}: only in {'the first' if k in a else 'the second'}")
            else:
                out.extend(_summary_differences(a[k], b[k], f"{where}{k}."))
        return out
    if a != b:
        return [f"summary.json {where.rstrip('.')}: {a!r} against {b!r}"]
    return []


def compare_runs(a: str | Path, b: str | Path) -> list[str]:
    """The differences between the results of run folders ``a`` and ``b`` (empty: bitwise
    equal), one line each."""
    a, b = Path(a), Path(b)
    out: list[str] = []
    for pattern in RESULT_PATTERNS:
        names = sorted({p.relative_to(a).as_posix() for p in a.glob(pattern)}
                       | {p.relative_to(b).as_posix() for p in b.glob(pattern)})
        for name in names:
            pa, pb = a / name, b / name
            if not pa.is_file() or not pb.is_file():
                out.append(f"{name}: only in {a if pa.is_file() else b}")
                continue
            da, db = pa.read_bytes(), pb.read_bytes()
            if da != db:
                detail = "" if name.endswith((".png", ".vtu")) else f" ({_first_difference(da, db)})"
                out.append(f"{name}: differs{detail}")
    ca, cb = a / "case.resolved.toml", b / "case.resolved.toml"
    if ca.is_file() and cb.is_file() and _case_body(ca) != _case_body(cb):
        out.append("case.resolved.toml: the cases differ")
    sa, sb = a / "summary.json", b / "summary.json"
    if sa.is_file() and sb.is_file():
        out.extend(_summary_differences(strip_timing(json.loads(sa.read_text())),
                                        strip_timing(json.loads(sb.read_text()))))
    elif sa.is_file() != sb.is_file():
        out.append(f"summary.json: only in {a if sa.is_file() else b}")
    return out


__all__ = ["RESULT_PATTERNS", "TIMING_KEYS", "compare_runs", "strip_timing"]
