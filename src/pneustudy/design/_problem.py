"""The design problem in casadi: the spring and supports, ``|T|^2``, the inequalities and the NLP's functions."""

from __future__ import annotations

import math
import warnings
from types import SimpleNamespace
from typing import Any

import numpy as np

from .. import laws, units
from ..params import ParameterSet
from . import N_LOCAL
from ._constraints import NV, SCALE, Constraints, band_grid, peak_grid


NTH = 13   # length of theta


def theta(base: ParameterSet, mass_kg: float, rubber_damping: float) -> np.ndarray:
    """Fixed parameters of the design problem for one set (SI)."""
    r, g_, rg = base.rubber, base.geometry, base.rig
    G_ref = geom_factor_np(g_.D1, g_.eps2, g_.L2)
    b_per_G = r.b / G_ref if rubber_damping else 0.0
    b_fixed = 0.0 if rubber_damping else r.b
    kc = rg.mount_stiffness if mass_kg > 0 else 0.0
    cc = 2.0 * rg.mount_damping_ratio * math.sqrt(kc * mass_kg) if kc > 0 else 0.0
    return np.array([mass_kg, rg.platform_mass, kc, cc, base.gas.polytropic_index, base.gas.p_atm,
                     r.E * r.thickness, r.alpha, r.h0, b_fixed, b_per_G, rg.n_springs, units.G])


def geom_factor(D1, eps2, H):
    """Geometric factor ``G`` of Eq 17, ``k_x = E delta G``: the stiffness (:mod:`pneustudy.laws`)
    of a wall of unit modulus and thickness at ``H``, active (floats or casadi symbols)."""
    dm = eps2 * D1
    return -laws.rubber_elastic_dz(H, laws.rubber_constant(1.0, 1.0, eps2, dm), laws.rubber_c2(D1, dm), 0.0 * H)


def geom_factor_np(D1: float, eps2: float, H: float) -> float:
    """:func:`geom_factor` on floats."""
    return float(geom_factor(D1, eps2, H))


def spring_terms(ca, x, th):
    """Casadi expressions of the spring and supports at ``H = L2``: a dict of SI quantities
    (Eq 6, 10, 11, 17, 21, 25).

    The forces and stiffnesses are the laws of :mod:`pneustudy.laws` on casadi symbols."""
    D1, D2, L1, L2, e2, lm, P, k_s, c_s = (x[i] for i in range(NV))
    m0, Mp, kc, cc, lam, P0, Ed, a, h0, b_fixed, b_per_G, n, g = (th[i] for i in range(NTH))
    A = math.pi * D1**2 / 4.0
    dm = e2 * D1
    shape = 1.0 + e2 + e2**2
    slope = A * shape / 3.0                                   # dV/dH (Eq 6)
    V_con = math.pi / 4.0 * (D1**2 * L1 + D2**2 * L2 - dm**2 * lm)   # Eq 3
    V = V_con + slope * L2                                    # Eq 6 at H = L2
    with warnings.catch_warnings():
        # numpy ufuncs of pneustudy.laws on casadi symbols: casadi's numpy mode announces itself
        warnings.filterwarnings("ignore", message="(?s).*numpy function was called on a casadi value",
                                category=FutureWarning)
        kg = -laws.gas_force_dz(P, V, lam, slope, A)             # Eq 11 (corrected)
        kg_iso = -laws.gas_force_dz(P, V, 1.0, slope, A)         # lambda = 1
        c2 = laws.rubber_c2(D1, dm)
        C = laws.rubber_constant(Ed, 1.0, e2, dm)                # Ed = E delta
        G = geom_factor(D1, e2, L2)
        kx = -laws.rubber_elastic_dz(L2, C, c2, h0)              # Eq 17 (corrected), Eq 21
        F_rub = laws.rubber_elastic_force(L2, C, c2, h0)
        F_gas = laws.gas_force(P, P0, A)
    b = n * (b_fixed + b_per_G * G)
    W = (m0 + Mp) * g
    share = 1.0 - n * (F_gas + F_rub) / W
    k = n * (kg + kx) + k_s
    k_iso = n * (kg_iso + kx) + k_s
    return {"A": A, "V": V, "V_con": V_con, "slope": slope, "kg": kg, "kg_iso": kg_iso, "kx": kx,
            "F_rub": F_rub, "b": b, "k": k, "k_iso": k_iso, "share": share, "W": W, "k_s": k_s, "c_s": c_s}


