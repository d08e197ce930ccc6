"""The shared option handling of the commands (pneustudy.commands._common): one declaration,
one parser, one message for every command that takes the same option."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from pneustudy import cli
from pneustudy.commands import _common


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_a_shared_option_reads_the_same_in_every_command():
    """--mass KG, --pressure BAR, --freq, --set, --params, --out FILE, --format, --actuator: the
    same help (and choices) wherever they appear (the --yes help names each command's limit)."""
    seen: dict[tuple[str, str], tuple[str, str, object]] = {}
    shared = {"--mass", "--pressure", "--freq", "--freq-unit", "--set", "--params", "--format", "--actuator"}
    n = 0
    for name, p in _subparsers().items():
        for a in p._actions:
            opt = max(a.option_strings, key=len) if a.option_strings else None
            if opt not in shared and not (opt == "--out" and a.metavar == "FILE"):
                continue
            key = (opt, str(a.metavar))
            help_ = a.help if opt not in ("--set", "--params") else a.help.split("default")[0]
            if key in seen:
                other, h, ch = seen[key]
                assert (help_, a.choices) == (h, ch), f"{opt} differs between {other} and {name}"
                n += 1
            else:
                seen[key] = (name, help_, a.choices)
    assert n >= 20  # the options really are shared by several commands


def test_every_command_declares_its_options_through_arguments():
    from importlib import import_module

    for name in cli.COMMANDS:
        mod = import_module(f"pneustudy.commands.{name}")
        assert mod.add_arguments.__qualname__ == "arguments.<locals>.add_arguments", name


def test_arguments_refuses_an_unknown_group():
    with pytest.raises(ValueError, match=r"^parts: unknown option group 'pointt'; allowed: point, grid"):
        _common.arguments("pointt")
    with pytest.raises(ValueError, match=r"^parts: expected a group name or a function, got int"):
        _common.arguments(3)


def test_arguments_keeps_the_declared_order():
    p = argparse.ArgumentParser()
    _common.arguments(lambda q: q.add_argument("--own"), "point", "source")(p)
    opts = [a.option_strings[0] for a in p._actions if a.option_strings and a.dest != "help"]
    assert opts == ["--own", "--mass", "--pressure", "--set", "--params"]


def _ns(**kw):
    base = dict(out=None, set="baseline", params=None, mass="10", pressure="1.2", freq="40", freq_unit="Hz",
                yes=False)
    base.update(kw)
    return argparse.Namespace(**base)


def test_inputs_one_point_and_grid():
    inp = _common.inputs(_ns(mass="10:10:1", freq="1:3:1"))
    assert inp.mass == 10.0 and inp.pressure == 1.2 and inp.freq.tolist() == [1.0, 2.0, 3.0]
    assert inp.params.name == "baseline"
    g = _common.inputs(_ns(mass="10,20", pressure="1.2:2:0.4"), point="grid")
    assert g.mass.tolist() == [10.0, 20.0] and np.allclose(g.pressure, [1.2, 1.6, 2.0])
    assert _common.inputs(_ns(), point=None, freq=False).mass is None


@pytest.mark.parametrize("kw, message", [
    (dict(mass="10,20"), r"^--mass: give one payload in kg \(hint\)$"),
    (dict(pressure="1.2,2"), r"^--pressure: give one absolute pressure in bar \(hint\)$"),
    (dict(mass="0"), r"^--mass: 0 kg is out of range; allowed \(0, 1000\] kg$"),
    (dict(pressure="1"), r"^--pressure: 1 bar absolute is out of range; allowed \(1(\.01325)?, 20\] bar absolute$"),
    (dict(freq="200", freq_unit="kHz"), r"^--freq: 200 kHz is out of range; allowed \(0, 100\] kHz$"),
    (dict(freq="1:30000:1"), r"^grid: 30000 points requested; allowed at most 20000 without --yes$"),
    # the first bad option in the order of inputs(): the set, the mass, the pressure, the frequency
    (dict(set="nosuch", mass="0", freq="0"), r"^set: unknown parameter set 'nosuch'"),
    (dict(mass="0", pressure="0", freq="0"), r"^--mass: "),
    (dict(pressure="0", freq="0"), r"^--pressure: "),
])
def test_inputs_messages_and_their_order(kw, message):
    with pytest.raises(ValueError, match=message):
        _common.inputs(_ns(**kw), hint=" (hint)")


def test_inputs_refuses_an_unknown_point_kind():
    with pytest.raises(ValueError, match=r"^point: 'two' is not allowed"):
        _common.inputs(_ns(), point="two")


def test_horizon_options():
    a = argparse.Namespace(horizon=None, controller="pid")
    assert _common.horizon_options(a, ("mpc",)) == {}
    a.horizon = 5
    with pytest.raises(ValueError, match=r"^--horizon: only for --controller mpc, rti, not pid$"):
        _common.horizon_options(a, ("mpc", "rti"))
    a.controller = "mpc"
    assert _common.horizon_options(a, ("mpc",)) == {"horizon": 5}
    a.horizon = 0
    with pytest.raises(ValueError, match=r"^--horizon: 0 is out of range; allowed an integer >= 1$"):
        _common.horizon_options(a)


def test_sensitivity_refuses_more_frequencies_than_its_yes_help_states(capsys):
    """--yes says 'allow grids of more than 20000 points': without it, 30000 frequencies are refused
    before any run (the command used to start them)."""
    code, out, err = run(capsys, "sensitivity", "--mass", "10", "--pressure", "1.2", "--freq", "1:30000:1",
                         "--samples", "4")
    assert code == 2 and "allowed at most 20000 without --yes" in err and err.count("\n") == 1 and out == ""


def test_one_payload_written_as_a_range_is_one_payload(capsys):
    """``--mass 10:10:1`` is the one value 10 kg for every single-point command (sensitivity took it,
    transmissibility and active refused it)."""
    code, out, err = run(capsys, "transmissibility", "--mass", "10:10:1", "--pressure", "1.2", "--freq", "40",
                         "--format", "csv")
    code2, out2, _ = run(capsys, "transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "40",
                         "--format", "csv")
    assert code == code2 == 0 and out == out2


@pytest.mark.parametrize("value, shown", [("-1,20", "-1 kg"), ("-1e3", "-1000 kg"), ("-1:5:1", "-1 kg"),
                                          ("-inf", "-inf kg"), ("-.5", "-0.5 kg")])
def test_a_negative_value_is_a_value_not_an_option(capsys, value, shown):
    """argparse knew only -3 and -0.5 as numbers: '--mass -1,20' said 'expected one argument'."""
    code, out, err = run(capsys, "transmissibility", "--mass", value, "--pressure", "1.2", "--freq", "40")
    assert code == 2 and err == f"pneustudy: error: --mass: {shown} is out of range; allowed (0, 1000] kg\n"


def test_an_unknown_short_option_is_still_refused(capsys):
    code, out, err = run(capsys, "transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "40", "-x")
    assert code == 2 and "unrecognized arguments: -x" in err
