"""Built-in controllers by name (private module)."""

from __future__ import annotations

from typing import Any

from ._controllers import LQR, BogieFeedforward, Passive, pid, skyhook
from ._hinf import hinf
from ._mpc import LinearMPC
from ._nmpc import NMPC
from ._ocp import OpenLoopOCP
from ._plants import Plant
from ._rti import RTI

#: Names accepted by :func:`make_controller` (and ``pneustudy active --controller``).
CONTROLLERS = ("passive", "skyhook", "pid", "lqr", "hinf", "ff", "mpc", "nmpc", "rti", "ocp")


def make_controller(name: str, plant: Plant, **options: Any):
    """Build a built-in controller designed for ``plant``.

    Parameters
    ----------
    name : str
        One of ``CONTROLLERS``.
    plant : Plant
        The design plant (operating point, actuator, limits, sensors).
    **options
        Passed to the controller's constructor (e.g. ``c=5000`` for skyhook,
        ``horizon=30`` for MPC, ``plugin='osqp'``). ``hinf`` is designed for the force
        actuator only (a valve plant raises ValueError).

    Returns
    -------
    Controller
    """
    if name not in CONTROLLERS:
        raise ValueError(f"controller: {name!r} is unknown; allowed: {', '.join(CONTROLLERS)}")
    if not isinstance(plant, Plant):
        raise ValueError(f"plant: expected a Plant, got {type(plant).__name__}")
    if name == "passive":
        return Passive(plant, **options)
    if name == "skyhook":
        return skyhook(plant, **options)
    if name == "pid":
        return pid(plant, **options)
    if name == "lqr":
        return LQR(plant, **options)
    if name == "ff":
        return BogieFeedforward(plant, **options)
    if name == "hinf":
        return hinf(plant, **options)
    if name == "mpc":
        return LinearMPC(plant, **options)
    if name == "nmpc":
        return NMPC(plant, **options)
    if name == "rti":
        return RTI(plant, **options)
    return OpenLoopOCP(plant, **options)
