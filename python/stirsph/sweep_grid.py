"""The grid of a sweep (:mod:`stirsph.sweep`): the ``--grid`` items parsed, the cells' folder
names, :class:`Cell`, and :func:`plan`, which loads and validates every cell's case before anything
is run or written."""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import re
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from . import __version__
from .case import CaseError, format_value, load_case, load_schema, parse_override, resolved_toml

#: The longest folder name written whole (longer ones are cut and end in a hash).
MAX_NAME = 160

_KEY_RE = re.compile(r"[A-Za-z0-9_-]+(\.[A-Za-z0-9_-]+)*")
_SAFE_RE = re.compile(r"[^A-Za-z0-9._+=,-]")


def split_values(text: str) -> list[str]:
    """``v1,v2,...`` split at the commas that are not inside brackets, braces or quotes (so
    ``[0.0, 0.01],[0.0, 0.02]`` is two values), each stripped."""
    values, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            if ch == quote and text[i - 1] != "\\":
                quote = ""
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            values.append(text[start:i].strip())
            start = i + 1
    values.append(text[start:].strip())
    return values


def parse_grid(items: Iterable[str]) -> dict[str, list[Any]]:
    """The CLI's ``--grid section.key=v1,v2,...`` items as ``{key: [value, ...]}``, each value
    read as ``--set`` reads it (TOML, else a plain string; a text key's value as written).

    :class:`CaseError` for an item without ``=``, a bad key, no values, an empty value, or a key
    given twice.
    """
    schema = load_schema()
    grid: dict[str, list[Any]] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        example = "e.g. --grid tool.angular_velocity=20,40,60"
        if not sep:
            raise CaseError(f"--grid {item}: expected section.key=value,value,...; {example}")
        if not _KEY_RE.fullmatch(key):
            raise CaseError(f"--grid {item}: {key!r} is not a section.key; {example}")
        if key in grid:
            raise CaseError(f"--grid {key}: the key is given twice; give all its values in one "
                            f"--grid {key}=v1,v2,...")
        if not text.strip():
            raise CaseError(f"--grid {key}=: no values; {example}")
        texts = split_values(text)
        if any(not t for t in texts):
            raise CaseError(f"--grid {item}: an empty value; {example}")
        grid[key] = [parse_override(f"{key}={t}", schema)[1] for t in texts]
    return grid


def _value_text(value: Any) -> str:
    """A Python value as the TOML text of a ``--set`` (strings quoted, floats as repr)."""
    return format_value(value)


def _name_value(value: Any) -> str:
    """A resolved value as it is written in a folder name: 40.0 as 40, 0.002 as 0.002 (the
    shortest text that reads back as the same float), a string as itself."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return str(int(value)) if value.is_integer() and abs(value) < 1e16 else repr(value)
    if isinstance(value, str):
        return value
    return format_value(value)


def cell_name(values: Mapping[str, Any]) -> str:
    """The folder name of a cell: ``key=value,key=value`` in the grid's order. Characters that
    are not safe in a file name become ``_``, and then (or when the name is longer than
    :data:`MAX_NAME`) a hash of the exact name is appended, so distinct cells never share one."""
    raw = ",".join(f"{k}={_name_value(v)}" for k, v in values.items())
    safe = _SAFE_RE.sub("_", raw)
    if safe == raw and len(raw) <= MAX_NAME:
        return raw
    digest = hashlib.sha1(raw.encode("utf-8")).hexdigest()[:10]
    return f"{safe[:MAX_NAME]}~{digest}"


def _get(case: dict, key: str) -> Any:
    value: Any = case
    for part in key.split("."):
        value = value[part]
    return value


@dataclasses.dataclass
class Cell:
    """One combination of the grid: its folder name, swept values (as resolved), the ``--set``
    list that makes it, its resolved case and that case's case.resolved.toml body."""

    name: str
    values: dict[str, Any]
    overrides: list[str]
    case: dict
    body: str


def _case_body(text: str) -> str:
    """case.resolved.toml past its comment header (as :mod:`stirsph.compare` reads it)."""
    lines = text.splitlines()
    while lines and (lines[0].startswith("#") or not lines[0].strip()):
        lines.pop(0)
    return "\n".join(lines)


def plan(case: str | Path, grid: Mapping[str, Sequence[Any]],
         overrides: Iterable[str] = ()) -> list[Cell]:
    """Every cell of the grid (the first key varies slowest), each case loaded and validated
    with :func:`stirsph.case.load_case`; :class:`CaseError` listing every problem (a key not in
    the case schema, a value the case loader refuses, a key both swept and ``--set``, no values,
    two values that make the same cell) before anything is run or written."""
    schema = load_schema()
    overrides = list(overrides)
    if not grid:
        raise CaseError("a sweep needs at least one --grid section.key=value,value,...")
    set_keys = {parse_override(item, schema)[0] for item in overrides}
    problems: list[str] = []
    for key, values in grid.items():
        if not isinstance(key, str) or not _KEY_RE.fullmatch(key):
            problems.append(f"--grid {key!r}: not a section.key")
        elif key not in schema.keys:
            try:  # the case loader's own suggestion (private to it: optional here)
                from .case import _suggest_key

                close = _suggest_key(key, schema)
            except ImportError:
                close = None
            problems.append(f"--grid {key}: unknown key"
                            + (f" (did you mean {close}?)" if close else ""))
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or not values:
            problems.append(f"--grid {key}: no values (give a list of them)")
        if key in set_keys:
            problems.append(f"--grid {key}: also given with --set; sweep it or set it, not both")
    if problems:
        raise CaseError(problems)
    keys = list(grid)
    try:  # problems of the case and --set alone are reported once, not once per cell
        load_case(case, overrides)
        common: list[str] = []
    except CaseError as e:
        common = e.problems
    cells: list[Cell] = []
    seen: dict[str, str] = {}
    for combo in itertools.product(*(grid[k] for k in keys)):
        cell_sets = overrides + [f"{k}={_value_text(v)}" for k, v in zip(keys, combo)]
        label = ", ".join(f"{k}={_name_value(v)}" for k, v in zip(keys, combo))
        try:
            resolved = load_case(case, cell_sets)
        except CaseError as e:
            for p in e.problems:
                line = p if p in common else f"cell {label}: {p}"
                if line not in problems:
                    problems.append(line)
            continue
        values = {k: _get(resolved, k) for k in keys}
        name = cell_name(values)
        if name in seen:
            problems.append(f"--grid: the cells {seen[name]} and {label} are the same case "
                            f"({name}); give each value once")
            continue
        seen[name] = label
        body = _case_body(resolved_toml(resolved, __version__))
        cells.append(Cell(name, values, cell_sets, resolved, body))
    if problems:
        raise CaseError(problems)
    return cells
