"""The maps of a sweep (:mod:`stirsph.sweep`): T_max, each probe's peak temperature, torque,
power and heat input over the grid, a colour-coded cell grid on two swept keys or a line plot on
one, the cells that reached the melting temperature marked."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from ..case import load_schema
from ..sweep_cells import _columns
from ..sweep_grid import Cell, _name_value

#: (column, title, quantity, unit) of each map, the probes' after T_max.
_FIGURES = (("T_max_C", "peak temperature in the plate", "T_max", "°C"),
            ("torque_N_m_per_m", "torque per unit thickness", "torque", "N m/m"),
            ("power_W_per_m", "power per unit thickness", "power", "W/m"),
            ("heat_input_J_per_mm", "heat input per weld length, plate thickness "
             "thermal.thickness", "heat input", "J/mm"))
_PREFIXES = ((1e9, "G"), (1e6, "M"), (1e3, "k"))


def _axis(key: str) -> tuple[str, float]:
    """The axis label of a swept key with its display unit, and the factor to it: m/s are shown
    in mm/s and m in mm."""
    spec = load_schema().keys.get(key)
    unit = spec.unit if spec else "-"
    scale = 1.0
    if unit == "m/s":
        unit, scale = "mm/s", 1e3
    elif unit == "m":
        unit, scale = "mm", 1e3
    return (f"{key} ({unit})" if unit not in ("-", "") else key), scale


def _tick(value: Any, scale: float) -> str:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return f"{value * scale:.6g}"
    return _name_value(value)


def _display(values: Sequence[float], unit: str) -> tuple[float, str]:
    """A factor and unit that keep the printed values below 10^4 (W/m as kW/m etc.); none for
    temperatures."""
    if unit == "°C" or not values:
        return 1.0, unit
    biggest = max(abs(v) for v in values)
    for factor, prefix in _PREFIXES:
        if biggest >= 10 * factor:
            return 1.0 / factor, prefix + unit
    return 1.0, unit


def _melt_label(n: int, total: int) -> str:
    return f"T_melt reached ({n} of {total} cells)"


def _new_figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=150, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _grid_map(path: Path, keys: Sequence[str], cells: Sequence[Cell], rows, column: str,
              title: str, quantity: str, unit: str, case_name: str) -> Path:
    """A colour-coded cell grid of ``column``: the first key along x, the second along y, the
    value written in each cell, the cells that reached T_melt hatched."""
    import numpy as np
    from matplotlib.patches import Patch, Rectangle

    from .figures import save_png

    xs = list(dict.fromkeys(_name_value(c.values[keys[0]]) for c in cells))
    ys = list(dict.fromkeys(_name_value(c.values[keys[1]]) for c in cells))
    xv = {_name_value(c.values[keys[0]]): c.values[keys[0]] for c in cells}
    yv = {_name_value(c.values[keys[1]]): c.values[keys[1]] for c in cells}
    Z = np.full((len(ys), len(xs)), np.nan)
    melt = np.zeros(Z.shape, dtype=bool)
    status = np.full(Z.shape, "", dtype=object)
    for cell, row in zip(cells, rows):
        i = xs.index(_name_value(cell.values[keys[0]]))
        j = ys.index(_name_value(cell.values[keys[1]]))
        status[j, i] = row["status"]
        if row["status"] == "done" and row.get(column) is not None:
            Z[j, i] = row[column]
            melt[j, i] = bool(row.get("melt_reached"))
    factor, shown_unit = _display([v for v in Z.ravel() if np.isfinite(v)], unit)
    Zs = Z * factor
    fig = _new_figure(max(5.0, 1.3 * len(xs) + 2.6), max(3.6, 0.8 * len(ys) + 2.4))
    ax = fig.add_subplot()
    ax.set_facecolor("0.88")
    cmap = "inferno" if unit == "°C" else "viridis"
    mesh = ax.pcolormesh(np.arange(len(xs) + 1) - 0.5, np.arange(len(ys) + 1) - 0.5,
                         np.ma.masked_invalid(Zs), cmap=cmap, shading="flat")
    for j in range(len(ys)):
        for i in range(len(xs)):
            if np.isfinite(Zs[j, i]):
                face = mesh.cmap(mesh.norm(Zs[j, i]))
                r, g, b, _ = face
                colour = "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "white"
                text = f"{Zs[j, i]:.1f}" if unit == "°C" else f"{Zs[j, i]:.4g}"
            else:
                face, colour, text = "0.88", "0.25", status[j, i] or "-"
            # Over the hatching, the value sits on a patch of its cell's colour.
            box = dict(boxstyle="round,pad=0.25", facecolor=face, edgecolor="none")
            ax.text(i, j, text, ha="center", va="center", color=colour, fontsize="small",
                    zorder=4, bbox=box if melt[j, i] else None)
            if melt[j, i]:
                ax.add_patch(Rectangle((i - 0.5, j - 0.5), 1, 1, fill=False, hatch="xx",
                                       edgecolor="deepskyblue", linewidth=0.0, zorder=3))
    xlabel, xscale = _axis(keys[0])
    ylabel, yscale = _axis(keys[1])
    ax.set_xticks(range(len(xs)), [_tick(xv[x], xscale) for x in xs])
    ax.set_yticks(range(len(ys)), [_tick(yv[y], yscale) for y in ys])
    ax.set_xlim(-0.5, len(xs) - 0.5)
    ax.set_ylim(-0.5, len(ys) - 0.5)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(f"{title}: {case_name}", fontsize="medium")
    fig.colorbar(mesh, ax=ax, label=f"{quantity} ({shown_unit})")
    fig.legend(handles=[Patch(facecolor="none", edgecolor="deepskyblue", hatch="xx",
                              label=_melt_label(int(melt.sum()), int(np.isfinite(Z).sum())))],
               loc="outside lower center", fontsize="small")
    return save_png(fig, path)


def _line_map(path: Path, key: str, cells: Sequence[Cell], rows, column: str, title: str,
              quantity: str, unit: str, case_name: str) -> Path:
    """``column`` against the one swept key, the points that reached T_melt marked with an x."""
    from .figures import save_png

    label, scale = _axis(key)
    pts = [(c.values[key], r[column], bool(r.get("melt_reached"))) for c, r in zip(cells, rows)
           if r["status"] == "done" and r.get(column) is not None]
    factor, shown_unit = _display([p[1] for p in pts], unit)
    numeric = all(isinstance(c.values[key], (int, float)) and not isinstance(c.values[key], bool)
                  for c in cells)
    if numeric:
        pts.sort(key=lambda p: p[0])
        x = [p[0] * scale for p in pts]
    else:
        order = list(dict.fromkeys(_name_value(c.values[key]) for c in cells))
        x = [order.index(_name_value(p[0])) for p in pts]
    y = [p[1] * factor for p in pts]
    fig = _new_figure(6.4, 4.2)
    ax = fig.add_subplot()
    ax.plot(x, y, marker="o", color="tab:blue", label=quantity)
    mx = [xi for xi, p in zip(x, pts) if p[2]]
    my = [yi for yi, p in zip(y, pts) if p[2]]
    ax.scatter(mx, my, marker="x", s=90, color="tab:red", zorder=3,
               label=_melt_label(len(mx), len(pts)))
    if not numeric:
        ax.set_xticks(range(len(order)), order)
    ax.set_xlabel(label)
    ax.set_ylabel(f"{quantity} ({shown_unit})")
    ax.set_title(f"{title}: {case_name}", fontsize="medium")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.legend(fontsize="small")
    return save_png(fig, path)


def write_maps(out: Path, keys: Sequence[str], cells: Sequence[Cell],
               rows: Sequence[Mapping[str, Any]], log: Callable[[str], None]) -> list[Path]:
    """The maps of T_max, each probe's peak T, torque, power and heat input (see the docstring
    of :mod:`stirsph.sweep`); a figure without a value in any done cell is left out, and said so."""
    if len(keys) > 2:
        log(f"no maps: {len(keys)} swept keys (maps are drawn for 1 or 2)")
        return []
    figures = list(_FIGURES[:1])
    for column in _columns(keys, rows):
        if column.startswith("T_peak_C_"):
            name = column[len("T_peak_C_"):]
            figures.append((column, f"peak temperature at probe {name}", f"T_peak at {name}",
                            "°C"))
    figures.extend(_FIGURES[1:])
    case_name = str(cells[0].case.get("name", "")) if cells else ""
    paths, empty = [], []
    for column, title, quantity, unit in figures:
        if not any(r["status"] == "done" and r.get(column) is not None for r in rows):
            empty.append(column)
            continue
        path = out / f"map_{column}.png"
        if len(keys) == 2:
            paths.append(_grid_map(path, keys, cells, rows, column, title, quantity, unit,
                                   case_name))
        else:
            paths.append(_line_map(path, keys[0], cells, rows, column, title, quantity, unit,
                                   case_name))
    if empty:
        log(f"no map of {', '.join(empty)}: no done cell has a value")
    return paths