def T2(ca, x, th, w, mount: bool):
    """``|T(j w)|^2`` of one member: :func:`pneustudy.linear.body_transfer` in real arithmetic
    (:class:`pneustudy.linear.RealPair` on casadi symbols), the spring impedance from
    :func:`spring_terms` plus the support damper."""
    from .. import linear  # lazily: python-control is imported only when a problem is built
    s = spring_terms(ca, x, th)
    m0, Mp, kc, cc, a = th[0], th[1], th[2], th[3], th[7]
    wa = w**a
    K = linear.RealPair(s["k"] + s["b"] * wa * ca.cos(a * math.pi / 2.0),
                        s["b"] * wa * ca.sin(a * math.pi / 2.0) + w * s["c_s"])
    bodies = SimpleNamespace(has_mount=mount, moving_mass=m0 + Mp, platform_mass=Mp, payload=m0,
                             mount_stiffness=kc, mount_damping=cc)
    return linear.body_transfer(K, bodies, linear.RealPair(0.0, w)).abs2()


def has_mount(base: ParameterSet, mass_kg: float) -> bool:
    return base.rig.mount_stiffness > 0 and mass_kg > 0


#: Inequalities ``g >= 0`` shared by every member: name, unit, display factor.
G_GEOM = [
    ("clearance", "mm", 1e3), ("volume over the working stroke", "-", 1.0),
    ("upper end stop (L1 >= working stroke)", "mm", 1e3), ("lm <= L1", "mm", 1e3),
    ("pressure >= pressure_min", "bar", 1e-5), ("pressure <= pressure_max", "bar", 1e-5),
]
#: Inequalities of each member (the resonance-peak row stands for the N_PEAK grid rows).
G_MEMBER = [
    ("static stroke", "mm", 1e3), ("connector taut over the working stroke", "mm", 1e3),
    ("support share >= support_share_min", "-", 1.0), ("support share <= support_share_max", "-", 1.0),
    ("support preload <= k_s x support_travel", "N", 1.0),
]
PEAK = ("resonance peak", "%", 100.0)
#: Slack scale (display units) of the elastic problem and of the ``ok``/``binding`` tolerances.
UNIT_SCALE = {"mm": 1.0, "bar": 0.01, "-": 0.01, "N": 0.1, "%": 1.0}


def geom_exprs(ca, x, cons: Constraints):
    """Member-independent inequalities, display units (:data:`G_GEOM`)."""
    D1, D2, L1, L2, e2, lm, P = (x[i] for i in range(7))
    A = math.pi * D1**2 / 4.0
    slope = A * (1.0 + e2 + e2**2) / 3.0
    V = math.pi / 4.0 * (D1**2 * L1 + D2**2 * L2 - (e2 * D1)**2 * lm) + slope * L2
    ws = cons.working_stroke
    g_ = [D2 - D1 - 2.0 * cons.clearance, (V - slope * ws) / V - cons.min_volume, L1 - ws, L1 - lm,
          P - cons.pressure_min, cons.pressure_max - P]
    return [gi * fac for gi, (_, _, fac) in zip(g_, G_GEOM)]


