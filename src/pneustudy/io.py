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
import stat
import tempfile
from pathlib import Path
from typing import Any, Iterator, Sequence

FORMATS = ("table", "csv", "json")


#: Suffixes that choose the output format when ``--format`` is not given.
SUFFIX_FORMATS = {".csv": "csv", ".json": "json"}

#: ``--out`` value meaning standard output.
STDOUT = "-"


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP received: the command stops as on Ctrl-C (cleanup runs), exit 128 + signal.

    A subclass of :class:`KeyboardInterrupt`, so that every cleanup written for Ctrl-C (the
    temporary output files and folders, the chapter kernel, the worker pools) runs for it too.

    Parameters
    ----------
    signum : int
        The signal.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


#: Stop signals received (see :func:`note_stop`); an output is not put in place after one.
_STOPS: list[int] = []


def note_stop(signum: int | None) -> None:
    """Record that a stop signal (SIGINT, SIGTERM, SIGHUP) arrived, or forget them (None).

    The CLI's handlers call it before raising; :func:`atomic_path` and :func:`staged_dir`
    check it before they put an output in place, so an output is never completed after a stop
    even when the exception the handler raised was swallowed (a signal that lands in a
    ``__del__`` or a C callback is printed and ignored by Python).

    Parameters
    ----------
    signum : int or None
        The signal, or None to clear the record.
    """
    if signum is None:
        _STOPS.clear()
    else:
        _STOPS.append(int(signum))


def _check_stop() -> None:
    if _STOPS:
        import signal

        if _STOPS[0] == signal.SIGINT:
            raise KeyboardInterrupt
        raise Terminated(_STOPS[0])


def resolve_format(fmt: str | None, out: str | os.PathLike | None) -> str:
    """The output format: ``fmt`` if given, else from the suffix of ``out`` (``.csv``,
    ``.json``, any case), else ``table``.

    Parameters
    ----------
    fmt : str or None
        The ``--format`` value, None when not given.
    out : str, os.PathLike or None
        The ``--out`` value.

    Returns
    -------
    str
        One of ``FORMATS`` (table, csv, json).
    """
    if fmt is not None:
        if fmt not in FORMATS:
            raise ValueError(f"--format: {_short(str(fmt))} is not allowed; allowed: {', '.join(FORMATS)}")
        return fmt
    if out is None or str(out) == STDOUT:
        return "table"
    return SUFFIX_FORMATS.get(Path(out).suffix.lower(), "table")


def check_name_length(path: str | os.PathLike, option: str = "--out") -> None:
    """Refuse a path the system cannot take (a name longer than ``NAME_MAX``, a path longer than
    ``PATH_MAX``) with a ``ValueError`` naming ``option``.

    Parameters
    ----------
    path : str or os.PathLike
        The path as given.
    option : str
        Option named in the message.
    """
    raw = os.fsencode(path)
    try:
        name_max = os.pathconf(".", "PC_NAME_MAX")
        path_max = os.pathconf(".", "PC_PATH_MAX")
    except (OSError, ValueError, AttributeError):  # pragma: no cover - not POSIX
        name_max, path_max = 255, 4096
    if len(raw) >= path_max:
        raise ValueError(f"{option}: path is too long ({len(raw)} bytes); the system allows {path_max - 1}")
    longest = max((len(part) for part in raw.split(b"/")), default=0)
    if longest > name_max:
        raise ValueError(f"{option}: a file name in the path is too long ({longest} bytes); "
                         f"the system allows {name_max}")


