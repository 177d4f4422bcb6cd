"""report.html of a run folder (read back with a real HTML parser) and the smooth field figures
of stirsph.post.fields (on synthetic arrays: this tests the report and the gridding, not the
physics)."""

from __future__ import annotations

import base64
import binascii
import copy
import io
import json
import math
from html.parser import HTMLParser

import numpy as np
import pytest
from matplotlib.image import imread
from scipy.spatial import Delaunay

from conftest import SMALL_CASE, StandInSimulation
from stirsph import io as sio
from stirsph import run as R
from stirsph.case import core_json, resolve_case
from stirsph.post import fields as F
from stirsph.post import report as rep
from stirsph.post.figures import temperature_figure

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
SECTION_IDS = ["summary", "energy", "warnings", "figures", "time-series", "case"]


# ---- a real parser ---------------------------------------------------------------------------


class ReportParser(HTMLParser):
    """Collects the tags, the <h2> ids, the images, the text of each section, the table rows
    (cell texts) of each section, the figure captions and the <pre> texts."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.tags: list[str] = []
        self.h2_ids: list[str] = []
        self.images: list[dict] = []
        self.links: list[str] = []
        self.text: dict[str, list[str]] = {}
        self.rows: dict[str, list[list[str]]] = {}
        self.captions: list[str] = []
        self.pre: list[str] = []
        self.section: str | None = None
        self._cell: list[str] | None = None
        self._row: list[str] | None = None
        self._caption: list[str] | None = None
        self._pre: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append(tag)
        if tag == "h2":
            self.h2_ids.append(a.get("id"))
            self.section = a.get("id")
        elif tag == "img":
            self.images.append(a)
        elif tag == "a" and "href" in a:
            self.links.append(a["href"])
        elif tag == "link":
            self.links.append(a.get("href", ""))
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th"):
            self._cell = []
        elif tag == "figcaption":
            self._caption = []
        elif tag == "pre":
            self._pre = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None and self._row is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self.rows.setdefault(self.section, []).append(self._row)
            self._row = None
        elif tag == "figcaption" and self._caption is not None:
            self.captions.append("".join(self._caption).strip())
            self._caption = None
        elif tag == "pre" and self._pre is not None:
            self.pre.append("".join(self._pre))
            self._pre = None

    def handle_data(self, data):
        if self.section is not None:
            self.text.setdefault(self.section, []).append(data)
        for part in (self._cell, self._caption, self._pre):
            if part is not None:
                part.append(data)

    def section_text(self, sid: str) -> str:
        return " ".join(" ".join(self.text.get(sid, [])).split())

    def table(self, sid: str) -> dict[str, list[str]]:
        """{first cell: other cells} of every table row in a section."""
        return {r[0]: r[1:] for r in self.rows.get(sid, []) if r}


def parse(path) -> ReportParser:
    parser = ReportParser()
    parser.feed(path.read_text(encoding="utf-8"))
    parser.close()
    return parser


def decode_png(src: str) -> np.ndarray:
    prefix = "data:image/png;base64,"
    assert src.startswith(prefix), src[:40]
    try:
        png = base64.b64decode(src[len(prefix):], validate=True)
    except binascii.Error as e:  # pragma: no cover - the assertion's message
        raise AssertionError(f"not base64: {e}") from None
    assert png[:8] == PNG_MAGIC
    image = imread(io.BytesIO(png), format="png")
    assert image.ndim == 3 and image.shape[2] in (3, 4) and min(image.shape[:2]) > 50
    return image


# ---- the report of a run with the stand-in core ----------------------------------------------


ODD_COMMENT = '# a note by hand: T < 500 & "quoted" </pre><script>alert(1)</script>\n'


@pytest.fixture
def run_dir(tmp_path, stand_in_core):
    out = tmp_path / "run"
    R.run_case(resolve_case(copy.deepcopy(SMALL_CASE)), out, progress=False)
    with open(out / R.RESOLVED_CASE, "a", encoding="utf-8") as f:
        f.write(ODD_COMMENT)  # characters the report must escape
    return out


def test_report_sections_images_summary_and_case(run_dir):
    path = rep.write_report(run_dir)
    assert path == run_dir / "report.html"
    assert not [p for p in run_dir.iterdir() if p.name.endswith(".tmp")]
    p = parse(path)

    # every section, as an <h2> with its id, in order
    assert p.h2_ids == SECTION_IDS

    # self-contained: no script, no style sheet or image from elsewhere, links only within
    assert "script" not in p.tags and "link" not in p.tags and "iframe" not in p.tags
    assert all(href.startswith("#") for href in p.links)
    assert {href[1:] for href in p.links} <= set(SECTION_IDS)

    # every image is an embedded PNG that decodes: the run's figures and the time series
    pngs = sorted(q.name for q in (run_dir / "figures").glob("*.png"))
    assert pngs == ["line_A-A.png", "mixing_t0.2s.png", "temperature_end.png", "velocity_end.png"]
    assert len(p.images) == len(pngs) + 1
    for img in p.images:
        decode_png(img["src"])
    # captions: file names, fields first, then lines, then mixing by time
    assert p.captions[:4] == ["figures/temperature_end.png", "figures/velocity_end.png",
                              "figures/line_A-A.png", "figures/mixing_t0.2s.png"]
    embedded = [base64.b64decode(img["src"].split(",", 1)[1]) for img in p.images[:4]]
    assert embedded == [(run_dir / c).read_bytes() for c in p.captions[:4]]

    # the summary's values with their units
    summary = json.loads((run_dir / "summary.json").read_text())
    table = p.table("summary")
    assert table["status"] == ["done", ""]
    assert table["steps"] == [str(summary["steps"]), ""]
    assert table["particles"] == [str(summary["particles"]), ""]
    for key, unit in (("T_max_C", "°C"), ("t_s", "s"), ("wall_time_s", "s")):
        value, got_unit = table[key]
        assert math.isclose(float(value), summary[key], rel_tol=1e-4), key
        assert got_unit == unit
    assert table["build"] == ["—", ""] and table["threads"] == ["—", ""]  # the stand-in: None
    assert math.isclose(float(table["dt_median_s"][0]), summary["dt_median_s"], rel_tol=1e-4)

    # no warnings
    assert p.section_text("warnings") == "Warnings none"

    # the energy section gives what the time series has, the time-series table its rows
    energy = p.table("energy")
    last = sio.read_csv(run_dir / "timeseries.csv")[1][-1]
    assert float(energy["stored_J_per_m"][0]) == pytest.approx(float(last[4]), rel=1e-4)
    assert energy["stored_J_per_m"][1] == "J/m"
    assert "work_J_per_m" in p.section_text("energy")  # named as absent
    series = p.rows["time-series"]
    assert series[0][:2] == ["t_s (s)", "T_max_C (°C)"]
    assert [r[0] for r in series[1:]] == ["0", "0.4"]  # rows 0 and the last of 9

    # the case, whole and escaped: the parser gets the file's text back, and no script
    case_text = (run_dir / R.RESOLVED_CASE).read_text(encoding="utf-8")
    assert p.pre[-1] == case_text
    raw = path.read_text(encoding="utf-8")
    assert "T &lt; 500 &amp; &quot;quoted&quot; &lt;/pre&gt;&lt;script&gt;" in raw
    assert ODD_COMMENT.strip() not in raw


def test_report_loads_probes_warnings_and_energy_balance(run_dir):
    summary = json.loads((run_dir / "summary.json").read_text())
    summary["loads"] = {"window_s": [0.3, 0.4], "torque_N_m_per_m": 52006.0,
                        "power_W_per_m": 1.0425e6, "force_x_N_per_m": 1.1631e6,
                        "heat_input_J_per_mm": 2606.1, "torque_N_m": 260.03, "power_W": 5212.3,
                        "force_y_N": 8585.3}
    summary["probes"] = {"P12.5": {"T_peak_C": 412.5, "t_peak_s": 8.95},
                         "P15": {"T_peak_C": 350.25, "t_peak_s": 9.0}}
    summary["warnings"] = ["T_max = 510 C > T_melt = 502 C at t = 0.3 s <check>"]
    sio.write_json(run_dir / "summary.json", summary)
    # a time series with the ledger's integrals: heat = 0.98 beta x work over any span
    beta = resolve_case(copy.deepcopy(SMALL_CASE))["material"]["beta"]
    t = np.linspace(0.0, 0.4, 9)
    work = 1e5 * t
    sio.write_csv(run_dir / "timeseries.csv",
                  ["t_s", "T_max_C", "heat_J_per_m", "work_J_per_m", "loss_J_per_m",
                   "stored_J_per_m", "kinetic_J_per_m", "elastic_J_per_m", "energy_mismatch"],
                  [[tt, 25 + tt, 0.98 * beta * w, w, 0.0, 0.98 * beta * w, 0.0, 0.0, 1e-6]
                   for tt, w in zip(t, work)])

    p = parse(rep.write_report(run_dir))
    table = p.table("summary")
    assert table["window_s"] == ["[0.3, 0.4]", "s"]
    assert table["torque_N_m_per_m"] == ["52006", "N·m/m"]
    assert table["power_W_per_m"] == ["1.0425e+06", "W/m"]
    assert table["force_x_N_per_m"] == ["1.1631e+06", "N/m"]
    assert table["heat_input_J_per_mm"] == ["2606.1", "J/mm"]
    assert table["torque_N_m"] == ["260.03", "N·m"]
    assert table["power_W"] == ["5212.3", "W"]
    assert table["force_y_N"] == ["8585.3", "N"]
    assert table["name"] == ["T_peak_C (°C)", "t_peak_s (s)"]  # the probes' header
    assert table["P12.5"] == ["412.5", "8.95"] and table["P15"] == ["350.25", "9"]
    assert p.section_text("warnings") == ("Warnings T_max = 510 C > T_melt = 502 C at t = 0.3 s "
                                          "<check>")
    energy = p.table("energy")
    assert energy["work_J_per_m"][:2] == ["40000", "J/m"]
    assert energy["energy_mismatch"][:2] == ["1e-06", ""]
    spans = [k for k in energy if k.startswith(("whole run", "second half"))]
    assert len(spans) == 2
    for span in spans:
        assert [float(v) for v in energy[span]] == pytest.approx([0.98, 0.98], rel=1e-9)


def test_field_figures_as_the_driver_will_draw_them(run_dir):
    """The calls the driver makes at the end of a run (the arrays of sim.fields and its tool
    drawing), and the report that embeds what they wrote, fields first."""
    case = resolve_case(copy.deepcopy(SMALL_CASE))
    sim = StandInSimulation(core_json(case))
    sim.advance(0.4)
    t, tool = sim.time, case["tool"]
    w = sim.fields("workpiece")
    drawing = {"boundary_x": np.concatenate([sim.fields(s)["x"] for s in ("tool", "wall")]),
               "dx": case["particles"]["dx"],
               "tool_centre": (tool["x0"] + tool["travel_speed"] * t, tool["y0"]),
               "tool_radius": tool["radius"]}
    figures = run_dir / "figures"
    F.velocity_figure(figures / "velocity_end.png", w["x"], w["v"], t=t, **drawing)
    rate = 1e-2 + np.linalg.norm(w["x"] - drawing["tool_centre"], axis=1) ** -1
    F.strain_rate_figure(figures / "strain_rate_end.png", w["x"], rate, t=t, **drawing)
    F.peak_temperature_figure(figures / "peak_temperature_end.png", w["x0"], w["T_C"] + 5.0,
                              {"HAZ": 30.0}, t=t, **drawing)
    p = parse(rep.write_report(run_dir))
    assert p.captions[:6] == ["figures/temperature_end.png", "figures/peak_temperature_end.png",
                              "figures/velocity_end.png", "figures/strain_rate_end.png",
                              "figures/line_A-A.png", "figures/mixing_t0.2s.png"]
    for img in p.images:
        decode_png(img["src"])


def test_report_of_a_folder_with_only_the_case(tmp_path):
    (tmp_path / "case.resolved.toml").write_text('name = "x"\n', encoding="utf-8")
    p = parse(rep.write_report(tmp_path))
    assert p.h2_ids == SECTION_IDS and not p.images
    assert "no summary.json" in p.section_text("summary")
    assert p.pre == ['name = "x"\n']


def test_report_entry_point(run_dir, tmp_path, capsys):
    assert rep.main([str(run_dir)]) == 0
    assert capsys.readouterr().out.strip() == str(run_dir / "report.html")
    assert rep.main([str(tmp_path / "missing")]) == 2


@pytest.mark.parametrize("key, unit", [
    ("T_max_C", "°C"), ("t_peak_s", "s"), ("wall_time_s", "s"), ("mu_first_layer_Pa_s", "Pa·s"),
    ("wall_shear_Pa", "Pa"), ("l_wall_m", "m"), ("sound_speed_m_s", "m/s"),
    ("torque_N_m_per_m", "N·m/m"), ("power_W_per_m", "W/m"), ("force_y_N_per_m", "N/m"),
    ("heat_input_J_per_mm", "J/mm"), ("heat_J_per_m", "J/m"), ("torque_N_m", "N·m"),
    ("power_W", "W"), ("force_x_N", "N"), ("steps", ""), ("Mach", ""), ("energy_mismatch", ""),
    ("dx_over_l_wall", ""), ("first_layer_speed", ""), ("rpm", "rpm"), ("_s", ""),
])
def test_units_from_key_suffixes(key, unit):
    assert rep.unit_of(key) == unit


def test_figure_order():
    names = ["mixing_t10s.png", "line_BB.png", "velocity_end.png", "mixing_t2.5s.png",
             "thermal_cycles_probes.png", "temperature_end.png", "line_AA.png", "zzz_map.png",
             "peak_temperature_end.png", "strain_rate_end.png"]
    assert sorted(names, key=rep.figure_order) == [
        "temperature_end.png", "peak_temperature_end.png", "velocity_end.png",
        "strain_rate_end.png", "zzz_map.png", "line_AA.png", "line_BB.png",
        "thermal_cycles_probes.png", "mixing_t2.5s.png", "mixing_t10s.png"]


# ---- smooth fields ---------------------------------------------------------------------------


DX = 1e-3
CENTRE = np.array([0.010, 0.005])
RADIUS = 2.5e-3


@pytest.fixture
def scattered():
    """A jittered lattice on [0, 20] x [0, 10] mm with the pin's disc left empty."""
    rng = np.random.default_rng(7)
    xs, ys = np.meshgrid(np.arange(DX / 2, 0.02, DX), np.arange(DX / 2, 0.01, DX))
    x = np.column_stack([xs.ravel(), ys.ravel()]) + rng.uniform(-0.25, 0.25, (xs.size, 2)) * DX
    return x[np.linalg.norm(x - CENTRE, axis=1) > RADIUS + 0.3 * DX]