def member_exprs(ca, x, th, cons: Constraints, w_peak, mount: bool):
    """Inequalities of one member, display units: :data:`G_MEMBER`, then one peak row per
    frequency of ``w_peak``."""
    s = spring_terms(ca, x, th)
    L2 = x[3]
    m0, h0, g = th[0], th[8], th[12]
    sag = cons.payload_change * m0 * g / s["k_iso"]
    g_ = [cons.stroke - sag, L2 - cons.working_stroke - h0, s["share"] - cons.support_share_min,
          cons.support_share_max - s["share"], s["k_s"] * cons.support_travel - s["share"] * s["W"]]
    out = [gi * fac for gi, (_, _, fac) in zip(g_, G_MEMBER)]
    for i in range(w_peak.shape[0]):
        out.append(PEAK[2] * (cons.peak_max - ca.sqrt(T2(ca, x, th, w_peak[i], mount))))
    return out


def band_expr(ca, x, th, w, mount: bool):
    n = w.shape[0]
    return sum(ca.sqrt(T2(ca, x, th, w[i], mount)) for i in range(n)) / n


def functions(mounts: tuple[bool, ...], n_grid: int, n_peak: int, cons: Constraints):
    """Casadi objects of the problem for members with these mount flags: the decision vector
    (with the epigraph variable for a family), parameters (each member's theta, the band grid,
    each member's peak grid of ``n_peak`` points), objective, constraints, their row info, and
    functions of the constraints and of the members' band means."""
    import casadi as ca

    nm = len(mounts)
    xs = ca.SX.sym("x", NV)
    x = xs * ca.DM(SCALE)
    ths = [ca.SX.sym(f"theta{j}", NTH) for j in range(nm)]
    w = ca.SX.sym("w", n_grid)
    wps = [ca.SX.sym(f"wp{j}", n_peak) for j in range(nm)]
    bands = [band_expr(ca, x, ths[j], w, mounts[j]) for j in range(nm)]
    g = geom_exprs(ca, x, cons)
    info = [(n_, u, -1) for n_, u, _ in G_GEOM]
    for j in range(nm):
        g += member_exprs(ca, x, ths[j], cons, wps[j], mounts[j])
        info += [(n_, u, j) for n_, u, _ in G_MEMBER] + [(PEAK[0], PEAK[1], j)] * n_peak
    n_g = len(g)
    if nm == 1:
        z, obj = xs, bands[0]
    else:   # worst member: min t subject to band_j <= t
        t = ca.SX.sym("t")
        z, obj = ca.vertcat(xs, t), t
        g += [100.0 * (t - bj) for bj in bands]
    p = ca.vertcat(*ths, w, *wps)
    fun_g = ca.Function("g", [xs, p], [ca.vertcat(*g[:n_g])])
    fun_band = ca.Function("band", [xs, p], [ca.vertcat(*bands)])
    return {"z": z, "p": p, "obj": obj, "g": ca.vertcat(*g), "info": info, "fun_g": fun_g,
            "fun_band": fun_band, "xs": xs, "nm": nm}


FUN_CACHE: dict[tuple, Any] = {}


def cached(mounts: tuple[bool, ...], n_grid: int, n_peak: int, cons: Constraints):
    key = (mounts, n_grid, n_peak, cons)
    if key not in FUN_CACHE:
        FUN_CACHE[key] = functions(mounts, n_grid, n_peak, cons)
    return FUN_CACHE[key]


# --------------------------------------------------------------------------------------------
# numeric helpers
# --------------------------------------------------------------------------------------------



def param_vector(members, mass_kg, cons, band, n_grid, n_peak, local=None) -> np.ndarray:
    """Parameter vector of :func:`functions`: thetas, band grid, each member's peak grid (rad/s)
    -- ``n_peak`` points, the last ``N_LOCAL`` of them ``local[j]`` when given."""
    th = [theta(b, mass_kg, cons.rubber_damping) for b in members]
    peaks = []
    for j in range(len(members)):
        if local is None:
            peaks.append(peak_grid(cons, n_peak))
        else:
            peaks.append(np.concatenate([peak_grid(cons, n_peak - N_LOCAL), local[j]]))
    return np.concatenate(th + [2 * math.pi * band_grid(band, n_grid)] + [2 * math.pi * f for f in peaks])

