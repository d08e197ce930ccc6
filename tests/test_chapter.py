"""The chapters' parameter mechanism (pneustudy.chapter) and ``pneustudy chapter run``."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from pneustudy import chapter, params

BOOK = Path(__file__).resolve().parents[1] / "book"


def test_param_set_is_the_book_default_without_override(monkeypatch):
    monkeypatch.delenv(chapter.ENV_VAR, raising=False)
    assert chapter.param_set("adopted") == "adopted"
    monkeypatch.setenv(chapter.ENV_VAR, "  ")
    assert chapter.param_set("baseline") == "baseline"


def test_param_set_returns_the_override(monkeypatch, tmp_path):
    monkeypatch.setenv(chapter.ENV_VAR, "baseline")
    assert chapter.param_set("adopted") == "baseline"
    f = tmp_path / "mine.toml"
    monkeypatch.setenv(chapter.ENV_VAR, str(f))
    assert chapter.param_set("adopted") == str(f)


def test_ran_with_lists_every_differing_value():
    text = chapter.ran_with("baseline", "adopted")
    a, b = params.load("adopted"), params.load("baseline")
    differing = [f"{s}.{n}" for s in params.SPECS for n in params.SPECS[s] if a.get(f"{s}.{n}") != b.get(f"{s}.{n}")]
    assert differing, "baseline and adopted should differ"
    for key in differing:
        assert f"`{key}`" in text
    same = [f"{s}.{n}" for s in params.SPECS for n in params.SPECS[s] if f"{s}.{n}" not in differing]
    for key in same:
        assert f"`{key}`" not in text
    assert "`baseline`" in text and "baseline.toml" in text and "not the study's result" in text
    assert f"{len(differing)} value(s) differ" in text


def test_ran_with_same_set_says_so():
    assert "Every value equals" in chapter.ran_with("adopted", "adopted")


def test_chapters_take_their_set_through_param_set():
    """Every chapter that loads a parameter set by name does it through ``param_set``, so a
    rerun reaches it (chapters about choosing the set may keep literal contrasts too)."""
    uses = {p.stem: p.read_text(encoding="utf-8") for p in BOOK.glob("*.md")}
    with_mechanism = {n for n, t in uses.items() if re.search(r"param_set\(\s*[\"']\w+[\"']\s*\)", t)}
    for n in ("model", "linear", "sim1", "sim2", "sim3", "experiments", "active", "own_controller", "errata"):
        assert n in with_mechanism, n
