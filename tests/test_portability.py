"""tools/portability.py: which OpenBLAS kernels a CPU can run, and its refusals."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("portability", ROOT / "tools" / "portability.py")
portability = importlib.util.module_from_spec(spec)
sys.modules["portability"] = portability
spec.loader.exec_module(portability)


@pytest.mark.parametrize("flags, expected", [
    ({"pni"}, ["Prescott"]),
    ({"pni", "sse4_2", "avx"}, ["Prescott", "Nehalem", "Sandybridge"]),
    ({"pni", "sse4_2", "avx", "avx2", "fma"}, ["Prescott", "Nehalem", "Sandybridge", "Haswell", "Zen"]),
    ({"pni", "sse4_2", "avx", "avx2", "fma", "avx512f", "avx512bw", "avx512vl", "avx512dq"},
     ["Prescott", "Nehalem", "Sandybridge", "Haswell", "Zen", "SkylakeX"]),
    (set(), []),
])
def test_supported_kernels_follow_the_flags(flags, expected):
    assert portability.supported_kernels(flags) == expected


def test_every_listed_test_file_exists():
    for t in portability.FULL_TESTS + portability.SHORT_TESTS:
        assert (ROOT / t.split("::")[0]).is_file(), t


def test_unknown_kernel_refused(capsys):
    assert portability.main(["--kernels", "Pentium9"]) == 2
    err = capsys.readouterr().err
    assert "--kernels" in err and "Pentium9" in err and "Haswell" in err


def test_kernel_env_forces_the_kernel():
    env = portability.kernel_env("Sandybridge")
    assert env["OPENBLAS_CORETYPE"] == "Sandybridge" and env["MPLBACKEND"] == "Agg"


def test_every_slow_test_name_exists(request):
    """tests/conftest.py marks tests slow by name: each file, function and parameter id must
    still be a test of the suite (a parameter id among this session's selected tests, else found by
    a collection of that test alone)."""
    import ast

    from conftest import SLOW_TESTS

    assert len(set(SLOW_TESTS)) == len(SLOW_TESTS), "a test is listed twice"
    for key in SLOW_TESTS:
        fname, _, rest = key.partition("::")
        assert (ROOT / "tests" / fname).is_file(), key
        if not rest:
            continue
        func, _, param = rest.partition("[")
        tree = ast.parse((ROOT / "tests" / fname).read_text(encoding="utf-8"))
        names = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
        assert func in names, key
        if param:
            # this session's items hold only the selected tests (``-m 'not slow'`` deselects the
            # listed ones): a key not among them is collected alone
            collected = {f"{it.path.name}::{it.name}" for it in request.session.items if it.path.name == fname}
            if key in collected:
                continue
            r = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider",
                                f"tests/{key}"], cwd=ROOT, capture_output=True, text=True, timeout=300)
            assert r.returncode == 0 and f"tests/{key}" in r.stdout, (key, r.stdout[-500:], r.stderr[-500:])
