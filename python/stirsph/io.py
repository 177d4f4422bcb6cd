"""Run-folder files: atomic writes, CSV, JSON, VTU frames with their PVD series, checkpoints.

Every file is written whole to a temporary file in the same folder and then renamed over the
target (``os.replace``), so a killed run leaves either the previous version or the new one,
never a half-written file.
"""

from __future__ import annotations

import csv
import io as _io
import json
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import meshio
import numpy as np

CHECKPOINT_BIN = "checkpoint.bin"
CHECKPOINT_JSON = "checkpoint.json"


# --------------------------------------------------------------------------------------------
# Atomic writes
# --------------------------------------------------------------------------------------------


def _umask_mode() -> int:
    """The permission bits a plain ``open(path, "w")`` would give (0o666 less the umask)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Writes ``data`` to ``path`` through a temporary file in the same folder and a rename."""

    def write(tmp: str) -> None:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())

    return _atomic_via(Path(path), ".tmp", write)


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Writes ``text`` (UTF-8) atomically, as :func:`atomic_write_bytes`."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def _atomic_via(path: Path, suffix: str, write) -> Path:
    """Calls ``write(tmp_path)`` for a library that writes by file name, then renames."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, _umask_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


# --------------------------------------------------------------------------------------------
# CSV and JSON
# --------------------------------------------------------------------------------------------


def format_cell(value: Any) -> str:
    """A CSV cell: NaN and None are empty, floats in shortest round-trip form, text as is."""
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    x = float(value)
    if math.isnan(x):
        return ""
    return repr(x)


def csv_text(columns: Sequence[str], rows: Iterable[Sequence[Any] | Mapping[str, Any]]) -> str:
    """CSV text with a header; a row is a sequence in column order or a mapping (missing keys
    are empty)."""
    buf = _io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        if isinstance(row, Mapping):
            row = [row.get(c) for c in columns]
        writer.writerow([format_cell(v) for v in row])
    return buf.getvalue()


def write_csv(path: str | Path, columns: Sequence[str], rows: Iterable) -> Path:
    """Writes a CSV file atomically (see :func:`csv_text`)."""
    return atomic_write_text(path, csv_text(columns, rows))


def read_csv(path: str | Path) -> tuple[list[str], list[list[str]]]:
    """The header and the rows (as strings) of a CSV file; ([], []) if it does not exist."""
    try:
        with open(path, newline="", encoding="utf-8") as f:
            table = list(csv.reader(f))
    except FileNotFoundError:
        return [], []
    return (table[0], table[1:]) if table else ([], [])


def cell_float(text: str) -> float:
    """A CSV cell as a float, empty as NaN."""
    return float(text) if text.strip() else math.nan


def jsonable(value: Any) -> Any:
    """``value`` with numpy scalars and arrays made plain and non-finite floats made None."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def read_json_dict(path: str | Path) -> dict | None:
    """A JSON file holding an object, as a dict; None when it is missing, unreadable or not an
    object (a run folder's summary.json of a run still going, say)."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def write_json(path: str | Path, value: Any) -> Path:
    """Writes strict JSON (NaN and infinities as null) atomically."""
    text = json.dumps(jsonable(value), indent=2, allow_nan=False)
    return atomic_write_text(path, text + "\n")


# --------------------------------------------------------------------------------------------
# VTU frames and PVD series
# --------------------------------------------------------------------------------------------


def _as_3d(a: np.ndarray) -> np.ndarray:
    """(n, 2) vectors padded to (n, 3) with z = 0, for ParaView; other shapes unchanged."""
    if a.ndim == 2 and a.shape[1] == 2:
        return np.column_stack([a, np.zeros(len(a), dtype=a.dtype)])
    return a


def write_vtu(path: str | Path, points: np.ndarray, point_data: Mapping[str, np.ndarray]) -> Path:
    """Writes particles as a VTU file: one VTK_VERTEX cell per point, ``point_data`` as point
    fields ((n, 2) vectors stored with z = 0). Atomic."""
    pts = _as_3d(np.asarray(points, dtype=float))
    data = {name: _as_3d(np.ascontiguousarray(v)) for name, v in point_data.items()}
    cells = [("vertex", np.arange(len(pts), dtype=np.int64).reshape(-1, 1))]
    mesh = meshio.Mesh(pts, cells, point_data=data)
    return _atomic_via(Path(path), ".vtu", lambda tmp: meshio.write(tmp, mesh, file_format="vtu"))


def pvd_text(entries: Iterable[tuple]) -> str:
    """A ParaView collection (.pvd) of (time, relative file) or (time, relative file, part)
    entries; files of one time with different parts open as the blocks of one data set."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    collection = ET.SubElement(root, "Collection")
    for t, file, *part in entries:
        ET.SubElement(collection, "DataSet", timestep=repr(float(t)), group="",
                      part=str(part[0] if part else 0), file=str(file))
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def write_pvd(path: str | Path, entries: Iterable[tuple]) -> Path:
    """Writes a .pvd collection atomically (see :func:`pvd_text`)."""
    return atomic_write_text(path, pvd_text(entries))


