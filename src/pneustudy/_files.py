"""Reading input files at the edges: one TOML reader that refuses what is not a readable file.

Used by every loader of a user-given TOML file (parameter sets, Sobol ranges, design
constraints), so that a folder, a FIFO (which would block the read), a device, a missing
file, a name the system rejects, a file that is not UTF-8 or not TOML all get the same
one-line ``ValueError`` that names the option.
"""

from __future__ import annotations

import os
import stat
import tomllib
from pathlib import Path
from typing import Any

#: Largest TOML input accepted (bytes).
MAX_TOML_BYTES = 10_000_000


def read_toml(path: str | os.PathLike, option: str, what: str = "TOML") -> tuple[dict[str, Any], Path]:
    """Parse the TOML file ``path``; refuse anything but a readable regular UTF-8 TOML file.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    option : str
        Name that starts every message (``params``; the CLI shows ``--params``).
    what : str
        What the file holds, for the messages (``"a parameter set"``, ``"a ranges"``).

    Returns
    -------
    (dict, pathlib.Path)
        The parsed document and the path.

    Raises
    ------
    ValueError
        One line naming ``option`` and what is wrong.
    """
    text, p = _read_utf8(path, option, what, ("a .toml file", f"{what} .toml file", "a .toml file"),
                         MAX_TOML_BYTES)
    try:
        return tomllib.loads(text), p
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{option}: malformed TOML in {p.name[:60]}: {str(exc).splitlines()[0]}") from None


def _read_utf8(path, option: str, what: str, give: tuple[str, str, str], max_bytes: int) -> tuple[str, Path]:
    """The UTF-8 text of a regular file and its path, or one line naming ``option``; ``give`` is
    what to ask for after an empty name, a folder and a FIFO/device."""
    text = str(path)
    shown = repr(text) if len(repr(text)) <= 80 else repr(text)[:76] + "...'"
    if not text.strip():
        raise ValueError(f"{option}: empty file name; give {give[0]}")
    p = Path(text)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise ValueError(f"{option}: file {shown} does not exist") from None
    except OSError as exc:
        raise ValueError(f"{option}: {shown}: {exc.strerror or exc}") from None
    if stat.S_ISDIR(st.st_mode):
        raise ValueError(f"{option}: {shown} is a folder; give {give[1]}")
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{option}: {shown} is not a regular file (a FIFO or device); give {give[2]}")
    if st.st_size > max_bytes:
        raise ValueError(f"{option}: {shown} is {st.st_size} bytes; {what} file is at most 10 MB")
    try:
        return p.read_bytes().decode("utf-8"), p
    except OSError as exc:
        raise ValueError(f"{option}: {shown}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{option}: {p.name[:60]} is not UTF-8 text") from None


#: Largest text input (CSV) accepted (bytes).
MAX_TEXT_BYTES = 10_000_000


def read_text(path: str | os.PathLike, option: str, what: str = "a CSV") -> str:
    """The UTF-8 text of the file ``path``; refuse a folder, FIFO, device, missing or large file.

    Parameters
    ----------
    path, option, what
        As in :func:`read_toml` (``option`` e.g. ``spectrum``; the CLI shows ``--spectrum``).

    Returns
    -------
    str
        The text; a bad file raises ``ValueError`` as :func:`read_toml` does.
    """
    return _read_utf8(path, option, what, (f"{what} file",) * 3, MAX_TEXT_BYTES)[0]


def check_keys(table: Any, allowed: tuple[str, ...] | list[str], where: str) -> None:
    """Refuse a key of the TOML table ``table`` that is not in ``allowed``, naming it.

    Parameters
    ----------
    table : Mapping
        A parsed TOML table (anything else is left to the caller's own check).
    allowed : sequence of str
        The keys the table may hold.
    where : str
        What starts the message, e.g. ``"parameter 'geometry.L1'"``.

    Raises
    ------
    ValueError
        ``<where>: unknown key 'typo'; allowed: value, unit, provenance, note``.

    Examples
    --------
    >>> check_keys({"value": 1}, ("value", "unit"), "x")
    """
    if not hasattr(table, "keys"):
        return
    extra = sorted(str(k) for k in table.keys() if k not in allowed)
    if extra:
        shown = extra[0] if len(extra[0]) <= 40 else extra[0][:37] + "..."
        raise ValueError(f"{where}: unknown key {shown!r}; allowed: {', '.join(allowed)}")
