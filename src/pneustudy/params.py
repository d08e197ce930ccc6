"""Validated, unit-explicit parameter sets with provenance.

A :class:`ParameterSet` bundles five frozen dataclasses (:class:`Geometry`, :class:`Gas`,
:class:`Rubber`, :class:`Rig`, :class:`Excitation`) whose fields are plain SI floats, plus a
:class:`Provenance` record for every field: where the value comes from (``paper``,
``assumed`` or ``calibrated``), a one-line note, and the unit and value it was given in.

Named sets live in ``data/params/NAME.toml``; each entry reads ::

    [geometry]
    L1 = { value = 23, unit = "mm", provenance = "paper", note = "Table 1" }

Every value is range-checked when a section is built; a bad value raises ``ValueError``
naming the field (``section.field``), the value and the allowed range.

Examples
--------
>>> from pneustudy import params
>>> p = params.load("baseline")
>>> round(p.geometry.D1, 3)
0.08
>>> p2 = p.with_values({"rig.payload": 30.0, "gas.pressure_abs": 1.6e5})
>>> p2.rig.payload
30.0
"""

from __future__ import annotations

import collections.abc as _abc
import dataclasses
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from . import units
from ._files import check_keys, read_toml
from ._validate import check_range

PROVENANCES = ("paper", "assumed", "calibrated")

#: The default parameter set of the whole toolbox: :func:`load`, :func:`pneustudy.simulate.sweep`,
#: :func:`pneustudy.calibrate.fit`, the active plants, the studies and the CLI start from it when
#: no set is given. It is ``paper``, the paper's own one-mass model (Eq 18-25) with its unstated
#: rubber values calibrated against Table 2's simulated column: no candidate explanation of the
#: experimental column passes every gate of the chapter "Reconciling Table 2" (``[meta] selection
#: = "none"`` of ``adopted.toml``), the reproduction chapters (Fig 9-13) need the paper's model as
#: their main curve, and ``tools/default_survey.py`` finds it the one candidate that runs every
#: command on the paper's grid (10-50 kg, 1.2-2.0 bar, 1-200 Hz) without an unflagged failure.
#: The experiment's explanations are the family ``experiment`` (:func:`load_family`).
DEFAULT_SET = "paper"



def _data_dir() -> Path:
    """The study's data folder: the package resource ``pneustudy/data`` of an installed wheel
    (``setup.py`` copies ``data/`` into it), else ``data/`` of the source tree (editable install)."""
    packaged = resources.files("pneustudy") / "data"
    if packaged.is_dir():
        return Path(str(packaged))
    return Path(__file__).resolve().parents[2] / "data"


#: Folder holding the study's data: inside the installed package (found with ``importlib.resources``),
#: or ``data/`` of the repository for an editable install.
#:
#: :meta hide-value:
DATA_DIR = _data_dir()
#: Folder holding the named parameter sets shipped with the study (``data/params``).
#:
#: :meta hide-value:
PARAMS_DIR = DATA_DIR / "params"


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

#: Orders ``a`` of the rubber's fractional term the toolbox computes: ``[0.01, 1.99]``. The
#: kernels are accurate on all of ``(0, 2)`` (Grunwald-Letnikov weights exact, exponential-sum
#: tail within 1e-2 relative, Oustaloup fit within 1.3e-2), but the term's damping vanishes
#: like ``sin(pi a / 2)`` at a pure spring (``a -> 0``) and ``sin(pi a)`` at a pure mass
#: (``a -> 2``), and its transients decay algebraically: closer to 0 or 2 the simulator does
#: not reach the steady state. Measured (nonlinear vs linear T, 1-200 Hz, baseline and
#: adopted sets, b x 0.2/1/5): within 0.6 % for ``a`` in [0.01, 1.998] with the sets' friction
#: and up to 1.998 without it; at 1.999 up to 14 % (adopted, 1 Hz), at 1.99999 up to 63 %,
#: at 0.001 without friction up to 41 %. The Table 2 fits use [0.05, 1.95].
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


