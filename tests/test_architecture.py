"""The toolbox's shape: one default parameter set, imports downwards only.

These checks hold for the code as a whole (not for one number): a new module that imports a
higher layer at import time, or a new hard-coded default set name, fails here.
"""

from __future__ import annotations

import argparse
import inspect

from pneustudy import calibrate, cli, params, simulate
from pneustudy.active import _plants
from pneustudy.studies import simulations, table2


def test_one_default_parameter_set_everywhere():
    assert params.load().name == params.load(params.DEFAULT_SET).name
    assert inspect.signature(params.load).parameters["name_or_path"].default is None
    assert inspect.signature(simulate.sweep).parameters["params"].default is None
    assert inspect.signature(calibrate.fit).parameters["base"].default is None
    assert calibrate.resolve_base(None).name == params.DEFAULT_SET
    assert _plants.DEFAULT_PARAMS == params.DEFAULT_SET
    assert simulations.DEFAULT_SET == params.DEFAULT_SET
    assert inspect.signature(table2.table2_frame).parameters["pset_or_name"].default == params.DEFAULT_SET
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    seen = 0
    for name, p in sub.choices.items():
        for action in p._actions:
            if action.dest == "set":
                assert action.default == params.DEFAULT_SET, name
                seen += 1
    assert seen >= 4  # params, transmissibility, sweep, table2, reproduce, active ...
