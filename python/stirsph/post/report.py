"""``report.html``: a run folder's results in one self-contained HTML file.

Every figure is embedded as a ``data:image/png;base64`` URI, the style sheet is inline and
there is no script, so the file opens in any browser without a server and can be mailed or
archived alone. Sections (each an ``<h2>`` with an id):

- ``summary``: the key results of ``summary.json`` with units (read from each key's suffix:
  ``_C`` degrees Celsius, ``_s`` seconds, ``_W_per_m`` W/m, ...), then its tables: ``loads``
  (means over ``window_s``), ``probes`` (one row per probe), the pin's wall layer and any other
  table; the remaining values and the whole file folded (``<details>``);
- ``energy``: the energy balance from the last row of ``timeseries.csv`` (time integrals of
  heat, losses and tool work; stored, kinetic and elastic energy; the ledger's mismatch) and
  heat / (beta x work) with the material's ``beta`` from ``case.resolved.toml``;
- ``warnings``: the run's warnings, or "none";
- ``figures``: every PNG in ``figures/`` with its file name as caption: fields first, then the
  sampling lines, the probes, and the mixing figures by time;
- ``time-series``: T_max, heat rate and torque against time (drawn here), and every 10th row;
- ``case``: the resolved case, ``case.resolved.toml`` as written.

``write_report(run_dir)`` writes it (atomically); ``python -m stirsph.post.report RUN_DIR``
does the same from a shell. A missing file leaves its section saying so: the report of an
unstable or interrupted run is written the same way.
"""

from __future__ import annotations

import argparse
import base64
import json
import math
import re
import sys
import tomllib
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..io import atomic_write_text, read_csv, read_json_dict
from .report_html import CSS, _e, _key_table, _scalar, _table_of, _value_cell, format_value, unit_of  # noqa: F401
from .timeseries_figure import column as _column, timeseries_png

REPORT = "report.html"
SECTIONS = ("summary", "energy", "warnings", "figures", "time-series", "case")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: Every n-th row of the time series in its table (and the last).
TABLE_EVERY = 10

#: The key results, first in the summary, in this order.
KEY_RESULTS = ("status", "diagnosis", "signal", "t_s", "particles", "steps", "T_max_C",
               "wall_time_s", "build", "threads", "version")
#: Tables of the summary, in this order (others follow by name).
KNOWN_TABLES = ("loads", "probes", "zones", "pin_wall_layer")
#: Parts of the summary too detailed for a table (in the whole summary.json at the end).
DETAIL_ONLY = ("quasi_static", "profile_s", "dt_limit_counts")

ENERGY_KEYS = ("heat_J_per_m", "loss_J_per_m", "work_J_per_m", "stored_J_per_m",
               "kinetic_J_per_m", "elastic_J_per_m", "energy_mismatch")
ENERGY_NOTES = {
    "heat_J_per_m": "heat generated, time integral",
    "loss_J_per_m": "heat lost through the edges and faces, time integral",
    "work_J_per_m": "work done by the tool, time integral",
    "stored_J_per_m": "thermal energy stored in the workpiece (above its initial state)",
    "kinetic_J_per_m": "kinetic energy (scaled system; 0 without inertia)",
    "elastic_J_per_m": "elastic energy of compression (0 without compressibility)",
    "energy_mismatch": "ledger: (stored change - (heat - loss)) / heat",
}
TIMESERIES_TABLE = ("t_s", "T_max_C", "heat_W_per_m", "power_W_per_m", "torque_N_m_per_m",
                    "force_x_N_per_m", "force_y_N_per_m", "energy_mismatch", "dt_s",
                    "dt_limit")



# --------------------------------------------------------------------------------------------
# Reading the run folder
# --------------------------------------------------------------------------------------------


def _read_json(path: Path) -> dict | None:
    return read_json_dict(path)