class _Section:
    """Mixin: range-check every field against :data:`SPECS` after construction."""

    _section: str = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            spec = SPECS[self._section][f.name]
            value = check_range(f"{self._section}.{f.name}", getattr(self, f.name), spec.lo, spec.hi,
                                lo_open=spec.lo_open, hi_open=spec.hi_open,
                                unit="" if spec.unit == "-" else spec.unit)
            object.__setattr__(self, f.name, value)
        self._check_consistency()

    def _check_consistency(self) -> None:  # pragma: no cover - overridden
        pass


@dataclass(frozen=True)
class Geometry(_Section):
    """Chamber and connector geometry (Table 1, Eq 1-7), in metres.

    Attributes
    ----------
    L1 : float
        Step length of the air chamber (m).
    L2 : float
        Length of the air spring cavity (m); the equilibrium floating height.
    D1 : float
        Outer diameter of the rubber connector (m).
    D2 : float
        Inner diameter of the fixed bogie (m), at least ``D1`` (the connector fits its bore).
    eps2 : float
        ``d_m / D1``, inner/outer connector diameter ratio, in (0, 1).
    lm : float
        Floating displacement inside the chamber (m), in [0, L1].
    """

    L1: float = 0.023
    L2: float = 0.056
    D1: float = 0.080
    D2: float = 0.086
    eps2: float = 0.5
    lm: float = 0.0
    _section = "geometry"

    def _check_consistency(self) -> None:
        # what the chamber of Eq 1-7 can be built with (the ranges of SPECS hold already):
        # the connector (outer diameter D1) sits inside the bogie's bore (D2), and the floating
        # part travels inside the step L1; d_m = eps2 D1 < D1 and V_con > 0 then follow.
        if self.D2 < self.D1:
            raise ValueError(f"geometry.D2: {self.D2 * 1e3:g} mm is below D1 = {self.D1 * 1e3:g} mm (a connector "
                             f"wider than the bogie bore); allowed [D1, 1000] mm = [{self.D1 * 1e3:g}, 1000] mm")
        if self.lm > self.L1:
            raise ValueError(f"geometry.lm: {self.lm * 1e3:g} mm exceeds L1 = {self.L1 * 1e3:g} mm; "
                             f"allowed [0, L1] = [0, {self.L1 * 1e3:g}] mm")

    @property
    def dm(self) -> float:
        """Inner connector diameter d_m = eps2 * D1 (m)."""
        return self.eps2 * self.D1

    @property
    def A_ef(self) -> float:
        """Effective area pi D1^2 / 4 (m^2), Eq 10."""
        return math.pi * self.D1**2 / 4.0

    @property
    def eps1(self) -> float:
        """D1 / D2 (Eq 7)."""
        return self.D1 / self.D2

    @property
    def eps3(self) -> float:
        """L1 / L2 (Eq 7)."""
        return self.L1 / self.L2

    @property
    def eps4(self) -> float:
        """lm / L1 (Eq 7)."""
        return self.lm / self.L1


@dataclass(frozen=True)
class Gas(_Section):
    """Polytropic gas (Eq 2, 8-11). Pressures in Pa, absolute.

    Attributes
    ----------
    polytropic_index : float
        Polytropic index lambda, in [1, 1.67] (1 isothermal, 1.4 adiabatic air).
    pressure_abs : float
        Chamber pressure at equilibrium (Pa, absolute), above ambient.
    p_atm : float
        Ambient pressure P0 (Pa, absolute).
    """

    polytropic_index: float = 1.4
    pressure_abs: float = 1.2e5
    p_atm: float = units.P_ATM
    _section = "gas"

    @property
    def pressure_gauge(self) -> float:
        """Chamber pressure above ambient (Pa)."""
        return self.pressure_abs - self.p_atm


