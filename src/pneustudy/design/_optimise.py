"""The optimiser: IPOPT from several starts, the peak refinement, the elastic problem when nothing is feasible."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from .._validate import check_range
from ..params import ParameterSet
from ._constraints import NV, SCALE, VARIABLES, N_BAND, N_PEAK, Constraints, as_vector, band_grid, box, load_constraints, peak_grid
from ._evaluate import (band_transmissibility, design_params, evaluate_constraints, member_sets, paper_design,
                        peak_transmissibility)
from ._problem import N_LOCAL, UNIT_SCALE, cached, has_mount, param_vector, spring_terms, theta


class DesignInfeasible(RuntimeError):
    """No design meets the constraints; ``constraint`` and ``violation`` say which and by how much."""

    def __init__(self, message: str, constraint: str, violation: float, unit: str):
        super().__init__(message)
        self.constraint = constraint
        self.violation = violation
        self.unit = unit


@dataclass
class DesignResult:
    """Outcome of :func:`optimise` for one payload.

    Attributes
    ----------
    mass_kg : float
        Payload (kg).
    design : dict
        Optimal values of :data:`VARIABLES` (SI).
    band_T : float
        Band-averaged ``|T|`` of the optimum (linear, ratio; the worst member of a family).
    band_T_paper : float
        Same for :func:`paper_design` at this payload.
    T_peak, f_peak : float
        Largest ``|T|`` of the optimum (ratio, worst member) and its frequency (Hz).
    T_peak_paper : float
        Same for the paper's spring.
    band : (float, float)
        Band (Hz).
    params : ParameterSet
        :func:`design_params` of the optimum (first member).
    constraints : pandas.DataFrame
        :func:`evaluate_constraints` of the optimum.
    paper_constraints : pandas.DataFrame
        :func:`evaluate_constraints` of the paper's spring.
    starts : pandas.DataFrame
        One row per start: status, objective, feasible.
    support_share : float
        Share of the moving weight carried by the support springs (first member).
    base : ParameterSet
        The reference set (first member).
    cons : Constraints
        The constraints used.
    members : list of ParameterSet
        The family (one set for a single-set design).
    band_T_members : list of float
        Band-averaged ``|T|`` of the optimum per member.
    """

    mass_kg: float
    design: dict[str, float]
    band_T: float
    band_T_paper: float
    T_peak: float
    f_peak: float
    T_peak_paper: float
    band: tuple[float, float]
    params: ParameterSet
    constraints: Any
    paper_constraints: Any
    starts: Any
    support_share: float
    base: ParameterSet
    cons: Constraints
    members: list = field(default_factory=list)
    band_T_members: list = field(default_factory=list)

    @property
    def constraints_ok(self) -> bool:
        """Whether every constraint holds at the optimum."""
        return bool(self.constraints["ok"].all())

    @property
    def binding(self) -> list[str]:
        """Names of the constraints active at the optimum."""
        return list(self.constraints.loc[self.constraints["binding"], "constraint"])

    @property
    def paper_feasible(self) -> bool:
        """Whether the paper's spring meets every constraint at this payload."""
        return bool(self.paper_constraints["ok"].all())

    @property
    def paper_breaks(self) -> str:
        """The constraints the paper's spring breaks and by how much (``''`` if none)."""
        bad = self.paper_constraints[~self.paper_constraints["ok"]]
        return "; ".join(f"{r.constraint} by {-r.margin:.3g} {r.unit}" for r in bad.itertuples())

    @property
    def improvement(self) -> float:
        """``band_T_paper / band_T`` (a reference only where :attr:`paper_feasible`)."""
        return self.band_T_paper / self.band_T

    @property
    def sag(self) -> float:
        """Static sag (m) for the payload change of the stroke check (first member)."""
        return self._sag(self.constraints)

    @property
    def sag_paper(self) -> float:
        """Same for the paper's spring on its support springs."""
        return self._sag(self.paper_constraints)

    def _sag(self, tab) -> float:
        margin = float(tab.loc[tab["constraint"].str.startswith("static stroke"), "margin"].iloc[0])
        return self.cons.stroke - margin * 1e-3


def _support_share(base: ParameterSet, design: Mapping[str, float], mass_kg: float, cons: Constraints) -> float:
    import casadi as ca

    s = spring_terms(ca, ca.DM(as_vector(design)), ca.DM(theta(base, mass_kg, cons.rubber_damping)))
    return float(s["share"])


