"""Every built-in controller's settings dataclass: ``settings=`` and keyword overrides build the same
controller, the defaults are the constructor's, a bad field is refused on one line naming it; and
``closed_loop`` simulates the plant's own rig (a field changed by ``plant.with_`` reaches it)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pneustudy import active

#: A non-default value of one field per built-in (with the name of the attribute that shows it).
CHANGED = {
    "passive": None,
    "skyhook": ("c", 5000.0),
    "pid": ("kp", 4000.0),
    "lqr": ("order", 3),
    "ff": ("budget", 0.5),
    "robust": ("memory", 0.8),
    "ocp": ("harmonics", 9),
}

#: Fields set to a value outside their allowed range, per settings class.
BAD = [
    (active.SkyhookSettings, "c", -1.0), (active.SkyhookSettings, "leak_hz", 0.0),
    (active.SkyhookSettings, "servo_hz", -5.0),
    (active.PIDSettings, "kp", -1.0), (active.PIDSettings, "d_hz", 0.0),
    (active.LQRSettings, "order", 0), (active.LQRSettings, "weights", {"q_w": 1.0}),
    (active.LQRSettings, "guard", {"p_width": 0.0}),
    (active.HinfSettings, "weights", {"u_max": 0.0}), (active.HinfSettings, "timeout", 0.0),
    (active.HinfSettings, "order", 1.5),
    (active.FFSettings, "budget", 1.5), (active.FFSettings, "f_range", (5.0, 1.0)),
    (active.FFSettings, "feedback", "pid"),
    (active.RobustSettings, "retune", 1.0), (active.RobustSettings, "update_every", 0),
    (active.RobustSettings, "budget", 0.0),
    (active.OCPSettings, "harmonics", 0), (active.OCPSettings, "r", -1.0),
]


@pytest.fixture(scope="module")
def plant():
    return active.force_plant(mass_kg=10, pressure_bar=1.2, params="baseline")


def test_every_builtin_has_exported_frozen_settings():
    for name in active.CONTROLLERS:
        cls = active.controller_settings(name)
        assert cls is not None and dataclasses.is_dataclass(cls), name
        assert getattr(active, cls.__name__) is cls and cls.__name__ in active.__all__
        assert cls.__dataclass_params__.frozen, name
        inst = cls()
        doc = "".join(k.__doc__ or "" for k in cls.__mro__ if dataclasses.is_dataclass(k))  # and its bases'
        for f in dataclasses.fields(cls):
            with pytest.raises(dataclasses.FrozenInstanceError):
                setattr(inst, f.name, getattr(inst, f.name))
            # every field is documented in the Attributes (numpydoc) of the class or of a base
            assert f"{f.name} :" in doc or f"{f.name}," in doc, (name, f.name)


@pytest.mark.parametrize("cls,field,value", BAD, ids=[f"{c.__name__}.{f}" for c, f, _ in BAD])
def test_bad_field_one_line(cls, field, value):
    with pytest.raises(ValueError) as err:
        cls(**{field: value})
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(field) and ("allowed" in msg or "must be" in msg), msg


@pytest.mark.parametrize("name", list(CHANGED))
def test_settings_and_overrides_build_the_same(plant, name):
    cls = active.controller_settings(name)
    default = active.make_controller(name, plant)
    assert default.settings == cls()
    if CHANGED[name] is None:
        assert active.make_controller(name, plant, settings=cls()).settings == cls()
        return
    field, value = CHANGED[name]
    by_kw = active.make_controller(name, plant, **{field: value})
    by_st = active.make_controller(name, plant, settings=cls(**{field: value}))
    assert by_kw.settings == by_st.settings == dataclasses.replace(cls(), **{field: value})
    assert by_kw.settings != default.settings
    # an override on top of a settings instance wins
    both = active.make_controller(name, plant, settings=cls(**{field: value}), **{field: getattr(cls(), field)})
    assert both.settings == cls()
    lin_kw, lin_st, lin_def = by_kw.linear_system(), by_st.linear_system(), default.linear_system()
    if lin_def is not None and name not in ("ff", "robust"):  # ff/robust: the feedback part only
        assert all(np.array_equal(a, b) for a, b in zip(lin_kw, lin_st))
        assert not all(a.shape == b.shape and np.array_equal(a, b) for a, b in zip(lin_kw, lin_def))


def test_defaults_are_the_constructors(plant):
    """The settings' defaults give the numbers the controllers had: skyhook's gain 7000 N s/m on
    a rigid force plant, the ff's budget 0.8, the robust one's 0.95, OCP's 15 harmonics."""
    sky = active.skyhook(plant)
    assert sky.linear_system()[3][0, 0] == pytest.approx(-7000.0 * plant.Ts)
    assert active.BogieFeedforward(plant).budget == 0.8
    assert active.RobustFeedforward(plant).budget == 0.95
    assert active.OpenLoopOCP(plant).harmonics == 15
    lqr = active.LQR(plant)
    assert lqr.weights == active.LQR_WEIGHTS["force"] and lqr.guard is None
    # positional first arguments keep working
    assert np.array_equal(active.skyhook(plant, 3000.0).linear_system()[3],
                          active.skyhook(plant, settings=active.SkyhookSettings(c=3000.0)).linear_system()[3])
    assert active.BogieFeedforward(plant, None).feedback is None


def test_wrong_settings_type_and_unknown_option(plant):
    with pytest.raises(ValueError, match="^settings: expected a SkyhookSettings"):
        active.make_controller("skyhook", plant, settings=active.PIDSettings())
    with pytest.raises(ValueError, match="^kq: unknown option of controller 'pid'"):
        active.make_controller("pid", plant, kq=1.0)


@pytest.mark.parametrize("change", [{"b": 2.0}, {"alpha": 1.2 / 1.45}, {"k_support": None}],
                         ids=["b", "alpha", "k_support"])
def test_closed_loop_simulates_the_plants_rig(plant, change):
    """A rig field changed through ``plant.with_`` changes the simulated plant as it changes the
    linear model: the passive spring (``u = 0``) at 5 Hz, 5 mm, no noise, follows the linear
    transmissibility of the changed plant (within 4 %: the spring's nonlinearity and the
    bearing's friction at 5 mm) and leaves the unchanged plant's by more than 25 %."""
    key, factor = next(iter(change.items()))
    value = 2.0e4 if key == "k_support" else getattr(plant, key) * factor
    changed = plant.with_(**{key: value})
    T = {}
    for nm, pl in (("base", plant), ("changed", changed)):
        res = active.closed_loop(pl, active.Passive(pl), 5.0, noise=False, settle=2.0, duration=3.0)
        T[nm] = res.attrs["summary"]["T_pct"]
    lin = 100 * active.linear_transmissibility(changed, active.Passive(changed), 5.0)[0]
    assert T["changed"] == pytest.approx(lin, rel=0.04)
    assert abs(T["changed"] - T["base"]) > 0.25 * T["base"]
