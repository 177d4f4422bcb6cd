"""V9: the paper weld against the independent mesh-based solution (issue #18).

Not an exact solution: the reference is a mesh-based solution of the same model
(:mod:`stirsph.verify.reference_weld`), so this is validation of the whole scheme on the
production case, with the bounds of issue #18. It is run only when named (``stirsph verify
paper-weld [--fine]``): it takes minutes, and the suite's "every bound met" is that of V1-V8.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from . import reference_weld as ref
from .base import CASES_DIR, Curve, Metric, Panel, VerifyCase, read_line, read_timeseries

T_BOUND = 0.005
LOAD_BOUND = 0.01
HEAT_BOUND = 0.02
SMOOTH_BOUND = 0.02
#: The load series is judged after this time (s), as issue #18 asks.
SMOOTH_AFTER_S = 5.0


def window_mean(ts: dict, integral: str, window: tuple[float, float]) -> float:
    """Time mean of a rate over the window from its ledger integral (interpolated in t)."""
    t = ts["t_s"]
    a, b = (float(np.interp(w, t, ts[integral])) for w in window)
    return (b - a) / (window[1] - window[0])


def line_rms(run_dir: Path, name: str, coord: str, points: dict) -> tuple[float, np.ndarray]:
    """RMS over the reference points of (T - T_ref) / (T_ref - T0), and T at the points."""
    blocks = read_line(run_dir, name)
    last = blocks[max(blocks)]
    s, T = last[coord], last["T_C"]
    ok = np.isfinite(T)
    p = np.array(list(points))
    got = np.interp(p, s[ok], T[ok])
    want = np.array(list(points.values()))
    return float(np.sqrt(np.mean(((got - want) / (want - ref.T0_C)) ** 2))), got


def revolution_changes(run_dir: Path, after: float) -> dict[str, float]:
    """Largest |change| from row to row, relative to the later row, of the revolution means
    (``loads_revolution.csv``) after ``after`` s."""
    with open(Path(run_dir) / "loads_revolution.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t_s"]) for r in rows])
    out = {}
    for key in ("torque_N_m_per_m", "heat_W_per_m"):
        v = np.array([float(r[key]) for r in rows])[t > after]
        out[key] = float(np.max(np.abs(np.diff(v)) / np.abs(v[1:]))) if v.size > 1 else np.inf
    return out


class PaperWeld(VerifyCase):
    name, label, title = "paper-weld", "V9", "The paper weld against a mesh-based solution"
    in_suite = False
    reference_name = "mesh reference"
    reference_style = "s"
    #: dx = 0.5 mm and 0.35 mm.
    fine_factors = (0.5 / 0.35,)
    order_metric = "T_rms_AA"
    notes = """The production case itself (`cases/paper-validation.toml`, quasi-static scheme, 9 s) against the
body-fitted mesh solution of issue #18 (`python/stirsph/verify/reference_weld.py`; the Brinkman
one agrees with it to 0.13% / 0.15% RMS). Run only when named: `stirsph verify paper-weld
[--fine]` (about 6-12 min at 0.5 mm, 30 min at 0.35 mm on one core). Bounds: issue #18's.

