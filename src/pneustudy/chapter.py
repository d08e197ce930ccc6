"""Rerun one chapter of the book with another parameter set.

**The mechanism.** A chapter reads its parameter set through :func:`param_set`, once::

    from pneustudy.chapter import param_set
    PARAM_SET = param_set("flanking")    # the book's set; `pneustudy chapter run` overrides it

In the book's own build :func:`param_set` returns its argument (the book's set). When the
environment variable :data:`ENV_VAR` (``PNEUSTUDY_CHAPTER_PARAMS``) holds a set name or a TOML
file path, it returns that instead. ``pneustudy chapter run NAME --set S`` (or ``--params
FILE``) validates the set first, sets the variable in the kernel's environment only, and
puts the statement of :func:`ran_with` at the top of the rerun page, so a rerun is never
mistaken for the study's result. No chapter file is edited.
"""

from __future__ import annotations

import os
from pathlib import Path

#: Environment variable holding the parameter set (name or ``.toml`` path) of a rerun.
ENV_VAR = "PNEUSTUDY_CHAPTER_PARAMS"


def param_set(book_default: str) -> str:
    """The parameter set a chapter runs with: ``book_default``, unless a rerun chose another.

    Parameters
    ----------
    book_default : str
        The set the book's own build uses (a name in ``data/params``).

    Returns
    -------
    str
        A set name or a TOML file path, for :func:`pneustudy.params.load` and the studies.
    """
    chosen = os.environ.get(ENV_VAR, "").strip()
    return chosen or book_default


def ran_with(chosen: str, book_default: str) -> str:
    """The statement (Markdown) at the top of a rerun chapter: which set it ran with.

    It gives the set's name, file, description, a provenance summary (how many values are
    ``paper``, ``assumed``, ``calibrated``) and a table of every value that differs from
    the book's set ``book_default``.

    Parameters
    ----------
    chosen : str
        The rerun's set: a name in ``data/params`` or a TOML file path.
    book_default : str
        The set the book's own build of the chapter uses.

    Returns
    -------
    str
        Markdown text (one admonition).
    """
    from . import params, units

    new = params.load(chosen)
    book = params.load(book_default)
    path = Path(chosen) if Path(chosen).suffix == ".toml" else params.PARAMS_DIR / f"{chosen}.toml"
    counts = {s: 0 for s in params.PROVENANCES}
    for key in (f"{s}.{n}" for s in params.SPECS for n in params.SPECS[s]):
        prov = new.provenance.get(key)
        counts[prov.source if prov else "assumed"] += 1
    rows = []
    for section, specs in params.SPECS.items():
        for name, spec in specs.items():
            key = f"{section}.{name}"
            a, b = book.get(key), new.get(key)
            if a != b:
                prov = new.provenance.get(key)
                note = f"{prov.source}: {prov.note}" if prov else "assumed: class default"
                note = note.replace("|", "/")
                rows.append(f"| `{key}` | {units.from_si(a, spec.display_unit):.6g} | "
                            f"{units.from_si(b, spec.display_unit):.6g} | {spec.display_unit} | {note} |")
    summary = ", ".join(f"{n} {s}" for s, n in counts.items())
    lines = [
        ":::{important}",
        f"**This is a rerun, not the study's result.** This chapter ran with the parameter set "
        f"`{new.name}` (file `{_shown_path(path)}`){': ' + new.description.rstrip('. ') if new.description else ''}. "
        f"Provenance of its values: {summary}. The book runs this chapter with the set `{book_default}`.",
        "",
    ]
    if rows:
        lines += [f"{len(rows)} value(s) differ from the book's set `{book_default}`:", "",
                  f"| parameter | book (`{book_default}`) | this run | unit | provenance of this run's value |",
                  "|---|---|---|---|---|", *rows]
    else:
        lines.append(f"Every value equals the book's set `{book_default}`.")
    lines.append(":::")
    return "\n".join(lines) + "\n"


def _shown_path(path: Path) -> str:
    """A set file as a page shows it: relative to the repository, else its name (no machine path)."""
    root = Path(__file__).resolve().parents[2]
    try:
        return path.resolve().relative_to(root).as_posix()
    except ValueError:
        return path.name


# --------------------------------------------------------------------------------------------
# the runner: `pneustudy chapter run NAME [--set S | --params FILE] [--out DIR]`

#: The book's sources (chapters are ``book/NAME.md``, MyST notebooks).
BOOK_DIR = Path(__file__).resolve().parents[2] / "book"

_PARAM_SET_CALL = r"param_set\(\s*[\"']([^\"']+)[\"']\s*\)"
_DEFAULT_SET_CALL = r"param_set\(\s*(?:params\.|_params\.)?DEFAULT_SET\s*\)"


