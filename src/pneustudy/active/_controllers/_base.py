"""The controller interface: the measurement, the base classes and the linear controller."""

from __future__ import annotations

import math
from typing import Any, Callable, NamedTuple, Protocol, runtime_checkable

import numpy as np

from .._plants import Plant


def with_settings(cls: type, settings: Any = None, overrides: dict | None = None):
    """A controller's settings: the dataclass ``cls`` from ``settings`` (or its defaults) with ``overrides``.

    The dataclass validates itself (its ``__post_init__``, rerun by the replacement).

    Parameters
    ----------
    cls : type
        The settings dataclass (e.g. :class:`pneustudy.active.MPCSettings`).
    settings : cls instance, optional
    overrides : dict, optional
        Keyword overrides of its fields.
    """
    import dataclasses

    if settings is None:
        settings = cls()
    elif not isinstance(settings, cls):
        raise ValueError(f"settings: expected a {cls.__name__}, got {type(settings).__name__}")
    names = [f.name for f in dataclasses.fields(cls)]
    bad = sorted(set(overrides or {}) - set(names))
    if bad:
        raise ValueError(f"{bad[0]}: unknown setting of {cls.__name__}; allowed: {', '.join(names)}")
    return dataclasses.replace(settings, **(overrides or {})) if overrides else settings


