"""The HTML pieces of ``report.html`` (:mod:`stirsph.post.report`): units read from a key's
suffix, values as text, the key and row tables of the summary, and the inline style sheet."""

from __future__ import annotations

import html
import math
from typing import Any, Iterable

import numpy as np


#: Units by key suffix; the longest suffix that ends a key wins (``mu_Pa_s`` is Pa s, not s).
UNITS = {
    "_C": "°C", "_K": "K", "_s": "s", "_ms": "ms", "_m": "m", "_mm": "mm", "_um": "µm",
    "_m_s": "m/s", "_mm_s": "mm/s", "_m_s2": "m/s²", "_rad_s": "rad/s", "_1_s": "1/s",
    "_per_s": "1/s", "_Pa": "Pa", "_MPa": "MPa", "_Pa_s": "Pa·s", "_kg": "kg",
    "_kg_m3": "kg/m³", "_W": "W", "_W_per_m": "W/m", "_N": "N", "_N_per_m": "N/m",
    "_N_m": "N·m", "_N_m_per_m": "N·m/m", "_J": "J", "_J_per_m": "J/m", "_J_per_mm": "J/mm",
    "_J_per_kg": "J/kg", "_W_per_m2": "W/m²", "_Hz": "Hz", "_rpm": "rpm", "_percent": "%",
    "_J_per_m_per_m": "J/m²", "_mm_per_min": "mm/min", "_m_per_min": "m/min",
    "_mm_per_s": "mm/s", "_m_per_s": "m/s",
}
#: Keys that are their unit's name.
UNIT_KEYS = {"rpm": "rpm"}
_SUFFIXES = sorted(UNITS, key=len, reverse=True)

CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial,
       sans-serif; color: #1d1d1f; background: #fff; margin: 0; line-height: 1.45; }
main { max-width: 1180px; margin: 0 auto; padding: 1.2em 1.4em 3em; }
h1 { font-size: 1.6em; margin: 0.2em 0 0.1em; }
h2 { font-size: 1.25em; margin: 1.8em 0 0.6em; padding-bottom: 0.2em;
     border-bottom: 2px solid #d0d4da; }
h3 { font-size: 1.05em; margin: 1.3em 0 0.4em; }
p.meta { color: #555; margin: 0 0 0.8em; }
nav { font-size: 0.95em; margin: 0.4em 0 1em; }
nav a { margin-right: 1.1em; color: #0b5cad; text-decoration: none; }
nav a:hover { text-decoration: underline; }
table { border-collapse: collapse; margin: 0.3em 0 0.8em; font-size: 0.88em; }
th, td { border: 1px solid #d6d9de; padding: 0.2em 0.5em; text-align: left;
         vertical-align: top; }
th { background: #f1f3f5; font-weight: 600; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.unit { color: #555; white-space: nowrap; }
td.note { color: #555; }
code, pre, td.key { font-family: ui-monospace, "SFMono-Regular", Menlo, Consolas, monospace;
                    font-size: 0.9em; }
pre { background: #f6f8fa; border: 1px solid #e1e4e8; padding: 0.8em 1em; overflow-x: auto;
      line-height: 1.35; }
.status { display: inline-block; padding: 0.05em 0.6em; border-radius: 0.8em;
          font-weight: 600; font-size: 0.9em; }
.status.done { background: #d9f2de; color: #14532d; }
.status.unstable, .status.interrupted, .status.other { background: #fde2e1; color: #7f1d1d; }
ul.warnings li { margin: 0.2em 0; }
.none { color: #555; font-style: italic; }
figure { margin: 1.2em 0 1.6em; }
figure img { max-width: 100%; height: auto; border: 1px solid #e1e4e8; }
figcaption { font-family: ui-monospace, Menlo, Consolas, monospace; font-size: 0.85em;
             color: #444; margin-top: 0.2em; }
details { margin: 0.6em 0; }
summary { cursor: pointer; color: #0b5cad; }
.tablewrap { overflow-x: auto; }
.cards { display: flex; flex-wrap: wrap; gap: 0 1.6em; align-items: flex-start; }
.card h3 { margin-top: 0.8em; }
p.note { color: #555; font-size: 0.9em; margin: 0 0 0.2em; max-width: 28em; }
"""




def unit_of(key: str) -> str:
    """The unit of a summary or time-series key, from its suffix ('' when it has none)."""
    if key in UNIT_KEYS:
        return UNIT_KEYS[key]
    for suffix in _SUFFIXES:
        if key.endswith(suffix) and len(key) > len(suffix):
            return UNITS[suffix]
    return ""


def format_value(value: Any) -> str:
    """A value as text: floats to 5 significant digits (``repr``-free, readable), lists as
    ``[a, b]``, None as an em dash."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return "—"
        if v == 0.0:
            return "0"
        return f"{v:.5g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    return str(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def _scalar(value: Any) -> bool:
    return value is None or isinstance(value, (str, bool, int, float, np.integer, np.floating)) \
        or (isinstance(value, (list, tuple)) and all(_is_number(v) for v in value))


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _value_cell(value: Any) -> str:
    cls = "num" if _is_number(value) or isinstance(value, (list, tuple)) else "val"
    return f'<td class="{cls}">{_e(format_value(value))}</td>'


def _key_table(items: Iterable[tuple[str, Any]], notes: dict[str, str] | None = None) -> str:
    """A table of (key, value) rows with the unit from each key's suffix."""
    rows = []
    for key, value in items:
        note = f'<td class="note">{_e(notes.get(key, ""))}</td>' if notes is not None else ""
        rows.append(f'<tr><td class="key">{_e(key)}</td>{_value_cell(value)}'
                    f'<td class="unit">{_e(unit_of(key))}</td>{note}</tr>')
    head = "<tr><th>quantity</th><th>value</th><th>unit</th>" + \
        ("<th>what</th>" if notes is not None else "") + "</tr>"
    return f"<table>{head}{''.join(rows)}</table>"


def _row_table(rows: dict[str, dict]) -> str:
    """A table of named rows (probes: {NAME: {T_peak_C, t_peak_s}}), one column per key, the
    unit in its header."""
    columns = list(dict.fromkeys(k for r in rows.values() for k in r))
    head = "<tr><th>name</th>" + "".join(
        f"<th>{_e(c)}" + (f" ({_e(unit_of(c))})" if unit_of(c) else "") + "</th>"
        for c in columns) + "</tr>"
    body = "".join(f'<tr><td class="key">{_e(name)}</td>'
                   + "".join(_value_cell(r.get(c)) for c in columns) + "</tr>"
                   for name, r in rows.items())
    return f"<table>{head}{body}</table>"


def _table_of(value: Any) -> str | None:
    """HTML for a dict of the summary: a key table (scalars), a row table (named dicts of
    scalars), or both for a mixture; None for anything else."""
    if not isinstance(value, dict) or not value:
        return None
    flat = [(k, v) for k, v in value.items() if _scalar(v)]
    nested = {k: v for k, v in value.items()
              if isinstance(v, dict) and v and all(_scalar(x) for x in v.values())}
    if len(flat) + len(nested) != len(value):
        return None
    parts = []
    if flat:
        parts.append(_key_table(flat))
    if nested:
        parts.append(_row_table(nested))
    return "".join(parts)
