"""Design optimisation of the passive spring with casadi and IPOPT.

:func:`optimise` chooses the geometry (``D1, D2, L1, L2, eps2, lm``), the chamber pressure
and the rig's supports -- a spring of stiffness ``k_s`` and a viscous damper ``c_s`` between
bogie and platform, the parallel path ``-k_s z - c_s z'`` of Eq 25 (:mod:`pneustudy.rig`:
``rig.support_stiffness``, the linear damping on ``z'``) -- to minimise the **band-averaged
transmissibility**, the mean of ``|T|`` on a log-spaced grid over a band (default 5-100 Hz),
for one payload, under the constraints of :class:`Constraints` (read from
``data/design/constraints.toml``, one note per value):

* envelope: ``D1, D2, L1, L2`` within the reference spring's values ``x (1 -+ envelope)``,
  ``eps2_min <= eps2 <= eps2_max``, ``0 <= lm <= L1``; ``support_stiffness_min <= k_s <=
  support_stiffness_max``, ``0 <= c_s <= support_damping_max``;
* the connector fits the bogie: ``D2 - D1 >= 2 clearance``;
* static equilibrium at ``H = L2``: ``n ((P - P0) A_ef + F_rub(L2)) + s W = W`` with the
  moving weight ``W = (m0 + M_p) g`` (Eq 10, 21); the support share ``s`` in
  ``[support_share_min, support_share_max]``, and the supports are springs: their preload
  ``s W`` is at most ``k_s support_travel`` (a spring carries a load only by being
  compressed, so carrying weight on the supports costs stiffness);
* static stroke: a payload change of ``payload_change m0`` sags the platform by
  ``payload_change m0 g / k_iso <= stroke``, with ``k_iso = n (k_g,iso + k_x) + k_s`` the
  static stiffness with isothermal gas (Eq 11 with ``lambda = 1``, Eq 17, Eq 27);
* resonance peak: ``|T| <= peak_max`` on a log grid of :data:`N_PEAK` frequencies over
  ``[peak_f_min, peak_f_max]`` (the suspension resonance below the band included);
* chamber volume positive over the working stroke: ``V(L2 - working_stroke) >= min_volume
  V(L2)`` (Eq 6), the upper end stop ``L1 >= working_stroke`` and the connector taut over it,
  ``L2 - working_stroke >= h0`` (Eq 21), so that the linear model stays valid;
* pressure ``pressure_min <= P <= pressure_max`` (absolute).

The transmissibility is the **exact fractional frequency response** of
:mod:`pneustudy.linear` with the support damper added, ``K = k + b_n (j w)^a + j w c_s``,
written in real arithmetic for casadi so that IPOPT gets exact derivatives: ``(j w)^a = w^a
cos(a pi/2) + j w^a sin(a pi/2)``, and ``|T|^2`` from the real and imaginary parts of ``K``
and, with a compliant payload mount, of ``T = K (Z_c - m w^2) / ((K - M_p w^2)(Z_c - m w^2) -
m w^2 Z_c)``. The stiffnesses ``k_g`` (Eq 11, corrected), ``k_x`` (Eq 17, corrected) and the
volume (Eq 6) are the laws of :mod:`pneustudy.laws`; a test checks that
:func:`transmissibility` (this casadi expression) equals :func:`linear_transmissibility`
(:func:`pneustudy.linear.k_eff` of :func:`design_params` plus ``j w c_s`` through
:func:`pneustudy.linear.body_transfer`, and :func:`pneustudy.linear.transmissibility`
itself when ``c_s = 0``) to 1e-9 at random points. With ``rubber_damping = 1`` the connector's
damping coefficient scales with the geometric factor of its elastic stiffness (a fractional
Kelvin-Voigt rubber ``sigma = E eps + eta D^a eps`` in the same connector: ``b / k_x`` is a
material constant), so that a smaller connector is also a less damped one.

**A family of sets** (``base`` a list of sets or names): the geometry, pressure and supports
are shared, every member must meet its constraints, and the objective is the worst member's
band average (an epigraph variable ``t >= band_T_j``).

**Starts**: the paper's spring (:func:`paper_design`, clipped into the box), then seeded
uniform draws in the box; the best converged feasible optimum wins. Where the paper's spring
is feasible it is also a candidate, so the optimum is never worse than it. :func:`confirm`
re-evaluates designs with the nonlinear simulator (:func:`pneustudy.simulate.sweep`, the
damper as its ``inlet_damping``, the same ``-c z'`` term of Eq 25) on the same band grid.
When no start is feasible, :func:`optimise` solves the elastic problem (every inequality
relaxed by a slack in its own units, the scaled sum of slacks minimised) and raises
:class:`DesignInfeasible` naming the constraint that must be relaxed most and by how much.

Examples
--------
>>> from pneustudy import design
>>> res = design.optimise(10.0, starts=2)                         # doctest: +SKIP
>>> res.band_T, res.T_peak, res.constraints_ok, res.paper_breaks   # doctest: +SKIP
"""

from __future__ import annotations

from .._api import adopt

#: The decision variables, SI: m, m, m, m, -, m, Pa (absolute), N/m, N s/m.
VARIABLES = ("D1", "D2", "L1", "L2", "eps2", "lm", "pressure_abs", "k_support", "c_support")
#: Number of points of the band grid (log-spaced, both ends included).
N_BAND = 40
#: Number of points of the resonance-peak grid (log-spaced over ``[peak_f_min, peak_f_max]``).
N_PEAK = 300
#: Extra peak-grid points per member, placed around the design's exact peak by :func:`optimise`.
N_LOCAL = 25
#: Columns of :func:`results_frame` (and of ``pneustudy design``).
COLUMNS = ["mass_kg", "band_T_paper_pct", "paper_feasible", "paper_breaks", "band_T_opt_pct",
           "band_T_opt_nonlinear_pct", "T_peak_pct", "D1_mm", "D2_mm", "L1_mm", "L2_mm", "eps2", "lm_mm",
           "pressure_bar", "k_support_N_mm", "c_support_Ns_m", "constraints_ok"]
#: Extra columns of :func:`results_frame` with ``details=True``.
DETAIL_COLUMNS = ["improvement", "T_peak_paper_pct", "sag_paper_mm", "f_peak_hz", "support_share", "sag_mm",
                  "binding"]

# the constants above come first: the submodules import them from the package
from . import _constraints  # noqa: E402
from ._constraints import (CONSTRAINTS_FILE, Constraints, band_grid, load_constraints, peak_grid,  # noqa: E402
                           reference_design)
from ._evaluate import (band_transmissibility, design_params, evaluate_constraints,  # noqa: E402
                        linear_transmissibility, paper_design, peak_transmissibility, transmissibility)
from ._optimise import DesignInfeasible, DesignResult, optimise  # noqa: E402
from ._report import confirm, results_frame  # noqa: E402

__all__ = ["Constraints", "DesignResult", "DesignInfeasible", "VARIABLES", "CONSTRAINTS_FILE",
           "load_constraints", "band_grid", "peak_grid", "reference_design", "design_params",
           "transmissibility", "linear_transmissibility", "band_transmissibility", "peak_transmissibility",
           "evaluate_constraints", "optimise", "confirm", "paper_design", "results_frame", "COLUMNS",
           "DETAIL_COLUMNS", "N_BAND", "N_PEAK"]

# the fields of the constraints file and the bounds of the variables, under their former names
_CFIELDS = _constraints.CFIELDS
_box = _constraints.box

adopt(globals())
