"""Rerun one chapter of the book with another parameter set.

**The mechanism.** A chapter reads its parameter set through :func:`param_set`, once::

    from pneustudy.chapter import param_set
    PARAM_SET = param_set("adopted")     # the book's set; `pneustudy chapter run` overrides it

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
        f"`{new.name}` (file `{path.resolve()}`){': ' + new.description if new.description else ''}. "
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
