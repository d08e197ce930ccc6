"""The rig integrator one step at a time (:class:`RigStepper`), re-exported by :mod:`pneustudy.simulate`; private."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from . import rig
from ._grid import MEMORY, rig_error
from ._packing import pack_rig
from ._validate import check_positive, check_range
from .fractional import exact_weights, soe_tail
from .params import ParameterSet
from .rig import RigModel


class RigStepper:
    """The rig integrator one step at a time, for closed-loop simulation (active control).

    Same method as :func:`pneustudy.simulate.simulate` (trapezoidal mechanics, implicit friction, second-order
    fractional history with ``memory`` exact terms and an exponential-sum tail valid for
    ``horizon`` steps): constant cost per :meth:`step` (one compiled call; about 3 us per
    step measured for a 1 kHz loop including the Python controller of the example) and
    constant memory, whatever the length of the run.

    Parameters
    ----------
    p : ParameterSet
    dt : float
        Step (s), e.g. 1e-3 for a 1 kHz loop; the controller's sample time. Keep it well below
        the period of the highest frequency of interest (the tests use <= period/100 for
        0.5 % accuracy of T).
    horizon : int
        Steps over which the exponential-sum tail is accurate (default 10^7); after it the
        oldest history decays slightly too fast (harmless: the weights there are ~1e-17).
    start, friction_on, friction_model, v_smooth, inlet_damping, stroke
        As :meth:`pneustudy.rig.RigModel.from_params`.
    initial_displacement, initial_velocity : float
        ``z(0)`` (m), ``X0'(0)`` (m/s).
    xi0, vi0 : float
        Bogie displacement and velocity at ``t = 0``.
    scheme, memory
        As :func:`pneustudy.simulate.simulate`.

    Examples
    --------
    >>> from pneustudy import params
    >>> st = RigStepper(params.load("baseline"), 1e-3)
    >>> import math
    >>> for k in range(1, 1001):                      # 1 s at 1 kHz, 10 Hz bogie motion
    ...     t = k * 1e-3
    ...     xi, vi = 1e-3 * math.sin(20 * math.pi * t), 1e-3 * 20 * math.pi * math.cos(20 * math.pi * t)
    ...     u = -200.0 * st.v0                       # a skyhook damper, 200 N s/m
    ...     state = st.step(xi, vi, u)
    >>> round(st.t, 6)
    1.0

    Notes
    -----
    :meth:`step` returns a *reused* array ``[X0, v0, z, F_gas, F_rubber, F_friction,
    pressure_abs]`` (with a compliant mount also ``q``, the mount deflection from the
    unloaded mount, and ``vp``, the payload velocity: see :attr:`state_fields`); copy it if
    you keep it. The payload starts at rest on its static sag. ``u`` is held constant over the step (zero-order
    hold, as a digital controller does). Raises :class:`~pneustudy.rig.RigError` on an end
    stop or non-finite state, with the time.
    """

    STATE_FIELDS = ("X0", "v0", "z", "F_gas", "F_rubber", "F_friction", "pressure_abs")
    #: Fields of the step output with a compliant mount.
    MOUNT_STATE_FIELDS = STATE_FIELDS + ("q", "vp")

    def __init__(self, p: ParameterSet, dt: float, *, horizon: int = 10**7,
                 start: Literal["balanced", "settle"] = "balanced",
                 friction_on: Literal["absolute", "relative"] = "absolute",
                 friction_model: Literal["coulomb", "tanh"] = "coulomb", v_smooth: float = 1e-3,
                 inlet_damping: float = 0.0, stroke: float | None = None,
                 initial_displacement: float = 0.0, initial_velocity: float = 0.0,
                 xi0: float = 0.0, vi0: float = 0.0, scheme: Literal["wsgd", "gl"] = "wsgd",
                 memory: int = MEMORY) -> None:
        model = RigModel.from_params(p, start=start, friction_on=friction_on, friction_model=friction_model,
                                     v_smooth=v_smooth, inlet_damping=inlet_damping, stroke=stroke)
        self._setup(model, dt, horizon, initial_displacement, initial_velocity, xi0, vi0, scheme, memory)

    @classmethod
    def from_model(cls, model: RigModel, dt: float, *, horizon: int = 10**7, initial_displacement: float = 0.0,
                   initial_velocity: float = 0.0, xi0: float = 0.0, vi0: float = 0.0,
                   scheme: Literal["wsgd", "gl"] = "wsgd", memory: int = MEMORY) -> "RigStepper":
        """A stepper of ``model`` as it is (e.g. an active plant's ``plant.rig``, changed fields and all).

        Parameters
        ----------
        model : RigModel
            The resolved rig (its start, friction and stroke options are its own).
        dt : float
        horizon, initial_displacement, initial_velocity, xi0, vi0, scheme, memory
            As the constructor.

        Returns
        -------
        RigStepper
        """
        if not isinstance(model, RigModel):
            raise ValueError(f"model: expected a RigModel, got {type(model).__name__}")
        self = cls.__new__(cls)
        self._setup(model, dt, horizon, initial_displacement, initial_velocity, xi0, vi0, scheme, memory)
        return self

    def _setup(self, model: RigModel, dt: float, horizon: int, initial_displacement: float,
               initial_velocity: float, xi0: float, vi0: float, scheme: str, memory: int) -> None:
        from . import _kernel  # numba: compiling/loading the kernels costs seconds, only when running

        self._k = _kernel
        self.dt = check_positive("dt", dt, unit="s")
        if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 10:
            raise ValueError(f"horizon: expected an integer >= 10, got {horizon!r}")
        self.model = model
        self._prm = pack_rig(self.model)
        self._kstep = _kernel.step  # branches on the mount itself
        self._w = np.array(exact_weights(self.model.alpha, int(memory), scheme))
        r, d, self.weight_tol = soe_tail(self.model.alpha, int(memory), int(horizon), scheme)
        self._r, self._d = np.array(r), np.array(d)
        self._Bh = self.model.n * self.model.b * self.dt ** (-self.model.alpha)
        self._init = (check_range("initial_displacement", initial_displacement, -1, 1, unit="m"),
                      check_range("initial_velocity", initial_velocity, -100, 100, unit="m/s"),
                      check_range("xi0", xi0, -1, 1, unit="m"), check_range("vi0", vi0, -100, 100, unit="m/s"))
        self.reset()

    def reset(self) -> None:
        """Back to ``t = 0`` with the initial state and an empty (resting) history."""
        z0, v0, xi0, vi0 = self._init
        K = self._w.size - 1
        self._zz = np.zeros(2 * K)
        self._zz[0] = self._zz[K] = z0
        self._y = np.zeros(self._r.size)
        m = self.model
        Fg, Fr, _, P = rig.spring_force_scalar(z0, *m._spring_args())
        Fs = (Fg + Fr - self._Bh * self._w[0] * z0 - m.k_support * z0 - m.c_inlet * (v0 - vi0)
              + m.F_pre - m.m_plat * m.g)
        # [X, v, Fn, ring position, steps, q, vp, Fm, previous v] (see _kernel.step)
        self._st = np.array([xi0 + z0, v0, Fs, 0.0, 0.0, m.q_static, v0,
                             m.m0 * m.g if m.has_mount else 0.0, v0])
        self._out = np.array([xi0 + z0, v0, z0, Fg, Fr - self._Bh * self._w[0] * z0, 0.0, P])
        if m.has_mount:
            self._out = np.concatenate([self._out, [m.q_static, v0]])
        check_state = rig.check_state
        check_state(m, 0.0, z0, v0)

    def step(self, xi: float, vi: float, u: float = 0.0) -> np.ndarray:
        """Advance one step to ``t + dt`` where the bogie is at ``xi`` (m) moving at ``vi`` (m/s).

        Parameters
        ----------
        xi, vi : float
            Bogie displacement (m) and velocity (m/s) at the END of the step.
        u : float
            Actuator force (N), held over the step.

        Returns
        -------
        numpy.ndarray
            The reused state array ``[X0, v0, z, F_gas, F_rubber, F_friction,
            pressure_abs]`` (plus ``q, vp`` with a compliant mount) at ``t + dt``.
        """
        code = self._kstep(self._prm, self.dt, self._Bh, self._st, self._zz, self._y, self._w,
                           self._r, self._d, float(xi), float(vi), float(u), self._out)
        if code != 0:
            raise rig_error(int(code), int(self._st[4]) + 1, self.dt)
        return self._out

    def kernel_arrays(self) -> dict[str, Any]:
        """The arrays :func:`pneustudy._kernel.step` works on, for compiled loops built on it.

        The active plants (:mod:`pneustudy.active`) advance them in their own compiled loop
        (one call per control period). The arrays are the stepper's own (not copies): a loop
        that advances them advances this stepper.

        Returns
        -------
        dict
            ``prm`` (packed rig, :func:`pneustudy._packing.pack_rig`), ``st`` (step state),
            ``zz`` (ring of ``z``), ``y`` (exponential sums), ``w`` (exact weights), ``r``,
            ``d`` (exponential rates and coefficients), ``Bh`` (``n b h^-a``), ``out`` (the
            output array of :meth:`step`).
        """
        return {"prm": self._prm, "st": self._st, "zz": self._zz, "y": self._y, "w": self._w, "r": self._r,
                "d": self._d, "Bh": self._Bh, "out": self._out}

    @property
    def t(self) -> float:
        """Time of the current state (s)."""
        return self._st[4] * self.dt

    @property
    def X0(self) -> float:
        """Platform displacement (m)."""
        return float(self._out[0])

    @property
    def v0(self) -> float:
        """Platform velocity (m/s)."""
        return float(self._out[1])

    @property
    def z(self) -> float:
        """Deflection ``X0 - Xi`` (m)."""
        return float(self._out[2])

    @property
    def state_fields(self) -> tuple[str, ...]:
        """Names of the entries of :meth:`step`'s output (more with a compliant mount)."""
        return self.MOUNT_STATE_FIELDS if self.model.has_mount else self.STATE_FIELDS

    @property
    def vp(self) -> float:
        """Payload velocity (m/s): the platform's for a rigid mount."""
        return float(self._out[8]) if self.model.has_mount else float(self._out[1])

    @property
    def state(self) -> dict[str, float]:
        """The current state as a dict (a copy)."""
        return dict(zip(self.state_fields, map(float, self._out)))