class ChapterError(RuntimeError):
    """A chapter's cell raised while it ran (exit status 1 from the CLI)."""


def chapters() -> list[str]:
    """Names of the book's chapters, in the order of ``book/_toc.yml`` (the API pages excluded).

    Returns
    -------
    list of str
        E.g. ``['intro', 'model', 'linear', 'sim1', ...]``.
    """
    import re

    toc = (BOOK_DIR / "_toc.yml").read_text(encoding="utf-8")
    names = re.findall(r"^\s*(?:root|-\s*file)\s*:\s*([\w./-]+?)(?:\.md)?\s*$", toc, re.M)
    return [n for n in names if not n.startswith("api") and (BOOK_DIR / f"{n}.md").exists()]


def chapter_source(name: str) -> Path:
    """The MyST file of chapter ``name``; ``ValueError`` listing the chapters if unknown.

    Parameters
    ----------
    name : str
        A name from :func:`chapters`.

    Returns
    -------
    pathlib.Path
        ``book/NAME.md``.
    """
    names = chapters()
    if name not in names:
        shown = name if len(name) <= 40 else name[:37] + "..."
        raise ValueError(f"chapter: unknown chapter {shown!r}; available: {', '.join(names)}")
    return BOOK_DIR / f"{name}.md"


def book_set(name: str) -> str | None:
    """The set the book runs chapter ``name`` with (its :func:`param_set` argument), or None
    when the chapter takes no parameter set.

    Parameters
    ----------
    name : str
        As in :func:`chapter_source` (an unknown name raises the same error).

    Returns
    -------
    str or None
        The set name.
    """
    import re

    text = chapter_source(name).read_text(encoding="utf-8")
    found = re.findall(_PARAM_SET_CALL, text)
    if found:
        return found[0]
    if re.search(_DEFAULT_SET_CALL, text):  # param_set(params.DEFAULT_SET): the book's default set
        from . import params as _params

        return _params.DEFAULT_SET
    return None


def resolve_params(name: str, params: str | os.PathLike | None) -> tuple[str | None, str | None]:
    """Validate the rerun's set *before anything runs*; return ``(set, book's set)``.

    Parameters
    ----------
    name : str
        The chapter.
    params : str, os.PathLike or None
        A set name or a TOML path; None runs the book's own set.

    Returns
    -------
    tuple
        The set as passed to the kernel (name, or absolute path of a file) and the book's set.

    Raises
    ------
    ValueError
        Unknown chapter, a chapter that takes no set, or a set that fails validation.
    """
    from . import params as _params

    default = book_set(name)
    if params is None:
        return None, default
    if default is None:
        takes = [c for c in chapters() if book_set(c)]
        raise ValueError(f"chapter: {name!r} takes no parameter set (no --set/--params); chapters that do: "
                         f"{', '.join(takes)}")
    text = str(params)
    chosen = str(Path(text).resolve()) if Path(text).suffix == ".toml" or os.sep in text else text
    _params.load(chosen)  # raises ValueError naming the field
    return chosen, default


def _inject(nb, statement: str) -> None:
    """Put ``statement`` right below the chapter's title (its first ``# `` heading)."""
    import nbformat

    for cell in nb.cells:
        if cell.cell_type != "markdown":
            continue
        lines = cell.source.splitlines()
        for i, line in enumerate(lines):
            if line.startswith("# "):
                cell.source = "\n".join(lines[: i + 1] + ["", statement] + lines[i + 1:])
                return
        break
    nb.cells.insert(0, nbformat.v4.new_markdown_cell(statement))


def kernel_env(chosen: str | None) -> dict[str, str]:
    """The environment of a rerun's kernel: this process's, without ``MPLBACKEND`` (which
    would silence inline figures), with :data:`ENV_VAR` set to the rerun's set.

    Parameters
    ----------
    chosen : str or None
        The rerun's set; None runs the book's own.

    Returns
    -------
    dict
        Environment variables.
    """
    env = {k: v for k, v in os.environ.items() if k not in ("MPLBACKEND", ENV_VAR)}
    env.setdefault("PYTHONHASHSEED", "0")
    if chosen:
        env[ENV_VAR] = chosen
    return env


def _kill_kernel(client, pids: list[int]) -> None:
    """Stop the kernel of an interrupted run and its children (it leads its own process group)."""
    import signal

    km = getattr(client, "km", None)
    prov = getattr(km, "provisioner", None)
    pid = getattr(prov, "pid", None)
    for p in {*pids, *([pid] if pid else [])}:
        try:
            os.killpg(p, signal.SIGKILL)
        except OSError:
            pass