def _read_case(path: Path) -> tuple[dict | None, str | None]:
    """(the parsed case or None, its text or None)."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError:
        return None, None
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError:
        return None, text


def _read_timeseries(path: Path) -> tuple[list[str], list[list[str]]]:
    try:
        return read_csv(path)
    except (OSError, ValueError):
        return [], []


def _num(text: str) -> Any:
    """A CSV cell as a number where it is one (else the text; '' is None)."""
    if text == "":
        return None
    try:
        return int(text) if re.fullmatch(r"[+-]?\d+", text) else float(text)
    except ValueError:
        return text


# --------------------------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------------------------


_MIXING = re.compile(r"^mixing_t(.+)s\.png$")
_FIELD_ORDER = ("temperature", "peak_temperature", "velocity", "speed", "strain_rate",
                "viscosity", "grain")


def figure_order(name: str) -> tuple:
    """Sort key of a figure's file name: fields (temperature, peak temperature, velocity,
    strain rate, then others by name), sampling lines, probes, mixing by time."""
    stem = name[:-4] if name.lower().endswith(".png") else name
    m = _MIXING.match(name)
    if m:
        try:
            return (3, float(m.group(1)), name)
        except ValueError:
            return (3, math.inf, name)
    if stem.startswith("line_"):
        return (1, 0, name)
    if "probe" in stem or "thermal_cycle" in stem:
        return (2, 0, name)
    for i, prefix in enumerate(_FIELD_ORDER):
        if stem.startswith(prefix):
            return (0, i, name)
    return (0, len(_FIELD_ORDER), name)


def figure_files(run_dir: Path) -> list[Path]:
    """The PNG files of ``figures/`` in the report's order."""
    folder = run_dir / "figures"
    if not folder.is_dir():
        return []
    files = [p for p in folder.iterdir() if p.is_file() and p.suffix.lower() == ".png"
             and not p.name.startswith(".")]
    return sorted(files, key=lambda p: figure_order(p.name))


def data_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _img(png: bytes, alt: str) -> str:
    return f'<img src="{data_uri(png)}" alt="{_e(alt)}">'


# --------------------------------------------------------------------------------------------
# Sections
# --------------------------------------------------------------------------------------------


def _section(sid: str, title: str, body: str) -> str:
    return f'<section>\n<h2 id="{sid}">{_e(title)}</h2>\n{body}\n</section>\n'


def _summary_section(summary: dict | None) -> str:
    if summary is None:
        return '<p class="none">no summary.json in the run folder</p>'
    parts = []
    key_items = [(k, summary[k]) for k in KEY_RESULTS if k in summary]
    parts.append(f'<div class="card"><h3 id="summary-key">key results</h3>'
                 f"{_key_table(key_items)}</div>")
    tables = [k for k in KNOWN_TABLES if k in summary] + sorted(
        k for k, v in summary.items() if isinstance(v, dict) and k not in KNOWN_TABLES
        and k not in DETAIL_ONLY)
    for key in tables:
        table = _table_of(summary[key])
        if table is None:
            continue
        title = {"loads": "loads", "probes": "probes (thermocouples)",
                 "zones": "zones", "pin_wall_layer": "the pin's wall layer"}.get(key, key)
        note = ""
        if key == "loads" and isinstance(summary[key], dict) and "window_s" in summary[key]:
            w = summary[key]["window_s"]
            note = (f'<p class="note">means over t in [{_e(format_value(w[0]))}, '
                    f"{_e(format_value(w[1]))}] s; per metre of depth (_per_m) and for the "
                    "plate's thickness</p>"
                    if isinstance(w, (list, tuple)) and len(w) == 2 else "")
        parts.append(f'<div class="card"><h3 id="summary-{_e(key)}">{_e(title)}</h3>{note}'
                     f"{table}</div>")
    others = [(k, v) for k, v in summary.items()
              if k not in KEY_RESULTS and k != "warnings" and _scalar(v)]
    more = ""
    if others:
        more = (f'<details id="summary-other"><summary>other values ({len(others)}: the '
                f"solver's diagnostics)</summary>{_key_table(others)}</details>\n")
    return ('<div class="cards">' + "\n".join(parts) + "</div>\n" + more +
            "<details><summary>summary.json, whole</summary><pre>"
            + _e(json.dumps(summary, indent=2, ensure_ascii=False)) + "</pre></details>")


