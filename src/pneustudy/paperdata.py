"""The paper's own numbers, read from ``data/paper/*.csv``.

Every number printed in Sun et al., *Materials* 2022, 15, 1121 lives in one of four CSV
files (described in ``data/paper/README.md``):

``table1.csv``
    Table 1 geometry (L1, L2, D1, D2) and the design choice eps2 = 0.5; long format
    ``key, symbol, description, value, unit, source, note``.
``table2.csv``
    Table 2, 11 rows: ``freq_hz, mass_kg, pressure_bar`` (absolute), ``sim_pct, exp_pct``,
    the label printed in the paper and the corrected reading.
``text_numbers.csv``
    Every number quoted in the prose (abstract, Sections 2-6); long format
    ``key, value, unit, quantity, source, printed, note``.
``experiments.csv``
    Fig 14-15: source and platform peak velocities and the transmission rates the text
    quotes next to them, one row per frequency and payload/pressure case.

The files are the edge of the toolbox, so they keep the paper's units (mm, bar, %); the
loaders add ``value_si``/``unit_si`` to the long tables and :func:`quoted` returns SI.
Each loader validates what it reads and raises ``ValueError`` naming the file, the column
and the row. Example: ``paperdata.quoted("sim1.amplitude")`` is ``0.005`` (m) and
``len(paperdata.table2())`` is 11.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from . import units
from .params import DATA_DIR

#: Folder holding the paper's numbers (``data/paper`` of the repository).
#:
#: :meta hide-value:
PAPER_DIR = DATA_DIR / "paper"

_LONG = ["key", "value", "unit", "source", "note"]

#: Required columns of each file, and the columns that must be numeric with no NaN.
SCHEMAS: dict[str, dict[str, list[str]]] = {
    "table1": {
        "required": ["key", "symbol", "description", "value", "unit", "source", "note"],
        "numeric": ["value"],
    },
    "table2": {
        "required": ["row_in_paper", "row_label_in_paper", "freq_hz", "mass_kg", "pressure_bar",
                     "pressure_ref", "sim_pct", "exp_pct", "source", "note"],
        "numeric": ["row_in_paper", "freq_hz", "mass_kg", "pressure_bar", "sim_pct", "exp_pct"],
    },
    "text_numbers": {
        "required": ["key", "value", "unit", "quantity", "source", "printed", "note"],
        "numeric": ["value"],
    },
    "experiments": {
        "required": ["freq_hz", "mass_kg", "pressure_bar", "pressure_ref", "source_peak_velocity_m_s",
                     "platform_peak_velocity_m_s", "t_quoted_pct", "t_sentence_freq_printed_hz",
                     "figure", "source", "note"],
        "numeric": ["freq_hz", "mass_kg", "pressure_bar", "source_peak_velocity_m_s",
                    "platform_peak_velocity_m_s", "t_quoted_pct", "t_sentence_freq_printed_hz"],
    },
}


def _read(name: str, data_dir: str | Path | None) -> pd.DataFrame:
    """Read ``NAME.csv`` from ``data_dir`` (default :data:`PAPER_DIR`) and validate it.

    Checks: the file exists and parses, every required column is present, every numeric
    column parses as numbers with no NaN, text columns other than ``note`` are non-empty,
    ``pressure_ref`` (if present) is ``absolute`` and ``unit`` (if present) is a unit known
    to :mod:`pneustudy.units`.
    """
    path = Path(PAPER_DIR if data_dir is None else data_dir) / f"{name}.csv"
    if not path.exists():
        raise ValueError(f"paperdata: file {str(path)!r} does not exist")
    try:
        df = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True)
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise ValueError(f"paperdata: {path.name} is not a readable CSV: {exc}") from None
    schema = SCHEMAS[name]
    missing = [c for c in schema["required"] if c not in df.columns]
    if missing:
        raise ValueError(f"paperdata: {path.name} lacks required column(s) {', '.join(missing)}; "
                         f"required: {', '.join(schema['required'])}")
    if df.empty:
        raise ValueError(f"paperdata: {path.name} has no rows")
    for col in schema["numeric"]:
        num = pd.to_numeric(df[col].str.strip().replace("", np.nan), errors="coerce")
        bad = num.isna()
        if bad.any():
            i = int(np.flatnonzero(bad.to_numpy())[0])
            raise ValueError(f"paperdata: {path.name} column {col!r}, data row {i + 1}: "
                             f"{df[col].iloc[i]!r} is not a number (NaN or empty not allowed)")
        df[col] = num.astype(float)
    for col in schema["required"]:
        if col in schema["numeric"] or col == "note":
            continue
        empty = df[col].str.strip() == ""
        if empty.any():
            i = int(np.flatnonzero(empty.to_numpy())[0])
            raise ValueError(f"paperdata: {path.name} column {col!r}, data row {i + 1}: empty")
    if "pressure_ref" in df.columns:
        wrong = df["pressure_ref"] != "absolute"
        if wrong.any():
            i = int(np.flatnonzero(wrong.to_numpy())[0])
            raise ValueError(f"paperdata: {path.name} column 'pressure_ref', data row {i + 1}: "
                             f"{df['pressure_ref'].iloc[i]!r}; allowed: 'absolute' (Section 5.2)")
    if "unit" in df.columns:
        for i, u in enumerate(df["unit"]):
            try:
                units.si_unit(u)
            except ValueError:
                raise ValueError(f"paperdata: {path.name} column 'unit', data row {i + 1}: "
                                 f"unknown unit {u!r}") from None
        df["value_si"] = [units.to_si(v, u) for v, u in zip(df["value"], df["unit"])]
        df["unit_si"] = [units.si_unit(u) for u in df["unit"]]
    if "key" in df.columns and df["key"].duplicated().any():
        dup = df.loc[df["key"].duplicated(), "key"].iloc[0]
        raise ValueError(f"paperdata: {path.name} column 'key': {dup!r} appears more than once")
    return df


#: What :func:`_read` refuses in a long table (``key, value, unit, ...``) and in a wide one.
_RAISES_LONG = "Missing file or column, non-numeric or empty value, unknown unit, duplicate key."
_RAISES_WIDE = "Missing file or column, NaN or non-numeric value, pressure reference not absolute."


def _loader(name: str, about: str, columns: str, raises: str):
    """The public loader of ``data/paper/<name>.csv`` (:func:`_read`), with its docstring.

    ``about`` is the docstring's summary (and paragraphs), ``columns`` the description of
    the returned frame, ``raises`` that of the ``ValueError``; all three without indentation.
    """
    def load(data_dir: str | Path | None = None) -> pd.DataFrame:
        return _read(name, data_dir)

    def indent(text: str, by: str) -> str:
        return "\n".join(by + line if line else line for line in text.split("\n"))[len(by):]

    load.__name__ = load.__qualname__ = name
    load.__doc__ = (f"{indent(about, '    ')}\n\n    Parameters\n    ----------\n    data_dir : path, optional\n"
                    f"        Folder to read ``{name}.csv`` from; default :data:`PAPER_DIR`.\n\n"
                    f"    Returns\n    -------\n    pandas.DataFrame\n        {indent(columns, ' ' * 8)}\n\n"
                    f"    Raises\n    ------\n    ValueError\n        {indent(raises, ' ' * 8)}\n    ")
    return load


table1 = _loader("table1", "Table 1 geometry and the eps2 design choice.", """\
Columns ``key, symbol, description, value, unit, source, note, value_si, unit_si``;
``value`` in the paper's unit (mm, -), ``value_si`` in SI (m, -).""", _RAISES_LONG)

