"""Argument helpers shared by the CLI commands: value specs, parameter sets, output options.

A command declares the shared options it takes in one line,
``add_arguments = arguments("point", "freq", _own, "source", "output")`` (names of
:data:`SHARED` and the command's own adder functions, in ``--help`` order), and reads them
back in ``run`` with one call, ``inp = inputs(args)`` (:func:`inputs`: ``--out`` checked, the
parameter set loaded, ``--mass``/``--pressure``/``--freq`` parsed and range-checked).
"""

from __future__ import annotations

from ..._api import adopt

#: Largest number of grid points a command accepts without ``--yes``.
MAX_POINTS = 20000
#: Longest ``--horizon`` (samples) a command accepts: the linear MPC's own limit, for every
#: predictive controller (an NMPC or RTI horizon of 10^5 builds an NLP for minutes).
MAX_HORIZON = 400
#: Highest excitation frequency a command accepts (Hz), whatever ``--freq-unit``.
FREQ_MAX_HZ = 1e5


# the constants above come first: the submodules import them from the package
from ._values import integer, number, parse_spec, seed, strict_types  # noqa: E402
from ._options import (add_actuator, add_family, add_freq, add_operating_point, add_output,  # noqa: E402
                       add_param_source, add_protocol, check_grid_size, check_outputs, family_or_set, freqs_hz, given,
                       horizon_options, load_params, masses, prepare_out, pressures, refuse_unused, source_name,
                       with_member)
from ._inputs import SHARED, Inputs, arguments, inputs  # noqa: E402

adopt(globals())