@dataclass(frozen=True)
class Rubber(_Section):
    """Fractional Kelvin-Voigt rubber connector (Eq 12-17, 21).

    Attributes
    ----------
    E : float
        Young's modulus of the rubber (Pa).
    thickness : float
        Rubber wall thickness delta (m).
    alpha : float
        Fractional order a of the Kelvin-Voigt element, in (0, 2).
    b : float
        Fractional damping coefficient b (N s^a / m).
    h0 : float
        Activation length of the rubber elastic stiffness (m).
    """

    E: float = 2.0e6
    thickness: float = 2.0e-3
    alpha: float = 0.5
    b: float = 0.0
    h0: float = 0.0
    _section = "rubber"


@dataclass(frozen=True)
class Rig(_Section):
    """Test-rig quantities (Eq 18-25).

    Attributes
    ----------
    payload : float
        Payload mass m0 on the platform (kg).
    platform_mass : float
        Moving mass of the platform itself (kg).
    friction : float
        Friction coefficient f of one linear bearing (Eq 19).
    support_stiffness : float
        Stiffness of a parallel path between bogie and platform (N/m).
    n_springs : float
        Number of pneumatic springs in parallel, 1 or 2.
    mount_stiffness : float
        Stiffness ``k_c`` of a compliant mount between the payload and the platform (N/m).
        0 (the default) means a rigid mount: the payload moves with the platform and the rig
        is the one-mass model of the paper (moving mass ``payload + platform_mass``). With
        ``k_c > 0`` the payload is a second mass on the mount, the platform (mass
        ``platform_mass``, carrying the sensor) rides on the spring.
    mount_damping_ratio : float
        Damping ratio ``zeta_c`` of the payload on its mount, in [0, 2]; the mount's viscous
        coefficient is ``c_c = 2 zeta_c sqrt(k_c m0)`` (N s/m) with the payload ``m0``.
        Ignored for a rigid mount.
    """

    payload: float = 10.0
    platform_mass: float = 0.0
    friction: float = 0.0
    support_stiffness: float = 0.0
    n_springs: float = 1
    mount_stiffness: float = 0.0
    mount_damping_ratio: float = 0.0
    _section = "rig"

    def _check_consistency(self) -> None:
        if self.n_springs not in (1.0, 2.0):
            raise ValueError(f"rig.n_springs: {self.n_springs:g} is not allowed; allowed 1 or 2")
        if self.payload + self.platform_mass <= 0:
            raise ValueError("rig.payload: moving mass payload + platform_mass must be > 0; allowed (0, 2000] kg")

    @property
    def moving_mass(self) -> float:
        """Mass carried by the spring, payload + platform (kg)."""
        return self.payload + self.platform_mass

    @property
    def has_mount(self) -> bool:
        """Whether the payload is a second mass on a compliant mount (``mount_stiffness > 0``
        and a payload > 0); False means the one-mass model."""
        return self.mount_stiffness > 0 and self.payload > 0

    @property
    def mount_damping(self) -> float:
        """Viscous coefficient of the mount ``c_c = 2 zeta_c sqrt(k_c m0)`` (N s/m); 0 if rigid."""
        if not self.has_mount:
            return 0.0
        return 2.0 * self.mount_damping_ratio * math.sqrt(self.mount_stiffness * self.payload)


@dataclass(frozen=True)
class Excitation(_Section):
    """Sinusoidal bogie motion, by displacement amplitude or by peak velocity.

    Exactly one of ``amplitude`` and ``peak_velocity`` is positive.

    Attributes
    ----------
    frequency : float
        Excitation frequency (Hz).
    amplitude : float
        Displacement amplitude of the bogie (m); 0 to use ``peak_velocity``.
    peak_velocity : float
        Peak bogie velocity (m/s); 0 to use ``amplitude``.
    """

    frequency: float = 20.0
    amplitude: float = 5e-3
    peak_velocity: float = 0.0
    _section = "excitation"

    def _check_consistency(self) -> None:
        if (self.amplitude > 0) == (self.peak_velocity > 0):
            raise ValueError(
                "excitation.amplitude: give exactly one of amplitude > 0 or peak_velocity > 0 "
                f"(got amplitude={self.amplitude:g} m, peak_velocity={self.peak_velocity:g} m/s)"
            )

    def amplitude_at(self, frequency_hz: float) -> float:
        """Displacement amplitude (m) at ``frequency_hz``: fixed, or peak_velocity / omega.

        Parameters
        ----------
        frequency_hz : float
            Excitation frequency (Hz).
        """
        if self.amplitude > 0:
            return self.amplitude
        return self.peak_velocity / (2.0 * math.pi * frequency_hz)


