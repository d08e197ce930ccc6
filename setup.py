"""Build hook: the study's data (everything under ``data/``: params, paper, design ...) travel inside the wheel.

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


class build_py_with_data(build_py):
    """``build_py`` that also copies every file under ``data/`` into ``pneustudy/data``."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return
        for f in sorted(DATA.rglob("*")):
            if f.is_file() and "__pycache__" not in f.parts:
                dest = Path(self.build_lib) / "pneustudy" / "data" / f.relative_to(DATA)
                dest.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(f, dest)


setup(cmdclass={"build_py": build_py_with_data})
