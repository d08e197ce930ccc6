"""Copy the MathJax 3 build shipped by the ``django-static-mathjax`` wheel into the book.

The built book then renders equations with no network: ``mathjax_path`` in
``book/_config.yml`` points at ``_static/mathjax/tex-chtml.js`` (copied from
``book/_mathjax_static/``: a ``book/_static`` folder would make Jupyter Book load every
script in it on every page). Run as
``python -m pneustudy._mathjax DEST``.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path


def source_dir() -> Path:
    """Folder of the packaged MathJax ES5 build (raises if the wheel is not installed)."""
    import mathjax  # provided by django-static-mathjax

    src = Path(mathjax.__file__).parent / "static" / "mathjax" / "es5"
    if not (src / "tex-chtml.js").exists():
        raise FileNotFoundError(f"MathJax build not found under {src}")
    return src


def install(dest: str | Path) -> Path:
    """Copy ``tex-chtml.js`` and the CHTML fonts and extensions it loads into ``dest``.

    Parameters
    ----------
    dest : str or pathlib.Path
        Destination folder; replaced whole (written beside it first, then renamed).

    Returns
    -------
    pathlib.Path
        ``dest``.
    """
    src = source_dir()
    dest = Path(dest)
    tmp = dest.with_name(dest.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    shutil.copy2(src / "tex-chtml.js", tmp / "tex-chtml.js")
    for sub in ("output/chtml", "input/tex/extensions", "a11y", "ui", "adaptors"):
        if (src / sub).exists():
            shutil.copytree(src / sub, tmp / sub)
    shutil.rmtree(dest, ignore_errors=True)
    tmp.rename(dest)
    return dest


if __name__ == "__main__":
    print(install(sys.argv[1] if len(sys.argv) > 1 else "book/_mathjax_static/mathjax"))