def linear(P):
    return 300.0 + 2.0e4 * P[..., 0] - 7.0e3 * P[..., 1]


def test_grid_field_reproduces_a_linear_field_and_masks_the_tool(scattered):
    x = scattered
    X, Y, V = F.grid_field(x, linear(x), DX, CENTRE, RADIUS, None)
    P = np.stack([X, Y], axis=-1)
    exact = linear(P)
    r = np.linalg.norm(P - CENTRE, axis=-1)
    hull = Delaunay(x).find_simplex(P.reshape(-1, 2)).reshape(X.shape) >= 0
    finite = np.isfinite(V)
    # inside the convex hull and outside the tool: every grid point has the field, exactly
    assert finite[hull & (r >= RADIUS)].all()
    assert np.all(np.abs(V[hull & finite] - exact[hull & finite])
                  <= 1e-9 * np.abs(exact[hull & finite]))
    # and so has every value drawn (the particles' cells beyond the hull, up to the pin)
    assert np.all(np.abs(V[finite] - exact[finite]) <= 1e-9 * np.abs(exact[finite]))
    assert finite[(r >= RADIUS) & (r < RADIUS + DX)].all()  # the map meets the pin
    # inside the tool: NaN
    assert (r < RADIUS).any() and np.isnan(V[r < RADIUS]).all()
    # without masking, the grid runs on under the pin's edge for a grid step (the disc that a
    # figure draws over the pin then meets the map)
    _, _, U = F.grid_field(x, linear(x), DX, CENTRE, RADIUS, None, mask_tool=False)
    assert np.isfinite(U[(r < RADIUS) & (r > RADIUS - F.GRID_STEP * DX)]).all()


