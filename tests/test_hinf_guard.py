"""The mixsyn guard of the H-infinity design: a CPU-time budget (not the wall clock), and a clear
error when the child spins or dies."""

from __future__ import annotations

import os
import time

import pytest

from pneustudy.active._controllers import _hinf


def _spin(args, queue):  # runs in the child
    while True:
        pass


def _sleep(args, queue):
    time.sleep(60)


def _die(args, queue):
    os._exit(3)


def test_a_spinning_solver_is_stopped_by_its_cpu_budget(monkeypatch):
    monkeypatch.setattr(_hinf, "_mixsyn_worker", _spin)
    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match="within 0.5 s of CPU time"):
        _hinf._mixsyn_guarded(None, None, None, None, timeout=0.5)
    assert time.monotonic() - t0 < 5.0 * 3  # the CPU budget, not the 10x wall cap, ended it (loaded machine: x3)


def test_a_waiting_child_is_not_charged_for_the_wall_clock(monkeypatch):
    monkeypatch.setattr(_hinf, "_mixsyn_worker", _sleep)
    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match="within 0.3 s of CPU time"):
        _hinf._mixsyn_guarded(None, None, None, None, timeout=0.3)
    assert time.monotonic() - t0 >= 2.9  # only the wall cap (10 x 0.3 s) ends a child that uses no CPU


def test_a_child_that_dies_is_reported(monkeypatch):
    monkeypatch.setattr(_hinf, "_mixsyn_worker", _die)
    with pytest.raises(RuntimeError, match="ended without an answer .exit code 3"):
        _hinf._mixsyn_guarded(None, None, None, None, timeout=30)
