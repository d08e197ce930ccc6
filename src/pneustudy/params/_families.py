"""Families of parameter sets: hypotheses that explain the same data, each with its record."""

from __future__ import annotations

import collections.abc as _abc
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from .._files import read_toml
from . import MEMBER_KEYS, MEMBER_OPTIONAL
from ._sets import ParameterSet, load, where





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
    return sorted(p.stem for p in where().FAMILIES_DIR.glob("*.toml")) if where().FAMILIES_DIR.is_dir() else []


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
    data, _ = read_toml(where().FAMILIES_DIR / f"{text}.toml", "family", "a family")
    return family_from_dict(data, name=text)