SECTION_CLASSES: dict[str, type] = {
    "geometry": Geometry,
    "gas": Gas,
    "rubber": Rubber,
    "rig": Rig,
    "excitation": Excitation,
}


@dataclass(frozen=True)
class ParameterSet:
    """A complete, validated parameter set with the provenance of every value.

    Attributes
    ----------
    name, description : str
        Set name (the file stem for a loaded set) and one line about it.
    geometry : Geometry
    gas : Gas
    rubber : Rubber
    rig : Rig
    excitation : Excitation
        The five validated sections.
    provenance : Mapping[str, Provenance]
        ``'section.field'`` -> where the value comes from; a missing key means the class
        default (``assumed``).
    """

    name: str
    description: str
    geometry: Geometry
    gas: Gas
    rubber: Rubber
    rig: Rig
    excitation: Excitation
    provenance: Mapping[str, Provenance] = field(default_factory=dict)

    def get(self, key: str) -> float:
        """Value of ``'section.field'`` in SI.

        Parameters
        ----------
        key : str
            ``'section.field'``, e.g. ``'rig.payload'``; ``ValueError`` if unknown.
        """
        section, name = _split_key(key)
        return getattr(getattr(self, section), name)

    def with_values(self, values: Mapping[str, float], *, source: str = "assumed",
                    note: str = "override") -> "ParameterSet":
        """Return a copy with ``{'section.field': SI value}`` replaced (validated).

        The provenance of each replaced value becomes ``source`` with ``note``.

        Parameters
        ----------
        values : Mapping[str, float]
            ``'section.field'`` -> new value in SI.
        source : {'assumed', 'paper', 'calibrated'}
            Provenance of the new values.
        note : str
            One-line provenance note.
        """
        by_section: dict[str, dict[str, float]] = {}
        for key, value in values.items():
            section, name = _split_key(key)
            by_section.setdefault(section, {})[name] = value
        new_sections = {s: dataclasses.replace(getattr(self, s), **kw) for s, kw in by_section.items()}
        prov = dict(self.provenance)
        for key, value in values.items():
            section, name = _split_key(key)
            unit = SPECS[section][name].unit
            prov[key] = Provenance(source, note, float(value), unit)
        return dataclasses.replace(self, provenance=prov, **new_sections)

    def operating_point(self, *, mass_kg: float | None = None, pressure_bar: float | None = None,
                        eps2: float | None = None) -> "ParameterSet":
        """Copy at another payload (kg), absolute pressure (bar) and/or eps2.

        Parameters
        ----------
        mass_kg : float, optional
            Payload (kg), in [0, 1000].
        pressure_bar : float, optional
            Chamber pressure (bar, absolute), above ambient and at most 20.
        eps2 : float, optional
            Connector diameter ratio, in (0, 1).
        """
        vals: dict[str, float] = {}
        if mass_kg is not None:
            vals["rig.payload"] = check_range("mass_kg", mass_kg, 0, 1000, unit="kg")
        if pressure_bar is not None:
            p = check_range("pressure_bar", pressure_bar, self.gas.p_atm / units.BAR, 20,
                            lo_open=True, unit="bar (absolute)")
            vals["gas.pressure_abs"] = p * units.BAR
        if eps2 is not None:
            vals["geometry.eps2"] = check_range("eps2", eps2, 0, 1, lo_open=True, hi_open=True)
        return self.with_values(vals, note="operating point") if vals else self

    def table(self) -> "Any":
        """A :class:`pandas.DataFrame` with value (display unit), unit, provenance and note."""
        import pandas as pd

        rows = []
        for section, specs in SPECS.items():
            for name, spec in specs.items():
                key = f"{section}.{name}"
                prov = self.provenance.get(key)
                value = units.from_si(self.get(key), spec.display_unit)
                rows.append({
                    "parameter": key,
                    "value": value,
                    "unit": spec.display_unit,
                    "provenance": prov.source if prov else "assumed",
                    "note": prov.note if prov else "class default",
                })
        return pd.DataFrame(rows)


