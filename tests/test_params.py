"""Parameter sets: loading, provenance, validation."""

import math
import textwrap

import pytest

from pneustudy import params, units


def test_baseline_loads_with_provenance_for_every_field():
    p = params.load("baseline")
    for section, specs in params.SPECS.items():
        for name in specs:
            prov = p.provenance[f"{section}.{name}"]
            assert prov.source in params.PROVENANCES
            assert prov.note, f"{section}.{name} has no note"


def test_table1_values_in_si():
    p = params.load("baseline")
    g = p.geometry
    assert (g.L1, g.L2, g.D1, g.D2) == pytest.approx((0.023, 0.056, 0.080, 0.086))
    assert g.A_ef == pytest.approx(math.pi * 0.08**2 / 4)
    assert p.gas.pressure_abs == pytest.approx(1.2e5)


def test_toml_roundtrip(tmp_path):
    p = params.load("baseline")
    f = tmp_path / "x.toml"
    f.write_text(params.to_toml(p))
    q = params.load(f)
    for section, specs in params.SPECS.items():
        for name in specs:
            key = f"{section}.{name}"
            assert q.get(key) == pytest.approx(p.get(key), rel=1e-12)
            assert q.provenance[key].source == p.provenance[key].source


@pytest.mark.parametrize("key, value, needle", [
    ("rig.payload", -1.0, "rig.payload"),
    ("gas.pressure_abs", 0.9e5, "gas.pressure_abs"),
    ("rubber.alpha", 2.0, "rubber.alpha"),
    ("rubber.alpha", 0.0, "rubber.alpha"),
    ("geometry.eps2", 1.0, "geometry.eps2"),
    ("rig.friction", float("nan"), "rig.friction"),
])
def test_bad_values_name_field_and_range(key, value, needle):
    p = params.load("baseline")
    with pytest.raises(ValueError) as exc:
        p.with_values({key: value})
    msg = str(exc.value)
    assert needle in msg and ("allowed" in msg or "finite" in msg)
    assert "\n" not in msg


def test_unknown_key_and_malformed_toml(tmp_path):
    p = params.load("baseline")
    with pytest.raises(ValueError, match="unknown"):
        p.with_values({"rig.colour": 1.0})
    bad = tmp_path / "bad.toml"
    bad.write_text("[geometry\nL1 = 3")
    with pytest.raises(ValueError, match="malformed TOML"):
        params.load(bad)
    extra = tmp_path / "extra.toml"
    extra.write_text(params.to_toml(p).replace("[rig]", "[rig]\ncolour = { value = 1, unit = \"-\", provenance = \"assumed\", note = \"\" }"))
    with pytest.raises(ValueError, match="rig.colour"):
        params.load(extra)
    partial = tmp_path / "partial.toml"
    partial.write_text(textwrap.dedent("""
        [geometry]
        L1 = { value = 23, unit = "mm", provenance = "paper", note = "" }
    """))
    with pytest.raises(ValueError, match="missing"):
        params.load(partial)


def test_unknown_set_name():
    with pytest.raises(ValueError, match="unknown parameter set"):
        params.load("no-such-set")


def test_a_former_set_name_fails_with_a_hint_to_its_name(capsys, tmp_path):
    """``adopted`` is not a set (no candidate is adopted): every way of naming a set refuses it
    with the unknown-set message and the set's name; ``params list`` shows ``flanking``."""
    import io

    import pandas as pd

    from pneustudy import calibrate, sensitivity

    assert params.RENAMED_SETS == {"adopted": "flanking"}
    assert "adopted" not in params.available() and "flanking" in params.available()
    fam = params.load_family("experiment")
    assert fam.info["flanking"].set_name == "flanking" and fam.nominal == "flanking"
    hint = "(the set 'adopted' is named 'flanking')"
    for call in (lambda: params.load("adopted"), lambda: calibrate.read_meta("adopted"),
                 lambda: sensitivity.family_members("adopted,paper")):
        with pytest.raises(ValueError) as exc:
            call()
        assert str(exc.value).endswith(hint) and "\n" not in str(exc.value)
    with pytest.raises(ValueError, match="available: .*flanking") as exc:
        params.load("adopted")
    assert str(exc.value).startswith("set: unknown parameter set 'adopted'; available: ")
    assert "named" not in params.unknown_set_message("nonesuch")      # no hint for a name never used
    for argv in (["params", "show", "--set", "adopted"],
                 ["table2", "--set", "adopted"],
                 ["transmissibility", "--set", "adopted", "--mass", "10", "--pressure", "1.2", "--freq", "40"],
                 ["chapter", "run", "linear", "--set", "adopted", "--out", str(tmp_path / "ch")]):
        rc, out, err = _cli(capsys, *argv)
        assert rc == 2 and err.strip().endswith(hint) and err.count("\n") == 1 and not out, (argv, err)
    assert not (tmp_path / "ch").exists()
    rc, out, _ = _cli(capsys, "params", "list", "--format", "csv")
    lst = pd.read_csv(io.StringIO(out), keep_default_na=False)
    sets = set(lst[lst["kind"] == "set"]["name"])
    assert "flanking" in sets and "adopted" not in sets
    assert "flanking=flanking" in lst[lst["name"] == "experiment"]["members"].iloc[0]


