"""A complete parameter set: building it from a parsed file, loading a named set, writing TOML."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from .. import units
from .._files import check_keys, read_toml
from .._validate import check_range
from ._sections import SECTION_CLASSES, Excitation, Gas, Geometry, Rig, Rubber
from . import SPECS
from ._spec import PROVENANCES, Provenance



def where():
    """The package :mod:`pneustudy.params`, whose ``PARAMS_DIR``, ``FAMILIES_DIR`` and
    ``DEFAULT_SET`` are read at each call (a test may point ``PARAMS_DIR`` elsewhere)."""
    from .. import params

    return params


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
    return sorted(p.stem for p in where().PARAMS_DIR.glob("*.toml"))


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
        name_or_path = where().DEFAULT_SET
    text = str(name_or_path)
    if isinstance(name_or_path, Path) or text.endswith(".toml") or "/" in text:
        return load_file(name_or_path)
    if text not in available():
        raise ValueError(unknown_set_message(text))
    return load_file(where().PARAMS_DIR / f"{text}.toml", option="set")


def unknown_set_message(name: str, option: str = "set") -> str:
    """The one-line message for a name that is not a set in ``data/params``.

    It names the available sets and, for a former name (:data:`~pneustudy.params.RENAMED_SETS`),
    the set's name: ``set: unknown parameter set 'adopted'; available: ...
    (the set 'adopted' is named 'flanking')``.

    Parameters
    ----------
    name : str
        The name asked for (shown cut to 60 characters).
    option : str
        Word that starts the message (``set``; the CLI's option without its dashes).

    Returns
    -------
    str
    """
    text = str(name)
    shown = text if len(text) <= 60 else text[:57] + "..."
    msg = f"{option}: unknown parameter set {shown!r}; available: {', '.join(available())}"
    renamed = where().RENAMED_SETS.get(text)
    return msg + (f" (the set {text!r} is named {renamed!r})" if renamed else "")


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