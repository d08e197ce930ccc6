"""``pneustudy chapter run|list|open``: rerun one chapter of the book with your own parameters.

``run NAME [--set S | --params FILE] [--out DIR]`` executes the chapter alone (see
:func:`pneustudy.chapter.run`) and writes ``DIR/NAME.html`` (the page with its figures, the
book's theme, a statement of the set at its top) and ``DIR/NAME.ipynb`` (the executed
notebook); DIR is replaced whole once everything succeeded. ``list`` shows the chapters and
the set each runs with in the book. ``open NAME`` opens the chapter in JupyterLab as a
notebook (jupytext reads and writes the MyST file; JupyterLab is an optional extra that
``make lab`` installs).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from functools import partial

from ._common import add_param_source, arguments, given, integer, source_name

NAME = "chapter"
HELP = "rerun one chapter with another parameter set (HTML page + executed notebook), or open it in JupyterLab"
DESCRIPTION = __doc__.split("\n\n", 1)[1].replace("``", "") if __doc__ else HELP
TABULAR = False


def _positionals(p: argparse.ArgumentParser) -> None:
    """``run|list|open`` and ``NAME``."""
    p.add_argument("action", choices=["run", "list", "open"],
                   help="run: execute NAME and write its page and notebook; list: the chapters; "
                        "open: open NAME in JupyterLab")
    p.add_argument("name", nargs="?", default=None, metavar="NAME", help="chapter name (see `pneustudy chapter list`)")


def _own(p: argparse.ArgumentParser) -> None:
    """``--out DIR``, ``--timeout``."""
    p.add_argument("--out", dest="out_dir", default=None, metavar="DIR",
                   help="output folder for run (default: ./chapter-NAME); replaced whole, so it must be new, "
                        "empty or written by an earlier run")
    p.add_argument("--timeout", type=integer(1, 86400, unit="s"), default=600, metavar="S",
                   help="longest time one cell may take, in s, in [1, 86400] (default 600)")


add_arguments = arguments(_positionals, partial(add_param_source, unset="the set the book runs the chapter with"),
                          _own)


def run(args: argparse.Namespace):
    """Rerun a chapter, list the chapters, or open one in JupyterLab.

    Parameters
    ----------
    args : argparse.Namespace
        ``run``/``list``/``open``, ``NAME``, the set, ``--out`` and ``--timeout``.

    Returns
    -------
    str or pandas.DataFrame
        ``run``: one paragraph naming the files written and the times; ``list``: a table.
    """
    from .. import chapter

    if args.action == "list":
        import pandas as pd

        for opt, dest in (("set", "set"), ("params", "params"), ("out", "out_dir"), ("timeout", "timeout")):
            if getattr(args, dest) is not None and (dest != "timeout" or given(args, dest)):
                raise ValueError(f"--{opt}: not used by `chapter list`")
        if args.name is not None:
            raise ValueError("NAME: not used by `chapter list`")
        names = chapter.chapters()
        return pd.DataFrame({"chapter": names, "book_set": [chapter.book_set(n) or "-" for n in names]}).to_string(
            index=False) + "\n"
    if args.name is None:
        raise ValueError(f"NAME: missing; give a chapter: {', '.join(chapter.chapters())}")
    if not 1 <= args.timeout <= 86400:
        raise ValueError(f"--timeout: {args.timeout} s is out of range; allowed [1, 86400] s")
    source = source_name(args)
    chapter.chapter_source(args.name)
    if args.action == "open":
        if args.out_dir is not None:
            raise ValueError("--out: not used by `chapter open`")
        if given(args, "timeout"):
            raise ValueError("--timeout: not used by `chapter open` (JupyterLab runs the cells)")
        return _open(chapter, args.name, source)
    res = chapter.run(args.name, source, args.out_dir, timeout=args.timeout)
    n_img = sum(1 for _ in (res["out"] / "_images").glob("*")) if (res["out"] / "_images").exists() else 0
    ran = "the book's own set" if res["set"] is None else f"the parameter set {res['set']}"
    return (f"wrote {res['html']} (the page, {n_img} figure file(s)) and {res['notebook']}\n"
            f"ran with {ran}; execute {res['execute_s']:.1f} s, "
            f"HTML {res['render_s']:.1f} s\n")


def _open(chapter, name: str, source: str | None) -> str:
    """Start JupyterLab on ``book/`` with chapter ``name`` open as a notebook (blocks until it stops)."""
    import importlib.util

    chosen, _ = chapter.resolve_params(name, source)
    if importlib.util.find_spec("jupyterlab") is None:
        raise ValueError("open: JupyterLab is not installed; it is an optional extra: `make lab CH=NAME` "
                         "installs it (environment-lab.txt) and opens the chapter")
    settings = tempfile.mkdtemp(prefix="pneustudy-lab-settings-")
    try:
        plugin = os.path.join(settings, "@jupyterlab", "docmanager-extension")
        os.makedirs(plugin)
        with open(os.path.join(plugin, "plugin.jupyterlab-settings"), "w", encoding="utf-8") as fh:
            fh.write('{"defaultViewers": {"markdown": "Jupytext Notebook", "myst": "Jupytext Notebook"}}\n')
        env = chapter.kernel_env(chosen)
        env["JUPYTERLAB_SETTINGS_DIR"] = settings
        cmd = [sys.executable, "-m", "jupyterlab", f"--ServerApp.root_dir={chapter.BOOK_DIR}", f"{name}.md"]
        if hasattr(os, "geteuid") and os.geteuid() == 0:  # a container's root: JupyterLab refuses without it
            cmd.insert(3, "--allow-root")
        print(f"pneustudy: opening {chapter.BOOK_DIR / (name + '.md')} in JupyterLab"
              + (f" with the parameter set {chosen}" if chosen else "") + "; Ctrl-C stops it", file=sys.stderr)
        rc = subprocess.call(cmd, env=env, cwd=chapter.BOOK_DIR)
    finally:
        shutil.rmtree(settings, ignore_errors=True)
    if rc not in (0, 130, -2):
        raise RuntimeError(f"JupyterLab exited with status {rc}")
    return ""