def _split_key(key: str) -> tuple[str, str]:
    section, _, name = key.partition(".")
    if section not in SPECS or name not in SPECS[section]:
        allowed = ", ".join(f"{s}.{n}" for s in SPECS for n in SPECS[s])
        raise ValueError(f"parameter {key!r}: unknown; allowed: {allowed}")
    return section, name


def from_dict(data: Mapping[str, Any], *, name: str = "custom") -> ParameterSet:
    """Build a :class:`ParameterSet` from the parsed TOML structure (see module doc).

    Every section of :data:`SPECS` and every field in it must be present, each as a table
    with ``value``, ``unit``, ``provenance`` and ``note``. Unknown sections or keys raise.

    Parameters
    ----------
    data : Mapping
        The parsed TOML: an optional ``[meta]`` table and one table per section.
    name : str
        Set name used when ``[meta]`` has none.
    """
    if not isinstance(data, Mapping):
        raise ValueError("params: top level must be a table")
    meta = data.get("meta", {})
    if not isinstance(meta, Mapping):
        raise ValueError("meta: must be a table")
    unknown = set(data) - set(SPECS) - {"meta"}
    if unknown:
        raise ValueError(f"section {sorted(unknown)[0]!r}: unknown; allowed: meta, {', '.join(SPECS)}")
    sections: dict[str, Any] = {}
    prov: dict[str, Provenance] = {}
    for section, specs in SPECS.items():
        entries = data.get(section)
        if not isinstance(entries, Mapping):
            raise ValueError(f"section {section!r}: missing or not a table; required: {', '.join(SPECS)}")
        extra = set(entries) - set(specs)
        if extra:
            raise ValueError(f"parameter '{section}.{sorted(extra)[0]}': unknown; allowed: "
                             + ", ".join(f"{section}.{n}" for n in specs))
        values: dict[str, float] = {}
        for fname, spec in specs.items():
            key = f"{section}.{fname}"
            entry = entries.get(fname)
            if entry is None:
                raise ValueError(f"parameter {key!r}: missing; every field of [{section}] is required")
            check_keys(entry, ("value", "unit", "provenance", "note"), f"parameter {key!r}")
            if not isinstance(entry, Mapping) or "value" not in entry or "provenance" not in entry:
                raise ValueError(f"parameter {key!r}: must be a table "
                                 "{ value, unit, provenance, note }")
            unit = entry.get("unit", spec.unit)
            units.check_unit(unit, spec.unit, f"parameter {key!r}")
            raw = entry["value"]
            if isinstance(raw, bool) or not isinstance(raw, (int, float)):
                raise ValueError(f"parameter {key!r}: value must be a number, got {raw!r}")
            source = entry["provenance"]
            if source not in PROVENANCES:
                raise ValueError(f"parameter {key!r}: provenance {source!r} is not allowed; "
                                 f"allowed: {', '.join(PROVENANCES)}")
            note = entry.get("note", "")
            if not isinstance(note, str):
                raise ValueError(f"parameter {key!r}: note must be a string")
            values[fname] = units.to_si(raw, unit)
            prov[key] = Provenance(source, note, float(raw), unit)
        sections[section] = values
    built = {}
    for section, cls in SECTION_CLASSES.items():
        built[section] = cls(**sections[section])
    return ParameterSet(name=str(meta.get("name", name)), description=str(meta.get("description", "")),
                        provenance=prov, **built)


def available() -> list[str]:
    """Names of the parameter sets in ``data/params``."""
    return sorted(p.stem for p in PARAMS_DIR.glob("*.toml"))