def check_int(name: str, value: Any, lo: int, hi: int | None = None) -> int:
    """Return ``value`` as an int in ``[lo, hi]`` (``hi`` None: no upper end) or raise naming ``name``.

    Parameters
    ----------
    name : str
        Field name that starts the error message.
    value : object
        An integer (``bool`` is refused).
    lo : int
    hi : int, optional
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo or (
            hi is not None and value > hi):
        allowed = f"an integer >= {lo}" if hi is None else f"an integer in [{lo}, {hi}]"
        raise ValueError(f"{name}: {value!r} is out of range; allowed {allowed}")
    return int(value)


def check_keys(name: str, value: Any, allowed: tuple[str, ...]) -> dict | None:
    """Return ``value`` if it is None or a dict whose keys are among ``allowed``, else raise naming ``name``.

    Parameters
    ----------
    name : str
        Field name that starts the error message.
    value : dict or None
    allowed : tuple of str
    """
    if value is None:
        return None
    if not isinstance(value, dict):
        raise ValueError(f"{name}: expected a dict or None, got {type(value).__name__}")
    bad = sorted(set(value) - set(allowed))
    if bad:
        raise ValueError(f"{name}: key {bad[0]!r} is not allowed; allowed: {', '.join(allowed)}")
    return value


class Measurement(NamedTuple):
    """One sample of the rig's sensors (SI, noisy).

    Attributes
    ----------
    a0 : float
        Platform acceleration (m/s^2).
    ai : float
        Bogie acceleration (m/s^2).
    z : float
        Relative displacement ``X0 - Xi`` (m), 0 at the static equilibrium.
    p : float
        Chamber pressure (Pa, absolute).
    ap : float
        Payload acceleration (m/s^2), an optional second accelerometer on the payload (with a
        rigid mount the platform's); no built-in controller uses it. Default nan.
    """

    a0: float
    ai: float
    z: float
    p: float
    ap: float = math.nan


@runtime_checkable
class ControllerProtocol(Protocol):
    """What :func:`pneustudy.active.closed_loop` needs: ``reset()`` and ``__call__(t, meas)``."""

    def reset(self) -> None:
        """Forget all internal state before a run."""

    def __call__(self, t: float, meas: Measurement) -> float:  # pragma: no cover - protocol
        ...


class Controller:
    """Base class of the built-in controllers.

    Subclasses implement ``__call__(t, meas)`` and, when they hold state, :meth:`reset`.
    The evaluation reads ``name``, ``failures`` and ``solve_times`` if present.

    Parameters
    ----------
    plant : Plant
        The plant the controller was designed for (its actuator fixes the command's unit).

    Attributes
    ----------
    name : str
        Short name shown in results.
    plant : Plant
    failures : int
        Solver failures in the last run (optimisation-based controllers).
    solve_times : list of float
        Wall time of each optimisation solve in the last run (s).
    """

    name = "controller"

    def __init__(self, plant: Plant) -> None:
        if not isinstance(plant, Plant):
            raise ValueError(f"plant: expected a Plant, got {type(plant).__name__}")
        self.plant = plant
        self.failures = 0
        self.solve_times: list[float] = []

    def reset(self) -> None:
        """Forget the internal state and the statistics of the previous run."""
        self.failures = 0
        self.solve_times = []

    def __call__(self, t: float, meas: Measurement) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def linear_system(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """Discrete ``(A, B, C, D)`` from ``y = [a0, ai, z, p - P_eq]`` to ``u``, or None if nonlinear."""
        return None

    def command_bounds(self, meas: Measurement) -> tuple[float, float]:
        """Deliverable command range: the actuator limit; for the valve also its capacity.

        The valve cannot exhaust more than the ISO 6358 flow to ambient at the measured
        pressure (nor fill faster than from the supply); commanding more would make the
        delivered flow asymmetric and let the mean pressure drift. Clipping to what can be
        delivered keeps the model's record of the applied command true.

        Parameters
        ----------
        meas : Measurement
        """
        return self.plant.command_bounds(meas.p)


class FunctionController(Controller):
    """Wrap a plain function ``f(t, meas) -> u`` as a controller (no state, no reset).

    Parameters
    ----------
    func : callable
        ``func(t, meas)``; ``meas`` is a :class:`Measurement`.
    name : str, optional
        Default: the function's ``__name__``.
    """

    def __init__(self, func: Callable[[float, Measurement], float], name: str | None = None) -> None:
        self.func = func
        self.name = name or getattr(func, "__name__", "function")
        self.failures = 0
        self.solve_times = []
        self.plant = None  # type: ignore[assignment]

    def __call__(self, t: float, meas: Measurement) -> float:
        return self.func(t, meas)


def as_controller(obj: Any, name: str | None = None) -> Any:
    """Return ``obj`` if it has ``reset`` and is callable, wrap a plain function, else raise.

    Parameters
    ----------
    obj : object
        A controller (``reset()`` and ``__call__(t, meas)``) or a function ``f(t, meas)``.
    name : str, optional
        Name for a wrapped function.
    """
    if callable(obj) and callable(getattr(obj, "reset", None)):
        return obj
    if callable(obj):
        return FunctionController(obj, name)
    raise ValueError(f"controller: expected a callable f(t, meas) or an object with reset() and "
                     f"__call__(t, meas), got {type(obj).__name__}")


class LinearController(Controller):
    """A discrete linear controller ``x+ = A x + B y``, ``u = C x + D y`` on ``y = [a0, ai, z, p - P_eq]``.

    The command is clipped to the actuator limit (what any implementation does before the
    amplifier); the clipping is the only nonlinearity. The pressure channel is tared: the
    first pressure sample after ``reset()`` (the rig at rest) is the reference, so that a
    design keeps working when the operator sets another static pressure.

    Parameters
    ----------
    plant : Plant
    A, B, C, D : array_like
        Controller matrices; ``B`` has 4 columns, ``C`` and ``D`` one row.
    name : str
        Name shown in results.
    clip : bool
        Clip ``u`` to ``+-plant.limit`` (default True).
    """

    def __init__(self, plant: Plant, A, B, C, D, name: str = "linear", clip: bool = True) -> None:
        super().__init__(plant)
        self.A = np.atleast_2d(np.asarray(A, float))
        self.B = np.atleast_2d(np.asarray(B, float))
        self.C = np.atleast_2d(np.asarray(C, float))
        self.D = np.atleast_2d(np.asarray(D, float))
        n = self.A.shape[0] if self.A.size else 0
        if self.B.shape != (n, 4) and n:
            raise ValueError(f"B: expected shape ({n}, 4), got {self.B.shape}")
        if self.D.shape != (1, 4):
            raise ValueError(f"D: expected shape (1, 4), got {self.D.shape}")
        self.n = n
        self.name = name
        self.clip = clip
        self._x = np.zeros(n)
        self._y = np.zeros(4)
        self._c = self.C.reshape(-1)
        self._d = self.D.reshape(-1)

    def reset(self) -> None:
        """Zero the controller state and forget the pressure tare."""
        super().reset()
        self._x = np.zeros(self.n)
        self._p0 = None

    def __call__(self, t: float, meas: Measurement) -> float:
        if self._p0 is None:  # tare: the static pressure found at start-up is the reference
            self._p0 = meas.p
        y = self._y
        y[0] = meas.a0
        y[1] = meas.ai
        y[2] = meas.z
        y[3] = meas.p - self._p0
        if self.n:
            u = float(self._c @ self._x + self._d @ y)
            self._x = self.A @ self._x + self.B @ y
        else:
            u = float(self._d @ y)
        if self.clip:
            lim = self.plant.limit
            u = -lim if u < -lim else (lim if u > lim else u)
        return u

    def linear_system(self):
        """``(A, B, C, D)`` of the controller (without the clipping)."""
        n = self.n
        return (self.A.reshape(n, n), self.B.reshape(n, 4), self.C.reshape(1, n), self.D.reshape(1, 4))