def _forget_cleanup(client) -> None:
    """Drop nbclient's exit hook (an interrupted run leaves it registered, and at exit it
    would print a traceback about the kernel it already cleaned up)."""
    import atexit

    hook = getattr(client, "_cleanup_kernel", None)
    if hook is not None:
        atexit.unregister(hook)


def _execute(name: str, nb, env: dict[str, str], timeout: int) -> None:
    """Execute ``nb`` in a fresh kernel; a failing or too slow cell raises :class:`ChapterError`.

    nbclient runs in a worker thread, so that Ctrl-C (and SIGTERM, which the CLI turns into an
    exception) reaches this thread as the exception itself: nbclient's own handlers, which it
    installs only in the main thread, would turn it into a dead-kernel error. On such an
    exception the kernel is killed and the exception goes on (exit status 130 or 143).
    """
    import subprocess
    import threading

    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError

    state: dict = {"index": None, "stop": False, "exc": None}
    pids: list[int] = []

    def started(notebook=None, **_):
        pid = getattr(getattr(client.km, "provisioner", None), "pid", None)
        if pid:
            pids.append(pid)
        if state["stop"]:  # interrupted while the kernel started
            _kill_kernel(client, pids)
            raise KeyboardInterrupt

    def cell_started(cell=None, cell_index=None, **_):
        state["index"] = cell_index
        if state["stop"]:
            raise KeyboardInterrupt

    client = NotebookClient(nb, timeout=timeout, kernel_name="python3", allow_errors=False,
                            resources={"metadata": {"path": str(BOOK_DIR)}},
                            on_notebook_start=started, on_cell_start=cell_started)
    # the kernel's own log (its warnings, its tracebacks when it is stopped) is not ours to show
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}

    def work() -> None:
        import asyncio

        loop = asyncio.new_event_loop()  # this thread's own loop, closed when done
        asyncio.set_event_loop(loop)
        try:
            task = loop.create_task(client.async_execute(env=env, **quiet))
            state["loop"], state["task"] = loop, task
            loop.run_until_complete(task)
        except BaseException as exc:  # handed to the main thread
            state["exc"] = exc
        finally:
            try:
                pending = asyncio.all_tasks(loop)
                for task in pending:
                    task.cancel()
                loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
                loop.run_until_complete(loop.shutdown_asyncgens())
            finally:
                asyncio.set_event_loop(None)
                loop.close()

    worker = threading.Thread(target=work, name="pneustudy-chapter", daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(0.1)
    except BaseException:  # Ctrl-C, SIGTERM: stop the kernel and the worker's loop, go on
        state["stop"] = True
        _kill_kernel(client, pids)
        loop, task = state.get("loop"), state.get("task")
        if loop is not None and task is not None:
            try:
                loop.call_soon_threadsafe(task.cancel)  # also a kernel that is still starting
            except RuntimeError:  # the loop already closed
                pass
        # a worker still inside zmq when the interpreter exits would abort it (status -6)
        worker.join(60)
        _kill_kernel(client, pids)
        _forget_cleanup(client)
        raise
    _forget_cleanup(client)
    exc = state["exc"]
    if exc is None:
        return
    if isinstance(exc, CellTimeoutError):
        i = state["index"]
        where = "a code cell"
        if i is not None:
            n = sum(1 for c in nb.cells[: i + 1] if c.cell_type == "code")
            first = next((ln for ln in nb.cells[i].source.splitlines() if ln.strip()), "")[:60]
            where = f"code cell {n} ({first!r})"
        raise ChapterError(f"chapter {name}: {where} did not finish within --timeout {timeout} s; "
                           "give a larger --timeout") from None
    if not isinstance(exc, CellExecutionError):
        raise exc
    n = 0
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        n += 1
        errs = [o for o in cell.get("outputs", []) if o.get("output_type") == "error"]
        if errs:
            first = next((ln for ln in cell.source.splitlines() if ln.strip()), "")[:60]
            evalue = " ".join(str(errs[0].get("evalue", "")).split())[:200]
            raise ChapterError(f"chapter {name}: code cell {n} ({first!r}) raised "
                               f"{errs[0].get('ename', 'Error')}: {evalue}") from None
    raise ChapterError(f"chapter {name}: " + " ".join(str(exc).split())[:200]) from None


def _render(name: str, nb, work: Path, dest: Path) -> None:
    """Build the executed notebook as a one-page book with the book's theme (no execution)."""
    import shutil
    import subprocess
    import sys

    import nbformat
    import yaml

    src = work / "src"
    src.mkdir()
    nbformat.write(nb, src / f"{name}.ipynb")
    cfg = yaml.safe_load((BOOK_DIR / "_config.yml").read_text(encoding="utf-8"))
    cfg["execute"] = {"execute_notebooks": "off"}
    cfg["only_build_toc_files"] = True
    sph = cfg.setdefault("sphinx", {})
    sph.pop("local_extensions", None)
    sph["extra_extensions"] = [e for e in sph.get("extra_extensions", []) if e not in ("sphinx.ext.autodoc", "numpydoc")]
    sph["config"] = {k: v for k, v in sph.get("config", {}).items() if not k.startswith(("autodoc_", "numpydoc_"))}
    (src / "_config.yml").write_text(yaml.safe_dump(cfg, sort_keys=False), encoding="utf-8")
    toc = f"format: jb-book\nroot: {name}\n"
    if (BOOK_DIR / "references.bib").is_file() and (BOOK_DIR / "references.md").is_file() and name != "references":
        shutil.copy(BOOK_DIR / "references.md", src / "references.md")  # the {cite} roles resolve there
        toc += "chapters:\n  - file: references\n"
    (src / "_toc.yml").write_text(toc, encoding="utf-8")
    for extra in ("references.bib", "matplotlibrc"):  # the bibliography of {cite} roles; figure settings
        if (BOOK_DIR / extra).is_file():
            shutil.copy(BOOK_DIR / extra, src / extra)
    mj = BOOK_DIR / "_mathjax_static"
    if (mj / "mathjax" / "tex-chtml.js").exists():
        shutil.copytree(mj, src / "_mathjax_static")
    else:
        from . import _mathjax

        _mathjax.install(src / "_mathjax_static" / "mathjax")
    env = {k: v for k, v in os.environ.items() if k != ENV_VAR}
    cmd = [sys.executable, "-c", "from jupyter_book.cli.main import main; main()", "build",
           "--keep-going", "--path-output", str(work), str(src)]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        tail = [ln for ln in (proc.stdout + proc.stderr).splitlines() if "WARNING" in ln or "ERROR" in ln]
        raise ChapterError(f"chapter {name}: the HTML build failed: {(tail or ['see jupyter-book'])[0][:200]}")
    shutil.copytree(work / "_build" / "html", dest, dirs_exist_ok=True)


def run(name: str, params: str | os.PathLike | None = None, out: str | os.PathLike | None = None, *,
        timeout: int = 600) -> dict:
    """Execute one chapter alone (with another parameter set) and write its page and notebook.

    Everything is validated first (chapter name, parameter set, output folder); then the
    chapter runs in a fresh kernel whose environment carries the set (:data:`ENV_VAR`) and no
    ``MPLBACKEND``; the executed notebook is built into an HTML page with the book's theme and
    figures. ``out`` is replaced whole, atomically, only when everything succeeded. The book's
    own build (``book/_build``) is not touched.

    Parameters
    ----------
    name : str
        A chapter from :func:`chapters`.
    params : str, os.PathLike or None
        A set name in ``data/params`` or a TOML file; None runs the book's own set.
    out : str, os.PathLike or None
        Output folder; default ``./chapter-NAME``.
    timeout : int
        Longest time one cell may take (s).

    Returns
    -------
    dict
        ``out`` (folder), ``html`` (``out/NAME.html``), ``notebook`` (``out/NAME.ipynb``),
        ``set`` (the set it ran with), ``execute_s`` and ``render_s`` (wall-clock seconds).

    Raises
    ------
    ValueError
        Bad input, before anything runs.
    ChapterError
        A cell raised; the message names the cell and the error.
    """
    import tempfile
    import time

    import jupytext
    import nbformat

    from .io import check_out_dir, staged_dir

    src = chapter_source(name)
    chosen, default = resolve_params(name, params)
    dest = check_out_dir(out if out is not None else f"chapter-{name}")
    nb = jupytext.read(src, fmt="md:myst")
    if chosen:
        _inject(nb, ran_with(chosen, default))
    t0 = time.perf_counter()
    _execute(name, nb, kernel_env(chosen), timeout)
    t1 = time.perf_counter()
    with staged_dir(dest) as stage, tempfile.TemporaryDirectory(prefix="pneustudy-chapter-") as work:
        _render(name, nb, Path(work), stage)
        nbformat.write(nb, stage / f"{name}.ipynb")
    t2 = time.perf_counter()
    return {"out": dest, "html": dest / f"{name}.html", "notebook": dest / f"{name}.ipynb",
            "set": chosen or default, "execute_s": t1 - t0, "render_s": t2 - t1}
