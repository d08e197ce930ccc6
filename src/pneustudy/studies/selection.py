"""The model selection of Table 2 under its own name: candidates, gates, the rule, the stored table.

The selection is part of the package :mod:`pneustudy.studies.table2` (its statistics, its stored
table and its registry of candidates); the chapters call it by this name, so its public names are
importable from here too. Writing a parameter set from a candidate is the command's job
(``pneustudy table2 --adopt KEY``, ``pneustudy table2 --record-outcome``).
"""

from __future__ import annotations

from .. import calibrate  # noqa: F401 (the chapters read saved sets through selection.calibrate)
from ..mechanisms import rubber_b_from_eta  # noqa: F401
from .table2 import (AT_BOUND_REL, BOOT_DRAWS, CLI_COLUMNS, FIXED, GATES_VERSION, HYPOTHESES,  # noqa: F401
                     LOSS_FACTOR_MAX, MEASUREMENT_MODELS, NR_ALPHA, NR_ETA100, PAD_ZETA, PAPER_UNKNOWNS, RANGES,
                     RULE_TEXT, RUNNABLE, STARTS, STORE, STORE_META, TIE_PCT, Evaluation, adoption_rule,
                     all_candidates, at_bound, candidates_table, compute_table, describe_set, evaluate, floor_size,
                     gates, lofo, loo, loss_factor_max, low_frequency_bound_paper, new_candidates, outcome, profile,
                     protocol_assumption, protocol_of, ranking, recompute_command, score, screen_store,
                     sdof_transient_pct, stale_keys, update_store)

__all__ = ["LOSS_FACTOR_MAX", "BOOT_DRAWS", "PAPER_UNKNOWNS", "RANGES", "HYPOTHESES", "RUNNABLE", "STORE", "STORE_META",
           "CLI_COLUMNS", "STARTS", "TIE_PCT", "AT_BOUND_REL", "RULE_TEXT", "GATES_VERSION", "NR_ETA100", "NR_ALPHA",
           "PAD_ZETA", "FIXED", "MEASUREMENT_MODELS", "new_candidates", "all_candidates", "loss_factor_max", "gates",
           "loo", "lofo", "profile", "at_bound", "score", "ranking", "adoption_rule", "outcome", "Evaluation",
           "evaluate", "compute_table", "update_store", "screen_store", "candidates_table", "stale_keys",
           "recompute_command", "rubber_b_from_eta", "sdof_transient_pct", "low_frequency_bound_paper", "protocol_of",
           "floor_size", "protocol_assumption", "describe_set"]
