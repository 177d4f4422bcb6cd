"""Smooth field figures: particle values interpolated to a regular grid and drawn as a filled
contour map with a colour bar, the pin drawn as a circle (no core needed).

:func:`grid_field` does the gridding. Within the Delaunay triangulation of the particles the
value is the linear interpolation on it (what ``scipy.interpolate.griddata`` with method
``"linear"`` computes: its ``LinearNDInterpolator``, used here on a triangulation kept to tell
which triangle a grid point is in). Where the triangulation does not describe the material, the
value is a local linear least-squares fit of the nearest particles: in a triangle spanning a
hole (the pin's: an edge longer than ``max_edge`` spacings), out to ``reach`` spacings from the
nearest particle; beyond the convex hull, in each particle's own cell and a little more (within
``edge_reach`` = 0.75 spacing of it in the max norm), so the map ends at the plate's edges; next
to the tool, out to the pin's wall. Grid points farther than ``reach`` spacings from every
particle, and those inside the tool circle, are NaN (not drawn). Both rules reproduce a linear
field exactly, so the map neither invents structure nor spills across the pin.

The figures follow :mod:`stirsph.post.figures`: Matplotlib's object API on the Agg canvas,
positions in metres in the arguments and drawn in millimetres, each PNG written atomically.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from matplotlib import colors, ticker
from matplotlib.patches import Circle
from scipy.interpolate import LinearNDInterpolator
from scipy.spatial import Delaunay, cKDTree

from .figures import MM, _draw_tool, _fit_markers, _new_figure, _particle_axes, save_png

#: Grid points farther than this many particle spacings from every particle are not drawn.
REACH = 1.5
#: Beyond the triangulation's hull, the field covers each particle's own cell and a little more:
#: the points within this many spacings of a particle in the max norm (a lattice's cells are
#: 0.5; the margin keeps a disordered edge from fraying, at the cost of a quarter spacing's
#: overhang past a lattice's edge, under the wall particles drawn over it).
EDGE_REACH = 0.75
#: A Delaunay triangle with an edge longer than this many spacings spans a hole.
MAX_EDGE = 3.0
#: Grid step as a fraction of the particle spacing, and the most grid points along one side.
GRID_STEP = 0.25
GRID_MAX = 500
#: Nearest particles of the local linear fit.
FIT_NEIGHBOURS = 8
#: Filled contour bands of a map (odd: a constant field sits in the middle of a band).
LEVELS = 45


def particle_spacing(x: np.ndarray) -> float:
    """The particle spacing: the median distance from a particle to its nearest neighbour."""
    x = np.asarray(x, dtype=float).reshape(-1, 2)
    if len(x) < 2:
        return 1.0
    d, _ = cKDTree(x).query(x, k=2)
    d = d[:, 1][d[:, 1] > 0]
    return float(np.median(d)) if len(d) else 1.0


def _local_linear_fit(x: np.ndarray, values: np.ndarray, tree: cKDTree, points: np.ndarray,
                      spacing: float) -> np.ndarray:
    """Value at ``points`` of a weighted linear least-squares fit of the nearest particles (exact
    for a linear field); the nearest particle's value where the neighbours are degenerate."""
    k = min(FIT_NEIGHBOURS, len(x))
    if len(points) == 0:
        return np.zeros(0)
    d, idx = tree.query(points, k=k)
    d, idx = d.reshape(len(points), k), idx.reshape(len(points), k)
    if k < 3:
        return values[idx[:, 0]]
    rel = (x[idx] - points[:, None, :]) / spacing          # (m, k, 2), O(1)
    A = np.concatenate([np.ones((len(points), k, 1)), rel], axis=2)   # (m, k, 3)
    w = np.exp(-(d / spacing) ** 2)[:, :, None]
    M = np.einsum("mki,mkj->mij", A * w, A)
    rhs = np.einsum("mki,mk->mi", A * w, values[idx])
    # A tiny regularisation of the gradient only keeps collinear neighbours solvable.
    M[:, 1, 1] += 1e-12
    M[:, 2, 2] += 1e-12
    fit = np.linalg.solve(M, rhs[:, :, None])[:, 0, 0]
    cond = np.linalg.cond(M)
    return np.where(np.isfinite(fit) & (cond < 1e10), fit, values[idx[:, 0]])


