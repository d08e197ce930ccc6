"""`make lab` / `pneustudy chapter open`: JupyterLab started headless on book/ opens a chapter as a notebook."""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HAVE_LAB = importlib.util.find_spec("jupyterlab") is not None


def test_open_without_jupyterlab_is_refused(monkeypatch):
    """Without the optional extra the command says how to get it (one line, no traceback)."""
    from pneustudy import chapter
    from pneustudy.commands import chapter as cmd

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda n, *a: None if n == "jupyterlab" else real(n, *a))
    with pytest.raises(ValueError, match="JupyterLab is not installed.*make lab"):
        cmd._open(chapter, "sim1", None)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _get(url: str, timeout: float = 10.0) -> tuple[int, bytes]:
    try:
        with urllib.request.urlopen(url, timeout=timeout) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read()


@pytest.mark.skipif(not HAVE_LAB, reason="JupyterLab is not installed (optional extra: `make lab` installs "
                                         "environment-lab.txt); the refusal is tested above")
@pytest.mark.timeout(240)
def test_lab_starts_headless_and_opens_a_chapter(tmp_path):
    """`pneustudy chapter open sim1 --set baseline` serves book/ and the chapter opens as a notebook."""
    port, token = _free_port(), "pneustudy-test"
    cfg = tmp_path / "config"
    cfg.mkdir()
    (cfg / "jupyter_server_config.json").write_text(json.dumps({
        "ServerApp": {"ip": "127.0.0.1", "port": port, "port_retries": 0, "open_browser": False},
        "IdentityProvider": {"token": token}}))
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    env.update(JUPYTER_CONFIG_DIR=str(cfg), JUPYTER_RUNTIME_DIR=str(tmp_path / "runtime"),
               JUPYTERLAB_WORKSPACES_DIR=str(tmp_path / "workspaces"), BROWSER="true")
    exe = Path(sys.executable).parent / "pneustudy"
    cmd = [str(exe) if exe.is_file() else sys.executable, *([] if exe.is_file() else ["-m", "pneustudy.cli"]),
           "chapter", "open", "sim1", "--set", "baseline"]
    log = (tmp_path / "lab.log").open("w")
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 180
        while True:
            assert proc.poll() is None, "JupyterLab exited: " + (tmp_path / "lab.log").read_text()[-2000:]
            try:
                if _get(f"{base}/api/status?token={token}", timeout=2)[0] == 200:
                    break
            except OSError:
                pass
            assert time.monotonic() < deadline, "JupyterLab did not answer: " + (tmp_path / "lab.log").read_text()[-2000:]
            time.sleep(1.0)
        # the chapter as a notebook (jupytext reads the MyST source), with its code cells
        status, body = _get(f"{base}/api/contents/sim1.md?type=notebook&content=1&token={token}")
        assert status == 200, body[:500]
        nb = json.loads(body)
        assert nb["type"] == "notebook" and nb["path"] == "sim1.md"
        code = [c for c in nb["content"]["cells"] if c["cell_type"] == "code"]
        assert code and any("param_set" in "".join(c["source"]) for c in code)
        # the Lab page of the chapter is served
        status, body = _get(f"{base}/lab/tree/sim1.md?token={token}")
        assert status == 200 and b"JupyterLab" in body, body[:300]
        # the kernel the chapter runs in gets the chosen set
        log.flush()
        assert "with the parameter set baseline" in (tmp_path / "lab.log").read_text()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)  # the group this test started (the CLI and its JupyterLab)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=10)
        log.close()