def _energy_section(header: list[str], rows: list[list[str]], beta: float | None) -> str:
    if not rows:
        return '<p class="none">no time series (timeseries.csv) in the run folder</p>'
    last = dict(zip(header, rows[-1]))
    t_end = _num(last.get("t_s", ""))
    items = [(k, _num(last[k])) for k in ENERGY_KEYS if k in last]
    missing = [k for k in ENERGY_KEYS if k not in last]
    parts = [f"<p>At the last row of the time series, t = {_e(format_value(t_end))} s "
             "(energies per metre of depth):</p>", _key_table(items, ENERGY_NOTES)]
    ratios = []
    heat, work = _column(header, rows, "heat_J_per_m"), _column(header, rows, "work_J_per_m")
    if beta is not None and heat is not None and work is not None and len(heat) > 1:
        kin = _column(header, rows, "kinetic_J_per_m")
        ela = _column(header, rows, "elastic_J_per_m")

        def ratio(a: int, b: int) -> tuple[float, float]:
            dh, dw = heat[b] - heat[a], work[b] - work[a]
            dk = 0.0 if kin is None else kin[b] - kin[a]
            de = 0.0 if ela is None else ela[b] - ela[a]
            def over(num: float, den: float) -> float:
                return float(num / den) if math.isfinite(num) and math.isfinite(den) and den else math.nan

            raw = over(dh, beta * dw)
            net = over(dh, beta * (dw - dk - de))
            return raw, net

        t = _column(header, rows, "t_s")
        n = len(rows) - 1
        i = int(np.argmin(np.abs(t - 0.5 * t[-1])))
        for label, a in (("whole run", 0), ("second half", i)):
            raw, net = ratio(a, n)
            ratios.append((f"{label}, t in [{format_value(t[a])}, {format_value(t[n])}] s",
                           raw, net))
        rows_html = "".join(f'<tr><td>{_e(lab)}</td>{_value_cell(raw)}{_value_cell(net)}</tr>'
                            for lab, raw, net in ratios)
        parts.append(f"<p>Heat generated against the tool's work (beta = {_e(format_value(beta))}"
                     ", the fraction of plastic work turned into heat; 1 at steady state):</p>"
                     "<table><tr><th>span</th><th>heat / (beta x work)</th>"
                     "<th>heat / (beta x (work - kinetic and elastic change))</th></tr>"
                     f"{rows_html}</table>")
    elif beta is None:
        parts.append('<p class="none">heat / (beta x work): the case gives no material beta</p>')
    if missing:
        parts.append('<p class="none">not in this time series: '
                     + ", ".join(f"<code>{_e(k)}</code>" for k in missing) + "</p>")
    return "\n".join(parts)


def _warnings_section(summary: dict | None) -> str:
    warnings = list((summary or {}).get("warnings") or [])
    if not warnings:
        return '<p class="none">none</p>'
    return '<ul class="warnings">' + "".join(f"<li>{_e(w)}</li>" for w in warnings) + "</ul>"


def _figures_section(run_dir: Path) -> str:
    parts = []
    for path in figure_files(run_dir):
        try:
            png = path.read_bytes()
        except OSError:
            continue
        if not png.startswith(PNG_MAGIC):
            continue
        parts.append(f"<figure>{_img(png, path.name)}<figcaption>figures/{_e(path.name)}"
                     "</figcaption></figure>")
    return "\n".join(parts) or '<p class="none">no figures in figures/</p>'


