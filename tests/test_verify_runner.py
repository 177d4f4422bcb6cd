"""`stirsph verify` end to end on the cheapest case (V5d, default resolution): the run folder,
report.md, the figure, verify.json in its contracted form, the exit code (0 when the case meets its
bounds, as it does at the default resolution; 4 when a bound is missed, at a coarser one), and docs
generation."""
import json

import pytest

pytest.importorskip("stirsph._core")
from stirsph.cli import main  # noqa: E402
from stirsph.verify import report  # noqa: E402


def test_verify_writes_reports_and_json(tmp_path):
    out = tmp_path / "verify"
    code = main(["verify", "conduction-robin", "--out", str(out)])
    result = json.loads((out / "verify.json").read_text())
    assert set(result) == {"conduction-robin"}
    for metric in result["conduction-robin"].values():
        assert set(metric) == {"value", "bound", "passed"}
    # V5d meets its bounds at the default resolution (0.23% and 0.56%, bound 1%): exit code 0
    assert all(m["passed"] for m in result["conduction-robin"].values()), result
    assert code == 0
    run = out / "conduction-robin"
    for name in ("report.md", "compare.png", "timeseries.csv", "line_axis.csv", "summary.json"):
        assert (run / name).is_file(), name
    text = (run / "report.md").read_text()
    assert "| `solver.flow` | False |" in text and "l2_t1" in text
    docs = tmp_path / "docs"
    page = report.write_docs(out, docs)
    body = page.read_text()
    assert "V5d" in body and "validation/conduction-robin.png" in body
    assert (docs / "validation" / "conduction-robin.png").is_file()


def test_verify_missed_bound_exits_4(tmp_path, monkeypatch, capsys):
    """The same case at twice the spacing misses its t = 1 s bound (the edge model is first order:
    1.2% at dx = 0.5 mm, 2026-12-20): `stirsph verify` says so and exits with 4."""
    from stirsph.verify.registry import by_name

    vc = by_name("conduction-robin")
    monkeypatch.setattr(vc, "overrides", tuple(vc.overrides) + ("particles.dx=5e-4",))
    out = tmp_path / "verify"
    code = main(["verify", "conduction-robin", "--out", str(out)])
    metrics = json.loads((out / "verify.json").read_text())["conduction-robin"]
    assert metrics["l2_t1"]["passed"] is False and metrics["l2_t1"]["value"] > 0.01, metrics
    assert metrics["l2_t0.2"]["passed"] is True, metrics
    assert code == 4
    assert "some bounds FAILED" in capsys.readouterr().out


def test_verify_unknown_case_is_a_usage_error(tmp_path):
    assert main(["verify", "no-such-case", "--out", str(tmp_path)]) == 2


def test_every_sampling_line_is_sampled():
    """Two lines sampled at the same time both get their event (the schedule once bound every
    line's events to the last line's index)."""
    from stirsph.case import load_case
    from stirsph.run import events
    from stirsph.verify.base import CASES_DIR

    case = load_case(CASES_DIR / "rosenthal.toml")
    assert [e.lines for e in events(case) if e.lines] == [[0, 1]]


def test_docs_of_a_partial_run_replace_only_its_cases():
    from stirsph.verify.registry import by_name
    from stirsph.verify.report import splice

    def page(values):
        rows, secs = [], []
        for name, v in values.items():
            vc = by_name(name)
            rows.append(f"| {vc.label} `{vc.name}` | `l2` | {v} | 0.01 | yes |")
            secs.append(f"## {vc.label} {vc.title} (`cases/verify/{vc.case_file.name}`)\n\nvalue {v}\n")
        return "# V\n\n| case | metric | value | bound | passed |\n|---|---|---|---|---|\n" + "\n".join(rows) + "\n\n" + "\n".join(secs)

    old = page({"couette": "1", "poiseuille": "2"})
    new = page({"poiseuille": "3"})
    out = splice(old, new, ["poiseuille"])
    assert out == page({"couette": "1", "poiseuille": "3"})
    # A case the old page lacks is added.
    out = splice(page({"couette": "1"}), new, ["poiseuille"])
    assert "| V2 `poiseuille` | `l2` | 3 |" in out and "value 3" in out and "value 1" in out
