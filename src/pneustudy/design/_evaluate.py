"""Evaluating a design: its parameter set, transmissibility (casadi and linear), band mean, peak and constraints."""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from .. import units
from ..params import ParameterSet
from ._constraints import (DISPLAY, SCALE, VARIABLES, N_BAND, N_PEAK, Constraints, as_vector, band_grid, box,
                           load_constraints, peak_grid, reference_design)
from ._problem import PEAK, UNIT_SCALE, cached, geom_factor_np, has_mount, param_vector, spring_terms, theta, T2


def member_sets(base) -> list[ParameterSet]:
    """A set, a set name, or a non-empty sequence of them, as a list of sets."""
    from .. import params as _params

    if isinstance(base, str) and base in _params.families():
        base = list(_params.load_family(base).values())  # a named family: its members
    elif isinstance(base, _params.Family):
        base = list(base.values())
    if isinstance(base, (ParameterSet, str)):
        base = [base]
    out = [_params.load(b) if isinstance(b, str) else b for b in base]
    if not out:
        raise ValueError("base: empty family; give at least one parameter set")
    for b in out:
        if not isinstance(b, ParameterSet):
            raise ValueError(f"base: {b!r} is not a ParameterSet or a set name")
    return out


def paper_design(base: ParameterSet, mass_kg: float, cons: Constraints | None = None) -> dict[str, float]:
    """The paper's spring at payload ``mass_kg``: its geometry at the paper's pressure rule, on support springs.

    The paper sets ``P = P0 + m0 g / A_ef`` (1.2 bar at 10 kg, 2.0 bar at 50 kg, Section
    5.2); the rig's supports carry the rest (the platform and the connector's pull). They
    are springs (the paper has no damper): the softest that carry that preload within
    ``cons.support_travel``, ``k_s = max(rig.support_stiffness, preload / support_travel)``.

    Parameters
    ----------
    base : ParameterSet
        Reference set.
    mass_kg : float
        Payload (kg).
    cons : Constraints, optional
        Default :func:`load_constraints`; its ``support_travel``.
    """
    import casadi as ca

    cons = cons or load_constraints()
    d = reference_design(base)
    d["pressure_abs"] = base.gas.p_atm + mass_kg * units.G / (base.rig.n_springs * base.geometry.A_ef)
    s = spring_terms(ca, ca.DM(as_vector(d)), ca.DM(theta(base, mass_kg, cons.rubber_damping)))
    preload = float(s["share"] * s["W"])
    d["k_support"] = max(base.rig.support_stiffness, preload / cons.support_travel)
    return d


def design_params(base: ParameterSet, design: Mapping[str, float], mass_kg: float,
                  cons: Constraints | None = None) -> ParameterSet:
    """The :class:`~pneustudy.params.ParameterSet` of a design at payload ``mass_kg`` (validated).

    Geometry, pressure and ``rig.support_stiffness`` from ``design``; with
    ``cons.rubber_damping = 1`` the rubber's ``b`` scaled by the geometric factor of Eq 17
    relative to ``base``'s spring. The support preload is implied: the simulator's balanced
    start adds ``spring.static_imbalance``. The damper ``c_support`` is not a field of a set:
    :func:`linear_transmissibility` and :func:`confirm` add it.

    Parameters
    ----------
    base : ParameterSet
        Reference set (rubber, gas, rig).
    design : mapping
        Values of :data:`VARIABLES` (SI).
    mass_kg : float
        Payload (kg).
    cons : Constraints, optional
        Default :func:`load_constraints`.
    """
    cons = cons or load_constraints()
    x = as_vector(design)
    if x[5] > x[2] and x[5] - x[2] <= 1e-6 * x[2]:   # lm = L1 up to the solver's rounding
        x[5] = x[2]
    vals = {"geometry.D1": x[0], "geometry.D2": x[1], "geometry.L1": x[2], "geometry.L2": x[3],
            "geometry.eps2": x[4], "geometry.lm": x[5], "gas.pressure_abs": x[6], "rig.payload": float(mass_kg),
            "rig.support_stiffness": max(0.0, x[7])}
    if cons.rubber_damping:
        g_ = base.geometry
        vals["rubber.b"] = base.rubber.b * geom_factor_np(x[0], x[4], x[3]) / geom_factor_np(g_.D1, g_.eps2, g_.L2)
    return base.with_values(vals, note="design")


def transmissibility(base: ParameterSet, design: Mapping[str, float], mass_kg: float, freq_hz,
                     cons: Constraints | None = None) -> np.ndarray:
    """``|T|`` of a design from the casadi expression (the objective's integrand).

    Equals :func:`linear_transmissibility` (tested).

    Parameters
    ----------
    base : ParameterSet
        Reference set.
    design : mapping
        Values of :data:`VARIABLES` (SI).
    mass_kg : float
        Payload (kg).
    freq_hz : array_like
        Frequencies (Hz), > 0.
    cons : Constraints, optional
        Only ``rubber_damping`` matters here.
    """
    import casadi as ca

    cons = cons or load_constraints()
    f = np.atleast_1d(np.asarray(freq_hz, float))
    x = ca.DM(as_vector(design))
    th = ca.DM(theta(base, mass_kg, cons.rubber_damping))
    mount = has_mount(base, mass_kg)
    return np.array([math.sqrt(float(T2(ca, x, th, 2 * math.pi * fi, mount))) for fi in f])