def check_out_path(out: str | os.PathLike | None, option: str = "--out") -> Path | None:
    """Validate an ``--out`` file *before* any work is done; return the file to replace.

    ``None`` and ``"-"`` mean standard output (returned as None). A symbolic link is
    followed: its target is the file replaced (the link stays). The file must be absent or
    a regular file (a folder, FIFO, device or socket is refused), its folder must exist and
    be writable, and the name must be one the system accepts.

    Parameters
    ----------
    out : str, os.PathLike or None
        The output file.
    option : str
        Option named in the messages.

    Returns
    -------
    pathlib.Path or None
        The regular file to write (the link's target for a link), or None for stdout.
    """
    if out is None or str(out) == STDOUT:
        return None
    text = str(out)
    if text.strip() == "":
        raise ValueError(f"{option}: empty path; give a file path or - for standard output")
    check_name_length(text, option)
    path = Path(text)
    try:
        if path.is_symlink():
            path = Path(os.path.realpath(path))
            check_name_length(str(path), option)
        st = os.stat(path) if path.exists() else None
    except OSError as exc:
        raise ValueError(f"{option}: {_short(text)}: {exc.strerror or exc}") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise ValueError(f"{option}: {_short(text)} is a folder; give a file path")
        if not stat.S_ISREG(st.st_mode):
            kind = ("a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device" if stat.S_ISCHR(st.st_mode)
                    or stat.S_ISBLK(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
            raise ValueError(f"{option}: {_short(text)} is {kind}; only a regular file is replaced "
                             "(use --out - for standard output)")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ValueError(f"{option}: folder {_short(str(folder))} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"{option}: folder {_short(str(folder))} is not writable")
    if st is not None and not os.access(path, os.W_OK):
        raise ValueError(f"{option}: file {_short(text)} is not writable")
    return path


def _real(path: str | os.PathLike) -> Path:
    return Path(os.path.realpath(os.fsdecode(os.fspath(path))))


def _within(child: Path, parent: Path) -> bool:
    return child == parent or parent in child.parents


def check_not_input(out: str | os.PathLike, inputs: Sequence[tuple[str, str | os.PathLike]], *,
                    folder: bool = False, protected: Sequence[tuple[str, str | os.PathLike]] = (),
                    option: str = "--out") -> None:
    """Refuse an output path that would overwrite an input, before any work.

    A file output is refused when it is an input: the same path after following symbolic
    links, or the same file by device and inode (a hard link). A folder output (replaced
    whole) is refused when an input lies inside it. Either is refused inside (a folder also:
    around) a ``protected`` folder.

    Parameters
    ----------
    out : str or os.PathLike
        The output as given.
    inputs : sequence of (str, path)
        ``(option, path)`` of every input file, e.g. ``("--params", "p.toml")``.
    folder : bool
        ``out`` is a folder.
    protected : sequence of (str, path)
        ``(description, folder)`` that no output may touch, e.g. the study's data folder.
    option : str
        Option named in the message.

    Raises
    ------
    ValueError
        One line naming ``option`` and the input it would overwrite.
    """
    try:
        target = _real(out)
    except (OSError, ValueError):  # a name the system refuses: check_out_path says so
        return
    for opt, inp in inputs:
        try:
            src = _real(inp)
        except (OSError, ValueError):
            continue
        same = src == target
        if not same and not folder:
            try:
                same = os.path.samefile(inp, out)
            except (OSError, ValueError):
                same = False
        if same:
            raise ValueError(f"{option}: {_short(str(out))} is the {opt} input file; write the output elsewhere")
        if folder and _within(src, target):
            raise ValueError(f"{option}: folder {_short(str(out))} holds the {opt} input {_short(str(inp))} "
                             "(the folder is replaced whole); write the output elsewhere")
    for what, root in protected:
        r = _real(root)
        if _within(target, r):
            raise ValueError(f"{option}: {_short(str(out))} is inside {what} ({r}), an input of every command; "
                             "write the output elsewhere")
        if folder and _within(r, target):
            raise ValueError(f"{option}: folder {_short(str(out))} contains {what} ({r}), an input of every "
                             "command; write the output elsewhere")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``, else it is removed.

    A new file gets the permissions a plain ``open`` would give (``0o666`` less the umask); a
    replaced file keeps its own. A symbolic link is followed: its target is replaced and the
    link stays.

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
    if path.is_symlink():  # replace the link's target, keep the link
        path = Path(os.path.realpath(path))
    folder = path.parent if str(path.parent) else Path(".")
    fd, name = tempfile.mkstemp(prefix=f".{path.name[:200]}.", suffix=suffix, dir=folder)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        try:
            mode = stat.S_IMODE(os.stat(path).st_mode)
        except OSError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        _check_stop()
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


def check_stdout() -> None:
    """Refuse, before any work, a standard output that cannot take the result: closed
    (``>&-``: Python's ``sys.stdout`` is None, or its descriptor is not open) or open for
    reading only.

    Raises
    ------
    ValueError
        One line naming standard output and what to do.
    """
    hint = "redirect it to a file or give --out FILE"
    out = sys.stdout
    if out is None:
        raise ValueError(f"standard output: closed; {hint}")
    try:
        fd = out.fileno()
    except (AttributeError, OSError, ValueError):  # a StringIO or the like: in-process use
        return
    try:
        os.fstat(fd)
    except OSError:
        raise ValueError(f"standard output: closed; {hint}") from None
    try:
        import fcntl

        flags = fcntl.fcntl(fd, fcntl.F_GETFL)
    except (ImportError, OSError):  # pragma: no cover - not POSIX
        return
    if flags & os.O_ACCMODE == os.O_RDONLY:
        raise ValueError(f"standard output: open for reading only; {hint}")


def emit(result: Any, *, fmt: str | None = None, out: str | None = None) -> None:
    """Print ``result`` (DataFrame or text) or write it atomically to ``out``.

    Parameters
    ----------
    result : pandas.DataFrame or str
        A command's result; a string is written as it is.
    fmt : {'table', 'csv', 'json'} or None
        Format of a DataFrame (see :func:`format_frame`); None picks it from the suffix of
        ``out`` (:func:`resolve_format`).
    out : str or None
        File to write with :func:`write_atomic` (through a symbolic link: its target);
        ``None`` or ``"-"`` prints to standard output.
    """
    fmt = resolve_format(fmt, out)
    text = result if isinstance(result, str) else format_frame(result, fmt)
    target = check_out_path(out)
    if target is not None:
        write_atomic(target, text)
    else:
        check_stdout()
        sys.stdout.write(text)
        sys.stdout.flush()


#: File a folder written by :func:`staged_dir` carries, so that a later run may replace it.
DIR_MARKER = ".pneustudy-output"


def check_out_dir(out: str | os.PathLike | None, option: str = "--out", ours: tuple[str, ...] = ()) -> Path:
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
    ours : tuple of str
        More file names that mark a folder as an earlier output (e.g. ``index.csv``).

    Returns
    -------
    pathlib.Path
        The folder.
    """
    if out is None or str(out).strip() == "":
        raise ValueError(f"{option}: empty path; give a folder")
    if str(out) == STDOUT:
        raise ValueError(f"{option}: '-' (standard output) cannot take a folder of files; give a folder path "
                         "(./- for a folder named '-')")
    check_name_length(str(out), option)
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
        if any(path.iterdir()) and not any((path / m).exists() for m in (DIR_MARKER, *ours)):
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
def staged_dir(dest: str | os.PathLike, option: str = "--out", ours: tuple[str, ...] = (),
               marker: bool = True) -> Iterator[Path]:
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
    ours : tuple of str
        More file names that mark ``dest`` as an earlier output (see :func:`check_out_dir`).
    marker : bool
        Write :data:`DIR_MARKER` into the folder (not needed when ``ours`` marks it).

    Yields
    ------
    pathlib.Path
        Where to write.
    """
    dest = check_out_dir(dest, option, ours)
    parent = dest.parent if str(dest.parent) else Path(".")
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", suffix=".partial", dir=parent))
    try:
        yield tmp
        if marker:
            (tmp / DIR_MARKER).write_text("written by pneustudy; a later run replaces this folder whole\n",
                                          encoding="utf-8")
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)
        _check_stop()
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


def shorten(text: str, n: int = 80) -> str:
    """``repr`` of ``text`` cut to at most ``n`` characters (an ellipsis marks the cut), for
    echoing a bad value in a one-line message.

    Parameters
    ----------
    text : str
        The value as the user gave it.
    n : int
        Longest result.

    Returns
    -------
    str
        The quoted, possibly shortened value.
    """
    r = repr(text)
    return r if len(r) <= n else r[: n - 4] + "...'"


_short = shorten
