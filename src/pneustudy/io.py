"""Output at the edges: deterministic formatting and atomic file writes.

:func:`write_atomic` writes to a temporary file in the destination folder and renames it into
place, so a failure never leaves a partial or truncated output file. :func:`format_frame`
renders a DataFrame as an aligned table, CSV or JSON with fixed float formatting, so the same
command twice gives byte-identical output.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import math
import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any, Iterator

FORMATS = ("table", "csv", "json")


def check_out_path(out: str | os.PathLike | None) -> Path | None:
    """Validate an ``--out`` path *before* any work is done: its folder must exist and be writable.

    Parameters
    ----------
    out : str, os.PathLike or None
        The output file; ``None`` means standard output and is returned unchanged.
    """
    if out is None:
        return None
    path = Path(out)
    folder = path.parent if str(path.parent) else Path(".")
    if path.exists() and path.is_dir():
        raise ValueError(f"--out: {str(path)!r} is a directory; give a file path")
    if not folder.is_dir():
        raise ValueError(f"--out: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise ValueError(f"--out: folder {str(folder)!r} is not writable")
    if path.exists() and not os.access(path, os.W_OK):
        raise ValueError(f"--out: file {str(path)!r} is not writable")
    return path


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``, else it is removed.

    The file gets the permissions a plain ``open`` would give (``0o666`` less the umask), so
    an atomic write is indistinguishable from a direct one.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file; its folder must exist.
    suffix : str
        Suffix of the temporary name (some writers pick the format from it).

    Yields
    ------
    pathlib.Path
        Where to write.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=folder)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_atomic(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename).

    Parameters
    ----------
    path : str or os.PathLike
        Destination file; replaced only once ``data`` is fully written.
    data : str or bytes
        Text (written as UTF-8, newlines untranslated) or bytes.
    """
    with atomic_path(path) as tmp:
        if isinstance(data, bytes):
            tmp.write_bytes(data)
        else:
            with open(tmp, "w", encoding="utf-8", newline="") as fh:
                fh.write(data)
    return Path(path)


def _clean(v: Any) -> Any:
    if isinstance(v, float):
        if math.isnan(v):
            return None
        return float(f"{v:.10g}")
    if hasattr(v, "item"):
        return _clean(v.item())
    return v


def format_frame(df: Any, fmt: str = "table") -> str:
    """Render a DataFrame deterministically as ``table``, ``csv`` or ``json``.

    Parameters
    ----------
    df : pandas.DataFrame
        The result to render.
    fmt : {'table', 'csv', 'json'}
        Output format; floats use 10 significant digits (6 in ``table``).
    """
    if fmt not in FORMATS:
        raise ValueError(f"--format: {fmt!r} is not allowed; allowed: {', '.join(FORMATS)}")
    if fmt == "csv":
        return df.to_csv(index=False, float_format="%.10g", lineterminator="\n")
    if fmt == "json":
        records = [{k: _clean(v) for k, v in row.items()} for row in df.to_dict(orient="records")]
        return json.dumps(records, indent=1) + "\n"
    return df.to_string(index=False, float_format=lambda x: f"{x:.6g}") + "\n"


def emit(result: Any, *, fmt: str = "table", out: str | None = None) -> None:
    """Print ``result`` (DataFrame or text) or write it atomically to ``out``.

    Parameters
    ----------
    result : pandas.DataFrame or str
        A command's result; a string is written as it is.
    fmt : {'table', 'csv', 'json'}
        Format of a DataFrame (see :func:`format_frame`).
    out : str or None
        File to write with :func:`write_atomic`; ``None`` prints to standard output.
    """
    text = result if isinstance(result, str) else format_frame(result, fmt)
    if out:
        write_atomic(out, text)
    else:
        sys.stdout.write(text)


#: File a folder written by :func:`staged_dir` carries, so that a later run may replace it.
DIR_MARKER = ".pneustudy-output"


def check_out_dir(out: str | os.PathLike | None, option: str = "--out") -> Path:
    """Validate an output *folder* before any work is done (nothing is created).

    The folder may be absent (its parent must exist and be writable), empty, or a folder an
    earlier run wrote (it holds :data:`DIR_MARKER`); any other existing folder is refused,
    because :func:`staged_dir` replaces the folder whole.

    Parameters
    ----------
    out : str, os.PathLike or None
        The folder.
    option : str
        Option named in the messages.

    Returns
    -------
    pathlib.Path
        The folder.
    """
    if out is None or str(out).strip() == "":
        raise ValueError(f"{option}: empty path; give a folder")
    path = Path(out)
    try:
        exists = path.exists() or path.is_symlink()
    except OSError as exc:
        raise ValueError(f"{option}: {_short(str(path))}: {exc.strerror or exc}") from None
    if exists:
        if not path.is_dir():
            raise ValueError(f"{option}: {_short(str(path))} exists and is not a folder; give a folder")
        if path.is_symlink():
            raise ValueError(f"{option}: {_short(str(path))} is a symbolic link; give the folder itself")
        if any(path.iterdir()) and not (path / DIR_MARKER).exists():
            raise ValueError(f"{option}: folder {_short(str(path))} is not empty and was not written by "
                             "pneustudy; give a new or empty folder")
        parent = path.parent
    else:
        parent = path.parent if str(path.parent) else Path(".")
        if not parent.is_dir():
            raise ValueError(f"{option}: parent folder {_short(str(parent))} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"{option}: parent folder {_short(str(parent))} is not writable")
    return path


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically with ``renameat2(RENAME_EXCHANGE)`` (Linux); False if unavailable."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    AT_FDCWD, RENAME_EXCHANGE = -100, 2
    rc = fn(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE)
    return rc == 0


@contextlib.contextmanager
def staged_dir(dest: str | os.PathLike, option: str = "--out") -> Iterator[Path]:
    """Yield an empty temporary folder beside ``dest``; on success it replaces ``dest`` whole.

    ``dest`` is validated by :func:`check_out_dir` first. The temporary folder is swapped in
    atomically where the system allows it (``renameat2``), else by two renames; an error or
    Ctrl-C while writing removes the temporary folder and leaves ``dest`` as it was.

    Parameters
    ----------
    dest : str or os.PathLike
        The output folder.
    option : str
        Option named in validation messages.

    Yields
    ------
    pathlib.Path
        Where to write.
    """
    dest = check_out_dir(dest, option)
    parent = dest.parent if str(dest.parent) else Path(".")
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", suffix=".partial", dir=parent))
    try:
        yield tmp
        (tmp / DIR_MARKER).write_text("written by pneustudy; a later run replaces this folder whole\n",
                                      encoding="utf-8")
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)
        if dest.exists():
            if not _exchange(tmp, dest):
                old = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", suffix=".old", dir=parent))
                os.rmdir(old)
                os.rename(dest, old)
                os.rename(tmp, dest)
                tmp = old
            shutil.rmtree(tmp, ignore_errors=True)  # the previous contents
        else:
            os.rename(tmp, dest)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _short(text: str, n: int = 80) -> str:
    """``repr`` of ``text`` cut to at most ``n`` characters (an ellipsis marks the cut)."""
    r = repr(text)
    return r if len(r) <= n else r[: n - 4] + "...'"