def linear_transmissibility(base: ParameterSet, design: Mapping[str, float], mass_kg: float, freq_hz,
                            cons: Constraints | None = None) -> np.ndarray:
    """``|T|`` of a design from :mod:`pneustudy.linear`: ``k_eff`` of :func:`design_params` plus ``j w c_support``.

    The rig's bodies are :func:`pneustudy.linear.body_transfer`; with ``c_support = 0``
    this is :func:`pneustudy.linear.transmissibility` of :func:`design_params`.

    Parameters
    ----------
    base, design, mass_kg, freq_hz, cons
        As :func:`transmissibility`.
    """
    from .. import linear

    p = design_params(base, design, mass_kg, cons)
    w = 2 * math.pi * np.atleast_1d(np.asarray(freq_hz, float))
    K = linear.k_eff(p, w) + 1j * w * float(design["c_support"])
    return np.abs(linear.body_transfer(K, p.rig, 1j * w))


def band_transmissibility(base: ParameterSet, design: Mapping[str, float], mass_kg: float,
                          band: tuple[float, float] = (5.0, 100.0), n: int = N_BAND,
                          cons: Constraints | None = None) -> float:
    """Band-averaged ``|T|`` (a ratio): the mean on :func:`band_grid` of :func:`linear_transmissibility`.

    Parameters
    ----------
    base, design, mass_kg, cons
        As :func:`transmissibility`.
    band : (float, float)
        Band (Hz).
    n : int
        Grid points.
    """
    return float(np.mean(linear_transmissibility(base, design, mass_kg, band_grid(band, n), cons)))


def peak_transmissibility(base: ParameterSet, design: Mapping[str, float], mass_kg: float,
                          cons: Constraints | None = None) -> tuple[float, float]:
    """The largest ``|T|`` over ``[cons.peak_f_min, cons.peak_f_max]`` and where (ratio, Hz).

    A dense log grid (20 :data:`N_PEAK` points), then a bounded scalar search around its
    largest point, on :func:`linear_transmissibility`.

    Parameters
    ----------
    base, design, mass_kg, cons
        As :func:`transmissibility`.
    """
    from scipy.optimize import minimize_scalar

    cons = cons or load_constraints()
    f = peak_grid(cons, 20 * N_PEAK)
    T = linear_transmissibility(base, design, mass_kg, f, cons)
    i = int(np.argmax(T))
    lo, hi = math.log(f[max(i - 1, 0)]), math.log(f[min(i + 1, f.size - 1)])
    best = (float(T[i]), float(f[i]))
    if hi > lo:
        r = minimize_scalar(lambda u: -float(linear_transmissibility(base, design, mass_kg, [math.exp(u)], cons)[0]),
                            bounds=(lo, hi), method="bounded", options={"xatol": 1e-9})
        if -r.fun > best[0]:
            best = (float(-r.fun), math.exp(r.x))
    return best


def evaluate_constraints(base, design: Mapping[str, float], mass_kg: float, cons: Constraints | None = None):
    """Every constraint of a design: value of ``g >= 0`` in its own unit, and whether it holds.

    The resonance peak is one row per member, its margin from :func:`peak_transmissibility`
    (exact, not the optimiser's grid); the bounds of the box (envelope, eps2, supports) are
    rows too.

    Parameters
    ----------
    base : ParameterSet, str or sequence of them
        The set, or the family (one row per member for the member constraints).
    design, mass_kg
        As :func:`transmissibility`.
    cons : Constraints, optional
        Default :func:`load_constraints`.

    Returns
    -------
    pandas.DataFrame
        Columns ``constraint``, ``margin`` (>= 0 when met), ``unit``, ``ok``, ``binding``
        (margin within 1e-3 of its scale).
    """
    import casadi as ca
    import pandas as pd

    cons = cons or load_constraints()
    members = member_sets(base)
    x = as_vector(design)
    mounts = tuple(has_mount(b, mass_kg) for b in members)
    F = cached(mounts, 2, 2, cons)
    g = np.array(F["fun_g"](ca.DM(x / SCALE), ca.DM(param_vector(members, mass_kg, cons, (5.0, 100.0), 2, 2)))).ravel()
    rows = []
    def tag(j):
        return "" if len(members) == 1 or j < 0 else f" [{members[j].name}]"

    for (name, unit, j), gi in zip(F["info"], g):
        if name == PEAK[0]:
            continue
        rows.append({"constraint": name + tag(j), "margin": gi, "unit": unit})
    for j, b in enumerate(members):
        T_pk, f_pk = peak_transmissibility(b, design, mass_kg, cons)
        rows.append({"constraint": PEAK[0] + tag(j), "margin": 100.0 * (cons.peak_max - T_pk), "unit": "%"})
    lo, hi = box(members[0], cons)
    for i, v in enumerate(VARIABLES):
        unit, fac = DISPLAY[v]
        if v in ("lm", "pressure_abs"):
            continue
        u = "" if unit == "-" else f" {unit}"
        rows.append({"constraint": f"{v} >= {lo[i] * fac:.4g}{u}", "margin": (x[i] - lo[i]) * fac, "unit": unit})
        rows.append({"constraint": f"{v} <= {hi[i] * fac:.4g}{u}", "margin": (hi[i] - x[i]) * fac, "unit": unit})
    df = pd.DataFrame(rows)
    scale = df["unit"].map(UNIT_SCALE).fillna(1.0)
    df["ok"] = df["margin"] >= -1e-4 * scale
    df["binding"] = df["margin"].abs() <= 1e-3 * scale
    return df

