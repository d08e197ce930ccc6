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


def test_operating_point_and_units():
    p = params.load("baseline").operating_point(mass_kg=50, pressure_bar=2.0, eps2=0.6)
    assert p.rig.payload == 50 and p.gas.pressure_abs == pytest.approx(2e5) and p.geometry.eps2 == 0.6
    assert p.provenance["rig.payload"].note == "operating point"
    with pytest.raises(ValueError, match="pressure_bar"):
        p.operating_point(pressure_bar=0.5)
    with pytest.raises(ValueError, match="unit"):
        units.to_si(1.0, "furlong")
    assert units.to_si(23, "mm") == pytest.approx(0.023)
