"""Linear design models of the actuated plants (private module).

The design model is the rig's linearisation (:func:`pneustudy.linear.plant_model`, on the
plant's rig) interconnected with the actuator's linear block
(:meth:`pneustudy.actuators.Actuator.linear_block`) and a leaky integrator of the measured
bogie acceleration, then discretised (zero-order hold) with the loop's delay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import linear
from .._validate import check_positive
from ._plants import Plant, filter_zpk

#: Design-model names of the states of :func:`pneustudy.linear.plant_model`.
_RIG_STATE = {"z": "z", "v": "v0", "q": "q", "v_p": "vp"}


@dataclass(frozen=True)
class DesignModel:
    """Discrete-time linear model of a plant for controller design, with the loop's delay.

    States (``names``): relative displacement ``z = X0 - Xi`` (m), absolute platform velocity
    ``v0`` (m/s), the fractional filter states ``xf*``, with a compliant mount the mount
    deflection ``q`` (m) and the payload velocity ``vp`` (m/s), the actuator state(s)
    (``ua``, N, for the force plant; ``dP``, Pa, and ``md``, kg/s, for the valve), the bogie
    velocity ``vi`` (m/s; integrated from the measured bogie acceleration with a slow leak,
    which makes the absolute velocities observable) and, with a one-sample delay, the
    previous command ``uprev``. ``x+ = A x + B u + G ai`` with ``ai`` the measured bogie
    acceleration (held over the sample). Output rows ``c`` (``y = c @ x``) are in ``out``.

    Attributes
    ----------
    A, B, G : numpy.ndarray
        Discrete dynamics; ``B`` and ``G`` are ``(nx, 1)``.
    names : tuple of str
        State names.
    out : dict of str to numpy.ndarray
        Output rows: ``'a0'`` (m/s^2), ``'z'`` (m), ``'p'`` (Pa, deviation from ``P_eq``),
        ``'v0'``, ``'vi'``, ``'w'`` (``z'``, m/s), ``'force'`` (actuator force on the platform,
        N) and, with a compliant mount, ``'vp'`` (payload velocity) and ``'ap'`` (payload
        acceleration).
    Ts : float
        Sample period (s).
    delay : int
        Input delay in samples (0 or 1) included in ``A, B``.
    cont : tuple of numpy.ndarray
        Continuous ``(Ac, Bc, Gc)`` of the states before ``uprev``.
    npx : int
        Number of physical plant states (before ``vi``); the last one is the actuator's.
    """

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    names: tuple[str, ...]
    out: dict
    Ts: float
    delay: int
    cont: tuple
    npx: int

    @property
    def nx(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    def index(self, name: str) -> int:
        """Index of the state ``name``.

        Parameters
        ----------
        name : str
            A state name from ``names``.
        """
        return self.names.index(name)


def design_model(plant: Plant, *, order: int = 2, band: tuple[float, float] = (1.0, 6.0e3),
                 delay: int | None = None, leak_hz: float = 0.1) -> DesignModel:
    """Linearise the plant at equilibrium and discretise it (ZOH) for controller design.

    The continuous model is ``control.interconnect`` of three blocks, with the input ``u``
    applied to the actuator and the measured bogie acceleration ``ai``:

    * the rig, :func:`pneustudy.linear.plant_model` of ``plant.rig`` (inputs bogie velocity
      ``v_b`` and force ``F``; states ``z = X0 - Xi``, ``v0``, the Oustaloup filter ``xf*`` of
      ``order`` on ``band``, and ``q``, ``vp`` with a compliant mount), with the gas stiffness
      of the sealed chambers when the actuator keeps them sealed (``actuator.sealed``);
    * the actuator's block (:meth:`pneustudy.actuators.Actuator.linear_block`: inputs ``u``,
      ``z``, ``w = z'``; outputs ``F`` and the chamber pressure ``p``);
    * the bogie velocity ``vi' = ai - 2 pi leak_hz vi`` (``v_b = vi``): the leak stands for the
      high-pass that any integration of a real accelerometer needs.

    With ``delay = 1`` the state ``uprev`` holds the command that acts during the sample.

    Parameters
    ----------
    plant : Plant
        The actuated plant.
    order : int
        Oustaloup order of the design model (``2 order + 1`` filter states; none for
        ``alpha = 1``).
    band : tuple of float
        Oustaloup band (rad/s).
    delay : int, optional
        Input delay in samples, 0 or 1; default the plant's ``sensors.delay_steps``.
    leak_hz : float
        Corner of the leak of the bogie velocity (Hz).

    Returns
    -------
    DesignModel
    """
    delay = plant.sensors.delay_steps if delay is None else delay
    if delay not in (0, 1):
        raise ValueError(f"delay: {delay!r} is not allowed for design models; allowed 0, 1")
    check_positive("leak_hz", leak_hz, unit="Hz")
    filter_zpk(plant.alpha, order, band)  # the band's and order's checks
    sysc, names, npx = _continuous(plant, order, band, leak_hz)
    Ac, Bc, Gc = sysc.A, sysc.B[:, 0], sysc.B[:, 1]
    nc = Ac.shape[0]
    import control

    sysd = control.sample_system(control.ss(Ac, sysc.B, np.eye(nc), 0.0), plant.Ts, method="zoh")
    n = nc + delay
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    G = np.zeros((n, 1))
    A[:nc, :nc] = sysd.A
    G[:nc, 0] = sysd.B[:, 1]
    if delay:
        A[:nc, nc] = sysd.B[:, 0]
        B[nc, 0] = 1.0
        names = names + ["uprev"]
    else:
        B[:nc, 0] = sysd.B[:, 0]
    rows = {lab: np.pad(sysc.C[i], (0, delay)) for i, lab in enumerate(sysc.output_labels)}
    out = {"a0": rows["acc"], "z": rows["z"], "v0": rows["v"], "vi": rows["v_b"], "w": rows["w"],
           "p": rows["p"], "force": rows["F"]}
    if plant.has_mount:
        out["vp"] = rows["v_p"]
        out["ap"] = np.pad(Ac[names.index("vp")], (0, delay))
    return DesignModel(A=A, B=B, G=G, names=tuple(names), out=out, Ts=plant.Ts, delay=delay,
                       cont=(Ac, Bc, Gc), npx=npx)


def _continuous(plant: Plant, order: int, band: tuple[float, float], leak_hz: float):
    """The interconnected continuous model (inputs ``u``, ``ai``), its state names and ``npx``."""
    import control

    act = plant.actuator
    rig = linear.plant_model(plant.rig, order=order, w_low=band[0], w_high=band[1], gas=act.sealed,
                             scaled_filter=False)
    rig = control.ss(rig.A, rig.B, rig.C, rig.D, inputs=rig.input_labels, outputs=rig.output_labels,
                     states=rig.state_labels, name="rig")
    block = act.linear_block(plant.rig)
    wl = 2 * math.pi * leak_hz
    bogie = control.ss([[-wl]], [[1.0]], [[1.0]], [[0.0]], inputs=["ai"], outputs=["v_b"], states=["vi"],
                       name="bogie")
    rate = control.summing_junction(inputs=["v", "-v_b"], output="w", name="rate")
    outputs = ["acc", "z", "p", "v", "v_b", "w", "F"] + (["v_p"] if plant.has_mount else [])
    sysc = control.interconnect([rig, block, bogie, rate], inplist=["u", "ai"], outlist=outputs,
                                inputs=["u", "ai"], outputs=outputs)
    if np.any(sysc.D):
        raise RuntimeError("design model: an output with a direct feedthrough of u or ai")  # pragma: no cover
    names = [_RIG_STATE.get(s, s.replace("xi", "xf")) for s in rig.state_labels] + list(act.states) + ["vi"]
    return sysc, names, rig.nstates + len(act.states)


def _cascade(zeros: np.ndarray, poles: np.ndarray, gain: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Cascade realisation of ``gain prod (s - z_i)/(s - p_i)`` (real roots), slow sections first.

    Section ``i``: ``x_i' = p_i x_i + e_i``, ``y_i = (p_i - z_i) x_i + e_i``, ``e_1 = gain e``,
    ``e_{i+1} = y_i``; the output is ``y_N``. Returns ``(A, B, C, D)`` with 1-D ``B``, ``C``.
    """
    idx = np.argsort(poles)[::-1]
    z, p = zeros[idx], poles[idx]
    n = len(p)
    A = np.zeros((n, n))
    B = np.zeros(n)
    # e_i = gain e + sum_{j<i} (p_j - z_j) x_j
    d = p - z
    for i in range(n):
        A[i, i] = p[i]
        A[i, :i] = d[:i]
        B[i] = gain
    C = d.copy()
    return A, B, C, float(gain)


def cascade_filter(plant: Plant, *, order: int | None = None, band: tuple[float, float] | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Continuous ``(A, B, C, D)`` of the plant's Oustaloup filter (``s^(a-1)`` on ``z'``, ``s^a`` on ``z``).

    Parameters
    ----------
    plant : Plant
    order, band : optional
        Default: the plant's truth order and band.
    """
    zf, pf, gf = filter_zpk(plant.alpha, plant.truth_order if order is None else order,
                             plant.truth_band if band is None else band)
    return _cascade(zf, pf, gf)