What made the run hot (issue #18; bench/RESULTS.md, "Issue #18"): the tool pairs carried the
particle's own viscosity, so the stress across the layer between the pin and the first ring fell
to the floor's only once the whole ring was at T_melt: a hot zone dx wide where the mesh
solutions have a thin layer at r = R. The start-up heat, bound by conduction from that zone,
followed the ring's width (+18.6% to 0.2 s and +5.7% to 1 s at 0.5 mm, half order in dx). The
pin's wall layer (`solver.quasi_static.wall_layer = "extrapolated"`, docs/model.md) gives the tool
pairs the harmonic-mean viscosity of a layer from the particle to the extrapolated wall
temperature.

With it every heat and load criterion holds at 0.5 mm, and T is converged in dx: the 0.7, 0.5 and
0.35 mm runs agree within 1.4 K at the nine points (bench/RESULTS.md, issue #18 item 8), and
the `--fine` run's differences from the default are below what this comparison resolves, so it
need not do better on every metric. The solve interval's own error is small too: at 0.7 mm to
2 s the default interval (40 steps) is within 0.8% of a solve at every step in the late heat and
torque and 0.23 K at the probes; at 0.5 mm the window heat and torque move by 0.36% and 0.1%
from 40 to 10 steps (bench/RESULTS.md, issue #19, "Fewer solves, kept"). The T bound (0.5% RMS of the
rise) is missed at both spacings. The reference's own ledger does not close: it generates
935.6 kJ/m to 9 s, stores 920.5 kJ/m and loses about 9.5 kJ/m through the edges, so 5.6 kJ/m,
2.4 K of the plate-mean temperature (0.5% of the rise), are neither stored nor lost. The runs'
ledgers close to rounding, and their mean excess at the nine points tracks the stored-heat excess
over the reference, not the heat excess alone. So below about 0.5% this comparison measures the
reference's energy closure as much as the run; the two points far ahead of the tool (x = 40 and
50 mm) agree within about 1 K, those near it, beside it and behind it, where the heat the tool
made has been carried, are 2-7 K hot. The heat to 0.2 s (+8%, not bounded) is made while the cold plate is sheared in the first
milliseconds, for which there is no reference value."""

    @property
    def case_file(self) -> Path:
        return CASES_DIR.parent / "paper-validation.toml"

    def evaluate(self, run_dir: Path, case: dict):
        run_dir = Path(run_dir)
        ts = read_timeseries(run_dir)
        t = ts["t_s"]
        metrics: dict[str, Metric] = {}
        rms_aa, t_aa = line_rms(run_dir, "AA", "x_m", ref.LINE_AA_C)
        rms_bb, t_bb = line_rms(run_dir, "BB", "y_m", ref.LINE_BB_C)
        for name, rms, got, pts, coord in (("AA", rms_aa, t_aa, ref.LINE_AA_C, "x"),
                                           ("BB", rms_bb, t_bb, ref.LINE_BB_C, "y")):
            at = ", ".join(f"{1e3 * p:g}: {g:.1f} ({w:.1f})" for p, g, w in zip(pts, got, pts.values()))
            metrics[f"T_rms_{name}"] = Metric(
                rms, T_BOUND, f"RMS of (T - T_ref) / (T_ref - T0) along {name[0]}-{name[1]} at 9 s; "
                f"{coord}_mm: T_C (reference) {at}")
        heat = window_mean(ts, "heat_J_per_m", ref.WINDOW_S)
        torque = window_mean(ts, "torque_integral_N_m_s_per_m", ref.WINDOW_S)
        metrics["heat_window"] = Metric(
            abs(heat / ref.HEAT_W_PER_M - 1.0), LOAD_BOUND,
            f"|heat rate / reference - 1|, mean over [8.5, 9] s: {heat:.0f} against "
            f"{ref.HEAT_W_PER_M:.0f} W/m")
        metrics["torque_window"] = Metric(
            abs(torque / ref.TORQUE_N_M_PER_M - 1.0), LOAD_BOUND,
            f"|torque / reference - 1|, mean over [8.5, 9] s: {torque:.0f} against "
            f"{ref.TORQUE_N_M_PER_M:.0f} N m/m (2850-2871)")
        q = {s: float(np.interp(s, t, ts["heat_J_per_m"])) for s in ref.HEAT_J_PER_M}
        early = q[0.2] / ref.HEAT_J_PER_M[0.2] - 1.0
        for s, want in ref.HEAT_J_PER_M.items():
            if s < 1.0:
                continue
            metrics[f"heat_to_{s:g}s"] = Metric(
                abs(q[s] / want - 1.0), HEAT_BOUND,
                f"|heat generated to {s:g} s / reference - 1|: {q[s] / 1e3:.1f} against "
                f"{want / 1e3:.1f} kJ/m" + (f" (to 0.2 s, not bounded: {early:+.2%})"
                                             if s == 1.0 else ""))
        smooth = revolution_changes(run_dir, SMOOTH_AFTER_S)
        for key, label in (("torque_N_m_per_m", "torque"), ("heat_W_per_m", "heat")):
            metrics[f"{label}_row_change"] = Metric(
                smooth[key], SMOOTH_BOUND,
                f"largest row-to-row change of the revolution-mean {label} after "
                f"{SMOOTH_AFTER_S:g} s (loads_revolution.csv)")
        panels = [
            Panel("T along A-A at 9 s", "x (mm)", "T (C)",
                  [Curve("", 1e3 * np.array(list(ref.LINE_AA_C)), t_aa,
                         np.array(list(ref.LINE_AA_C.values())))]),
            Panel("T along B-B at 9 s", "y (mm)", "T (C)",
                  [Curve("", 1e3 * np.array(list(ref.LINE_BB_C)), t_bb,
                         np.array(list(ref.LINE_BB_C.values())))]),
            Panel("heat generated", "t (s)", "kJ/m",
                  [Curve("", np.array(list(q)), np.array(list(q.values())) / 1e3,
                         np.array(list(ref.HEAT_J_PER_M.values())) / 1e3)]),
        ]
        return metrics, panels


CASES = [PaperWeld()]
