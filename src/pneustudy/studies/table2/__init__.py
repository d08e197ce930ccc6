"""Reconciling Table 2: its inconsistencies, candidate explanations, and the regenerated table.

Table 2 of the paper lists 11 transmission rates (simulated and experimental). This package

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
    An amplitude-dependent nonlinearity on top of the set ``two_mass_phys``: the rubber's activation
    length ``h0`` near ``L2`` makes the connector go slack (no elastic force, Eq 21 as read in
    :mod:`pneustudy.rig`) on large compression strokes, which softens the spring on the
    large-stroke rows only. Fitted with the nonlinear simulator (:data:`NONLINEAR`), free
    ``rubber.h0`` and the bearing friction ``rig.friction``; slow (minutes), so
    :func:`compare` leaves it out unless asked for.

The physics of every candidate is :mod:`pneustudy.mechanisms`, not :mod:`pneustudy.linear`,
whose ``T`` is mass, stiffness and the payload mount only. The package is split by concept:
the one registry of candidates and readings (``_registry``), the consistency checks
(``_checks``), the fits (``_fitting``), the statistics of the model selection (``_stats``: LOO,
LOFO, gates, profile, the rule and its ties), the stored candidates table (``_store``), the
regenerated table (``_frame``), the family of hypotheses (``_family``) and the plot (``_plot``);
every public name is importable from here. Writing a parameter set is the command's job
(``pneustudy table2 --adopt KEY``, :mod:`pneustudy.commands.table2`).

The nonlinear Table 2 (:data:`NONLINEAR`, ``table2_frame(..., model="nonlinear")``) drives
each row as the experiments chapter does: the measured source peak velocity at 40 and
100 Hz (1.462 and 1.475 m/s, ``data/paper/experiments.csv``), the printed 5 mm amplitude at
3, 7 and 10 Hz, where the paper quotes no source velocity.
"""

from __future__ import annotations

from ...mechanisms import AMPLITUDE_PRINTED, row_excitation, source_vmax
from ...calibrate import NONLINEAR
from ._checks import (alpha_needed, low_frequency_bound, low_frequency_bound_paper, mass_ratio_check,
                      one_mass_pair_bound, sdof_transient_pct)
from ._family import describe_set, family_summary, floor_size, protocol_assumption
from ._fitting import ADOPTED, compare, fit_candidate, h0_profile, plausibility
from ._frame import FLOOR_LF_MODELS, TABLE2_COLUMNS, protocol_model, set_model, table2_frame
from ._plot import parity_plot
from ._registry import (BASE_BOUNDS, BASE_FREE, CANDIDATES, FIXED, GROUPS, HYPOTHESES, MEASUREMENT_MODELS, NR_ALPHA,
                        NR_ETA100, NR_STARTS, PAD_ZETA, PAPER_UNKNOWNS, PLAUSIBLE, RANGES, READING_RUBBER, READINGS,
                        REGISTRY, RUNNABLE, Candidate, all_candidates, candidate, new_candidates)
from ._stats import (AT_BOUND_REL, BOOT_DRAWS, LOSS_BAND_HZ, LOSS_FACTOR_MAX, PROFILE_RISE, REFIT_NFEV, RULE_TEXT,
                     STARTS, TIE_PCT, Evaluation, adoption_rule, at_bound, evaluate, gates, lofo, loo,
                     loss_factor_max, outcome, profile, protocol_of, ranking, score)
from ._store import (CLI_COLUMNS, GATES_VERSION, STORE, STORE_META, candidates_table, compute_table,
                     recompute_command, screen_store, stale_keys, update_store)

__all__ = [
    # the table and its checks
    "TABLE2_COLUMNS", "table2_frame", "set_model", "protocol_model", "FLOOR_LF_MODELS", "parity_plot",
    "mass_ratio_check", "alpha_needed", "low_frequency_bound", "low_frequency_bound_paper", "sdof_transient_pct",
    "one_mass_pair_bound", "AMPLITUDE_PRINTED", "NONLINEAR", "row_excitation", "source_vmax",
    # the registry
    "REGISTRY", "GROUPS", "Candidate", "CANDIDATES", "READINGS", "READING_RUBBER", "all_candidates", "new_candidates", "candidate",
    "BASE_FREE", "BASE_BOUNDS", "PLAUSIBLE", "RANGES", "PAPER_UNKNOWNS", "HYPOTHESES", "RUNNABLE",
    "MEASUREMENT_MODELS", "FIXED", "NR_ETA100", "NR_ALPHA", "PAD_ZETA", "NR_STARTS",
    # fits and the selection
    "ADOPTED", "fit_candidate", "compare", "h0_profile", "plausibility", "LOSS_FACTOR_MAX", "LOSS_BAND_HZ",
    "BOOT_DRAWS", "REFIT_NFEV", "PROFILE_RISE", "AT_BOUND_REL", "STARTS", "TIE_PCT", "RULE_TEXT", "loss_factor_max",
    "profile", "at_bound", "gates", "loo", "lofo", "score", "ranking", "adoption_rule", "outcome", "Evaluation",
    "evaluate", "protocol_of",
    # the stored table
    "STORE", "STORE_META", "CLI_COLUMNS", "GATES_VERSION", "recompute_command", "compute_table", "update_store",
    "screen_store", "candidates_table", "stale_keys",
    # the family of hypotheses
    "family_summary", "floor_size", "protocol_assumption", "describe_set",
]