def test_operating_point_and_units():
    p = params.load("baseline").operating_point(mass_kg=50, pressure_bar=2.0, eps2=0.6)
    assert p.rig.payload == 50 and p.gas.pressure_abs == pytest.approx(2e5) and p.geometry.eps2 == 0.6
    assert p.provenance["rig.payload"].note == "operating point"
    with pytest.raises(ValueError, match="pressure_bar"):
        p.operating_point(pressure_bar=0.5)
    with pytest.raises(ValueError, match="unit"):
        units.to_si(1.0, "furlong")
    assert units.to_si(23, "mm") == pytest.approx(0.023)


# --------------------------------------------------------------------------------------------
# families
# --------------------------------------------------------------------------------------------

def test_experiment_family_loads_in_order_with_a_record_per_member():
    fam = params.load_family("experiment")
    assert "experiment" in params.families()
    assert list(fam) == list(fam.members) and len(fam) >= 3
    assert fam.nominal in fam and fam.nominal_set is fam[fam.nominal]
    for name, pset in fam.items():
        info = fam.info[name]
        assert isinstance(pset, params.ParameterSet) and info.set_name in params.available()
        assert pset.name == params.load(info.set_name).name
        assert info.provenance and info.explains and info.misses and info.falsified_by
    # members are different hypotheses: no two run the same set
    assert len(set(fam.set_names().values())) == len(fam)
    with pytest.raises(AttributeError):
        fam.nominal = "x"
    with pytest.raises(KeyError, match="no member"):
        fam["nope"]
    tab = fam.table()
    assert list(tab["member"]) == list(fam) and tab["nominal"].sum() == 1


_FAMILY = textwrap.dedent("""\
    [meta]
    name = "f"
    nominal = "a"
    [[member]]
    name = "a"
    set = "baseline"
    provenance = "p"
    explains = "e"
    misses = "m"
    falsified_by = ["x"]
    """)


def test_family_file_errors_name_the_field(tmp_path):
    f = tmp_path / "f.toml"
    f.write_text(_FAMILY)
    assert list(params.load_family(f)) == ["a"]
    cases = [
        (_FAMILY.replace('set = "baseline"', 'set = "nope"'), "unknown parameter set"),
        (_FAMILY.replace('misses = "m"\n', ""), "'misses' is missing"),
        (_FAMILY.replace('falsified_by = ["x"]', "falsified_by = []"), "falsified_by"),
        (_FAMILY.replace('nominal = "a"', 'nominal = "b"'), "nominal 'b' is not a member"),
        (_FAMILY + _FAMILY[_FAMILY.index("[[member]]"):], "appears twice"),
        (_FAMILY.replace('explains = "e"', 'explains = "e"\ncolour = "red"'), "'colour' is unknown"),
        (_FAMILY.replace('name = "a"', 'name = "a b"'), "name 'a b' is not allowed"),
    ]
    for text, needle in cases:
        f.write_text(text)
        with pytest.raises(ValueError) as exc:
            params.load_family(f)
        assert needle in str(exc.value) and "\n" not in str(exc.value)
    with pytest.raises(ValueError, match="unknown family 'nope'; available: experiment"):
        params.load_family("nope")


def _cli(capsys, *argv):
    from pneustudy import cli

    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_cli_family_gives_one_row_per_member_per_point(capsys):
    import io

    import pandas as pd

    fam = params.load_family("experiment")
    rc, out, _ = _cli(capsys, "transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "10,40",
                      "--family", "experiment", "--format", "csv")
    df = pd.read_csv(io.StringIO(out))
    assert rc in (0, None) and df.columns[0] == "member" and len(df) == 2 * len(fam)
    assert list(dict.fromkeys(df["member"])) == list(fam)
    for name in fam:   # each member's rows are that member's set run alone
        rc, one, _ = _cli(capsys, "transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "10,40",
                          "--set", fam.info[name].set_name, "--format", "csv")
        alone = pd.read_csv(io.StringIO(one))
        assert df[df["member"] == name]["T_pct"].to_numpy() == pytest.approx(alone["T_pct"].to_numpy(), rel=1e-12)
    rc, out, _ = _cli(capsys, "sweep", "--mass", "10,50", "--pressure", "1.2", "--freq", "40", "--model", "linear",
                      "--family", "experiment", "--format", "csv")
    sw = pd.read_csv(io.StringIO(out))
    assert sw.columns[0] == "member" and len(sw) == 2 * len(fam)
    rc, out, _ = _cli(capsys, "params", "list", "--format", "csv")
    lst = pd.read_csv(io.StringIO(out))
    assert set(lst["kind"]) == {"set", "family"} and "experiment" in set(lst[lst["kind"] == "family"]["name"])


def test_cli_family_refuses_set_and_unknown_names(capsys):
    for argv, needle in [(["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "40", "--family",
                           "experiment", "--set", "baseline"], "--family"),
                         (["sweep", "--mass", "10", "--pressure", "1.2", "--freq", "40", "--family", "nope"],
                          "unknown family 'nope'")]:
        rc, out, err = _cli(capsys, *argv)
        assert rc == 2 and needle in err and err.count("\n") == 1 and not out
