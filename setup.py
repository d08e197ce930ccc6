"""Build hook: the study's data (``data/params``, ``data/paper``) travel inside the wheel.

The data stay at the top of the repository (``data/``), where the book and the developers
edit them; a wheel (``pip install .``) gets a copy as the package resource ``pneustudy/data``,
which :mod:`pneustudy.params` finds with :mod:`importlib.resources`. An editable install
(``pip install -e .``, the Makefile's) reads ``data/`` in place.
"""

from pathlib import Path
import shutil

from setuptools import setup
from setuptools.command.build_py import build_py

DATA = Path(__file__).resolve().parent / "data"
SUBDIRS = {"params": ("*.toml",), "paper": ("*.csv", "*.md")}


class build_py_with_data(build_py):
    """``build_py`` that also copies ``data/params`` and ``data/paper`` into ``pneustudy/data``."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return
        for sub, patterns in SUBDIRS.items():
            dest = Path(self.build_lib) / "pneustudy" / "data" / sub
            dest.mkdir(parents=True, exist_ok=True)
            for pattern in patterns:
                for f in sorted((DATA / sub).glob(pattern)):
                    shutil.copy2(f, dest / f.name)


setup(cmdclass={"build_py": build_py_with_data})
