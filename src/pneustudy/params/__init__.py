"""Validated, unit-explicit parameter sets with provenance.

A :class:`ParameterSet` bundles five frozen dataclasses (:class:`Geometry`, :class:`Gas`,
:class:`Rubber`, :class:`Rig`, :class:`Excitation`) whose fields are plain SI floats, plus a
:class:`Provenance` record for every field: where the value comes from (``paper``,
``assumed`` or ``calibrated``), a one-line note, and the unit and value it was given in.

Named sets live in ``data/params/NAME.toml``; each entry reads ::

    [geometry]
    L1 = { value = 23, unit = "mm", provenance = "paper", note = "Table 1" }

Every value is range-checked when a section is built; a bad value raises ``ValueError``
naming the field (``section.field``), the value and the allowed range.

Examples
--------
>>> from pneustudy import params
>>> p = params.load("baseline")
>>> round(p.geometry.D1, 3)
0.08
>>> p2 = p.with_values({"rig.payload": 30.0, "gas.pressure_abs": 1.6e5})
>>> p2.rig.payload
30.0
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

#: The default parameter set of the whole toolbox: :func:`load`, :func:`pneustudy.simulate.sweep`,
#: :func:`pneustudy.calibrate.fit`, the active plants, the studies and the CLI start from it when
#: no set is given. It is ``paper``, the paper's own one-mass model (Eq 18-25) with its unstated
#: rubber values calibrated against Table 2's simulated column: no candidate explanation of the
#: experimental column passes every gate of the chapter "Reconciling Table 2" (``[meta] selection
#: = "none"`` of ``flanking.toml``), the reproduction chapters (Fig 9-13) need the paper's model as
#: their main curve, and ``tools/default_survey.py`` runs every command on it over the paper's
#: grid (10-50 kg, 1.2-2.0 bar, 1-200 Hz) without an unflagged failure.
#: The experiment's explanations are the family ``experiment`` (:func:`load_family`).
DEFAULT_SET = "paper"

#: Former names of shipped parameter sets -> their names. A former name is not a set: loading
#: it fails with the unknown-set message and a hint to the set's name
#: (:func:`unknown_set_message`).
RENAMED_SETS = {"adopted": "flanking"}


def _data_dir() -> Path:
    """The study's data folder: the package resource ``pneustudy/data`` of an installed wheel
    (``setup.py`` copies ``data/`` into it), else ``data/`` of the source tree (editable install)."""
    packaged = resources.files("pneustudy") / "data"
    if packaged.is_dir():
        return Path(str(packaged))
    return Path(__file__).resolve().parents[3] / "data"


#: Folder holding the study's data: inside the installed package (found with ``importlib.resources``),
#: or ``data/`` of the repository for an editable install.
#:
#: :meta hide-value:
DATA_DIR = _data_dir()
#: Folder holding the named parameter sets shipped with the study (``data/params``).
#:
#: :meta hide-value:
PARAMS_DIR = DATA_DIR / "params"
#: Folder holding the named families of parameter sets (``data/params/families``).
#:
#: :meta hide-value:
FAMILIES_DIR = PARAMS_DIR / "families"

from .. import units  # noqa: E402
from .._api import adopt  # noqa: E402
from ._spec import INF, PROVENANCES, FieldSpec, Provenance  # noqa: E402
from ._spec import field_spec as _spec  # noqa: E402

#: Orders ``a`` of the rubber's fractional term the toolbox computes: ``[0.01, 1.99]``. The
#: kernels are accurate on all of ``(0, 2)`` (Grunwald-Letnikov weights exact, exponential-sum
#: tail within 1e-2 relative, Oustaloup fit within 1.3e-2), but the term's damping vanishes
#: like ``sin(pi a / 2)`` at a pure spring (``a -> 0``) and ``sin(pi a)`` at a pure mass
#: (``a -> 2``), and its transients decay algebraically: closer to 0 or 2 the simulator does
#: not reach the steady state. Measured (nonlinear vs linear T, 1-200 Hz, sets baseline and
#: flanking, b x 0.2/1/5): within 0.6 % for ``a`` in [0.01, 1.998] with the sets' friction
#: and up to 1.998 without it; at 1.999 up to 14 % (flanking, 1 Hz), at 1.99999 up to 63 %,
#: at 0.001 without friction up to 41 %. The Table 2 fits use [0.05, 1.95].
ALPHA_MIN, ALPHA_MAX = 0.01, 1.99

#: Field specifications by section; the single source of ranges and units.
SPECS: dict[str, dict[str, FieldSpec]] = {
    "geometry": {
        "L1": _spec("m", 0, 1, "step length of the air chamber", lo_open=True, display="mm"),
        "L2": _spec("m", 0, 1, "length of the air spring cavity", lo_open=True, display="mm"),
        "D1": _spec("m", 0, 1, "outer diameter of the rubber connector", lo_open=True, display="mm"),
        "D2": _spec("m", 0, 1, "inner diameter of the fixed bogie", lo_open=True, display="mm"),
        "eps2": _spec("-", 0, 1, "d_m / D1, inner/outer connector diameter", lo_open=True, hi_open=True),
        "lm": _spec("m", 0, 1, "floating displacement inside the chamber", display="mm"),
    },
    "gas": {
        "polytropic_index": _spec("-", 1.0, 1.67, "polytropic index lambda (1 isothermal, 1.4 adiabatic)"),
        "pressure_abs": _spec("Pa", units.P_ATM, 20e5, "chamber pressure at equilibrium, absolute",
                              lo_open=True, display="bar"),
        "p_atm": _spec("Pa", 0.5e5, 1.2e5, "ambient pressure P0, absolute", display="bar"),
    },
    "rubber": {
        "E": _spec("Pa", 0, 1e9, "Young's modulus of the rubber", lo_open=True, display="MPa"),
        "thickness": _spec("m", 0, 0.05, "rubber wall thickness delta", lo_open=True, display="mm"),
        "alpha": _spec("-", ALPHA_MIN, ALPHA_MAX, "fractional order a of the Kelvin-Voigt element"),
        "b": _spec("N*s^a/m", 0, INF, "fractional damping coefficient b"),
        "h0": _spec("m", 0, 1, "activation length of the rubber elastic stiffness", display="mm"),
    },
    "rig": {
        "payload": _spec("kg", 0, 1000, "payload mass m0 on the platform"),
        "platform_mass": _spec("kg", 0, 1000, "moving mass of the platform itself"),
        "friction": _spec("-", 0, 1, "friction coefficient f of one linear bearing (Eq 19)"),
        "support_stiffness": _spec("N/m", 0, INF, "stiffness of a parallel path bogie-platform"),
        "n_springs": _spec("-", 1, 2, "number of pneumatic springs in parallel (1 or 2)"),
        "mount_stiffness": _spec("N/m", 0, INF, "stiffness of the payload's mount on the platform (0: rigid, "
                                 "the payload moves with the platform)"),
        "mount_damping_ratio": _spec("-", 0, 2, "damping ratio of the payload on its mount, "
                                     "c_c / (2 sqrt(k_c m0))"),
    },
    "excitation": {
        "frequency": _spec("Hz", 0, 1e5, "excitation frequency", lo_open=True),
        "amplitude": _spec("m", 0, 1, "displacement amplitude of the bogie (0: use peak_velocity)", display="mm"),
        "peak_velocity": _spec("m/s", 0, 100, "peak bogie velocity (0: use amplitude)"),
    },
}

#: Keys of one ``[[member]]`` entry of a family file: required, then optional.
MEMBER_KEYS = ("name", "set", "provenance", "explains", "misses", "falsified_by")
MEMBER_OPTIONAL = ("candidate", "protocol")

# the constants above come first: the submodules import them from the package
from ._sections import SECTION_CLASSES, Excitation, Gas, Geometry, Rig, Rubber  # noqa: E402
from ._sets import ParameterSet, available, from_dict, load, load_file, to_toml, unknown_set_message  # noqa: E402
from ._families import Family, Member, families, family_from_dict, load_family  # noqa: E402

__all__ = ["ALPHA_MAX", "ALPHA_MIN", "DATA_DIR", "DEFAULT_SET", "Excitation", "FAMILIES_DIR", "Family",
           "FieldSpec", "Gas", "Geometry", "INF", "MEMBER_KEYS", "MEMBER_OPTIONAL", "Member", "PARAMS_DIR",
           "PROVENANCES", "ParameterSet", "Provenance", "RENAMED_SETS", "Rig", "Rubber", "SECTION_CLASSES", "SPECS",
           "available", "families", "family_from_dict", "from_dict", "load", "load_family", "load_file", "to_toml",
           "unknown_set_message"]

adopt(globals())
