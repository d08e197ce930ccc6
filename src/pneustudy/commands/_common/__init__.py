"""Argument helpers shared by the CLI commands: value specs, parameter sets, output options.

A command declares the shared options it takes in one line,
``add_arguments = arguments("point", "freq", _own, "source", "output")`` (names of
:data:`SHARED` and the command's own adder functions, in ``--help`` order), and reads them
back in ``run`` with one call, ``inp = inputs(args)`` (:func:`inputs`: ``--out`` checked, the
parameter set loaded, ``--mass``/``--pressure``/``--freq`` parsed and range-checked).
"""

from __future__ import annotations

from . import _inputs, _values
from ._values import (integer, number, parse_spec, seed, strict_types)
from ._options import (add_actuator, add_family, add_freq, add_operating_point, add_output, add_param_source,
                       check_grid_size, check_outputs, family_or_set, freqs_hz, given, horizon_options, load_params,
                       masses, prepare_out, pressures, refuse_unused, source_name, with_member)
from ._inputs import (Inputs, arguments, inputs)

#: Largest number of grid points a command accepts without ``--yes``.
MAX_POINTS = _values.MAX_POINTS
#: Longest ``--horizon`` (samples) a command accepts: the linear MPC's own limit, for every
#: predictive controller (an NMPC or RTI horizon of 10^5 builds an NLP for minutes).
MAX_HORIZON = _values.MAX_HORIZON
#: Highest excitation frequency a command accepts (Hz), whatever ``--freq-unit``.
FREQ_MAX_HZ = _values.FREQ_MAX_HZ
#: Shared option groups a command declares by name in :func:`arguments`.
SHARED = _inputs.SHARED

for _obj in list(globals().values()):   # the shared helpers are documented as this module's
    if getattr(_obj, "__module__", "").startswith(__name__ + "."):
        _obj.__module__ = __name__
del _obj
