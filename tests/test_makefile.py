"""The Makefile refuses a .venv that is not this checkout's own (make venv-owner, run before
every target that uses the venv): `pip install -e .` would re-point another checkout's
editable install, and using it as it is would test and build the other checkout's code."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="no make")


def _checkout(tmp_path: Path) -> Path:
    co = tmp_path / "checkout"
    co.mkdir()
    shutil.copy(ROOT / "Makefile", co / "Makefile")
    (co / "src").mkdir()
    return co


def _venv(at: Path, editable_src: str | None) -> Path:
    site = at / "lib" / "python3.11" / "site-packages"
    site.mkdir(parents=True)
    (at / "pyvenv.cfg").write_text("home = /usr/bin\n")
    if editable_src is not None:
        (site / "__editable__.pneustudy-0.1.0.pth").write_text(editable_src + "\n")
    return at


def _make(co: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["make", "-s", "-C", str(co), "venv-owner", *args], capture_output=True, text=True,
                          timeout=60)


def test_own_venv_and_no_venv_pass(tmp_path):
    co = _checkout(tmp_path)
    assert _make(co).returncode == 0  # a fresh clone: no .venv yet
    _venv(co / ".venv", str(co.resolve() / "src"))
    r = _make(co)
    assert r.returncode == 0, r.stderr


def test_venv_outside_the_checkout_refused(tmp_path):
    co = _checkout(tmp_path)
    other = _venv(tmp_path / "other" / ".venv", str(tmp_path / "other" / "src"))
    r = _make(co, f"VENV={other}")
    assert r.returncode == 2 and "outside this checkout" in r.stderr
    (co / ".venv").symlink_to(other)  # a link to another checkout's .venv
    r = _make(co)
    assert r.returncode == 2 and "outside this checkout" in r.stderr


def test_venv_running_another_checkouts_code_refused(tmp_path):
    co = _checkout(tmp_path)
    _venv(co / ".venv", "/somewhere/else/src")
    r = _make(co)
    assert r.returncode == 2 and "/somewhere/else/src" in r.stderr and "rm -rf .venv" in r.stderr


def test_every_venv_target_checks_first():
    text = (ROOT / "Makefile").read_text()
    for target in ("setup", "unit", "unit-all", "unit-slow", "book", "bench", "chapter", "lab", "fuzz"):
        line = next(ln for ln in text.splitlines() if ln.startswith(f"{target}:"))
        assert "| venv-owner" in line, line
    assert "$(STAMP): environment.txt pyproject.toml | venv-owner" in text


def test_checkout_reached_through_a_link_passes(tmp_path):
    """pip may record the path as typed (through a symbolic link); it is the same checkout."""
    co = _checkout(tmp_path)
    link = tmp_path / "link"
    link.symlink_to(co)
    _venv(co / ".venv", str(link / "src"))
    r = _make(link)
    assert r.returncode == 0, r.stderr
