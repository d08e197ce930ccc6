"""Sphinx hook: bundle plotly's JavaScript in the book (``_static/plotly.min.js``), no CDN.

The explorer page (``book/explorer.md``) loads ``_static/plotly.min.js``. This hook copies
the file shipped with the pinned ``plotly`` Python package into a folder under the build
directory and adds that folder to ``html_static_path``, so the built book carries it and
works offline. Only the explorer page loads it.
"""

from __future__ import annotations

import shutil
from pathlib import Path


def _add_plotly(app) -> None:
    import plotly

    src = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
    if not src.exists():
        raise RuntimeError(f"plotly.min.js not found in the plotly package ({src}); reinstall plotly")
    dest = Path(app.outdir).parent / "_plotly_static"
    dest.mkdir(parents=True, exist_ok=True)
    if not (dest / src.name).exists() or (dest / src.name).stat().st_size != src.stat().st_size:
        shutil.copyfile(src, dest / src.name)
    app.config.html_static_path = list(app.config.html_static_path) + [str(dest)]


def setup(app):
    app.connect("builder-inited", _add_plotly)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
