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
from ._robust import RobustFeedforward

#: Names accepted by :func:`make_controller` (and ``pneustudy active --controller``).
CONTROLLERS = ("passive", "skyhook", "pid", "lqr", "hinf", "ff", "mpc", "nmpc", "rti", "ocp", "robust")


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
    _check_options(name, options)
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
    if name == "robust":
        return RobustFeedforward(plant, **options)
    return OpenLoopOCP(plant, **options)


def _constructor(name: str):
    return {"passive": Passive, "skyhook": skyhook, "pid": pid, "lqr": LQR, "ff": BogieFeedforward, "hinf": hinf,
            "mpc": LinearMPC, "nmpc": NMPC, "rti": RTI,
            "robust": RobustFeedforward}.get(name, OpenLoopOCP)


def _check_options(name: str, options: dict) -> None:
    """Refuse an option the controller's constructor does not take, listing the ones it does."""
    import inspect

    ctor = _constructor(name)
    allowed: list[str] = []
    for klass in (ctor.__mro__ if inspect.isclass(ctor) else (ctor,)):
        fn = klass.__init__ if inspect.isclass(ctor) else klass
        if inspect.isclass(ctor) and "__init__" not in vars(klass):
            continue
        try:
            sig = inspect.signature(fn)
        except (TypeError, ValueError):  # pragma: no cover - builtins
            return
        ps = [p for n, p in sig.parameters.items() if n not in ("self", "plant")]
        allowed += [p.name for p in ps if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name not in allowed]
        if not any(p.kind == p.VAR_KEYWORD for p in ps):
            break  # no **kwargs: the parents' options do not pass through
        if klass is object:
            break
    else:
        return
    bad = sorted(set(options) - set(allowed))
    if bad:
        raise ValueError(f"{bad[0]}: unknown option of controller {name!r}; allowed: {', '.join(allowed) or 'none'}")
