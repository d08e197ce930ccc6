"""What a parameter field may be: its SI unit, allowed range and description (:data:`SPECS`), and where a value comes from (:class:`Provenance`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .. import units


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


def _spec(unit, lo, hi, desc, *, lo_open=False, hi_open=False, display=None) -> FieldSpec:
    return FieldSpec(unit, lo, hi, lo_open, hi_open, desc, display or unit)


INF = math.inf

# the orders a of the rubber's fractional term the toolbox computes (see pneustudy.params.ALPHA_MIN)
ALPHA_MIN, ALPHA_MAX = 0.01, 1.99

#: Field specifications by section; the single source of ranges and units.
SPECS: dict[str, dict[str, FieldSpec]] = {
    "geometry": {
        "L1": _spec("m", 0, 1, "step length of the air chamber", lo_open=True, display="mm"),
        "L2": _spec("m", 0, 1, "length of the air spring cavity", lo_open=True, display="mm"),
        "D1": _spec("m", 0, 1, "outer diameter of the rubber connector", lo_open=True, display="mm"),
        "D2": _spec("m", 0, 1, "inner diameter of the fixed bogie", lo_open=True, display="mm"),
        "eps2": _spec("-", 0, 1, "d_m / D1, inner/outer connector diameter", lo_open=True, hi_open=True),
        "lm": _spec("m", 0, 1, "floating displacement inside the chamber", display="mm"),
    },
    "gas": {
        "polytropic_index": _spec("-", 1.0, 1.67, "polytropic index lambda (1 isothermal, 1.4 adiabatic)"),
        "pressure_abs": _spec("Pa", units.P_ATM, 20e5, "chamber pressure at equilibrium, absolute",
                              lo_open=True, display="bar"),
        "p_atm": _spec("Pa", 0.5e5, 1.2e5, "ambient pressure P0, absolute", display="bar"),
    },
    "rubber": {
        "E": _spec("Pa", 0, 1e9, "Young's modulus of the rubber", lo_open=True, display="MPa"),
        "thickness": _spec("m", 0, 0.05, "rubber wall thickness delta", lo_open=True, display="mm"),
        "alpha": _spec("-", ALPHA_MIN, ALPHA_MAX, "fractional order a of the Kelvin-Voigt element"),
        "b": _spec("N*s^a/m", 0, INF, "fractional damping coefficient b"),
        "h0": _spec("m", 0, 1, "activation length of the rubber elastic stiffness", display="mm"),
    },
    "rig": {
        "payload": _spec("kg", 0, 1000, "payload mass m0 on the platform"),
        "platform_mass": _spec("kg", 0, 1000, "moving mass of the platform itself"),
        "friction": _spec("-", 0, 1, "friction coefficient f of one linear bearing (Eq 19)"),
        "support_stiffness": _spec("N/m", 0, INF, "stiffness of a parallel path bogie-platform"),
        "n_springs": _spec("-", 1, 2, "number of pneumatic springs in parallel (1 or 2)"),
        "mount_stiffness": _spec("N/m", 0, INF, "stiffness of the payload's mount on the platform (0: rigid, "
                                 "the payload moves with the platform)"),
        "mount_damping_ratio": _spec("-", 0, 2, "damping ratio of the payload on its mount, "
                                     "c_c / (2 sqrt(k_c m0))"),
    },
    "excitation": {
        "frequency": _spec("Hz", 0, 1e5, "excitation frequency", lo_open=True),
        "amplitude": _spec("m", 0, 1, "displacement amplitude of the bogie (0: use peak_velocity)", display="mm"),
        "peak_velocity": _spec("m/s", 0, 100, "peak bogie velocity (0: use amplitude)"),
    },
}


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

