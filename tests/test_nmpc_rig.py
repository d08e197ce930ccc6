"""NMPC and RTI with the exact rig step as their prediction model (``model="rig"``).

The model itself is compared with the compiled step in ``tests/test_crosscheck.py``
(``test_casadi_rig_step_equals_the_compiled_step``); here: the controllers built on it run
the closed loop, read the plant's state, and refuse what they cannot do.
"""

from __future__ import annotations

import numpy as np
import pytest

from pneustudy import active
from pneustudy.active import make_controller


@pytest.mark.parametrize("actuator", ["force", "valve"])
@pytest.mark.parametrize("name", ["nmpc", "rti"])
def test_rig_model_controllers_run_the_closed_loop(name, actuator):
    plant = active.make_plant(actuator, mass_kg=10, pressure_bar=1.2)
    ctl = make_controller(name, plant, model="rig", horizon=4)
    res = active.closed_loop(plant, ctl, active.Sine(10.0), settle=0.01, duration=0.02, noise=False)
    s = res.summary
    assert s["failures"] == 0
    assert np.isfinite(s["T_pct"]) and s["T_pct"] > 0
    u = res.timeseries["u_cmd"].to_numpy()
    assert np.max(np.abs(u)) > 0  # it acts
    assert np.max(np.abs(u)) <= plant.limit * (1 + 1e-12)
    assert ctl._rig["F"].size1_in(0) == len(ctl._rig["names"])


def test_rig_model_reads_the_plant_state():
    """The state the controller reads is the plant's own (the compiled step's arrays)."""
    plant = active.make_plant("force", mass_kg=10, pressure_bar=1.2)
    ctl = make_controller("rti", plant, model="rig", horizon=3)
    seen = []
    orig = ctl._call_rig

    def spy(meas):
        b = ctl._bound
        seen.append((float(b["arrays"]["out"][1]), float(b["arrays"]["out"][2])))
        return orig(meas)

    ctl._call_rig = spy
    res = active.closed_loop(plant, ctl, active.Sine(10.0), settle=0.005, duration=0.01, noise=False)
    ts = res.timeseries
    np.testing.assert_allclose([v for v, _ in seen], ts["v0"].to_numpy()[:-1], rtol=0, atol=1e-15)
    np.testing.assert_allclose([z for _, z in seen], ts["z"].to_numpy()[:-1], rtol=0, atol=1e-15)


def test_rig_model_needs_the_closed_loop_and_a_known_model():
    plant = active.make_plant("force", mass_kg=10, pressure_bar=1.2)
    ctl = make_controller("nmpc", plant, model="rig", horizon=2)
    with pytest.raises(RuntimeError, match="closed_loop"):
        ctl(0.0, active.Measurement(0.0, 0.0, 0.0, plant.P_eq, 0.0))
    with pytest.raises(ValueError, match="linearisation"):
        ctl.linear_system()
    with pytest.raises(ValueError, match="model: 'exact' is not allowed"):
        make_controller("nmpc", plant, model="exact")
