"""Packing of the rig model into the compiled kernels' float vectors; private.

The layout is generated from the dataclass fields: every float field of
:class:`pneustudy.rig.RigModel` in field order, then the derived quantities of
:data:`RIG_DERIVED` (properties of the model); the actuator add-ons
(:class:`~pneustudy.rig.ForceActuator`, :class:`~pneustudy.rig.Valve`) pack into a second
vector, :data:`ACT_LAYOUT`. No slot index is written by hand: the kernels hold a copy of the
layouts as literals (so that numba's on-disk cache sees a change of layout as a change of
source) and take their indices from them by name; ``tests/test_architecture.py`` checks
that the copies equal these layouts.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

import numpy as np

from .rig import ForceActuator, RigModel, Valve

#: Properties of :class:`~pneustudy.rig.RigModel` packed after its float fields.
RIG_DERIVED = ("m_plat", "nb", "relative_friction", "tanh_friction")


def _float_fields(cls) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls) if f.type in ("float", float))


def rig_layout() -> tuple[str, ...]:
    """Names of the slots of :func:`pack_rig`: the float fields of RigModel, then :data:`RIG_DERIVED`.

    Returns
    -------
    tuple of str
    """
    return _float_fields(RigModel) + RIG_DERIVED


def actuator_layout() -> tuple[str, ...]:
    """Names of the slots of :func:`pack_actuator`: ``kind`` (0 none, 1 force, 2 valve), then
    ``force_<field>`` and ``valve_<field>`` for the float fields of the two add-ons.

    Returns
    -------
    tuple of str
    """
    return (("kind",) + tuple(f"force_{n}" for n in _float_fields(ForceActuator))
            + tuple(f"valve_{n}" for n in _float_fields(Valve)))


#: Slot names of the rig vector.
RIG_LAYOUT = rig_layout()
#: Slot names of the actuator vector.
ACT_LAYOUT = actuator_layout()


def pack_rig(model: RigModel) -> np.ndarray:
    """The parameter vector of the compiled kernels (:mod:`pneustudy._kernel`) for ``model``.

    Parameters
    ----------
    model : pneustudy.rig.RigModel

    Returns
    -------
    numpy.ndarray
        One float per name of :data:`RIG_LAYOUT`.
    """
    return np.array([float(getattr(model, name)) for name in RIG_LAYOUT], dtype=float)


def pack_actuator(actuator: ForceActuator | Valve | None) -> np.ndarray:
    """The actuator vector (:data:`ACT_LAYOUT`); zeros but ``kind`` for the absent add-on.

    Parameters
    ----------
    actuator : ForceActuator or Valve or None

    Returns
    -------
    numpy.ndarray
    """
    out = np.zeros(len(ACT_LAYOUT))
    if actuator is None:
        return out
    prefix = "force_" if isinstance(actuator, ForceActuator) else "valve_"
    if not isinstance(actuator, (ForceActuator, Valve)):
        raise ValueError(f"actuator: expected a ForceActuator, a Valve or None, got {type(actuator).__name__}")
    out[0] = 1.0 if prefix == "force_" else 2.0
    for name in _float_fields(type(actuator)):
        out[ACT_LAYOUT.index(prefix + name)] = float(getattr(actuator, name))
    return out


#: Keywords of :meth:`pneustudy.rig.RigModel.from_params` that the run options may carry.
MODEL_KW = ("start", "friction_on", "friction_model", "v_smooth", "inlet_damping", "stroke")


def model_kwargs(opts: Mapping[str, Any]) -> dict[str, Any]:
    """The :data:`MODEL_KW` entries of ``opts``.

    Parameters
    ----------
    opts : mapping
        Run options.

    Returns
    -------
    dict
    """
    return {k: opts[k] for k in MODEL_KW if k in opts}