def _solver(F, opts):
    import casadi as ca

    return ca.nlpsol("design", "ipopt", {"x": F["z"], "f": F["obj"], "g": F["g"], "p": F["p"]}, opts)


def optimise(mass_kg: float, band: tuple[float, float] = (5.0, 100.0), *,
             base: ParameterSet | str | Sequence[ParameterSet | str] = "flanking",
             cons: Constraints | None = None, starts: int = 6, seed: int = 0, n_grid: int = N_BAND,
             ipopt_options: Mapping[str, Any] | None = None) -> DesignResult:
    """Minimise the band-averaged transmissibility at one payload (module doc).

    Parameters
    ----------
    mass_kg : float
        Payload (kg), in (0, 1000].
    band : (float, float)
        Band (Hz), within [0.5, 200].
    base : ParameterSet, str or sequence of them
        Reference set: rubber, gas, rig and the reference spring (default ``'flanking'``); a
        sequence is a family: every member's constraints hold and the worst member's band
        average is minimised (the box follows the first member's spring).
    cons : Constraints, optional
        Default :func:`load_constraints`.
    starts : int
        Number of IPOPT starts (>= 1): the paper's spring, then seeded uniform draws.
    seed : int
        Seed of the draws.
    n_grid : int
        Points of the band grid.
    ipopt_options : mapping, optional
        Extra IPOPT options.

    Raises
    ------
    DesignInfeasible
        When no start converges to a feasible point; names the constraint and by how much.
    """
    import casadi as ca
    import pandas as pd

    check_range("mass_kg", mass_kg, 0, 1000, lo_open=True, unit="kg")
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 1:
        raise ValueError(f"starts: {starts!r} is out of range; allowed integers >= 1")
    band_grid(band, n_grid)
    members = member_sets(base)
    b0 = members[0]
    cons = cons or load_constraints()
    mounts = tuple(has_mount(b, mass_kg) for b in members)
    F = cached(mounts, n_grid, N_PEAK, cons)
    fl = peak_grid(cons, N_LOCAL + 1)
    local = [np.sqrt(fl[:-1] * fl[1:])] * len(members)   # midpoints until the peak is known
    lo, hi = box(b0, cons)
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 1000,
            "ipopt.tol": 1e-10, "ipopt.acceptable_tol": 1e-8}
    opts.update({f"ipopt.{k}" if not k.startswith("ipopt.") else k: v for k, v in (ipopt_options or {}).items()})
    solver = _solver(F, opts)
    nm = F["nm"]
    ng = F["g"].shape[0]
    tol = 1e-4 * np.array([UNIT_SCALE[u] for _, u, _ in F["info"]])   # evaluate_constraints' 'ok'
    rng = np.random.default_rng(seed)
    paper = paper_design(b0, mass_kg, cons)
    x0s = [np.clip(as_vector(paper), lo, hi)]
    for _ in range(starts - 1):
        x0s.append(lo + (hi - lo) * rng.uniform(size=NV))

    def solve(x0, pvec):
        """One IPOPT run: (worst band mean, x, feasible on the grid, status)."""
        pd_ = ca.DM(pvec)
        z0, lbx, ubx = x0 / SCALE, lo / SCALE, hi / SCALE
        if nm > 1:
            z0 = np.append(z0, np.array(F["fun_band"](ca.DM(z0), pd_)).max())
            lbx, ubx = np.append(lbx, 0.0), np.append(ubx, np.inf)
        sol = solver(x0=z0, lbx=lbx, ubx=ubx, lbg=np.zeros(ng), ubg=np.full(ng, np.inf), p=pvec)
        xopt = np.clip(np.array(sol["x"]).ravel()[:NV] * SCALE, lo, hi)   # IPOPT relaxes bounds by 1e-8
        xd = ca.DM(xopt / SCALE)
        feas = bool(np.all(np.array(F["fun_g"](xd, pd_)).ravel() >= -tol))
        return float(np.array(F["fun_band"](xd, pd_)).max()), xopt, feas, solver.stats()["return_status"]

    pvec = param_vector(members, mass_kg, cons, band, n_grid, N_PEAK, local)
    rows, best = [], None
    for i, x0 in enumerate(x0s):
        fval, xopt, feas, status = solve(x0, pvec)
        rows.append({"start": i, "status": status, "band_T": fval, "feasible": feas,
                     **{v: xopt[j] for j, v in enumerate(VARIABLES)}})
        if feas and (best is None or fval < best[0] - 1e-12):
            best = (fval, xopt)
    # the grid may step over a narrow peak: put N_LOCAL points around each member's exact peak, re-solve
    for k in range(4 if best is not None else 0):
        d = dict(zip(VARIABLES, map(float, best[1])))
        pk = [peak_transmissibility(b, d, mass_kg, cons) for b in members]
        if all(T_ <= cons.peak_max + 1e-7 for T_, _ in pk):
            break
        local = [f_ * np.exp(np.linspace(-0.01, 0.01, N_LOCAL)) for _, f_ in pk]   # f_ itself in the middle
        pvec = param_vector(members, mass_kg, cons, band, n_grid, N_PEAK, local)
        fval, xopt, feas, status = solve(best[1], pvec)
        rows.append({"start": f"peak refinement {k + 1}", "status": status, "band_T": fval, "feasible": feas,
                     **{v: xopt[j] for j, v in enumerate(VARIABLES)}})
        if feas:
            best = (fval, xopt)
    # the paper's spring itself where it is feasible: the optimum is never worse than it
    xp = as_vector(paper)
    paper_tab = evaluate_constraints(members, paper, mass_kg, cons)
    if bool(paper_tab["ok"].all()) and np.all(xp >= lo) and np.all(xp <= hi):
        fp = max(band_transmissibility(b, paper, mass_kg, band, n_grid, cons) for b in members)
        rows.append({"start": "paper's spring", "status": "feasible", "band_T": fp, "feasible": True,
                     **{v: xp[j] for j, v in enumerate(VARIABLES)}})
        if best is None or fp < best[0]:
            best = (fp, xp)
    start_tab = pd.DataFrame(rows)
    if best is None:
        _raise_infeasible(F, members, mass_kg, cons, pvec, lo, hi, x0s[0])
    xopt = best[1]
    d = dict(zip(VARIABLES, map(float, xopt)))
    bT = [band_transmissibility(b, d, mass_kg, band, n_grid, cons) for b in members]
    bP = [band_transmissibility(b, paper, mass_kg, band, n_grid, cons) for b in members]
    pk = [peak_transmissibility(b, d, mass_kg, cons) for b in members]
    jp = int(np.argmax([p_[0] for p_ in pk]))
    return DesignResult(mass_kg=float(mass_kg), design=d, band_T=max(bT), band_T_paper=max(bP),
                        T_peak=pk[jp][0], f_peak=pk[jp][1],
                        T_peak_paper=max(peak_transmissibility(b, paper, mass_kg, cons)[0] for b in members),
                        band=(float(band[0]), float(band[1])), params=design_params(b0, d, mass_kg, cons),
                        constraints=evaluate_constraints(members, d, mass_kg, cons), paper_constraints=paper_tab,
                        starts=start_tab, support_share=_support_share(b0, d, mass_kg, cons), base=b0, cons=cons,
                        members=members, band_T_members=bT)