def test_grid_field_window_and_distance_mask(scattered):
    x = scattered
    window = (-0.005, 0.025, -0.002, 0.012)  # 5 and 2 mm past the particles
    X, Y, V = F.grid_field(x, linear(x), DX, None, None, window)
    assert (X.min(), X.max(), Y.min(), Y.max()) == pytest.approx(window)
    assert X.shape == Y.shape == V.shape and X.shape[1] > X.shape[0]
    P = np.stack([X, Y], axis=-1).reshape(-1, 2)
    d = np.min(np.linalg.norm(P[:, None, :] - x[None, :, :], axis=2), axis=1).reshape(X.shape)
    assert np.isnan(V[d > F.REACH * DX]).all()  # far from every particle
    assert np.isnan(V[(X < -DX) | (Y > 0.011)]).all()  # beyond the particles' cells
    finite = np.isfinite(V)
    assert np.all(np.abs(V[finite] - linear(P.reshape(X.shape + (2,)))[finite])
                  <= 1e-9 * 300.0)
    # a zoom near the tool: the grid covers the window only, the tool's disc is NaN
    zoom = (CENTRE[0] - 4 * RADIUS, CENTRE[0] + 4 * RADIUS, 0.0, 0.01)
    X, Y, V = F.grid_field(x, linear(x), DX, CENTRE, RADIUS, zoom)
    assert (X.min(), X.max()) == pytest.approx(zoom[:2])
    assert np.isnan(V[np.hypot(X - CENTRE[0], Y - CENTRE[1]) < RADIUS]).all()


