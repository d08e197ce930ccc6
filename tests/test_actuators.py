"""The actuators as objects (pneustudy.actuators): registry, validation, bounds, inverse, linear block."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from pneustudy import active, actuators, laws, rig


def test_registry_resolves_names_once_and_feeds_make_plant():
    assert actuators.names() == ("force", "valve") == active.ACTUATORS
    assert actuators.get("valve") is actuators.Valve
    for name in actuators.names():
        p = active.make_plant(name, 10, 1.2)
        assert type(p.actuator) is actuators.get(name) and p.actuator.name == name
        assert p.actuator is p.rig.actuator and isinstance(p.rig, rig.RigModel)
    with pytest.raises(ValueError, match="actuator: 'piston' is not allowed; allowed: force, valve"):
        active.make_plant("piston")


def test_plant_rig_is_the_rig_model_and_stiffnesses_come_from_it():
    p = active.force_plant(mass_kg=10, pressure_bar=1.2)
    assert type(p.rig) is rig.RigModel
    r = p.rig
    assert p.k_gas == r.k_gas == pytest.approx(r.n * r.lam * r.P_eq * r.V_slope * r.A_ef / r.V_eq, rel=1e-14)
    H = r.L2
    assert p.k_rubber == pytest.approx(r.n * r.C_rub * H / (H * H + r.c2_rub), rel=1e-14)
    assert p.k_static == pytest.approx(r.stiffness, rel=1e-12)  # Eq 27 two ways


def test_an_actuator_object_keeps_its_options_through_make_plant():
    act = actuators.Force(f_max=40.0)
    p = active.make_plant(act, 20, 1.5)
    assert p.f_max == 40.0 and p.at(10, 1.2).f_max == 40.0
    assert active.make_plant(act, 20, 1.5, f_max=60.0).f_max == 60.0


@pytest.mark.parametrize("cls, field, value", [(actuators.Force, "f_max", 0.0), (actuators.Force, "tau_force", 1.0),
                                                (actuators.Valve, "mdot_max", -1.0), (actuators.Valve, "b_valve", 1.0)])
def test_actuators_validate_their_own_limits(cls, field, value):
    with pytest.raises(ValueError, match=f"^{field}: "):
        cls.from_options(**{field: value})


def test_supply_below_the_chamber_is_refused_against_the_rig():
    with pytest.raises(ValueError, match="p_supply"):
        active.valve_plant(10, 3.0, p_supply=2.5e5)


def test_inverse_is_one_over_the_response_and_the_physics():
    for p in (active.force_plant(), active.valve_plant()):
        a = p.actuator
        for w in (2.0, 60.0, 900.0):
            assert a.inverse(p.rig, w) * a.response(p.rig, 1j * w) == pytest.approx(1.0, rel=1e-14)
    f, v = active.force_plant(), active.valve_plant()
    w = 40.0
    assert f.actuator.inverse(f.rig, w) == pytest.approx(1 + 1j * w * f.tau_force, rel=1e-14)
    gain = v.lam * rig.R_AIR * rig.T_SUPPLY / v.V_eq
    assert v.actuator.inverse(v.rig, w) == pytest.approx(1j * w * (1 + 1j * w * v.tau_valve) / (v.n * v.A_ef * gain),
                                                         rel=1e-12)


def test_linear_blocks_have_named_signals_and_the_sealed_pressure():
    import control

    for p in (active.force_plant(), active.valve_plant()):
        blk = p.actuator.linear_block(p.rig)
        assert isinstance(blk, control.StateSpace)
        assert blk.input_labels == ["u", "z", "w"] and blk.output_labels == ["F", "p"]
        assert blk.state_labels == list(p.actuator.states)
    # force: p = -(k_gas / (n A_ef)) z, the sealed chamber; F follows u with the current loop
    f = active.force_plant()
    blk = f.actuator.linear_block(f.rig)
    assert blk.D[1, 1] == pytest.approx(-f.k_gas / (f.n * f.A_ef), rel=1e-14)
    s = 2j * math.pi * 30.0
    assert complex(blk(s)[0, 0]) == pytest.approx(f.actuator.response(f.rig, s), rel=1e-12)
    # valve with the flow closed: a sealed chamber too (dP = -(k_gas / (n A_ef)) z, z' = w)
    v = active.valve_plant()
    blk = v.actuator.linear_block(v.rig)
    H = complex(blk(s)[1, 2])  # p per unit w at s; per unit z: times s
    assert H * s == pytest.approx(-v.k_gas / (v.n * v.A_ef), rel=1e-12)


@pytest.mark.parametrize("p_abs", [1.05e5, 1.2e5, 3.0e5, 6.9e5, 7.5e5])
def test_valve_bounds_are_the_iso6358_capacity_numpy_and_casadi(p_abs):
    import casadi as ca

    v = active.valve_plant()
    a = v.actuator
    q_in, q_out = laws.valve_capacity(p_abs, a.p_supply, v.p_atm, a.C_valve, rig.RHO_ANR, a.b_valve)
    lo, hi = v.command_bounds(p_abs)
    assert (lo, hi) == pytest.approx((-min(a.mdot_max, 0.9 * q_out), min(a.mdot_max, 0.9 * q_in)), rel=1e-15)
    P = ca.SX.sym("p")
    clo, chi = a.command_bounds_casadi(v.rig, P, ca)
    fn = ca.Function("b", [P], [clo, chi])
    assert [float(x) for x in fn(p_abs)] == pytest.approx([lo, hi], rel=1e-14, abs=1e-18)
    f = active.force_plant()
    assert f.command_bounds(p_abs) == (-f.f_max, f.f_max)


def test_limit_hits_count_the_samples_outside():
    f, v = active.force_plant(), active.valve_plant()
    force = np.array([0.0, f.f_max, 1.01 * f.f_max, -2 * f.f_max])
    assert f.actuator.limit_hits(f.rig, force, np.full(4, 1.2e5)) == {"force": 2}
    p = np.array([v.p_atm, 1.2e5, v.p_supply, 2e5])
    assert v.actuator.limit_hits(v.rig, np.zeros(4), p) == {"pressure": 2}


def test_register_refuses_a_class_that_is_not_an_actuator():
    with pytest.raises(ValueError, match="actuator"):
        actuators.register(int)


def test_no_actuator_string_test_outside_the_registry():
    path = Path(__file__).resolve().parents[1] / "tools" / "counts.py"
    spec = importlib.util.spec_from_file_location("counts", path)
    counts = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(counts)
    import ast

    bad = []
    for f in sorted(counts.SRC.rglob("*.py")):
        if any(part in counts.REGISTRY for part in f.relative_to(counts.SRC).with_suffix("").parts):
            continue
        bad += [f"{f.name}:{n.lineno}" for n in ast.walk(ast.parse(f.read_text())) if counts._is_actuator_test(n)]
    assert bad == []
    assert counts._is_actuator_test(ast.parse('a == "valve"').body[0].value)  # the check can fail
