"""What a verification case is: its case file, its metrics with their bounds, the exact solution it
is compared with, and the figure of SPH against exact.

A case module (``python/stirsph/verify/cases_*.py``) defines one :class:`VerifyCase` subclass per
case of ``docs/verification.md`` and registers an instance in ``CASES`` of
:mod:`stirsph.verify.registry`. The runner (:mod:`stirsph.verify.runner`) runs its case file with
:func:`stirsph.run.run_case`, then calls :meth:`VerifyCase.evaluate` on the run folder.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from .. import io as sio

#: The repository's cases/verify folder.
def _cases_dir() -> Path:
    """The verification case files: the repository's ``cases/verify`` next to the sources (an
    editable install or a checkout on the path), else ``cases/verify`` under the current directory
    (``pip install .`` then ``stirsph verify`` in the checkout). The wheel does not carry them."""
    here = Path(__file__).resolve().parent
    for candidate in (here.parents[2] / "cases" / "verify", Path.cwd() / "cases" / "verify"):
        if (candidate / "couette.toml").is_file():
            return candidate
    return here.parents[2] / "cases" / "verify"


CASES_DIR = _cases_dir()


@dataclasses.dataclass
class Metric:
    """One measured error, its bound and whether it passed (value < bound)."""

    value: float
    bound: float
    description: str = ""

    @property
    def passed(self) -> bool:
        return bool(np.isfinite(self.value) and self.value < self.bound)

    def as_json(self) -> dict:
        return {"value": float(self.value), "bound": float(self.bound), "passed": self.passed}


@dataclasses.dataclass
class Curve:
    """One panel series of the comparison figure: SPH points against the exact line."""

    label: str
    x: np.ndarray
    sph: np.ndarray
    exact: np.ndarray


@dataclasses.dataclass
class Panel:
    title: str
    xlabel: str
    ylabel: str
    curves: list[Curve]


class VerifyCase:
    """A verification case. Subclasses set the class attributes and implement :meth:`evaluate`."""

    #: Entry name: the folder runs/verify/<name>/ and, unless ``base`` is set, the case file
    #: cases/verify/<name>.toml.
    name: str = ""
    #: The case file cases/verify/<base>.toml when an entry runs another entry's case with
    #: ``overrides`` (e.g. the ``-qs`` entries: the same physical set-up with the quasi-static
    #: scheme); empty: the entry's own name.
    base: str = ""
    #: Label in docs/verification.md (V1, V4b, ...).
    label: str = ""
    title: str = ""
    #: Overrides applied on top of the case file at every resolution (none by default: the
    #: case file holds the settings).
    overrides: tuple[str, ...] = ()
    #: Refinement factors of the --fine study (dx / f for each f).
    fine_factors: tuple[float, ...] = (2.0,)
    #: The metric whose convergence in dx is reported first.
    order_metric: str = ""
    #: Why the settings are what they are, written into the report.
    notes: str = ""
    #: Whether ``stirsph verify`` without names runs it (False: only when named, e.g. V9, the
    #: production weld against a mesh-based solution, which takes minutes).
    in_suite: bool = True
    #: What the SPH run is compared with, in the figure's legend.
    reference_name: str = "exact"
    #: Its matplotlib format in the figure: a line for an exact solution, markers for values at
    #: points.
    reference_style: str = "-"

    @property
    def case_file(self) -> Path:
        return CASES_DIR / f"{self.base or self.name}.toml"

    @property
    def case_file_label(self) -> str:
        """The case file as the reports name it: relative to the repository's cases/."""
        return f"cases/{self.case_file.relative_to(CASES_DIR.parent).as_posix()}"

    def evaluate(self, run_dir: Path, case: dict) -> tuple[dict[str, Metric], list[Panel]]:
        """The metrics of a finished run in ``run_dir`` and the panels of its figure."""
        raise NotImplementedError


#: The override of the ``-qs`` entries: V4, V4b and V8 run with both schemes (issue #3), the
#: quasi-static one on the explicit entry's own case file, with the scheme's defaults.
QUASI_STATIC = ('solver.scheme="quasi-static"',)


# ---- helpers the case modules share -------------------------------------------------------------


def read_line(run_dir: Path, name: str) -> dict[float, dict[str, np.ndarray]]:
    """line_NAME.csv of a run as {t: {column: array}} in file order."""
    header, rows = sio.read_csv(Path(run_dir) / f"line_{name}.csv")
    data = np.array([[sio.cell_float(c) for c in r] for r in rows], dtype=float)
    out: dict[float, dict[str, np.ndarray]] = {}
    for t in dict.fromkeys(data[:, 0]):
        block = data[data[:, 0] == t]
        out[float(t)] = {h: block[:, i] for i, h in enumerate(header)}
    return out


def read_timeseries(run_dir: Path) -> dict[str, np.ndarray]:
    """timeseries.csv of a run as {column: array} (numeric columns only)."""
    header, rows = sio.read_csv(Path(run_dir) / "timeseries.csv")
    out = {}
    for i, h in enumerate(header):
        try:
            out[h] = np.array([sio.cell_float(r[i]) for r in rows], dtype=float)
        except ValueError:
            continue
    return out


def rel_l2(sph, exact, scale=None) -> float:
    """sqrt(sum (sph - exact)^2 / sum scale^2), scale = exact by default (NaN samples count as
    failures: the result is NaN)."""
    sph, exact = np.asarray(sph, float), np.asarray(exact, float)
    ref = exact if scale is None else np.broadcast_to(np.asarray(scale, float), exact.shape)
    return float(np.sqrt(np.sum((sph - exact) ** 2) / np.sum(ref**2)))


def linf(sph, exact, scale: float) -> float:
    return float(np.max(np.abs(np.asarray(sph, float) - np.asarray(exact, float))) / scale)
