"""``simulate.SimulationSettings`` (the rarely changed options, frozen) and one name, one meaning."""

from __future__ import annotations

import dataclasses
import inspect

import pytest

from pneustudy import calibrate, params, simulate


def _p():
    return params.load("baseline").operating_point(mass_kg=10, pressure_bar=1.2)


def test_settings_object_and_old_keywords_give_the_same_run():
    p = _p()
    s = simulate.SimulationSettings(friction_model="tanh", memory=24)
    a = simulate.simulate(p, 10.0, timeseries=False, settings=s).summary
    b = simulate.simulate(p, 10.0, timeseries=False, friction_model="tanh", memory=24).summary
    assert a == b
    c = simulate.simulate(p, 10.0, timeseries=False).summary
    assert c["T_pct"] != a["T_pct"]  # the setting is used
    # keywords apply on top of the settings object
    d = simulate.simulate(p, 10.0, timeseries=False, settings=s, friction_model="coulomb", memory=32).summary
    assert d == c


def test_settings_are_frozen_and_unknown_names_refused():
    s = simulate.DEFAULT_SETTINGS
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.tol = 1.0
    assert s.replace(tol=1e-4).tol == 1e-4 and s.tol == 1e-3
    with pytest.raises(TypeError, match="bogus"):
        simulate.simulate(_p(), 10.0, bogus=1)
    with pytest.raises(TypeError, match="settings"):
        simulate.simulate(_p(), 10.0, settings={"tol": 1e-3})


def test_common_keywords_stay_keywords_and_every_setting_has_a_default():
    sig = inspect.signature(simulate.simulate).parameters
    for name in ("freq_hz", "duration", "dt", "excitation", "u", "timeseries", "protocol", "settings"):
        assert name in sig, name
    fields = {f.name for f in dataclasses.fields(simulate.SimulationSettings)}
    assert not fields & set(sig)  # each option has one home
    assert len(sig) <= 11


def test_one_nonlinear_model_for_calibration_and_table2():
    from pneustudy.studies import table2

    assert table2.NONLINEAR is calibrate.NONLINEAR
    assert table2.row_excitation is calibrate.row_excitation
    p = _p()
    hi, lo = calibrate.row_excitation(p, 40.0), calibrate.row_excitation(p, 3.0)
    assert hi.excitation.amplitude == 0.0 and hi.excitation.peak_velocity > 1.0
    assert lo.excitation.amplitude == calibrate.AMPLITUDE_PRINTED


def test_sweep_takes_the_same_settings_object():
    s = simulate.SimulationSettings(friction_model="tanh", memory=24)
    a = simulate.sweep([10.0], [10.0], [1.2], params="baseline", progress=False, settings=s)
    b = simulate.sweep([10.0], [10.0], [1.2], params="baseline", progress=False, friction_model="tanh", memory=24)
    one = simulate.simulate(_p(), 10.0, timeseries=False, settings=s).summary
    assert a["T_pct"].iloc[0] == b["T_pct"].iloc[0] == pytest.approx(one["T_pct"], rel=1e-12)
    with pytest.raises(ValueError, match="initial_velocity"):
        simulate.sweep([10.0], [10.0], [1.2], params="baseline", progress=False,
                       settings=simulate.SimulationSettings(initial_velocity=0.1))
