"""Where a paper-validation run's temperature excess over the issue #18 reference comes from:
the heat it generated, or the energy the reference's own ledger does not account for.

    python studies/issue18/energy_gap.py RUN [RUN ...]

For each 9-s run folder it prints, at t = 9 s:
- the run's heat generated, edge loss and stored heat (its ledger closes to rounding), and the
  edge loss recomputed from the particles' temperatures at the edges (the last VTU);
- the reference's heat and stored heat (issue #18's table) and the loss they imply
  (heat - stored);
- the reference's edge loss estimated from the run's: the run's loss times the ratio of the
  reference's to the run's temperature rise at the four edge points of A-A and B-B
  (x = 0 and 50 mm, y = 0 and 20 mm), where the two differ by 1-2%;
- the plate-mean temperature excess that the stored heats imply, (stored - stored_ref) /
  (rho c_p A), and the one that the heats alone would (heat - heat_ref, the losses equal);
- the mean excess of T at the nine reference points of A-A and B-B.
"""
from __future__ import annotations

import csv
import glob
import math
import sys
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare_reference import AA_REF, BB_REF, T0  # noqa: E402

HEAT_REF_9, STORED_REF_9 = 935600.0, 920500.0
EDGE_POINTS = (("AA", "x_m", 0.0), ("AA", "x_m", 0.05), ("BB", "y_m", 0.0), ("BB", "y_m", 0.02))


def line_values(run: Path, name: str, coord: str) -> tuple[np.ndarray, np.ndarray]:
    files = sorted((run / "lines").glob(f"{name}*.csv")) if (run / "lines").is_dir() else sorted(run.glob(f"line_{name}*.csv"))
    with open(files[-1]) as f:
        rs = list(csv.DictReader(f))
    s = np.array([float(r[coord]) for r in rs])
    t = np.array([float(r["T_C"]) if r["T_C"] else math.nan for r in rs])
    ok = np.isfinite(t)
    return s[ok], t[ok]


def edge_loss_from_field(run: Path, dx: float, length: float, width: float, h_edge: float) -> float:
    import meshio

    vtu = sorted(glob.glob(str(run / "vtu" / "workpiece_*.vtu")))[-1]
    m = meshio.read(vtu)
    x, t = m.points[:, :2], m.point_data["T_C"]
    return float(sum(np.sum(h_edge * (t[d < dx] - T0) * dx) for d in (x[:, 0], length - x[:, 0], x[:, 1], width - x[:, 1])))


def main(paths: list[str]) -> None:
    for p in paths:
        run = Path(p)
        case = tomllib.loads((run / "case.resolved.toml").read_text())
        with open(run / "timeseries.csv") as f:
            last = list(csv.DictReader(f))[-1]
        if float(last["t_s"]) < 9.0 - 1e-9:
            print(f"== {run}: ends at {last['t_s']} s, not 9 s")
            continue
        heat, loss, stored = (float(last[k]) for k in ("heat_J_per_m", "loss_J_per_m", "stored_J_per_m"))
        d, mat, th = case["domain"], case["material"], case["thermal"]
        rho_c = mat["density"] * mat["specific_heat"]
        area = d["length"] * d["width"] - math.pi * case["tool"]["radius"] ** 2
        field_loss_rate = edge_loss_from_field(run, case["particles"]["dx"], d["length"], d["width"], th["h_edge"])
        lines = {"AA": line_values(run, "AA", "x_m"), "BB": line_values(run, "BB", "y_m")}
        refs = {"AA": AA_REF, "BB": BB_REF}
        rise_run = [float(np.interp(s0, *lines[n])) - T0 for n, _, s0 in EDGE_POINTS]
        rise_ref = [refs[n][s0] - T0 for n, _, s0 in EDGE_POINTS]
        ref_loss_est = loss * sum(rise_ref) / sum(rise_run)
        excess = [float(np.interp(s0, *lines[n])) - tref for n in ("AA", "BB") for s0, tref in refs[n].items()]
        print(f"== {run}")
        print(f"  run: heat {heat / 1e3:.1f}, edge loss {loss / 1e3:.2f}, stored {stored / 1e3:.1f} kJ/m;"
              f" edge loss rate at 9 s {float(last['loss_W_per_m']):.0f} W/m (from the edge particles' T: {field_loss_rate:.0f})")
        print(f"  reference: heat {HEAT_REF_9 / 1e3:.1f}, stored {STORED_REF_9 / 1e3:.1f} kJ/m: implied loss"
              f" {(HEAT_REF_9 - STORED_REF_9) / 1e3:.2f} kJ/m; its edge loss from the run's, scaled by the edge"
              f" points' rise ({sum(rise_ref) / sum(rise_run):.4f}): {ref_loss_est / 1e3:.2f} kJ/m")
        print(f"  gap in the reference's ledger (heat - stored - estimated loss): {(HEAT_REF_9 - STORED_REF_9 - ref_loss_est) / 1e3:.2f} kJ/m"
              f" = {(HEAT_REF_9 - STORED_REF_9 - ref_loss_est) / (rho_c * area):.2f} K of plate mean")
        print(f"  plate-mean excess over the reference: from the stored heats {(stored - STORED_REF_9) / (rho_c * area):+.2f} K,"
              f" from the heats alone {(heat - HEAT_REF_9) / (rho_c * area):+.2f} K;"
              f" mean excess at the nine points {np.mean(excess):+.2f} K")


if __name__ == "__main__":
    main(sys.argv[1:])
