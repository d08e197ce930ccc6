"""What a parameter field may be: its SI unit, allowed range and description (:data:`SPECS`), and where a value comes from (:class:`Provenance`)."""

from __future__ import annotations

import math
from dataclasses import dataclass



PROVENANCES = ("paper", "assumed", "calibrated")


@dataclass(frozen=True)
class FieldSpec:
    """SI unit, allowed range and description of one parameter field.

    Attributes
    ----------
    unit : str
        SI unit of the stored value.
    lo, hi : float
        Allowed range.
    lo_open, hi_open : bool
        Whether ``lo`` / ``hi`` themselves are excluded.
    description : str
        One line, shown in tables and error messages.
    display_unit : str
        Unit used in parameter files and tables (e.g. ``mm`` for ``m``).
    """

    unit: str
    lo: float
    hi: float
    lo_open: bool
    hi_open: bool
    description: str
    display_unit: str


def field_spec(unit, lo, hi, desc, *, lo_open=False, hi_open=False, display=None) -> FieldSpec:
    """A :class:`FieldSpec` (``display`` defaults to ``unit``)."""
    return FieldSpec(unit, lo, hi, lo_open, hi_open, desc, display or unit)


INF = math.inf

@dataclass(frozen=True)
class Provenance:
    """Where a parameter value comes from.

    Attributes
    ----------
    source : {'paper', 'assumed', 'calibrated'}
    note : str
        One line: table/equation/section, or how it was chosen or fitted.
    given_value, given_unit : float, str
        The value and unit as written in the parameter file.
    """

    source: str
    note: str
    given_value: float
    given_unit: str

    def __post_init__(self) -> None:
        if self.source not in PROVENANCES:
            raise ValueError(f"provenance: {self.source!r} is not allowed; allowed: {', '.join(PROVENANCES)}")