def grid_field(x: np.ndarray, values: np.ndarray, spacing: float | None = None,
               tool_centre: Sequence[float] | None = None, tool_radius: float | None = None,
               window: Sequence[float] | None = None, *, reach: float = REACH,
               edge_reach: float = EDGE_REACH, max_edge: float = MAX_EDGE,
               step: float | None = None,
               mask_tool: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Particle values on a regular grid: (X, Y, V), each (ny, nx), X and Y in m.

    ``x`` (n, 2) positions in m, ``values`` (n,); ``spacing`` the particle spacing in m
    (estimated from the positions when None); ``window`` (x0, x1, y0, y1) in m, the grid's extent
    (default: the particles' bounding box and half a spacing); ``step`` the grid step in m
    (default a quarter of a spacing, coarser where the grid would exceed 500 points a side). V is
    NaN farther than ``reach`` spacings from every particle, inside the circle of
    ``tool_centre``, ``tool_radius`` (unless ``mask_tool`` is False: a figure that covers the pin
    with a disc keeps the values there so that the map meets the disc's edge), and beyond the
    triangulation outside the particles' own cells (see the module's notes).
    """
    x = np.asarray(x, dtype=float).reshape(-1, 2)
    values = np.asarray(values, dtype=float).reshape(-1)
    if len(x) != len(values):
        raise ValueError(f"{len(x)} positions and {len(values)} values")
    keep = np.isfinite(values) & np.all(np.isfinite(x), axis=1)
    x, values = x[keep], values[keep]
    if len(x) == 0:
        raise ValueError("no particle with a finite value")
    h = float(spacing) if spacing else particle_spacing(x)
    if window is None:
        lo, hi = x.min(axis=0) - 0.5 * h, x.max(axis=0) + 0.5 * h
        window = (lo[0], hi[0], lo[1], hi[1])
    x0, x1, y0, y1 = (float(w) for w in window)
    if not (x1 > x0 and y1 > y0):
        raise ValueError(f"empty window {window}")
    g = float(step) if step else max(GRID_STEP * h, max(x1 - x0, y1 - y0) / GRID_MAX)
    nx, ny = max(int(round((x1 - x0) / g)) + 1, 2), max(int(round((y1 - y0) / g)) + 1, 2)
    X, Y = np.meshgrid(np.linspace(x0, x1, nx), np.linspace(y0, y1, ny))
    P = np.column_stack([X.ravel(), Y.ravel()])

    # Only the particles near the window take part (a zoom near the tool stays cheap).
    margin = (reach + max_edge + 1.0) * h
    near = ((x[:, 0] > x0 - margin) & (x[:, 0] < x1 + margin)
            & (x[:, 1] > y0 - margin) & (x[:, 1] < y1 + margin))
    xs, vs = x[near], values[near]
    V = np.full(len(P), np.nan)
    has_tool = tool_centre is not None and bool(tool_radius)
    r_tool = (np.linalg.norm(P - np.asarray(tool_centre, dtype=float), axis=1) if has_tool
              else None)
    if len(xs):
        tree = cKDTree(xs)
        dist, _ = tree.query(P)
        cell, _ = tree.query(P, p=np.inf)
        # Half a grid step more, so that a filled contour map, which ends at the last valid
        # grid point, ends within half a step of the cells' edge.
        fill = cell <= edge_reach * h + 0.5 * g
        if has_tool:  # the material reaches the pin's wall
            fill |= r_tool < float(tool_radius) + reach * h
        try:
            tri = Delaunay(xs)
        except (RuntimeError, ValueError):  # Qhull: fewer than 3 points, or all on a line
            tri = None
        if tri is not None:
            V = LinearNDInterpolator(tri, vs)(P)  # what griddata(method="linear") computes
            simplex = tri.find_simplex(P)
            corners = xs[tri.simplices]                                   # (m, 3, 2)
            edges = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2).max(axis=1)
            long_edge = np.zeros(len(P), dtype=bool)
            inside = simplex >= 0
            long_edge[inside] = edges[simplex[inside]] > max_edge * h
            V[long_edge] = np.nan
            fill |= inside  # within the hull, every point within reach (below) has a value
        redo = fill & ~np.isfinite(V)
        V[redo] = _local_linear_fit(xs, vs, tree, P[redo], h)
        V[dist > reach * h] = np.nan
    if has_tool and mask_tool:
        V[r_tool < float(tool_radius)] = np.nan
    return X, Y, V.reshape(X.shape)


def _levels(vmin: float, vmax: float, log: bool, n: int = LEVELS) -> np.ndarray:
    if log:
        return np.geomspace(vmin, vmax, n + 1)
    return np.linspace(vmin, vmax, n + 1)


def _limits(values: np.ndarray, log: bool, vmin: float | None, vmax: float | None):
    """Colour limits from the particles' values (not the grid's: a fitted value past them
    saturates the colour map instead of stretching it)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & ((v > 0) if log else True)]
    lo = float(vmin) if vmin is not None else (float(v.min()) if len(v) else (1.0 if log else 0.0))
    hi = float(vmax) if vmax is not None else (float(v.max()) if len(v) else 10.0 * lo if log
                                               else lo + 1.0)
    if log:
        lo = max(lo, 1e-300)
        if not hi > lo * (1.0 + 1e-9):
            lo, hi = lo / 10.0, max(hi, lo) * 10.0
    elif not hi > lo + 1e-12 * max(abs(lo), abs(hi), 1.0):
        pad = 0.01 * max(abs(lo), 1.0)
        lo, hi = lo - pad, hi + pad
    return lo, hi