def load(name_or_path: str | Path | None = None) -> ParameterSet:
    """Load a named set from ``data/params`` or a TOML file path.

    Parameters
    ----------
    name_or_path : str or pathlib.Path, optional
        A name from :func:`available`, or a path ending in ``.toml`` (see :func:`load_file`);
        default :data:`DEFAULT_SET`.

    Raises
    ------
    ValueError
        Unknown set name, malformed TOML, or any invalid value (the message names the field).
    """
    if name_or_path is None:
        name_or_path = DEFAULT_SET
    text = str(name_or_path)
    if isinstance(name_or_path, Path) or text.endswith(".toml") or "/" in text:
        return load_file(name_or_path)
    if text not in available():
        shown = text if len(text) <= 60 else text[:57] + "..."
        raise ValueError(f"set: unknown parameter set {shown!r}; available: {', '.join(available())}")
    return load_file(PARAMS_DIR / f"{text}.toml", option="set")


def load_file(path: str | Path, *, option: str = "params") -> ParameterSet:
    """Load a parameter set from a TOML file (any name), refusing what is not a readable file.

    Parameters
    ----------
    path : str or pathlib.Path
        The file. A folder, a FIFO or device, a missing file, a name the system rejects, a
        file that is not UTF-8 or not valid TOML is refused with a one-line ``ValueError``.
    option : str
        Name that starts the messages (``params``; the CLI shows ``--params``).

    Returns
    -------
    ParameterSet
        The validated set, named by its ``[meta] name`` or the file's stem.
    """
    data, p = read_toml(path, option, "a parameter set")
    return from_dict(data, name=p.stem)


