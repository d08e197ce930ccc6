"""Built-in controllers by name (private module)."""

from __future__ import annotations

import dataclasses
from typing import Any

from ._controllers import LQR, BogieFeedforward, Passive, pid, skyhook
from ._controllers._hinf import hinf
from ._controllers._mpc import LinearMPC
from ._controllers._nmpc import NMPC
from ._controllers._ocp import OpenLoopOCP
from ._plants import Plant
from ._controllers._rti import RTI
from ._controllers._robust import RobustFeedforward

#: The built-in controllers: name -> constructor ``ctor(plant, **options)``.
_BUILDERS: dict[str, Any] = {"passive": Passive, "skyhook": skyhook, "pid": pid, "lqr": LQR, "hinf": hinf,
                             "ff": BogieFeedforward, "mpc": LinearMPC, "nmpc": NMPC, "rti": RTI,
                             "ocp": OpenLoopOCP, "robust": RobustFeedforward}
#: Names accepted by :func:`make_controller` (and ``pneustudy active --controller``), at import;
#: :func:`controller_names` includes those added later by :func:`register_controller`.
CONTROLLERS = tuple(_BUILDERS)


def controller_names() -> tuple[str, ...]:
    """Names of the registered controllers (built-in and added)."""
    return tuple(_BUILDERS)


def controller_settings(name: str):
    """The settings dataclass of a registered controller (its ``Settings``), or None if it has none.

    Every built-in has one (``controller_settings("skyhook")`` is :class:`SkyhookSettings`);
    ``make_controller(name, plant, settings=controller_settings(name)(...))`` builds with it.

    Parameters
    ----------
    name : str
        One of :func:`controller_names`.
    """
    if name not in _BUILDERS:
        raise ValueError(f"controller: {name!r} is unknown; allowed: {', '.join(_BUILDERS)}")
    settings = getattr(_BUILDERS[name], "Settings", None)
    return settings if settings is not None and dataclasses.is_dataclass(settings) else None


def register_controller(name: str, ctor: Any) -> None:
    """Make ``ctor(plant, **options)`` buildable by :func:`make_controller` as ``name``.

    Parameters
    ----------
    name : str
        A new name (letters, digits, ``_``).
    ctor : callable
        A Controller class or a function of ``(plant, **options)`` returning one; a settings
        dataclass as its attribute ``Settings`` makes its fields options (and ``settings=``
        one of them, if the constructor takes it), as the built-ins do.
    """
    if not (isinstance(name, str) and name.isidentifier()) or name in _BUILDERS:
        raise ValueError(f"name: {name!r} is not allowed; allowed a new identifier (not {', '.join(_BUILDERS)})")
    if not callable(ctor):
        raise ValueError(f"ctor: expected a callable, got {type(ctor).__name__}")
    _BUILDERS[name] = ctor


def unregister_controller(name: str) -> None:
    """Remove a controller added by :func:`register_controller` (the built-ins stay).

    Parameters
    ----------
    name : str
    """
    if name in CONTROLLERS or name not in _BUILDERS:
        raise ValueError(f"name: {name!r} is not an added controller; allowed: "
                         f"{', '.join(n for n in _BUILDERS if n not in CONTROLLERS) or 'none'}")
    del _BUILDERS[name]


def make_controller(name: str, plant: Plant, **options: Any):
    """Build a registered controller designed for ``plant``.

    Parameters
    ----------
    name : str
        One of :func:`controller_names` (the built-ins are ``CONTROLLERS``).
    plant : Plant
        The design plant (operating point, actuator, limits, sensors).
    **options
        Passed to the controller's constructor: ``settings=`` an instance of its settings
        dataclass (:func:`controller_settings`, e.g. ``SkyhookSettings(c=5000)``) and/or
        keyword overrides of its fields (e.g. ``c=5000`` for skyhook, ``horizon=30`` for
        MPC, ``plugin='osqp'``). ``hinf`` is designed for the force actuator only (a valve
        plant raises ValueError).

    Returns
    -------
    Controller
    """
    if name not in _BUILDERS:
        raise ValueError(f"controller: {name!r} is unknown; allowed: {', '.join(_BUILDERS)}")
    if not isinstance(plant, Plant):
        raise ValueError(f"plant: expected a Plant, got {type(plant).__name__}")
    _check_options(name, options)
    return _BUILDERS[name](plant, **options)


def _check_options(name: str, options: dict) -> None:
    """Refuse an option the controller's constructor does not take, listing the ones it does.

    A controller with a settings dataclass (``ctor.Settings``) takes the named parameters of its
    constructor and the dataclass's fields; one without, the named parameters of its
    constructor (of a class: through the ``__init__`` of its parents while they pass
    ``**kwargs`` on).
    """
    import inspect

    ctor = _BUILDERS[name]
    settings = controller_settings(name)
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
        if settings is not None or not any(p.kind == p.VAR_KEYWORD for p in ps):
            break  # the settings' fields are the rest; without **kwargs the parents' options do not pass
        if klass is object:
            break
    else:
        return
    if settings is not None:
        allowed += [f.name for f in dataclasses.fields(settings) if f.name not in allowed]
    bad = sorted(set(options) - set(allowed))
    if bad:
        raise ValueError(f"{bad[0]}: unknown option of controller {name!r}; allowed: {', '.join(allowed) or 'none'}")
