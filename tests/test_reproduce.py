"""``pneustudy reproduce``: validates --out first, writes every file its index lists (quick mode)."""

from __future__ import annotations

import os

import pandas as pd
import pytest

from pneustudy import cli
from pneustudy.studies import reproduce as rep


def test_reproduce_quick_writes_every_indexed_file(tmp_path, capsys):
    out = tmp_path / "rep"
    code = cli.main(["reproduce", "--out", str(out), "--quick", "--no-progress"])
    o, e = capsys.readouterr()
    assert code == 0, e
    assert "wrote" in o
    index = pd.read_csv(out / "index.csv")
    assert list(index.columns) == rep.INDEX_COLUMNS
    listed = set(index["file"])
    on_disk = {p.name for p in out.iterdir()} - {"index.csv", "index.md"}
    assert listed == on_disk                      # every file indexed, nothing else written
    for name in listed:
        assert (out / name).stat().st_size > 0
    refs = " ".join(index["paper_ref"])
    for ref in ("Fig 9a", "Fig 10", "Fig 11", "Fig 12", "Fig 13", "Fig 14", "Fig 15", "Table 1", "Table 2"):
        assert ref in refs
    for stem in index.loc[index["kind"].str.startswith("figure"), "file"].str.rsplit(".", n=1).str[0]:
        assert (out / f"{stem}.png").exists() and (out / f"{stem}.svg").exists()
    md = (out / "index.md").read_text()
    assert all(name in md for name in listed)
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary files left


@pytest.mark.parametrize("make, needle", [
    (lambda d: (d / "file.txt").write_text("x") and d / "file.txt", "not a folder"),
    (lambda d: d / "missing" / "sub", "does not exist"),
])
def test_bad_out_fails_before_any_work(tmp_path, capsys, make, needle):
    target = make(tmp_path)
    code = cli.main(["reproduce", "--out", str(target), "--quick"])
    _, err = capsys.readouterr()
    assert code == 2
    assert "--out" in err and needle in err and err.count("\n") == 1


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores folder permissions")
def test_unwritable_out(tmp_path, capsys):
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o500)
    try:
        assert cli.main(["reproduce", "--out", str(d), "--quick"]) == 2
        assert "not writable" in capsys.readouterr().err
    finally:
        d.chmod(0o700)
