"""The wheel carries the study's data: ``pip install .`` (not editable), run from another folder.

Builds the wheel of this checkout (no build isolation, no network), installs it into a
temporary target folder and, from a folder outside the checkout, runs ``params.load``,
``paperdata.table2()`` and one CLI command with that target first on the path. The import
must come from the target (not the editable install), and the data from inside it.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    base = tmp_path_factory.mktemp("wheel")
    dist, target, src = base / "dist", base / "target", base / "src"
    # a clean copy of the checkout: no stale build/ folder, no caches, no virtualenv
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".git", ".venv", "build", "dist", "_build", "*.egg-info",
                                                             "__pycache__", ".pytest_cache", "mathjax"))
    env = {**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1", "PIP_NO_INDEX": "1"}
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                            "-w", str(dist), str(src)], capture_output=True, text=True, env=env, cwd=base)
    assert build.returncode == 0, build.stderr[-2000:]
    wheels = sorted(dist.glob("pneustudy-*.whl"))
    assert len(wheels) == 1
    inst = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target),
                           str(wheels[0])], capture_output=True, text=True, env=env, cwd=base)
    assert inst.returncode == 0, inst.stderr[-2000:]
    elsewhere = base / "elsewhere"
    elsewhere.mkdir()
    return target, elsewhere


def _run(target: Path, cwd: Path, code: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(target), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=cwd,
                          timeout=240)


def test_wheel_finds_its_data_from_another_folder(installed):
    target, cwd = installed
    code = (
        "import json, pneustudy\n"
        "from pneustudy import params, paperdata\n"
        "p = params.load('flanking'); b = params.load('baseline'); t2 = paperdata.table2()\n"
        "print(json.dumps({'file': pneustudy.__file__, 'data': str(params.DATA_DIR), 'sets': params.available(),\n"
        "                  'rows': len(t2), 'name': p.name, 'default': params.load().name}))\n"
    )
    r = _run(target, cwd, code)
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert Path(out["file"]).resolve().is_relative_to(target.resolve())
    assert Path(out["data"]).resolve().is_relative_to(target.resolve())
    assert {"flanking", "baseline"} <= set(out["sets"])
    assert out["rows"] == 11 and out["name"] == "flanking"


def test_wheel_cli_command_from_another_folder(installed):
    target, cwd = installed
    code = ("import sys\nfrom pneustudy import cli\n"
            "sys.exit(cli.main(['transmissibility', '--mass', '10', '--pressure', '1.2', '--freq', '40',"
            " '--model', 'linear', '--format', 'csv']))\n")
    r = _run(target, cwd, code)
    assert r.returncode == 0, r.stderr[-2000:]
    lines = [ln for ln in r.stdout.splitlines() if ln.strip()]
    assert len(lines) == 2 and "T_pct" in lines[0]
    assert not list(cwd.iterdir())  # nothing written where it ran
