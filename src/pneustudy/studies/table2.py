"""Reconciling Table 2: its inconsistencies, candidate explanations, and the regenerated table.

Table 2 of the paper lists 11 transmission rates (simulated and experimental). This module

* quantifies the three inconsistencies of Table 2 with a spring-mass isolator
  (:func:`mass_ratio_check`, :func:`alpha_needed`, :func:`low_frequency_bound`), and the
  best any one-mass rig does on a 10 kg / 50 kg pair of rows (:func:`one_mass_pair_bound`);
* defines candidate models (:data:`CANDIDATES`, each a :class:`pneustudy.calibrate.ModelSpec`
  plus the free parameters it fits) and fits and compares them (:func:`compare`);
* regenerates Table 2 for any parameter set (:func:`table2_frame`) and draws the parity plot
  (:func:`parity_plot`).

Candidates (all keep Table 1 geometry and the gas model; all fit the rubber's ``alpha``,
``b`` and wall thickness):

``paper``
    The paper's model linearised (:mod:`pneustudy.linear`), free ``alpha``, ``b``, thickness.
``mass``
    The payload is not the moving mass: ``m_moving = platform_mass + c * payload`` with the
    platform mass and the coupling fraction ``c`` free.
``parallel``
    A parallel flanking path between bogie and platform: support-spring stiffness
    ``rig.support_stiffness`` and a viscous dashpot ``c_par`` (N s/m) added to ``k_eff``.
``two_mass`` / ``two_mass_phys``
    The payload sits on a compliant mount (stiffness ``k_c = rig.mount_stiffness``, damping
    ratio ``zeta_c = rig.mount_damping_ratio``) on a platform of mass ``platform_mass``; the
    sensor is on the platform. Below the mount resonance the payload moves with the platform,
    above it the platform alone moves, which makes T at 40-100 Hz nearly independent of the
    payload. The model is :mod:`pneustudy.linear` itself (the mount is a field of
    :class:`~pneustudy.params.Rig`, so the nonlinear simulator runs the same model).
    ``two_mass`` fits inside the physical bounds, ``two_mass_phys`` inside the plausible
    ranges (:data:`PLAUSIBLE`).
``floor``
    A measurement floor (sensor noise or cross-talk, uncorrelated with the platform motion):
    ``T_meas = sqrt(T^2 + T_fl(f)^2)``, ``T_fl = T_fl40 (f / 40 Hz)^(-beta)``.
``friction``
    Coulomb friction of the two linear bearings acting on the *relative* velocity (the guide
    rods move with the bogie), ``F = 2 mu m0 g``, by its describing function
    (equivalent viscous damping ``4 F / (pi w Z)`` at relative amplitude ``Z``, solved by
    fixed-point iteration), with the source amplitude read as a velocity-limited exciter:
    ``Y(f) = min(5 mm, V_max / w)``, ``V_max`` = the mean of the quoted 40/100 Hz source
    maxima (1.462, 1.475 m/s).
``friction_5mm``
    The same with the printed 5 mm amplitude at every frequency (the other amplitude reading).
``h0_slack``
    An amplitude-dependent nonlinearity on top of the adopted set: the rubber's activation
    length ``h0`` near ``L2`` makes the connector go slack (no elastic force, Eq 21 as read in
    :mod:`pneustudy.rig`) on large compression strokes, which softens the spring on the
    large-stroke rows only. Fitted with the nonlinear simulator (:data:`NONLINEAR`), free
    ``rubber.h0`` and the bearing friction ``rig.friction``; slow (minutes), so
    :func:`compare` leaves it out unless asked for.

The new model ingredients (coupling fraction, floor, parallel dashpot, relative friction) are
:mod:`pneustudy.mechanisms`, not :mod:`pneustudy.linear`, whose ``T`` is mass, stiffness and
the payload mount only. The study is split by concept: the candidate registry and predictors,
the consistency checks, the fits (with :func:`adopt`), the regenerated table and the plot;
every name is importable from here.

The nonlinear Table 2 (:data:`NONLINEAR`, ``table2_frame(..., model="nonlinear")``) drives
each row as the experiments chapter does: the measured source peak velocity at 40 and
100 Hz (1.462 and 1.475 m/s, ``data/paper/experiments.csv``), the printed 5 mm amplitude at
3, 7 and 10 Hz, where the paper quotes no source velocity.
"""

from __future__ import annotations

from ._t2_candidates import (AMPLITUDE_PRINTED, BASE_BOUNDS, BASE_FREE, CANDIDATES, NONLINEAR, PLAUSIBLE, Candidate,
                             candidate, row_excitation, source_vmax)
from ._t2_family import family_summary
from ._t2_checks import alpha_needed, low_frequency_bound, mass_ratio_check, one_mass_pair_bound
from ._t2_fitting import ADOPTED, adopt, compare, fit_candidate, h0_profile, plausibility
from ._t2_frame import TABLE2_COLUMNS, set_model, table2_frame
from ._t2_plot import parity_plot

__all__ = [
    "set_model",
    "Candidate",
    "CANDIDATES",
    "NONLINEAR",
    "PLAUSIBLE",
    "TABLE2_COLUMNS",
    "ADOPTED",
    "AMPLITUDE_PRINTED",
    "BASE_BOUNDS",
    "BASE_FREE",
    "mass_ratio_check",
    "alpha_needed",
    "low_frequency_bound",
    "one_mass_pair_bound",
    "family_summary",
    "fit_candidate",
    "compare",
    "h0_profile",
    "plausibility",
    "table2_frame",
    "parity_plot",
    "source_vmax",
    "candidate",
    "row_excitation",
    "adopt",
]
