"""The order of the rubber's fractional term is refused outside the range the toolbox computes,
[params.ALPHA_MIN, params.ALPHA_MAX] = [0.01, 1.99] (params.py says why), by the API and the CLI
alike; inside it, at its very edges, the simulator still agrees with the exact linear response."""

from __future__ import annotations

import numpy as np
import pytest

from pneustudy import cli, linear, params, simulate


def test_the_range_is_the_one_in_the_specs():
    spec = params.SPECS["rubber"]["alpha"]
    assert (spec.lo, spec.hi, spec.lo_open, spec.hi_open) == (params.ALPHA_MIN, params.ALPHA_MAX, False, False)
    assert (params.ALPHA_MIN, params.ALPHA_MAX) == (0.01, 1.99)


@pytest.mark.parametrize("alpha", [0.0, 0.005, 0.0099, 1.9901, 1.995, 1.999, 2.0, -0.5, 3.0])
def test_api_refuses_with_field_and_range(alpha):
    with pytest.raises(ValueError, match=r"^rubber\.alpha: -?[\d.e+-]+ is out of range; allowed \[0\.01, 1\.99\]$"):
        params.load("baseline").with_values({"rubber.alpha": alpha})


@pytest.mark.parametrize("alpha", [0.01, 0.05, 0.5, 1.0, 1.45, 1.95, 1.99])
def test_every_order_the_fits_use_is_accepted(alpha):
    """The Table 2 fits search [0.05, 1.95] (calibrate.PHYSICAL_BOUNDS); the edges 0.01, 1.99 too."""
    assert params.load("baseline").with_values({"rubber.alpha": alpha}).rubber.alpha == alpha


def test_fit_bounds_lie_inside_the_range():
    from pneustudy import calibrate

    lo, hi, _ = calibrate.PHYSICAL_BOUNDS["rubber.alpha"]
    assert params.ALPHA_MIN <= lo < hi <= params.ALPHA_MAX
    for name in params.available():
        assert params.ALPHA_MIN <= params.load(name).rubber.alpha <= params.ALPHA_MAX, name


@pytest.mark.parametrize("value", ["1.995", "0.001", "2.0"])
def test_cli_refuses_a_file_with_exit_2_and_no_output(tmp_path, capsys, value):
    text = params.to_toml(params.load("baseline"))
    f = tmp_path / "a.toml"
    f.write_text(text.replace("alpha = { value = 1.45,", f"alpha = {{ value = {value},", 1))
    out = tmp_path / "t.csv"
    code = cli.main(["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "40", "--params", str(f),
                     "--out", str(out)])
    o, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and "rubber.alpha" in err and "allowed [0.01, 1.99]" in err
    assert not out.exists() and o == ""


@pytest.mark.parametrize("alpha, edits", [
    # the pure-mass edge, no friction (0.1 mm): only the rubber damps
    (1.99, {"rig.friction": 0.0, "excitation.amplitude": 1e-4, "excitation.peak_velocity": 0.0}),
    (0.01, {}),  # the pure-spring edge with the set's friction and excitation
])
def test_simulator_agrees_with_linear_at_the_edges(alpha, edits):
    p = params.load("baseline").with_values({**edits, "rubber.alpha": alpha})
    f = [1.0, 3.0, 10.0, 40.0]
    # on_error='keep': at the edges a lightly damped run may not pass the 1e-3 steady test within
    # the extensions (alpha = 0.01 at 10 Hz: flagged 'not settled' after 300 s); its T is kept and
    # must still be the linear one
    df = simulate.sweep(f, [float(p.rig.payload)], [p.gas.pressure_abs / 1e5], params=p, progress=False,
                        on_error="keep")
    assert set(df["status"]) <= {"ok", "not settled"}
    err = df["T_pct"].to_numpy() / 100 / np.asarray(linear.transmissibility(p, f)) - 1
    assert np.max(np.abs(err)) < 0.01, err