def field_figure(path: str | Path, x: np.ndarray, values: np.ndarray, label: str, *,
                 t: float | None = None, tool_centre: Sequence[float] | None = None,
                 tool_radius: float | None = None, boundary_x: np.ndarray | None = None,
                 window: Sequence[float] | None = None, cmap: str = "inferno",
                 spacing: float | None = None, title: str | None = None, log: bool = False,
                 vmin: float | None = None, vmax: float | None = None,
                 contours: Sequence[float] | Mapping[str, float] | None = None,
                 contour_colour: str = "white", arrows: np.ndarray | None = None,
                 mask_tool: bool = True, dx: float | None = None) -> Path:
    """A smooth map of particle values (:func:`grid_field`) with a colour bar labelled
    ``label``, the boundary particles (``boundary_x``) as grey dots and the pin as a circle.

    ``window`` (x0, x1, y0, y1) in m zooms (default: the particles and the boundary particles);
    ``log`` a logarithmic colour scale (values <= 0 not drawn); ``vmin``, ``vmax`` the colour
    limits (default: the particles' range within the window); ``contours`` levels drawn as
    labelled lines (a mapping gives each a name); ``arrows`` (n, 2) a vector per particle drawn
    as arrows on a coarse grid (velocity); ``mask_tool`` True covers the field inside the tool
    circle with a disc, False draws the circle's outline over the field (a map in the plate
    frame); ``spacing`` (or ``dx``, as the driver's tool drawing names it) the particle spacing
    in m (estimated from the positions when neither is given). Returns the path.
    """
    x = np.asarray(x, dtype=float).reshape(-1, 2)
    values = np.asarray(values, dtype=float).reshape(-1)
    spacing = spacing or dx
    h = float(spacing) if spacing else particle_spacing(x)
    bx = None if boundary_x is None else np.asarray(boundary_x, dtype=float).reshape(-1, 2)
    if window is None:
        pts = x if bx is None or not len(bx) else np.concatenate([x, bx])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = max(0.5 * h, 0.01 * float(max(hi - lo)))
        window = (lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad)
    window = tuple(float(w) for w in window)
    grid_values = values
    if log:
        grid_values = np.where(values > 0, np.log10(np.where(values > 0, values, 1.0)), np.nan)
    X, Y, V = grid_field(x, grid_values, h, tool_centre if mask_tool else None, tool_radius,
                         window, mask_tool=False)
    if log:
        V = 10.0 ** V
    in_window = ((x[:, 0] >= window[0]) & (x[:, 0] <= window[1])
                 & (x[:, 1] >= window[2]) & (x[:, 1] <= window[3]))
    lo, hi = _limits(values[in_window] if in_window.any() else values, log, vmin, vmax)

    width, height = window[1] - window[0], window[3] - window[2]
    wide = width > 1.5 * height
    fig = _new_figure(7.0, 4.2) if wide else _new_figure(6.0, 4.8)
    ax = _particle_axes(fig, window, t, title or label)
    ax.set_facecolor("0.93")
    Vm = np.ma.masked_invalid(np.clip(V, lo, hi))
    norm = colors.LogNorm(lo, hi) if log else colors.Normalize(lo, hi)
    filled = ax.contourf(X * MM, Y * MM, Vm, levels=_levels(lo, hi, log), cmap=cmap, norm=norm,
                         zorder=1)
    if mask_tool and tool_centre is not None and tool_radius:
        # The pin covers the field: a disc over the map, whose values run on under its edge.
        ax.add_patch(Circle((tool_centre[0] * MM, tool_centre[1] * MM), tool_radius * MM,
                            facecolor="0.93", edgecolor="none", zorder=1.5))
    boundary = _draw_tool(ax, tool_centre, tool_radius,
                          None if bx is None else bx[_inside(bx, window, h)])
    for sc in boundary:
        sc.set_zorder(2)
    if arrows is not None:
        _draw_arrows(ax, x, np.asarray(arrows, dtype=float).reshape(-1, 2), h, window,
                     tool_centre if mask_tool else None, tool_radius)
    cbar = fig.colorbar(filled, ax=ax, label=label, location="bottom" if wide else "right",
                        shrink=0.8, aspect=40 if wide else 20)
    cbar.set_ticks(_log_ticks(lo, hi) if log else
                   [v for v in ticker.MaxNLocator(7).tick_values(lo, hi) if lo <= v <= hi])
    if log:
        cbar.set_ticklabels([f"{v:g}" for v in cbar.get_ticks()])
        (cbar.ax.xaxis if wide else cbar.ax.yaxis).set_minor_locator(ticker.NullLocator())
    if contours is not None and len(contours):
        names = dict(contours) if isinstance(contours, Mapping) else {}
        levels = sorted(float(v) for v in (names.values() if names else contours))
        inside_range = [lv for lv in levels if np.nanmin(V) < lv < np.nanmax(V)] \
            if np.isfinite(V).any() else []
        if inside_range:
            lines = ax.contour(X * MM, Y * MM, np.ma.masked_invalid(V), levels=inside_range,
                               colors=contour_colour, linewidths=1.0, zorder=1.2)
            label_of = {float(v): f"{k} {v:g}" for k, v in names.items()}
            ax.clabel(lines, inline=True, fontsize="small",
                      fmt=lambda v: label_of.get(float(v), f"{v:g}"))
            cbar.add_lines(lines)
    if boundary:
        _fit_markers(fig, ax, window, h, [], boundary)
    return save_png(fig, path)


