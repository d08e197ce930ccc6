"""The sampled parameters: the constants of the analysis, a :class:`Range` each, the ranges file, and which ranges a set has the parts for."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .. import units
from .._files import check_keys, read_toml
from .._validate import check_range
from ..params import SPECS, ParameterSet
from . import PARTS, RANGES_FILE


@dataclass(frozen=True)
class Range:
    """Sampling range of one parameter, or of a product of parameters.

    Attributes
    ----------
    key : str
        ``'section.field'`` of :data:`pneustudy.params.SPECS`, or a product of such fields
        ``'rubber.E*rubber.thickness'``.
    lo, hi : float
        Bounds in SI (of the product for a product), ``lo < hi``; factors of the set's value
        when ``relative``.
    log : bool
        Sample uniformly in ``log10`` (needs ``lo > 0``).
    unit : str
        Unit of the file (for display).
    note : str
        Why this range.
    relative : bool
        ``lo``, ``hi`` are factors of the set's value (:func:`resolve` makes them absolute).
    """

    key: str
    lo: float
    hi: float
    log: bool
    unit: str
    note: str
    relative: bool = False

    @property
    def factors(self) -> tuple[str, ...]:
        """The fields of the key, ``('rubber.E', 'rubber.thickness')`` for a product."""
        return tuple(self.key.split("*"))

    @property
    def field(self) -> str:
        """The set field a sample moves (the first factor of a product)."""
        return self.factors[0]

    def value_of(self, p: ParameterSet) -> float:
        """The set's value of the key (the product of its factors), SI.

        Parameters
        ----------
        p : ParameterSet
            A set.
        """
        return math.prod(p.get(k) for k in self.factors)

    def to_internal(self) -> tuple[float, float]:
        """Bounds in the sampling coordinate (``log10`` or plain SI)."""
        return (math.log10(self.lo), math.log10(self.hi)) if self.log else (self.lo, self.hi)

    def from_internal(self, u: np.ndarray) -> np.ndarray:
        """SI values from sampling coordinates.

        Parameters
        ----------
        u : numpy.ndarray
            Values in the sampling coordinate.
        """
        return 10.0 ** u if self.log else u

    def field_values(self, values: np.ndarray, p: ParameterSet) -> np.ndarray:
        """Values of :attr:`field` that give the sampled ``values`` of the key at set ``p``.

        Parameters
        ----------
        values : numpy.ndarray
            Sampled values of the key (SI).
        p : ParameterSet
            The set (the other factors of a product keep its values).
        """
        rest = math.prod(p.get(k) for k in self.factors[1:]) if len(self.factors) > 1 else 1.0
        return np.asarray(values, float) / rest


def _number(key: str, b: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"ranges.{key}.{b}: must be a finite number, got {v!r}")
    return float(v)


def load_ranges(path: str | Path | None = None) -> list[Range]:
    """Read a ranges TOML (default ``RANGES_FILE``, ``data/sensitivity/ranges.toml``).

    ``[ranges]`` maps ``"section.field"`` (or a product ``"a.x*b.y"``) to
    ``{ lo, hi, unit, scale, note, relative }``; ``scale`` is ``"linear"`` (default) or
    ``"log"``; ``relative = true`` makes ``lo``, ``hi`` factors of the set's value (unit
    ``"-"``), and a product needs it.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The TOML file.

    Raises
    ------
    ValueError
        Malformed file, unknown parameter or unit, ``lo >= hi``, a bound outside the
        parameter's allowed range, a log range with ``lo <= 0``, a product that is not
        relative, or a missing note.
    """
    data, path = read_toml(path if path is not None else RANGES_FILE, "ranges", "a ranges")
    table = data.get("ranges")
    if not isinstance(table, Mapping) or not table:
        raise ValueError(f"ranges: {path.name} needs a non-empty [ranges] table")
    out = []
    for key, e in table.items():
        factors = key.split("*")
        for fk in factors:
            section, _, name = fk.partition(".")
            if section not in SPECS or name not in SPECS[section]:
                raise ValueError(f"ranges.{key}: unknown parameter {fk!r}; allowed section.field of "
                                 "pneustudy.params.SPECS, or a product of them joined by '*'")
        if len(set(factors)) != len(factors):
            raise ValueError(f"ranges.{key}: a product names a field twice")
        check_keys(e, ("lo", "hi", "unit", "scale", "note", "relative"), f"ranges.{key}")
        if not isinstance(e, Mapping) or "lo" not in e or "hi" not in e:
            raise ValueError(f"ranges.{key}: must be a table {{ lo, hi, unit, scale, note }}")
        relative = e.get("relative", False)
        if not isinstance(relative, bool):
            raise ValueError(f"ranges.{key}.relative: must be true or false, got {relative!r}")
        if len(factors) > 1 and not relative:
            raise ValueError(f"ranges.{key}: a range on a product needs relative = true "
                             "(lo, hi as factors of the set's product)")
        section, _, name = factors[0].partition(".")
        spec = SPECS[section][name]
        if relative:
            unit = e.get("unit", "-")
            if unit != "-":
                raise ValueError(f"ranges.{key}.unit: a relative range is in factors of the set's value; "
                                 f"allowed unit '-', got {unit!r}")
            lo, hi = (_number(key, b, e[b]) for b in ("lo", "hi"))
            if not lo > 0:
                raise ValueError(f"ranges.{key}.lo: a relative range needs factors > 0, got {e['lo']!r}")
        else:
            unit = e.get("unit", spec.unit)
            units.check_unit(unit, spec.unit, f"ranges.{key}")
            lo, hi = (units.to_si(_number(key, b, e[b]), unit) for b in ("lo", "hi"))
        if not lo < hi:
            raise ValueError(f"ranges.{key}: lo = {e['lo']!r} is not below hi = {e['hi']!r} {unit}; need lo < hi")
        if not relative:
            _check_spec(key, lo, hi)
        scale = e.get("scale", "linear")
        if scale not in ("linear", "log"):
            raise ValueError(f"ranges.{key}.scale: {scale!r} is not allowed; allowed 'linear', 'log'")
        if scale == "log" and lo <= 0:
            raise ValueError(f"ranges.{key}: a log range needs lo > 0, got {e['lo']!r}")
        note = e.get("note", "")
        if not isinstance(note, str) or not note.strip():
            raise ValueError(f"ranges.{key}.note: every range needs a note saying why")
        out.append(Range(key, lo, hi, scale == "log", unit, note, relative))
    return out


def _check_spec(key: str, lo: float, hi: float, where: str = "") -> None:
    section, _, name = key.partition(".")
    spec = SPECS[section][name]
    for b, v in (("lo", lo), ("hi", hi)):
        try:
            check_range(f"ranges.{key}.{b}", v, spec.lo, spec.hi, lo_open=spec.lo_open, hi_open=spec.hi_open,
                        unit=spec.unit)
        except ValueError as exc:
            raise ValueError(str(exc) + where) from None


def resolve(ranges: Sequence[Range], p: ParameterSet, *, strict: bool = True) -> tuple[list[Range], list[str]]:
    """The ranges that apply to set ``p``, absolute (module doc, *The ranges follow the set*).

    Parameters
    ----------
    ranges : sequence of Range
        From :func:`load_ranges`.
    p : ParameterSet
        The set (an operating point of it).
    strict : bool
        Refuse a range for a part the set does not have (a user's file); ``False`` leaves it
        out (the default file, written for every set).

    Returns
    -------
    (list of Range, list of str)
        The ranges with absolute SI bounds, and the keys left out with the reason.

    Raises
    ------
    ValueError
        ``strict`` and a range for an absent part; a relative range of a field the set has at
        0; bounds of the moved field outside its allowed range.
    """
    keep, left = [], []
    for r in ranges:
        absent = [(k, PARTS[k]) for k in r.factors if k in PARTS and not PARTS[k][1](p)]
        if absent:
            k, (part, _, says) = absent[0]
            msg = f"set {p.name!r} has no {part} ({says})"
            if strict:
                raise ValueError(f"ranges.{r.key}: {msg}; remove the range or use a set with one")
            left.append(f"{r.key}: {msg}")
            continue
        if r.relative:
            v0 = r.value_of(p)
            if not v0 > 0:
                raise ValueError(f"ranges.{r.key}: relative to the set's value, which is {v0:g}; "
                                 "give an absolute range (relative = false)")
            r = replace(r, lo=r.lo * v0, hi=r.hi * v0, relative=False)
        flo, fhi = r.field_values(np.array([r.lo, r.hi]), p)
        _check_spec(r.field, float(flo), float(fhi), f" (range {r.key} at set {p.name!r})")
        if r.field == "rig.platform_mass" and p.rig.has_mount and not flo > 0:
            raise ValueError(f"ranges.{r.key}.lo: must be > 0 with a compliant mount (set {p.name!r}); "
                             "allowed (0, 1000] kg")
        keep.append(r)
    if not keep:
        raise ValueError(f"ranges: none applies to set {p.name!r} (" + "; ".join(left) + ")")
    return keep, left