def to_toml(pset: ParameterSet, extra_meta: Mapping[str, Any] | None = None) -> str:
    """Serialise ``pset`` to TOML text in the format read by :func:`load`.

    Parameters
    ----------
    pset : ParameterSet
        The set to write, values in their display units with their provenance.
    extra_meta : Mapping, optional
        More ``[meta]`` keys: strings, numbers or lists of numbers.
    """
    def q(s: str) -> str:
        return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'

    lines = ["[meta]", f"name = {q(pset.name)}", f"description = {q(pset.description)}"]
    for k, v in (extra_meta or {}).items():
        if isinstance(v, str):
            lines.append(f"{k} = {q(v)}")
        elif isinstance(v, (list, tuple)):
            lines.append(f"{k} = [" + ", ".join(repr(float(x)) for x in v) + "]")
        else:
            lines.append(f"{k} = {float(v)!r}")
    for section, specs in SPECS.items():
        lines += ["", f"[{section}]"]
        for fname, spec in specs.items():
            key = f"{section}.{fname}"
            prov = pset.provenance.get(key) or Provenance("assumed", "class default", pset.get(key), spec.unit)
            unit = spec.display_unit
            value = units.from_si(pset.get(key), unit)
            lines.append(f"{fname} = {{ value = {value!r}, unit = {q(unit)}, "
                         f"provenance = {q(prov.source)}, note = {q(prov.note)} }}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# families of hypotheses
# --------------------------------------------------------------------------------------------

#: Folder holding the named families of parameter sets (``data/params/families``).
#:
#: :meta hide-value:
FAMILIES_DIR = PARAMS_DIR / "families"

#: Keys of one ``[[member]]`` entry of a family file: required, then optional.
MEMBER_KEYS = ("name", "set", "provenance", "explains", "misses", "falsified_by")
MEMBER_OPTIONAL = ("candidate", "protocol")


@dataclass(frozen=True)
class Member:
    """One member of a :class:`Family`: a named parameter set and what it stands for.

    Attributes
    ----------
    name : str
        Member name (the ``member`` column of the CLI's ``--family`` output).
    set_name : str
        Name of its parameter set in ``data/params`` (its ``[meta]`` carries the model).
    pset : ParameterSet
        The loaded set.
    provenance : str
        Where the member comes from (which fit, to which column, under which protocol).
    explains, misses : str
        What it explains of the data and what it does not.
    falsified_by : tuple of str
        Measurements that would falsify it.
    candidate : str
        Key of the Table 2 selection candidate whose model it is (``""`` if none).
    protocol : str
        Protocol it was fitted under (``steady`` or ``paper``; ``""`` if not fitted).
    """

    name: str
    set_name: str
    pset: ParameterSet
    provenance: str
    explains: str
    misses: str
    falsified_by: tuple[str, ...]
    candidate: str = ""
    protocol: str = ""


class Family(_abc.Mapping):
    """A named, ordered family of parameter sets: hypotheses that explain the same data.

    A read-only mapping member name -> :class:`ParameterSet`, in the file's order, plus the
    record of each member (``info``).

    Parameters
    ----------
    name, description : str
        Family name and one line about it.
    members : sequence of Member
        In order; names unique.
    nominal : str
        The member shown when one curve is drawn (one of the names).

    Attributes
    ----------
    name, description, nominal : str
    info : Mapping[str, Member]
        Member name -> its record (set name, provenance, explains, misses, falsified_by).
    """

    __slots__ = ("name", "description", "nominal", "info", "_sets")

    def __init__(self, name: str, description: str, members, nominal: str) -> None:
        import types

        info: dict[str, Member] = {}
        for m in members:
            if not isinstance(m, Member):
                raise ValueError(f"family {name!r}: members must be Member records, got {type(m).__name__}")
            if m.name in info:
                raise ValueError(f"family {name!r}: member {m.name!r} appears twice; member names are unique")
            info[m.name] = m
        if not info:
            raise ValueError(f"family {name!r}: no members; give at least one [[member]]")
        if nominal not in info:
            raise ValueError(f"family {name!r}: nominal {nominal!r} is not a member; allowed: {', '.join(info)}")
        object.__setattr__(self, "name", str(name))
        object.__setattr__(self, "description", str(description))
        object.__setattr__(self, "nominal", str(nominal))
        object.__setattr__(self, "info", types.MappingProxyType(info))
        object.__setattr__(self, "_sets", types.MappingProxyType({k: m.pset for k, m in info.items()}))

    def __setattr__(self, key, value):
        raise AttributeError("Family is frozen")

    def __getitem__(self, key: str) -> ParameterSet:
        try:
            return self._sets[key]
        except KeyError:
            raise KeyError(f"family {self.name!r}: no member {key!r}; members: {', '.join(self._sets)}") from None

    def __iter__(self):
        return iter(self._sets)

    def __len__(self) -> int:
        return len(self._sets)

    def __repr__(self) -> str:
        return f"Family({self.name!r}, members={list(self._sets)}, nominal={self.nominal!r})"

    @property
    def members(self) -> Mapping[str, ParameterSet]:
        """Member name -> :class:`ParameterSet`, in order (read-only)."""
        return self._sets

    @property
    def nominal_set(self) -> ParameterSet:
        """The nominal member's parameter set."""
        return self._sets[self.nominal]

    def set_names(self) -> dict[str, str]:
        """Member name -> name of its set in ``data/params``."""
        return {k: m.set_name for k, m in self.info.items()}

    def table(self) -> "Any":
        """A :class:`pandas.DataFrame`, one row per member: ``member``, ``set``, ``candidate``,
        ``protocol``, ``nominal``, ``provenance``, ``explains``, ``misses`` and ``falsified_by``
        (its entries joined by semicolons)."""
        import pandas as pd

        return pd.DataFrame([{"member": k, "set": m.set_name, "candidate": m.candidate, "protocol": m.protocol,
                              "nominal": k == self.nominal, "provenance": m.provenance, "explains": m.explains,
                              "misses": m.misses, "falsified_by": "; ".join(m.falsified_by)}
                             for k, m in self.info.items()])


def families() -> list[str]:
    """Names of the families in ``data/params/families``."""
    return sorted(p.stem for p in FAMILIES_DIR.glob("*.toml")) if FAMILIES_DIR.is_dir() else []


def _member(fam: str, i: int, entry: Any) -> Member:
    where = f"family {fam!r}: member {i + 1}"
    if not isinstance(entry, Mapping):
        raise ValueError(f"{where}: must be a table [[member]]")
    extra = set(entry) - set(MEMBER_KEYS) - set(MEMBER_OPTIONAL)
    if extra:
        raise ValueError(f"{where}: key {sorted(extra)[0]!r} is unknown; allowed: "
                         + ", ".join(MEMBER_KEYS + MEMBER_OPTIONAL))
    for k in MEMBER_KEYS:
        if k not in entry:
            raise ValueError(f"{where}: key {k!r} is missing; required: {', '.join(MEMBER_KEYS)}")
    for k in MEMBER_KEYS[:5] + MEMBER_OPTIONAL:
        if k in entry and not isinstance(entry[k], str):
            raise ValueError(f"{where}: {k} must be a string")
    fals = entry["falsified_by"]
    if not isinstance(fals, list) or not fals or not all(isinstance(s, str) and s for s in fals):
        raise ValueError(f"{where}: falsified_by must be a non-empty list of strings (measurements)")
    name = entry["name"].strip()
    if not name or not all(c.isalnum() or c in "_-" for c in name):
        raise ValueError(f"{where}: name {entry['name']!r} is not allowed; allowed: letters, digits, _ and -")
    proto = entry.get("protocol", "")
    if proto not in ("", "steady", "paper"):
        raise ValueError(f"{where}: protocol {proto!r} is not allowed; allowed: steady, paper")
    pset = load(entry["set"])
    return Member(name, entry["set"], pset, entry["provenance"], entry["explains"], entry["misses"],
                  tuple(fals), entry.get("candidate", ""), proto)


def family_from_dict(data: Mapping[str, Any], *, name: str = "custom") -> Family:
    """Build a :class:`Family` from a parsed family file.

    The file has a ``[meta]`` table (``name``, ``description``, ``nominal``) and one
    ``[[member]]`` table per member with the keys of :data:`MEMBER_KEYS` (``set`` a name in
    ``data/params``; ``falsified_by`` a list of measurements) and optionally ``candidate``
    and ``protocol``.

    Parameters
    ----------
    data : Mapping
        The parsed TOML.
    name : str
        Family name used when ``[meta]`` has none.

    Returns
    -------
    Family
    """
    if not isinstance(data, Mapping):
        raise ValueError("family: top level must be a table")
    unknown = set(data) - {"meta", "member"}
    if unknown:
        raise ValueError(f"family {name!r}: section {sorted(unknown)[0]!r} is unknown; allowed: meta, member")
    meta = data.get("meta", {})
    if not isinstance(meta, Mapping):
        raise ValueError(f"family {name!r}: meta must be a table")
    fam = str(meta.get("name", name))
    entries = data.get("member")
    if not isinstance(entries, list) or not entries:
        raise ValueError(f"family {fam!r}: no [[member]] tables; give at least one")
    members = [_member(fam, i, e) for i, e in enumerate(entries)]
    nominal = meta.get("nominal", members[0].name)
    if not isinstance(nominal, str):
        raise ValueError(f"family {fam!r}: nominal must be a member name (a string)")
    return Family(fam, str(meta.get("description", "")), members, nominal)


def load_family(name_or_path: str | Path) -> Family:
    """Load a named family from ``data/params/families`` or a TOML file path.

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        A name from :func:`families`, or a path ending in ``.toml``.

    Returns
    -------
    Family
        Ordered mapping member name -> :class:`ParameterSet`, each member's record in
        ``Family.info``.

    Raises
    ------
    ValueError
        Unknown family, malformed file, or a member whose set does not load.

    Examples
    --------
    >>> from pneustudy import params
    >>> fam = params.load_family("experiment")
    >>> fam.nominal in fam
    True
    """
    text = str(name_or_path)
    if isinstance(name_or_path, Path) or text.endswith(".toml") or "/" in text:
        data, p = read_toml(name_or_path, "family", "a family")
        return family_from_dict(data, name=p.stem)
    if text not in families():
        shown = text if len(text) <= 60 else text[:57] + "..."
        raise ValueError(f"family: unknown family {shown!r}; available: {', '.join(families()) or 'none'}")
    data, _ = read_toml(FAMILIES_DIR / f"{text}.toml", "family", "a family")
    return family_from_dict(data, name=text)
