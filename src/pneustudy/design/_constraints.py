"""The design problem's variables, its constraints file and its frequency grids."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np

from .. import units
from .._files import check_keys, read_toml
from .._validate import check_positive, check_range
from ..params import DATA_DIR, ParameterSet
from . import N_BAND, N_PEAK, VARIABLES


NV = len(VARIABLES)
#: Display unit and factor from SI of each variable.
DISPLAY = {"D1": ("mm", 1e3), "D2": ("mm", 1e3), "L1": ("mm", 1e3), "L2": ("mm", 1e3),
            "eps2": ("-", 1.0), "lm": ("mm", 1e3), "pressure_abs": ("bar", 1e-5),
            "k_support": ("N/mm", 1e-3), "c_support": ("N*s/m", 1.0)}
SCALE = np.array([1e-3, 1e-3, 1e-3, 1e-3, 1.0, 1e-3, 1e5, 1e3, 1e2])   # internal variable = SI / scale

CONSTRAINTS_FILE = DATA_DIR / "design" / "constraints.toml"
#: Fields of the constraints file and the unit of their value in the file.
CFIELDS = {
    "envelope": "-", "eps2_min": "-", "eps2_max": "-", "clearance": "mm", "payload_change": "-",
    "stroke": "mm", "working_stroke": "mm", "min_volume": "-", "pressure_min": "bar",
    "pressure_max": "bar", "support_share_min": "-", "support_share_max": "-",
    "support_stiffness_min": "N/mm", "support_stiffness_max": "N/mm", "support_travel": "mm",
    "support_damping_max": "N*s/m", "peak_max": "%", "peak_f_min": "Hz", "peak_f_max": "Hz",
    "rubber_damping": "-",
}


@dataclass(frozen=True)
class Constraints:
    """Design constraints (SI; see the module doc and ``data/design/constraints.toml``).

    Attributes
    ----------
    envelope : float
        Relative half-width of the box of ``D1, D2, L1, L2`` around the reference spring.
    eps2_min, eps2_max : float
        Bounds of ``eps2``.
    clearance : float
        Radial gap between connector and bogie bore (m).
    payload_change : float
        Relative payload change of the static-stroke check.
    stroke : float
        Largest static sag for that change (m).
    working_stroke : float
        Dynamic stroke the chamber must allow (m).
    min_volume : float
        ``V(L2 - working_stroke) / V(L2)`` lower bound.
    pressure_min, pressure_max : float
        Absolute pressure bounds (Pa).
    support_share_min, support_share_max : float
        Bounds of the share of the moving weight carried by the support springs.
    support_stiffness_min, support_stiffness_max : float
        Bounds of the support springs' total stiffness ``k_s`` (N/m).
    support_travel : float
        Largest static compression of the support springs (m): preload ``<= k_s support_travel``.
    support_damping_max : float
        Largest viscous coefficient of the support damper (N s/m); 0: no damper.
    peak_max : float
        Largest ``|T|`` (ratio) over ``[peak_f_min, peak_f_max]``.
    peak_f_min, peak_f_max : float
        Frequency range of the peak bound (Hz).
    rubber_damping : float
        1: ``b`` scales with the connector's geometric factor; 0: ``b`` fixed.
    notes : dict
        One note per field (from the file).
    """

    envelope: float = 0.5
    eps2_min: float = 0.2
    eps2_max: float = 0.9
    clearance: float = 2e-3
    payload_change: float = 0.1
    stroke: float = 5e-3
    working_stroke: float = 10e-3
    min_volume: float = 0.1
    pressure_min: float = 1.1e5
    pressure_max: float = 3.0e5
    support_share_min: float = 0.0
    support_share_max: float = 1.5
    support_stiffness_min: float = 0.0
    support_stiffness_max: float = 2.0e4
    support_travel: float = 20e-3
    support_damping_max: float = 1000.0
    peak_max: float = 3.0
    peak_f_min: float = 0.5
    peak_f_max: float = 200.0
    rubber_damping: float = 1.0
    notes: Mapping[str, str] = field(default_factory=dict, compare=False)

    def table(self):
        """The constraints in the units of the constraints file, with their notes.

        Returns
        -------
        pandas.DataFrame
            ``constraint, value, unit, note``.
        """
        import pandas as pd

        rows = []
        for k, unit in CFIELDS.items():
            rows.append({"constraint": k, "value": units.from_si(getattr(self, k), unit), "unit": unit,
                         "note": self.notes.get(k, "")})
        return pd.DataFrame(rows)

    def __post_init__(self) -> None:
        check_range("envelope", self.envelope, 0, 1, lo_open=True, hi_open=True)
        check_range("eps2_min", self.eps2_min, 0, 1, lo_open=True, hi_open=True)
        check_range("eps2_max", self.eps2_max, 0, 1, lo_open=True, hi_open=True)
        check_range("clearance", self.clearance, 0, 0.05, unit="m")
        check_range("payload_change", self.payload_change, 0, 1, lo_open=True)
        check_positive("stroke", self.stroke, unit="m")
        check_range("working_stroke", self.working_stroke, 0, 0.5, unit="m")
        check_range("min_volume", self.min_volume, 0, 1, hi_open=True)
        check_range("pressure_min", self.pressure_min, 0, 20e5, lo_open=True, unit="Pa")
        check_range("pressure_max", self.pressure_max, 0, 20e5, lo_open=True, unit="Pa")
        check_range("support_share_min", self.support_share_min, -10, 10)
        check_range("support_share_max", self.support_share_max, -10, 10)
        check_range("support_stiffness_min", self.support_stiffness_min, 0, 1e7, unit="N/m")
        check_range("support_stiffness_max", self.support_stiffness_max, 0, 1e7, unit="N/m")
        check_range("support_travel", self.support_travel, 0, 1.0, lo_open=True, unit="m")
        check_range("support_damping_max", self.support_damping_max, 0, 1e6, unit="N*s/m")
        check_range("peak_max", self.peak_max, 1.0, 1e6, lo_open=True)
        check_range("peak_f_min", self.peak_f_min, 0.1, 1000.0, unit="Hz")
        check_range("peak_f_max", self.peak_f_max, 0.1, 1000.0, unit="Hz")
        check_range("rubber_damping", self.rubber_damping, 0, 1)
        for lo, hi in (("eps2_min", "eps2_max"), ("pressure_min", "pressure_max"),
                       ("support_share_min", "support_share_max"),
                       ("support_stiffness_min", "support_stiffness_max"), ("peak_f_min", "peak_f_max")):
            if getattr(self, lo) > getattr(self, hi):
                raise ValueError(f"constraints.{lo}: {getattr(self, lo):g} is above {hi} = "
                                 f"{getattr(self, hi):g}; need {lo} <= {hi}")
        if not self.peak_f_max > self.peak_f_min:
            raise ValueError(f"constraints.peak_f_min: {self.peak_f_min:g} Hz is not below peak_f_max = "
                             f"{self.peak_f_max:g} Hz; need peak_f_min < peak_f_max")


def load_constraints(path: str | Path | None = None, **overrides: float) -> Constraints:
    """Read a constraints TOML (default ``CONSTRAINTS_FILE``, ``data/design/constraints.toml``), then apply ``overrides`` (SI).

    Each entry of ``[constraints]`` is ``{ value, unit, note }`` with the unit of the default
    file; missing entries keep the defaults of :class:`Constraints`.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The TOML file.
    **overrides : float
        Field values in SI, e.g. ``stroke=2e-3`` or ``peak_max=3.0`` (a ratio).
    """
    # one reader of user TOML files: a folder, FIFO, device, missing file, non-UTF-8 or malformed
    # TOML each gives one line naming the option (a FIFO no longer blocks)
    data, path = read_toml(CONSTRAINTS_FILE if path is None else path, "constraints", "a constraints")
    unknown = sorted(set(data) - {"meta", "constraints"})
    if unknown:
        raise ValueError(f"constraints: unknown table [{unknown[0][:40]}] in {path.name[:60]}; allowed: [meta], "
                         "[constraints]")
    table = data.get("constraints")
    if not isinstance(table, Mapping):
        raise ValueError(f"constraints: {path.name[:60]} needs a [constraints] table")
    values: dict[str, float] = {}
    notes: dict[str, str] = {}
    for key, entry in table.items():
        if key not in CFIELDS:
            raise ValueError(f"constraints.{key}: unknown; allowed: {', '.join(CFIELDS)}")
        check_keys(entry, ("value", "unit", "note"), f"constraints.{key}")
        if not isinstance(entry, Mapping) or "value" not in entry:
            raise ValueError(f"constraints.{key}: must be a table {{ value, unit, note }}")
        raw = entry["value"]
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise ValueError(f"constraints.{key}: value must be a number, got {raw!r}")
        unit = entry.get("unit", CFIELDS[key])
        # a unit of the field's own dimension only (kg for a clearance is refused, not read as m)
        units.check_unit(unit, units.si_unit(CFIELDS[key]), f"constraints.{key}")
        values[key] = units.to_si(float(raw), unit)
        notes[key] = str(entry.get("note", ""))
    for key in overrides:
        if key not in CFIELDS:
            raise ValueError(f"constraints.{key}: unknown; allowed: {', '.join(CFIELDS)}")
    values.update({k: float(v) for k, v in overrides.items()})
    return Constraints(**values, notes=notes)


def band_grid(band: tuple[float, float] = (5.0, 100.0), n: int = N_BAND) -> np.ndarray:
    """``n`` log-spaced frequencies (Hz) from ``band[0]`` to ``band[1]`` inclusive.

    Parameters
    ----------
    band : (float, float)
        Lower and upper frequency (Hz), ``0.5 <= lo < hi <= 200``.
    n : int
        Number of points (>= 2).
    """
    lo, hi = (float(v) for v in band)
    check_range("band", lo, 0.5, 200.0, unit="Hz")
    check_range("band", hi, 0.5, 200.0, unit="Hz")
    if not hi > lo:
        raise ValueError(f"band: {lo:g}:{hi:g} Hz is empty; need lo < hi within [0.5, 200] Hz")
    if int(n) < 2:
        raise ValueError(f"n: {n!r} is out of range; allowed integers >= 2")
    return np.logspace(math.log10(lo), math.log10(hi), int(n))


def peak_grid(cons: Constraints, n: int = N_PEAK) -> np.ndarray:
    """The :data:`N_PEAK` log-spaced frequencies (Hz) on which the optimiser bounds ``|T|``.

    Parameters
    ----------
    cons : Constraints
        Its ``peak_f_min`` and ``peak_f_max``.
    n : int
        Number of points (>= 2).
    """
    return np.logspace(math.log10(cons.peak_f_min), math.log10(cons.peak_f_max), int(n))


# --------------------------------------------------------------------------------------------
# the physics in casadi (same definitions as spring.py and linear.py)
# --------------------------------------------------------------------------------------------
def reference_design(base: ParameterSet) -> dict[str, float]:
    """The set's spring as a design dict (SI): its geometry, pressure and support stiffness, no damper.

    Parameters
    ----------
    base : ParameterSet
        Reference set (its geometry and pressure).
    """
    g_ = base.geometry
    return {"D1": g_.D1, "D2": g_.D2, "L1": g_.L1, "L2": g_.L2, "eps2": g_.eps2, "lm": g_.lm,
            "pressure_abs": base.gas.pressure_abs, "k_support": base.rig.support_stiffness, "c_support": 0.0}


def as_vector(design: Mapping[str, float]) -> np.ndarray:
    missing = [v for v in VARIABLES if v not in design]
    if missing:
        raise ValueError(f"design: missing {missing[0]!r}; required: {', '.join(VARIABLES)}")
    return np.array([float(design[v]) for v in VARIABLES])


def box(base: ParameterSet, cons: Constraints) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds (SI) of :data:`VARIABLES`."""
    r = reference_design(base)
    e = cons.envelope
    lo = np.array([r["D1"] * (1 - e), r["D2"] * (1 - e), r["L1"] * (1 - e), r["L2"] * (1 - e), cons.eps2_min,
                   0.0, cons.pressure_min, cons.support_stiffness_min, 0.0])
    hi = np.array([r["D1"] * (1 + e), r["D2"] * (1 + e), r["L1"] * (1 + e), r["L2"] * (1 + e), cons.eps2_max,
                   r["L1"] * (1 + e), cons.pressure_max, cons.support_stiffness_max, cons.support_damping_max])
    return lo, hi

