"""The verification cases, in the order of docs/verification.md."""

from __future__ import annotations

from . import (cases_annulus, cases_cavity, cases_channel, cases_conduction, cases_energy,
               cases_power_law, cases_rosenthal, cases_weld)
from .base import VerifyCase

CASES: list[VerifyCase] = [*cases_channel.CASES, *cases_power_law.CASES, *cases_annulus.CASES,
                            *cases_conduction.CASES,
                           *cases_rosenthal.CASES, *cases_cavity.CASES, *cases_energy.CASES,
                           *cases_weld.CASES]


def by_name(name: str) -> VerifyCase:
    for vc in CASES:
        if vc.name == name or vc.label.lower() == name.lower():
            return vc
    from ..case import CaseError

    raise CaseError(f"no verification case {name!r}; known: "
                    + ", ".join(f"{c.name} ({c.label})" for c in CASES))
