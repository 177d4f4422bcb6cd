"""``stirsph verify [NAME ...] [--fine] [--out DIR]``: runs the verification cases of
``docs/verification.md`` and writes their reports.

For each case, ``OUT/<case>/`` (default ``runs/verify/<case>/``) holds the normal run outputs
(:func:`stirsph.run.run_case`), ``report.md`` (settings, error table, figure), ``compare.png``
(SPH against exact) and ``metrics.json``; ``OUT/verify.json`` gathers
``{case: {metric: {"value": v, "bound": b, "passed": bool}}}``. With ``--fine`` each case is also
run at dx / f for its refinement factors f into ``OUT/<case>/fine-<i>/``; its metrics enter
verify.json as ``METRIC@dx=DX`` (passed only when under the bound *and* under the default-
resolution value, or negligible against the bound: fine runs must do better), and ``OUT/convergence.json`` holds the observed order
log(e1 / e2) / log(dx1 / dx2) of every metric.
"""

from __future__ import annotations

import math
from pathlib import Path

from .. import io as sio
from ..case import load_case
from .base import Metric, Panel, VerifyCase
from .registry import CASES, by_name

VERIFY_JSON = "verify.json"
#: A fine run "does better" when its error is below the default run's, or when both are
#: negligible against the bound (below NEGLIGIBLE x bound: round-off and steady-state residuals,
#: e.g. V1 at steady state, 3e-6 of V0, where refinement cannot improve anything).
NEGLIGIBLE = 0.01
CONVERGENCE_JSON = "convergence.json"

#: Keys of the resolved case quoted in each report as "the settings the case used".
SETTING_KEYS = (
    "solver.scheme", "solver.flow", "solver.regime", "solver.equation_of_state", "solver.xsph",
    "solver.particle_shifting", "solver.density_diffusion", "solver.density", "solver.viscous_form", "solver.boundary_velocity", "solver.artificial_viscosity",
    "solver.density_variation", "solver.mach_max", "solver.inertia_scaling",
    "solver.cfl_acoustic", "solver.cfl_viscous", "solver.cfl_thermal", "solver.cfl_force",
    "particles.dx", "particles.h_over_dx", "particles.kernel", "domain.kind",
    "material.viscosity_law", "thermal.walls", "thermal.edges", "thermal.initial",
)
SUMMARY_KEYS = ("particles", "steps", "dt_limit", "dt_median_s", "Mach", "Re_scaled",
                "sound_speed_m_s", "energy_mismatch", "wall_time_s")
#: The same for a quasi-static run: the keys that scheme uses (it has no sound speed, inertia
#: scaling, viscous or acoustic step limit; its boundaries and sub-cycled heat use
#: solver.boundary_velocity and solver.cfl_thermal) and its solve counters.
QS_SETTING_KEYS = (
    "solver.scheme", "solver.flow", "solver.boundary_velocity", "solver.cfl_thermal",
    *(f"solver.quasi_static.{k}" for k in (
        "viscous_operator", "pressure_stabilisation", "refresh_every", "refresh_mu_change", "refresh_heating_change", "heating_between_solves", "wall_layer",
        "picard_tol", "picard_max", "advection_cfl", "heating_dT_max", "shifting",
        "reuse_factorisation")),
    "particles.dx", "particles.h_over_dx", "particles.kernel", "domain.kind",
    "material.viscosity_law", "thermal.walls", "thermal.edges", "thermal.initial",
)
QS_SUMMARY_KEYS = ("particles", "steps", "dt_limit", "dt_median_s", "quasi_static.solves",
                   "quasi_static.factorisations", "quasi_static.solve_wall_s",
                   "energy_mismatch", "wall_time_s")


def _get(case: dict, dotted: str):
    node = case
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _quasi_static(case: dict) -> bool:
    return _get(case, "solver.scheme") == "quasi-static"


def settings(case: dict) -> dict:
    keys = QS_SETTING_KEYS if _quasi_static(case) else SETTING_KEYS
    return {k: _get(case, k) for k in keys if _get(case, k) is not None}