def _timeseries_section(header: list[str], rows: list[list[str]], beta: float | None,
                        omega: float | None = None) -> str:
    if not rows:
        return '<p class="none">no time series (timeseries.csv) in the run folder</p>'
    parts = []
    png = timeseries_png(header, rows, beta, omega)
    if png is not None:
        parts.append(f"<figure>{_img(png, 'time series')}<figcaption>T_max, heat rate and "
                     "torque against time (timeseries.csv)</figcaption></figure>")
    columns = [c for c in TIMESERIES_TABLE if c in header]
    picked = list(range(0, len(rows), TABLE_EVERY))
    if picked[-1] != len(rows) - 1:
        picked.append(len(rows) - 1)
    index = [header.index(c) for c in columns]
    head = "".join(f"<th>{_e(c)}" + (f" ({_e(unit_of(c))})" if unit_of(c) else "") + "</th>"
                   for c in columns)
    body = "".join("<tr>" + "".join(_value_cell(_num(rows[r][i]) if i < len(rows[r]) else None)
                                    for i in index) + "</tr>" for r in picked)
    parts.append(f"<p>Every {TABLE_EVERY}th row of timeseries.csv ({len(rows)} rows, "
                 f"{len(header)} columns) and the last:</p>"
                 f'<div class="tablewrap"><table><tr>{head}</tr>{body}</table></div>')
    return "\n".join(parts)


def _case_section(text: str | None) -> str:
    if text is None:
        return '<p class="none">no case.resolved.toml in the run folder</p>'
    return f"<pre>{_e(text)}</pre>"


# --------------------------------------------------------------------------------------------
# The report
# --------------------------------------------------------------------------------------------


def report_html(run_dir: str | Path) -> str:
    """The report of the run folder ``run_dir`` as HTML text."""
    run_dir = Path(run_dir)
    summary = _read_json(run_dir / "summary.json")
    case, case_text = _read_case(run_dir / "case.resolved.toml")
    header, rows = _read_timeseries(run_dir / "timeseries.csv")
    beta = None
    try:
        beta = float(case["material"]["beta"])  # type: ignore[index]
    except (TypeError, KeyError, ValueError):
        pass
    omega = None
    try:
        omega = float(case["tool"]["angular_velocity"])  # type: ignore[index]
    except (TypeError, KeyError, ValueError):
        pass
    name = (case or {}).get("name") or run_dir.name
    status = (summary or {}).get("status", "unknown")
    cls = status if status in ("done", "unstable", "interrupted") else "other"
    t_s = (summary or {}).get("t_s")
    meta = [f'<span class="status {cls}">{_e(status)}</span>']
    if t_s is not None:
        meta.append(f"t = {_e(format_value(t_s))} s")
    if summary and summary.get("version"):
        meta.append(f"stirsph {_e(summary['version'])}")
    meta.append(f"run folder <code>{_e(run_dir.resolve())}</code>")
    titles = {"summary": "Summary", "energy": "Energy balance", "warnings": "Warnings",
              "figures": "Figures", "time-series": "Time series", "case": "Case"}
    nav = " ".join(f'<a href="#{s}">{titles[s]}</a>' for s in SECTIONS)
    body = [
        _section("summary", titles["summary"], _summary_section(summary)),
        _section("energy", titles["energy"], _energy_section(header, rows, beta)),
        _section("warnings", titles["warnings"], _warnings_section(summary)),
        _section("figures", titles["figures"], _figures_section(run_dir)),
        _section("time-series", titles["time-series"], _timeseries_section(header, rows, beta, omega)),
        _section("case", titles["case"] + " (case.resolved.toml)", _case_section(case_text)),
    ]
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f"<title>stirsph report: {_e(name)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
            f"<main>\n<h1>stirsph report: {_e(name)}</h1>\n<p class=\"meta\">"
            + " · ".join(meta) + f"</p>\n<nav>{nav}</nav>\n" + "".join(body)
            + "</main>\n</body>\n</html>\n")


def write_report(run_dir: str | Path) -> Path:
    """Writes ``report.html`` in the run folder ``run_dir`` (atomically) and returns its path.
    FileNotFoundError when ``run_dir`` is not a folder."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FileNotFoundError(f"{run_dir}: no such run folder")
    return atomic_write_text(run_dir / REPORT, report_html(run_dir))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m stirsph.post.report",
                                     description="Write report.html in run folders.")
    parser.add_argument("run_dir", nargs="+", metavar="RUN_DIR", help="a run folder")
    args = parser.parse_args(argv)
    status = 0
    for d in args.run_dir:
        try:
            print(write_report(d))
        except FileNotFoundError as e:
            print(f"stirsph report: {e}", file=sys.stderr)
            status = 2
    return status


if __name__ == "__main__":
    sys.exit(main())