def _raise_infeasible(F, members, mass_kg, cons, pvec, lo, hi, x0) -> None:
    """Elastic problem: minimise the scaled slacks; raise naming the largest one."""
    import casadi as ca

    info = [r for r in F["info"] if r[0] != "worst-member epigraph"]
    g = F["fun_g"](F["xs"], ca.DM(pvec))
    sl = ca.SX.sym("s", len(info))
    scale = np.array([UNIT_SCALE[u] for _, u, _ in info])
    obj = ca.sum1(sl / ca.DM(scale))
    solver = ca.nlpsol("elastic", "ipopt", {"x": ca.vertcat(F["xs"], sl), "f": obj, "g": g + sl},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 1000})
    g0 = np.array(F["fun_g"](ca.DM(x0 / SCALE), ca.DM(pvec))).ravel()
    sol = solver(x0=np.concatenate([x0 / SCALE, np.maximum(-g0, 0.0) + scale]),
                 lbx=np.concatenate([lo / SCALE, np.zeros(len(info))]),
                 ubx=np.concatenate([hi / SCALE, np.full(len(info), np.inf)]),
                 lbg=np.zeros(len(info)), ubg=np.full(len(info), np.inf))
    s = np.array(sol["x"]).ravel()[NV:]
    k = int(np.argmax(s / scale))
    name, unit, j = info[k]
    if len(members) > 1 and j >= 0:
        name = f"{name} [{members[j].name}]"
    raise DesignInfeasible(f"design: no design at {mass_kg:g} kg meets the constraints; '{name}' must be "
                           f"relaxed by {s[k]:.3g} {unit}", name, float(s[k]), unit)