def read_pvd(path: str | Path, parts: bool = False) -> list[tuple]:
    """The (time, file) entries of a .pvd collection, (time, file, part) with ``parts``; [] if it
    does not exist."""
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        return []
    entries = [(float(d.get("timestep")), d.get("file"), int(d.get("part", "0")))
               for d in root.iter("DataSet")]
    return entries if parts else [e[:2] for e in entries]


class VtuSeries:
    """A time series of VTU frames of one particle set: ``NAME.pvd`` in the run folder and the
    frames ``vtu/NAME_000000.vtu``, ... The .pvd is rewritten after each frame."""

    def __init__(self, run_dir: str | Path, name: str):
        self.run_dir = Path(run_dir)
        self.name = name
        self.pvd = self.run_dir / f"{name}.pvd"
        self.entries: list[tuple[float, str]] = []

    def load(self, t_max: float) -> None:
        """Resumes a series: keeps the frames at times <= ``t_max`` (later ones are redone)."""
        self.entries = [(t, f) for t, f in read_pvd(self.pvd) if t <= t_max]

    def add(self, t: float, fields: Mapping[str, np.ndarray]) -> Path:
        """Writes a frame of ``fields`` (must hold the positions ``x``) at time ``t``."""
        rel = f"vtu/{self.name}_{len(self.entries):06d}.vtu"
        data = {k: np.asarray(v) for k, v in fields.items() if k != "x"}
        write_vtu(self.run_dir / rel, np.asarray(fields["x"]), data)
        self.entries.append((t, rel))
        write_pvd(self.pvd, self.entries)
        return self.run_dir / rel


# --------------------------------------------------------------------------------------------
# Checkpoints
# --------------------------------------------------------------------------------------------


def write_checkpoint(run_dir: str | Path, state: bytes, header: Mapping[str, Any]) -> None:
    """Writes ``checkpoint.bin`` (the core's checkpoint: state, caches and the driver's record,
    all in one file) atomically, then ``checkpoint.json``, a readable copy of ``header`` (time,
    steps, format, build) that nothing reads back."""
    run_dir = Path(run_dir)
    atomic_write_bytes(run_dir / CHECKPOINT_BIN, state)
    write_json(run_dir / CHECKPOINT_JSON, header)


def read_checkpoint(run_dir: str | Path) -> bytes:
    """The bytes of a run folder's checkpoint; FileNotFoundError if none."""
    return (Path(run_dir) / CHECKPOINT_BIN).read_bytes()


def remove_stale_temporaries(run_dir: str | Path) -> list[Path]:
    """Removes the temporary files of atomic writes that a killed run left (``.NAME.XXXX.tmp``,
    ``.NAME.XXXX.vtu`` etc. next to their targets, see :func:`_atomic_via`) in the run folder
    and its ``vtu/`` and ``figures/``; returns them."""
    run_dir = Path(run_dir)
    removed = []
    for folder in (run_dir, run_dir / "vtu", run_dir / "figures"):
        if not folder.is_dir():
            continue
        for path in folder.iterdir():
            name = path.name
            if name.startswith(".") and name.endswith((".tmp", ".vtu")) and path.is_file():
                path.unlink()
                removed.append(path)
    return removed