def _log_ticks(lo: float, hi: float) -> list[float]:
    """Ticks of a logarithmic colour bar: 1, 2, 5 x 10^k, or every mantissa over a short
    range, or the ends alone."""
    k0, k1 = int(np.floor(np.log10(lo))), int(np.ceil(np.log10(hi)))
    for mantissas in ((1,), (1, 2, 5), tuple(range(1, 10))):
        ticks = [m * 10.0 ** k for k in range(k0, k1 + 1) for m in mantissas
                 if lo * (1 - 1e-9) <= m * 10.0 ** k <= hi * (1 + 1e-9)]
        if len(ticks) >= 3:
            return ticks[:: max(1, len(ticks) // 8)]
    return [float(f"{lo:.3g}"), float(f"{hi:.3g}")]


def _inside(points: np.ndarray, window, margin: float) -> np.ndarray:
    return ((points[:, 0] >= window[0] - margin) & (points[:, 0] <= window[1] + margin)
            & (points[:, 1] >= window[2] - margin) & (points[:, 1] <= window[3] + margin))


def _draw_arrows(ax, x, vectors, h, window, tool_centre, tool_radius, per_side: int = 14):
    """The vector field interpolated to a coarse grid and drawn as arrows (directions and
    relative magnitude)."""
    step = max(window[1] - window[0], window[3] - window[2]) / per_side
    comps = []
    for c in range(2):
        X, Y, V = grid_field(x, vectors[:, c], h, tool_centre, tool_radius, window,
                             step=step)
        comps.append(V)
    U, W = comps
    ok = np.isfinite(U) & np.isfinite(W)
    speed = np.hypot(U[ok], W[ok])
    if ok.sum() and speed.max() > 0:
        # The fastest arrow spans 0.9 of the arrows' spacing (lengths in proportion to speed).
        ax.quiver(X[ok] * MM, Y[ok] * MM, U[ok], W[ok], color="white", alpha=0.85,
                  angles="xy", scale_units="xy", scale=speed.max() / (0.9 * step * MM),
                  pivot="middle", width=0.004, headwidth=3.5, zorder=3)


def _tool_window(x: np.ndarray, tool_centre, tool_radius, radii: float):
    """(x0, x1, y0, y1): ``radii`` tool radii about the centre, or None without a tool."""
    if tool_centre is None or not tool_radius:
        return None
    c, r = np.asarray(tool_centre, dtype=float), radii * float(tool_radius)
    return (c[0] - r, c[0] + r, c[1] - r, c[1] + r)


def velocity_figure(path: str | Path, x: np.ndarray, v: np.ndarray, *, t: float | None = None,
                    tool_centre: Sequence[float] | None = None,
                    tool_radius: float | None = None, boundary_x: np.ndarray | None = None,
                    spacing: float | None = None, radii: float = 4.0,
                    window: Sequence[float] | None = None, arrows: bool = True,
                    dx: float | None = None) -> Path:
    """The speed |v| in mm/s near the tool (a window of ``radii`` tool radii about its centre;
    the whole domain without a tool), with arrows of the flow. ``v`` (n, 2) in m/s."""
    v = np.asarray(v, dtype=float).reshape(-1, 2)
    if window is None:
        window = _tool_window(x, tool_centre, tool_radius, radii)
    return field_figure(path, x, np.hypot(v[:, 0], v[:, 1]) * MM, "|v| (mm/s)", t=t,
                        tool_centre=tool_centre, tool_radius=tool_radius, boundary_x=boundary_x,
                        window=window, cmap="viridis", spacing=spacing or dx, title="speed",
                        arrows=v if arrows else None)


def strain_rate_figure(path: str | Path, x: np.ndarray, strain_rate: np.ndarray, *,
                       t: float | None = None, tool_centre: Sequence[float] | None = None,
                       tool_radius: float | None = None, boundary_x: np.ndarray | None = None,
                       spacing: float | None = None, radii: float = 4.0,
                       window: Sequence[float] | None = None, dx: float | None = None) -> Path:
    """The equivalent strain rate (1/s) on a logarithmic colour scale near the tool (a window of
    ``radii`` tool radii about its centre; the whole domain without a tool). The gridding is of
    log10 of the rate; values <= 0 are left out."""
    if window is None:
        window = _tool_window(x, tool_centre, tool_radius, radii)
    return field_figure(path, x, strain_rate, "strain rate (1/s)", t=t,
                        tool_centre=tool_centre, tool_radius=tool_radius, boundary_x=boundary_x,
                        window=window, cmap="magma", spacing=spacing or dx, title="strain rate",
                        log=True)


def peak_temperature_figure(path: str | Path, x0: np.ndarray, T_peak_C: np.ndarray,
                            thresholds_C: Sequence[float] | Mapping[str, float] = (), *,
                            t: float | None = None, tool_centre: Sequence[float] | None = None,
                            tool_radius: float | None = None,
                            boundary_x: np.ndarray | None = None, spacing: float | None = None,
                            window: Sequence[float] | None = None,
                            dx: float | None = None) -> Path:
    """The peak temperature each material point reached, at the points' given positions ``x0``
    (n, 2) in m (the plate frame: where each point started), with labelled contour lines at
    ``thresholds_C`` (a mapping names them, e.g. ``{"HAZ": 250.0, "TMAZ": 400.0}``). The tool
    is drawn where ``tool_centre`` says (at that position in the plate frame) and not masked:
    in the plate frame material passed through where the pin is now."""
    return field_figure(path, x0, T_peak_C, "peak T (°C)", t=t, tool_centre=tool_centre,
                        tool_radius=tool_radius, boundary_x=boundary_x, window=window,
                        cmap="inferno", spacing=spacing or dx, title="peak temperature",
                        contours=thresholds_C, contour_colour="cyan", mask_tool=False)
