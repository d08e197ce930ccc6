"""The chapters' parameter mechanism (pneustudy.chapter) and ``pneustudy chapter run``."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from pneustudy import chapter, params

BOOK = Path(__file__).resolve().parents[1] / "book"


def test_param_set_is_the_book_default_without_override(monkeypatch):
    monkeypatch.delenv(chapter.ENV_VAR, raising=False)
    assert chapter.param_set("flanking") == "flanking"
    monkeypatch.setenv(chapter.ENV_VAR, "  ")
    assert chapter.param_set("baseline") == "baseline"


def test_param_set_returns_the_override(monkeypatch, tmp_path):
    monkeypatch.setenv(chapter.ENV_VAR, "baseline")
    assert chapter.param_set("flanking") == "baseline"
    f = tmp_path / "mine.toml"
    monkeypatch.setenv(chapter.ENV_VAR, str(f))
    assert chapter.param_set("flanking") == str(f)


def test_ran_with_lists_every_differing_value():
    text = chapter.ran_with("baseline", "flanking")
    a, b = params.load("flanking"), params.load("baseline")
    differing = [f"{s}.{n}" for s in params.SPECS for n in params.SPECS[s] if a.get(f"{s}.{n}") != b.get(f"{s}.{n}")]
    assert differing, "baseline and flanking should differ"
    for key in differing:
        assert f"`{key}`" in text
    same = [f"{s}.{n}" for s in params.SPECS for n in params.SPECS[s] if f"{s}.{n}" not in differing]
    for key in same:
        assert f"`{key}`" not in text
    assert "`baseline`" in text and "baseline.toml" in text and "not the study's result" in text
    assert f"{len(differing)} value(s) differ" in text


def test_ran_with_same_set_says_so():
    assert "Every value equals" in chapter.ran_with("flanking", "flanking")


def test_chapters_take_their_set_through_param_set():
    """Every chapter that loads a parameter set by name does it through ``param_set``, so a
    rerun reaches it (chapters about choosing the set may keep literal contrasts too)."""
    uses = {p.stem: p.read_text(encoding="utf-8") for p in BOOK.glob("*.md")}
    with_mechanism = {n for n, t in uses.items() if re.search(r"param_set\(\s*[\"']\w+[\"']\s*\)", t)
                      or re.search(chapter._DEFAULT_SET_CALL, t)}
    for n in ("model", "linear", "sim1", "sim2", "sim3", "experiments", "active", "own_controller", "errata"):
        assert n in with_mechanism, n


# --------------------------------------------------------------------------------------------
# pneustudy chapter run

from pneustudy import cli  # noqa: E402


def _run_cli(args, capsys):
    rc = cli.main(args)
    out, err = capsys.readouterr()
    return rc, out, err


def test_unknown_chapter_lists_the_chapters(capsys, tmp_path):
    rc, out, err = _run_cli(["chapter", "run", "nope", "--out", str(tmp_path / "o")], capsys)
    assert rc == 2 and len(err.strip().splitlines()) == 1
    for n in chapter.chapters():
        assert n in err
    assert not (tmp_path / "o").exists()


def test_invalid_params_refused_before_anything_runs(capsys, tmp_path, monkeypatch):
    bad = tmp_path / "bad.toml"
    bad.write_text(params.to_toml(params.load("baseline")).replace("value = 80.0", "value = -80.0", 1))
    ran = []
    monkeypatch.setattr(chapter, "_execute", lambda *a, **k: ran.append(1))
    rc, out, err = _run_cli(["chapter", "run", "sim1", "--params", str(bad), "--out", str(tmp_path / "o")], capsys)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "geometry.D1" in err
    assert not ran and not (tmp_path / "o").exists()


def test_chapter_without_parameters_refuses_set(capsys, tmp_path):
    rc, out, err = _run_cli(["chapter", "run", "references", "--set", "baseline", "--out", str(tmp_path / "o")], capsys)
    assert rc == 2 and "takes no parameter set" in err


def test_a_chapter_on_the_default_set_follows_params_default_set(monkeypatch):
    """`param_set(params.DEFAULT_SET)` in a chapter: the book's set is whatever DEFAULT_SET names."""
    from pneustudy import params

    assert "param_set(params.DEFAULT_SET)" in chapter.chapter_source("findings").read_text()
    assert chapter.book_set("findings") == params.DEFAULT_SET
    monkeypatch.setattr(params, "DEFAULT_SET", "baseline")
    assert chapter.book_set("findings") == "baseline"
    assert chapter.book_set("references") is None


def test_out_folder_of_someone_else_refused(capsys, tmp_path):
    (tmp_path / "mine.txt").write_text("keep")
    rc, out, err = _run_cli(["chapter", "run", "sim1", "--out", str(tmp_path)], capsys)
    assert rc == 2 and "not empty" in err
    assert (tmp_path / "mine.txt").read_text() == "keep"


def test_raising_cell_exits_1_naming_the_cell(capsys, tmp_path, monkeypatch):
    """A set that the chapter's code cannot use: the cell and the error are named, no output."""
    src = tmp_path / "book"
    src.mkdir()
    (src / "_toc.yml").write_text("format: jb-book\nroot: boom\n")
    (src / "boom.md").write_text(
        "---\njupytext:\n  text_representation:\n    format_name: myst\nkernelspec:\n  name: python3\n"
        "  display_name: Python 3\n---\n\n# Boom\n\n```{code-cell} ipython3\n"
        "from pneustudy.chapter import param_set\nPARAM_SET = param_set(\"flanking\")\n```\n\n"
        "```{code-cell} ipython3\nassert PARAM_SET == \"flanking\", f\"ran with {PARAM_SET}\"\n```\n")
    monkeypatch.setattr(chapter, "BOOK_DIR", src)
    rc, out, err = _run_cli(["chapter", "run", "boom", "--set", "baseline", "--out", str(tmp_path / "o")], capsys)
    assert rc == 1, err
    assert len(err.strip().splitlines()) == 1
    assert "code cell 2" in err and "AssertionError" in err and "ran with baseline" in err
    assert not (tmp_path / "o").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


@pytest.mark.timeout(300)
def test_rerun_sim3_with_baseline_has_figures_and_states_the_set(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")  # as `make` exports it: the runner must not pass it on
    out = tmp_path / "rerun"
    rc, stdout, err = _run_cli(["chapter", "run", "sim3", "--set", "baseline", "--out", str(out)], capsys)
    assert rc == 0, err
    html = (out / "sim3.html").read_text(encoding="utf-8")
    imgs = re.findall(r'<img[^>]+src="(_images/[^"]+\.png)"', html)
    import nbformat

    nb = nbformat.read(out / "sim3.ipynb", as_version=4)
    pngs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
            if o.get("output_type") == "display_data" and "image/png" in o.get("data", {})]
    assert len(pngs) >= 1, "the rerun's kernel drew no inline figure (MPLBACKEND leaking in?)"
    assert len(imgs) == len(pngs), "the page should carry every figure of the notebook"
    for src in imgs:
        assert (out / src).stat().st_size > 5000
    assert "not the study" in html and "baseline.toml" in html
    assert "ran with the parameter set `baseline`" in nb.cells[0].source