table2 = _loader("table2", """\
Table 2, simulated and experimental transmission rates (11 rows, in the paper's order).

``freq_hz`` is the study's reading; ``row_label_in_paper`` the frequency label the row
is printed under (row 8, a 100 Hz row, is printed under "10 Hz"). ``pressure_bar`` is
absolute; ``sim_pct`` and ``exp_pct`` are the transmission rates in per cent (Eq 28).""", """\
Columns ``row_in_paper, row_label_in_paper, freq_hz, mass_kg, pressure_bar,
pressure_ref, sim_pct, exp_pct, source, note``; numeric columns are float.""", _RAISES_WIDE)

text_numbers = _loader("text_numbers", "Every number quoted in the paper's prose, one per row, with a unique ``key``.", """\
Columns ``key, value, unit, quantity, source, printed, note, value_si, unit_si``.
``printed`` is the sentence fragment the number comes from (Greek letters spelled
out: lambda, eps2).""", _RAISES_LONG)

experiments = _loader("experiments", """\
Fig 14-15: peak velocities and quoted transmission rates of the 8 experiment cases.

``t_quoted_pct`` is attached to the frequency of the paragraph it stands in (the
study's reading); ``t_sentence_freq_printed_hz`` is the frequency the sentence itself
names, which is the other one (the paper swaps "40 Hz" and "100 Hz").""", """\
Columns ``freq_hz, mass_kg, pressure_bar, pressure_ref, source_peak_velocity_m_s,
platform_peak_velocity_m_s, t_quoted_pct, t_sentence_freq_printed_hz, figure, source,
note``.""", _RAISES_WIDE)


def quoted(key: str, data_dir: str | Path | None = None) -> float:
    """One quoted number, in SI, by its key in ``text_numbers.csv`` or ``table1.csv``.

    Percentages become fractions (``'sim2.t_20hz'`` -> 0.059), mm become m, bar become Pa
    (absolute).

    Parameters
    ----------
    key : str
        For example ``'sim1.source_peak_velocity'`` or ``'D1'``.
    data_dir : path, optional
        Folder of the CSV files; default :data:`PAPER_DIR`.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If ``key`` is in neither file (the message lists close matches).

    Examples
    --------
    >>> from pneustudy import paperdata
    >>> paperdata.quoted("sim1.amplitude")
    0.005
    >>> round(paperdata.quoted("sim2.t_20hz"), 6)
    0.059
    """
    return float(quoted_row(key, data_dir)["value_si"])


def quoted_row(key: str, data_dir: str | Path | None = None) -> pd.Series:
    """The full row of a quoted number: value as printed, unit, source, printed text, note.

    Parameters
    ----------
    key : str
        Key in ``text_numbers.csv`` (searched first) or ``table1.csv``.
    data_dir : path, optional
        Folder of the CSV files; default :data:`PAPER_DIR`.

    Returns
    -------
    pandas.Series
        The row, including ``value_si`` and ``unit_si``.

    Raises
    ------
    ValueError
        If ``key`` is not a string or is in neither file.
    """
    if not isinstance(key, str):
        raise ValueError(f"key: expected a string, got {key!r}")
    for df in (text_numbers(data_dir), table1(data_dir)):
        hit = df[df["key"] == key]
        if len(hit):
            return hit.iloc[0]
    import difflib

    known = list(text_numbers(data_dir)["key"]) + list(table1(data_dir)["key"])
    close = difflib.get_close_matches(key, known, n=3)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    raise ValueError(f"key: {key!r} is not a quoted number of the paper{hint}")
