"""Compare a paper-validation run folder with the independent mesh-based reference of issue #18.

    python studies/issue18/compare_reference.py RUN [RUN ...]

Prints the cumulative heat at 0.2/1/2/4/9 s, the window means over [8.5, 9] s (time means from
the ledger integrals), T along A-A and B-B at 9 s at the reference points, and the RMS of the
differences as a fraction of the temperature rise. The reference numbers are those of issue #18
(`stirsph.verify.reference_weld`; `stirsph verify paper-weld` gives the same comparison as V9).
"""
from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

from stirsph.verify import reference_weld as _ref

T0 = _ref.T0_C
HEAT_REF = _ref.HEAT_J_PER_M
AA_REF = _ref.LINE_AA_C  # x (m): T (C), y = 10 mm
BB_REF = _ref.LINE_BB_C  # y (m): T (C), x = 25 mm
LOADS_REF = {"heat_W_per_m": _ref.HEAT_W_PER_M, "torque_N_m_per_m": _ref.TORQUE_N_M_PER_M}


def rows(run: Path) -> list[dict]:
    with open(run / "timeseries.csv") as f:
        return [{k: float(v) if v not in ("", None) else math.nan for k, v in r.items() if k != "dt_limit"} for r in csv.DictReader(f)]


def at(rs: list[dict], t: float, key: str) -> float:
    ts = np.array([r["t_s"] for r in rs])
    return float(np.interp(t, ts, [r[key] for r in rs]))


def line(run: Path, name: str, coord: str, ref: dict) -> tuple[list, float]:
    files = sorted((run / "lines").glob(f"{name}*.csv")) if (run / "lines").is_dir() else sorted(run.glob(f"line_{name}*.csv"))
    if not files:
        return [], math.nan
    with open(files[-1]) as f:
        rs = list(csv.DictReader(f))
    s = np.array([float(r[coord]) for r in rs])
    T = np.array([float(r["T_C"]) if r["T_C"] else math.nan for r in rs])
    ok = np.isfinite(T)
    out, errs = [], []
    for p, tref in ref.items():
        tv = float(np.interp(p, s[ok], T[ok]))
        out.append((p * 1e3, round(tv, 1), round(tref, 1)))
        errs.append((tv - tref) / (tref - T0))
    return out, float(np.sqrt(np.mean(np.square(errs))))


def main(paths: list[str]) -> None:
    for p in paths:
        run = Path(p)
        rs = rows(run)
        tend = rs[-1]["t_s"]
        print(f"== {run}  (to {tend:g} s)")
        heat = [(t, round(at(rs, t, "heat_J_per_m")), f"{at(rs, t, 'heat_J_per_m') / h - 1:+.2%}") for t, h in HEAT_REF.items() if t <= tend + 1e-9]
        print("cumulative heat (t, J/m, vs ref):", heat)
        s = json.loads((run / "summary.json").read_text())
        loads = s.get("loads") or {}
        for k, ref in LOADS_REF.items():
            if k in loads:
                print(f"{k}: {loads[k]:.0f} (ref {ref:.0f}, {loads[k] / ref - 1:+.2%}); solved {loads.get('solved_' + k, math.nan):.0f}")
        if tend >= 9.0 - 1e-9:
            aa, ra = line(run, "AA", "x_m", AA_REF)
            bb, rb = line(run, "BB", "y_m", BB_REF)
            print("A-A (x_mm, T, ref):", aa, f"RMS {ra:.2%}")
            print("B-B (y_mm, T, ref):", bb, f"RMS {rb:.2%}")


if __name__ == "__main__":
    main(sys.argv[1:])