def summary_items(case: dict, summary: dict) -> dict:
    """The run's figures quoted in each report (dotted keys reach into the summary's dicts)."""
    keys = QS_SUMMARY_KEYS if _quasi_static(case) else SUMMARY_KEYS
    return {k: _get(summary, k) for k in keys if _get(summary, k) is not None}


def comparison_figure(path: Path, panels: list[Panel], title: str,
                      reference: str = "exact", reference_style: str = "-") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 4.0), squeeze=False)
    for ax, panel in zip(axes[0], panels):
        for i, c in enumerate(panel.curves):
            colour = f"C{i % 10}"
            ax.plot(c.x, c.exact, reference_style, color=colour, lw=1.2, ms=5,
                    label=f"{reference} {c.label}".strip())
            ax.plot(c.x, c.sph, "o", color=colour, ms=3, mfc="none", label=f"SPH {c.label}")
        ax.set_title(panel.title)
        ax.set_xlabel(panel.xlabel)
        ax.set_ylabel(panel.ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fmt(x) -> str:
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def report_text(vc: VerifyCase, case: dict, summary: dict, metrics: dict[str, Metric],
                fine: list[dict] | None = None, orders: dict | None = None) -> str:
    ok = all(m.passed for m in metrics.values())
    lines = [f"# {vc.label} {vc.title} (`{vc.name}`)", "",
             f"Case file: `{vc.case_file_label}`"
             + (" with " + ", ".join(f"`{o}`" for o in vc.overrides) if vc.overrides else "")
             + f". Status of the run: "
             f"{summary.get('status')}. Result: **{'PASS' if ok else 'FAIL'}**.", ""]
    if vc.notes:
        lines += [vc.notes.strip(), ""]
    lines += ["## Settings", "", "| key | value |", "|---|---|"]
    lines += [f"| `{k}` | {_fmt(v)} |" for k, v in settings(case).items()]
    lines += ["", "| run | value |", "|---|---|"]
    lines += [f"| {k} | {_fmt(v)} |" for k, v in summary_items(case, summary).items()]
    lines += ["", "## Errors at the default resolution", "",
              "| metric | value | bound | passed | meaning |", "|---|---|---|---|---|"]
    for k, m in metrics.items():
        lines.append(f"| `{k}` | {m.value:.4g} | {m.bound:.4g} | "
                     f"{'yes' if m.passed else '**no**'} | {m.description} |")
    if fine:
        lines += ["", "## Convergence in dx", "",
                  "| metric | " + " | ".join(f"dx = {f['dx']:.4g}" for f in fine) + " | order |",
                  "|---|" + "---|" * (len(fine) + 1)]
        for k in metrics:
            vals = " | ".join(f"{f['metrics'][k].value:.4g}" if k in f["metrics"] else "-"
                              for f in fine)
            order = (orders or {}).get(k)
            lines.append(f"| `{k}` | {vals} | {order:.2f} |" if order is not None
                         else f"| `{k}` | {vals} | - |")
    lines += ["", f"## SPH against {vc.reference_name}", "",
              f"![SPH against {vc.reference_name}](compare.png)", ""]
    return "\n".join(lines)


def observed_orders(fine: list[dict]) -> dict[str, float]:
    """log(e_i / e_last) / log(dx_i / dx_last) between the coarsest and the finest run."""
    first, last = fine[0], fine[-1]
    out = {}
    for k, m in first["metrics"].items():
        if k in last["metrics"]:
            e1, e2 = m.value, last["metrics"][k].value
            if e1 > 0 and e2 > 0 and math.isfinite(e1) and math.isfinite(e2):
                out[k] = math.log(e1 / e2) / math.log(first["dx"] / last["dx"])
    return out


def run_one(vc: VerifyCase, out_dir: Path, overrides=(), progress=False,
            run: bool = True) -> tuple[dict, dict, dict]:
    """Runs the case (with extra overrides) into out_dir; returns (case, summary, metrics).
    ``run=False`` evaluates the outputs already in out_dir instead (``stirsph verify
    --no-run``: reports refreshed without rerunning)."""
    import json

    from ..run import run_case

    case = load_case(vc.case_file, list(vc.overrides) + list(overrides))
    if run:
        summary = run_case(case, out_dir, progress=progress, source=vc.case_file)
    else:
        try:
            summary = json.loads((Path(out_dir) / "summary.json").read_text(encoding="utf-8"))
        except FileNotFoundError:
            from ..case import CaseError

            raise CaseError(f"{out_dir}: no run to evaluate (run without --no-run)") from None
    if summary.get("status") != "done":
        metrics = {"run": Metric(math.inf, 0.0, f"the run ended {summary.get('status')}: "
                                 f"{summary.get('diagnosis', '')}")}
        return case, summary, metrics
    metrics, panels = vc.evaluate(out_dir, case)
    comparison_figure(out_dir / "compare.png", panels,
                      f"{vc.label} {vc.title}: SPH against {vc.reference_name}", vc.reference_name,
                      vc.reference_style)
    return case, summary, metrics


def verify(names=None, fine=False, out="runs/verify", progress=False, echo=print,
           run: bool = True) -> dict:
    """Runs the named cases (all when None); returns the content of verify.json."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    chosen = [by_name(n) for n in names] if names else [vc for vc in CASES if vc.in_suite]
    path = out / VERIFY_JSON
    result = sio_read_json(path)
    conv = sio_read_json(out / CONVERGENCE_JSON)
    for vc in chosen:
        echo(f"{vc.label} {vc.name}: running {vc.case_file.name}")
        run_dir = out / vc.name
        case, summary, metrics = run_one(vc, run_dir, progress=progress, run=run)
        entry = {k: m.as_json() for k, m in metrics.items()}
        studies, orders = None, None
        if fine and summary.get("status") == "done":
            dx0 = case["particles"]["dx"]
            studies = [{"dx": dx0, "metrics": metrics}]
            for i, f in enumerate(vc.fine_factors, start=1):
                dx = dx0 / f
                echo(f"  fine run dx = {dx:.4g}")
                _, s_f, m_f = run_one(vc, run_dir / f"fine-{i}", [f"particles.dx={dx!r}"],
                                      run=run)
                studies.append({"dx": dx, "metrics": m_f})
                for k, m in m_f.items():
                    coarse = metrics.get(k)
                    better = (coarse is None or m.value <= coarse.value
                              or m.value < NEGLIGIBLE * m.bound)
                    entry[f"{k}@dx={dx:.4g}"] = {"value": float(m.value), "bound": float(m.bound),
                                                 "passed": bool(m.passed and better)}
            orders = observed_orders(studies)
            conv[vc.name] = {"dx": [s["dx"] for s in studies],
                             "errors": {k: [s["metrics"][k].value if k in s["metrics"] else None
                                            for s in studies] for k in metrics},
                             "order": orders}
        result[vc.name] = entry
        sio.write_json(run_dir / "metrics.json", entry)
        sio.write_json(run_dir / "settings.json", {"settings": settings(case),
                                                   "summary": summary_items(case, summary)})
        sio.atomic_write_text(run_dir / "report.md",
                              report_text(vc, case, summary, metrics, studies, orders))
        for k, m in entry.items():
            echo(f"  {k}: {m['value']:.4g} (bound {m['bound']:.4g}) "
                 f"{'pass' if m['passed'] else 'FAIL'}")
        sio.write_json(path, result)
        if conv:
            sio.write_json(out / CONVERGENCE_JSON, conv)
    return result


def sio_read_json(path: Path) -> dict:
    import json

    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (FileNotFoundError, ValueError):
        return {}


def all_passed(result: dict, names=None) -> bool:
    keys = names or list(result)
    return all(m["passed"] for k in keys for m in result.get(k, {}).values())