def assert_png(path):
    assert path.is_file() and path.read_bytes()[:8] == PNG_MAGIC
    image = imread(path)
    assert image.ndim == 3 and image.shape[2] in (3, 4) and image.shape[1] >= 400
    assert image[..., :3].std() > 0.05
    return image


def test_field_figures_are_written(tmp_path, scattered):
    x = scattered
    rel = x - CENTRE
    r = np.linalg.norm(rel, axis=1)
    T = 25.0 + 400.0 * np.exp(-r / 5e-3)
    v = 0.05 * (RADIUS / r)[:, None] * np.column_stack([-rel[:, 1], rel[:, 0]]) / r[:, None]
    rate = 20.0 * (RADIUS / r) ** 2
    rate[:5] = 0.0  # zero rates are left out of the log scale, not an error
    a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = CENTRE + 0.8 * RADIUS * np.column_stack([np.cos(a), np.sin(a)])
    tool = dict(tool_centre=CENTRE, tool_radius=RADIUS, boundary_x=ring)
    out = tmp_path / "figures"
    paths = [
        F.field_figure(out / "field.png", x, T, "T (°C)", t=1.0, **tool),
        F.field_figure(out / "zoom.png", x, T, "T (°C)", t=1.0, window=(0.004, 0.016, 0, 0.01),
                       cmap="viridis", **tool),
        F.velocity_figure(out / "velocity_end.png", x, v, t=1.0, spacing=DX, **tool),
        F.strain_rate_figure(out / "strain_rate_end.png", x, rate, t=1.0, **tool),
        F.peak_temperature_figure(out / "peak_temperature_end.png", x, T,
                                  {"HAZ": 150.0, "TMAZ": 300.0}, t=1.0, **tool),
        F.peak_temperature_figure(out / "peak_list.png", x, T, [100.0, 200.0]),
        F.field_figure(out / "constant.png", x, np.full(len(x), 25.0), "T (°C)"),
        temperature_figure(out / "temperature_end.png", x, T, t=1.0, dx=DX, **tool),
    ]
    for path in paths:
        assert_png(path)
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in paths)  # no temps
