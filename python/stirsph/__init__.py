"""stirsph: a meshless (SPH) thermo-mechanical simulator of friction stir welding.

The numerical core is the compiled extension ``stirsph._core`` (Rust); this package validates
case files (:mod:`stirsph.case`), drives runs and writes their outputs (:mod:`stirsph.run`,
:mod:`stirsph.io`), plots (:mod:`stirsph.post`) and offers the ``stirsph`` command
(:mod:`stirsph.cli`). Importing it does not import the core.
"""

from __future__ import annotations

import tomllib
from importlib import metadata
from pathlib import Path


def _version() -> str:
    """The installed distribution's version, else the checkout's pyproject.toml version."""
    try:
        return metadata.version("stirsph")
    except metadata.PackageNotFoundError:
        pass
    pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
    try:
        with pyproject.open("rb") as f:
            return tomllib.load(f)["project"]["version"] + "+checkout"
    except (OSError, KeyError, tomllib.TOMLDecodeError):
        return "unknown"


__version__ = _version()

from .case import CaseError, load_case  # noqa: E402  (after __version__, which case users read)
from .sweep import sweep  # noqa: E402  (process windows; imports Dask only when it runs)

__all__ = ["CaseError", "load_case", "sweep", "__version__"]
