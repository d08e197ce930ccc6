"""Choosing a model of Table 2 by what it predicts: out-of-sample errors, gates, the rule.

Every candidate (:data:`pneustudy.studies.table2.CANDIDATES` and the new ones of
:func:`new_candidates`) is fitted to the 11 experimental rows (log-ratio least squares,
:mod:`pneustudy.calibrate`) and then judged by

* **in-sample fit**: RSS, AICc, BIC, rows within 20 %;
* **leave-one-out** (LOO): each row in turn is removed, the candidate refitted on the other
  10 rows and the removed row predicted; ``loo_within20`` counts predictions within 20 %,
  ``loo_max_err_pct`` is the worst ``|prediction / measured - 1|``;
* **leave-one-frequency-out** (LOFO): the same with the rows of one frequency (3, 7, 10, 40,
  100 Hz) removed together;
* a **bootstrap** over rows (at least :data:`BOOT_DRAWS` draws) for the parameters'
  percentile intervals;
* **plausibility gates** (:func:`gates`), each code:

  ``loss_factor``
      the rubber's loss factor ``Im K_r / Re K_r`` (Eq 15, or the Zener element's) is at
      most :data:`LOSS_FACTOR_MAX` = 1 at every frequency of 1-100 Hz (elastomers: about
      0.05-1), with ``K_r`` the connector's own stiffness (Eq 17 elastic part + damping);
  ``ranges``
      every fitted value inside its stated physical range (:data:`RANGES`, which extends
      :data:`pneustudy.studies.table2.PLAUSIBLE`);
  ``hypotheses``
      every free parameter that the paper does not describe (anything outside
      :data:`PAPER_UNKNOWNS`) is declared as a hypothesis with a falsifiable prediction
      (:data:`HYPOTHESES`);
  ``identifiable``
      each free parameter that is off its fitting bounds has a Jacobian standard error below
      its value; a parameter at a bound (within :data:`AT_BOUND_REL` of its fitting range,
      in the fitting coordinates: the Jacobian there says nothing about the other side) or
      with a larger standard error needs a bounded profile likelihood instead: refitted with
      the parameter fixed on a grid over its fitting range, ``n/2 ln(RSS/n)`` rises by at
      least 1.92 (the 95 % chi-square(1) half-width) on both sides of the optimum within that
      range (a parameter on its bound has no side beyond it, so it fails);
  ``runnable``
      the rig is the toolbox's rig (:mod:`pneustudy.linear`, :mod:`pneustudy.simulate`,
      :mod:`pneustudy.active` run it from the parameter set alone), so that the chapters
      and controllers can use the adopted set; a model of the measurement on top of it (a
      sensor floor, the source sensor's drive path) is allowed (:data:`RUNNABLE`).

Every candidate gets the same effort: :data:`STARTS` starts for its full-data fit and for every
LOO and LOFO refit (the table's ``n_starts``).

**The adoption rule** (:func:`adoption_rule`): among the candidates that pass every gate, the
score is the worse of the two out-of-sample worst errors, ``max(loo_max_err_pct,
lofo_max_err_pct)`` (:func:`score`); the candidate with the smallest score is adopted if no
other passing candidate scores within :data:`TIE_PCT` of it. Scores within that tolerance are
a tie (:func:`ranking` reports it) and no single candidate is adopted; if none passes, nothing
is adopted. :func:`outcome` states the result in one sentence.

The full computation takes minutes (it refits every candidate 11 + 5 + 200 times); its
result is stored in :data:`STORE` (CSV, with the command that regenerates it and the git
commit in :data:`STORE_META`). :func:`candidates_table` reads it, or recomputes with
``recompute=True``; a test refits one candidate and compares it with the stored row.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from .. import calibrate, linear, protocol, spring, units
from ..calibrate import Extra, ModelSpec
from ..params import DATA_DIR, ParameterSet
from ._t2_candidates import BASE_BOUNDS, BASE_FREE, CANDIDATES, PLAUSIBLE, Candidate
from ._t2_fitting import fit_candidate
from ._t2_protocol import (append_meta, op_groups, predict_floor_lf, predict_floor_lf_paper, predict_lf,
                           predict_lf_paper, predict_linear_paper_rational, rubber_b_from_eta, source_amplitude,
                           with_eta)

__all__ = ["LOSS_FACTOR_MAX", "BOOT_DRAWS", "PAPER_UNKNOWNS", "RANGES", "HYPOTHESES", "RUNNABLE",
           "STORE", "STORE_META", "CLI_COLUMNS", "STARTS", "TIE_PCT", "AT_BOUND_REL", "at_bound", "score",
           "ranking", "outcome", "update_store", "screen_store", "record_outcome", "GATES_VERSION", "floor_size",
           "protocol_assumption", "NR_ETA100", "NR_ALPHA", "PAD_ZETA", "FIXED", "MEASUREMENT_MODELS", "new_candidates", "all_candidates", "loss_factor_max",
           "gates", "loo", "lofo", "profile", "evaluate", "adoption_rule", "compute_table",
           "candidates_table", "recompute_command", "rubber_b_from_eta", "sdof_transient_pct",
           "low_frequency_bound_paper", "protocol_of", "adopt_candidate", "Evaluation", "describe_set"]

#: Largest admissible rubber loss factor over 1-100 Hz.
LOSS_FACTOR_MAX = 1.0
#: Frequencies (Hz) over which the loss factor gate is checked.
LOSS_BAND_HZ = np.geomspace(1.0, 100.0, 61)
#: Bootstrap draws per candidate.
BOOT_DRAWS = 200
#: Function evaluations allowed to each bootstrap and profile refit (from the full-data optimum).
REFIT_NFEV = 30
#: Rise of the profile negative log-likelihood that bounds a 95 % interval (chi-square(1)/2).
PROFILE_RISE = 1.92
#: A fitted value within this fraction of its fitting range (fitting coordinates: log10 for a
#: log-scaled parameter) from a bound is "at the bound" and goes to the profile test.
AT_BOUND_REL = 1e-3
#: Starts of every fit and refit of every candidate (the same budget for all; the ``*_nr*``
#: candidates needed 8: with 3, floor_nr_1s stopped at a local optimum, RSS 5.36, where 8 and
#: 16 starts find RSS 0.184).
STARTS = 8
#: Two out-of-sample scores (percentage points of the worst error) closer than this are a tie:
#: the worst error of every leading candidate sits on one row, and a difference of a couple
#: of points there is below what 11 rows of one rig resolve.
TIE_PCT = 2.0

#: Loss factor at 100 Hz of the fixed "natural rubber" connector of the ``*_nr*`` candidates.
NR_ETA100 = 0.1
#: Fractional order of that connector.
NR_ALPHA = 0.5
#: Damping ratio of the natural-rubber pad of ``two_mass_nr_1s`` (zeta = eta / 2).
PAD_ZETA = 0.05

#: Least starts of the ``*_nr*`` candidates' fits (about 1 s per fit): with 3, floor_nr_1s
#: stopped at a local optimum (thickness on its 10 mm bound, RSS 5.36); 8 and 16 starts find
#: the same optimum (RSS 0.184). :data:`STARTS` gives every candidate that budget.
NR_STARTS = 8

#: Values the ``*_nr*`` candidates fix instead of fitting: key -> (SI value, reason). They
#: were chosen from the physics before those candidates were fitted; an adopted set records
#: them with provenance ``assumed`` and this reason.
FIXED: dict[str, tuple[float, str]] = {
    "rubber_eta100": (NR_ETA100, "natural rubber at room temperature has a loss factor of about 0.05-0.15 "
                      "(a rubber isolator's damping ratio about 0.05); 0.1 at 100 Hz, not fitted"),
    "rubber.alpha": (NR_ALPHA, "mid value of the admissible fractional order (0, 1]: the loss factor then rises "
                     "as about f^0.5 (0.01 at 1 Hz, 0.06 at 40 Hz, 0.1 at 100 Hz), not fitted"),
    "rig.mount_damping_ratio": (PAD_ZETA, "a natural-rubber pad: damping ratio eta / 2 = 0.05, not fitted"),
}

#: Parameters the paper leaves unstated for elements it describes (not hypotheses).
PAPER_UNKNOWNS = ("rubber.alpha", "rubber.b", "rubber_eta100", "rubber.thickness", "rubber.E", "rubber.h0", "rig.friction",
                  "gas.polytropic_index", "geometry.lm", "rig.platform_mass", "friction_rel")

#: Stated physical ranges (SI) of fitted values: table2.PLAUSIBLE plus the new parameters.
RANGES: dict[str, tuple[float, float, str]] = {
    **PLAUSIBLE,
    "zener_k1": (0.0, 1e6, "relaxing arm of a small rubber cone, below 1 MN/m"),
    "zener_tau": (1e-5, 1.0, "relaxation time of an elastomer, 10 us to 1 s"),
    "liftoff_kappa": (0.5, 2.0, "fundamental of the contact force of a bouncing payload: between "
                      "m0 g / 2 (rests part of the cycle) and 2 m0 g (one impulse per cycle)"),
    "drive_fn": (20.0, 2000.0, "a bolted exciter-bogie drive path resonates above 20 Hz"),
    "drive_zeta": (0.01, 0.5, "structural damping of a bolted drive path, 1-50 %"),
}

#: Declared hypotheses: parameter -> (element, falsifiable prediction on the rig).
HYPOTHESES: dict[str, tuple[str, str]] = {
    "mass_coupling": ("only a fraction of the payload moves with the platform",
                      "T at 40-100 Hz independent of added payload plates at fixed pressure"),
    "rig.mount_stiffness": ("the payload sits on a compliant mount on the platform",
                            "a notch and a hump in T between 10 and 60 Hz, at payload-dependent frequencies; "
                            "an accelerometer on the payload reads less than one on the platform above the notch"),
    "rig.mount_damping_ratio": ("the payload mount is damped", "depth of the notch of the mount"),
    "rig.support_stiffness": ("a parallel spring path bogie-platform", "static deflection under added payload "
                              "smaller than the gas stiffness alone predicts"),
    "c_par": ("a parallel viscous path bogie-platform", "T above resonance falling as 1/f, not 1/f^2"),
    "floor_t40": ("a measurement floor of the platform sensor (noise or cross-talk, uncorrelated with the "
                  "platform's motion)", "that with the source running and the platform blocked (or the sensor on a "
                  "quiet block) T reads the floor, about floor_t40 (40 Hz / f)^floor_beta, not nearly 0; and that "
                  "between 10 and 40 Hz T does not fall below the floor at any payload or pressure"),
    "floor_beta": ("the floor's frequency law", "the blocked-platform reading at 10, 20, 40 and 100 Hz falling as "
                   "f^-floor_beta"),
    "zener_k1": ("the rubber relaxes as a standard linear solid (Zener)", "a loss-factor peak of the connector "
                 "alone at 1/(2 pi tau)"),
    "zener_tau": ("the rubber's relaxation time", "the frequency of that peak"),
    "liftoff_kappa": ("loose payload plates lift off the platform above 1 g", "T depends on the payload "
                      "at 40-100 Hz when the plates are clamped, or when the source amplitude is lowered "
                      "until the platform stays below 1 g"),
    "drive_fn": ("the source accelerometer sits on the exciter, behind a compliant drive path",
                 "a second accelerometer on the bogie reads a different velocity than the source sensor "
                 "near and above the drive-path resonance"),
    "drive_zeta": ("the drive path is damped", "the width of that difference"),
}

#: Candidates whose rig is the toolbox's rig, run from a parameter set alone. A model of the
#: *measurement* on top of that rig (a sensor floor, the source sensor's drive path) leaves the
#: rig that linear/simulate/active run unchanged and counts as runnable; its parameters are
#: kept as extras in the set's [meta] and used where measured T is compared.
RUNNABLE = ("paper", "paper_1s", "two_mass", "two_mass_phys", "two_mass_phys_1s", "two_mass_lf", "two_mass_lf_1s",
            "two_mass_kv_1s", "floor", "drive_path", "paper_nr_1s", "floor_nr_1s", "floor_nr", "two_mass_nr_1s",
            "floor_lf_1s")

#: Runnable candidates whose model includes a model of the measurement (kept with the adopted set).
MEASUREMENT_MODELS = ("floor", "drive_path", "floor_nr_1s", "floor_nr", "floor_lf_1s")

#: Stored result of :func:`compute_table` (CSV, one row per candidate).
STORE = DATA_DIR / "candidates" / "table2_candidates.csv"
#: Provenance of :data:`STORE` (JSON: the command that regenerates it, settings, git commit, time).
STORE_META = DATA_DIR / "candidates" / "table2_candidates.json"

#: Columns of ``pneustudy table2 --candidates`` (fixed).
CLI_COLUMNS = ["candidate", "n_params", "n_starts", "loo_lofo_starts", "rss", "aicc", "bic", "in_sample_within20", "loo_within20",
               "loo_max_err_pct", "lofo_within20", "lofo_max_err_pct", "at_bound", "profile_ok", "gates_ok",
               "adopted"]


# --------------------------------------------------------------------------------------------
# new candidate models
# --------------------------------------------------------------------------------------------

def _zener_K(p: ParameterSet, ex: Mapping[str, float], s: np.ndarray) -> np.ndarray:
    """Spring path with a Zener rubber: ``n (k_g + k_x + k1 tau s / (1 + tau s)) + k_s``."""
    k = spring.static_stiffness(p)
    k1, tau = ex["zener_k1"], ex["zener_tau"]
    return k + p.rig.n_springs * k1 * tau * s / (1.0 + tau * s)


def _zener_H(p: ParameterSet, ex: Mapping[str, float], s: np.ndarray) -> np.ndarray:
    return linear.body_transfer(_zener_K(p, ex, s), p.rig, s)


def _zener(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    T = np.empty(len(rows))
    for p, idx, w in op_groups(pset, rows):
        T[idx] = np.abs(_zener_H(p, ex, 1j * w))
    return T


def _liftoff(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """Loose payload on the platform: unilateral contact, by its describing function.

    While the platform's acceleration amplitude ``A_p`` is below ``g`` the payload moves with
    it (moving mass ``M_p + m0``). Above ``g`` it separates every cycle and the fundamental of
    the contact force it exerts is at most ``kappa m0 g`` instead of ``m0 A_p``: the payload
    acts as a mass ``m0 c``, ``c = min(1, kappa g / A_p)``, ``A_p = w^2 T Y`` (``Y`` the row's
    source amplitude, :func:`~pneustudy.studies._t2_protocol.source_amplitude`); ``c`` is found by
    bisection on [0, 1].
    """
    kappa = ex["liftoff_kappa"]
    f = rows["freq_hz"].to_numpy(float)
    Y = source_amplitude(f)
    T = np.empty(len(rows))
    for p, idx, w in op_groups(pset, rows):
        K = linear.k_eff(p, w)
        Mp, m0 = p.rig.platform_mass, p.rig.payload

        def gap(c, K=K, w=w, Mp=Mp, m0=m0, y=Y[idx]):
            Tm = np.abs(K / (K - (Mp + c * m0) * w**2))
            return c - np.minimum(1.0, kappa * units.G / np.maximum(w**2 * Tm * y, 1e-12))

        lo, hi = np.zeros_like(w), np.ones_like(w)   # gap(0) <= 0 <= gap(1): bisection on [0, 1]
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            neg = gap(mid) < 0
            lo, hi = np.where(neg, mid, lo), np.where(neg, hi, mid)
        c = 0.5 * (lo + hi)
        T[idx] = np.abs(K / (K - (Mp + c * m0) * w**2))
    return T


def _drive_path(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """Measured T = (platform / bogie) x (bogie / source sensor): a drive-path resonance
    ``H_d = (1 + 2 j zeta r) / (1 - r^2 + 2 j zeta r)``, ``r = f / f_d``, between the
    exciter's sensor and the bogie."""
    T = np.empty(len(rows))
    for p, idx, w in op_groups(pset, rows):
        T[idx] = linear.transmissibility(p, w / (2 * math.pi))
    r = rows["freq_hz"].to_numpy(float) / ex["drive_fn"]
    z = ex["drive_zeta"]
    Hd = (1 + 2j * z * r) / (1 - r**2 + 2j * z * r)
    return T * np.abs(Hd)


def _fixed_rubber_candidates(B: Mapping[str, tuple[float, float]]) -> dict[str, Candidate]:
    """The candidates with a fixed natural-rubber connector (:data:`FIXED`): they fit only what the
    data determine (the 4.5 Hz resonance through ``k_x``; the 40/100 Hz levels through a floor
    or a payload mount)."""
    nr_ex = {"rubber_eta100": Extra(NR_ETA100, 0.0, 1.0, "-", False, "rubber loss factor at 100 Hz (sets rubber.b)")}
    fl_ex = {**nr_ex, **CANDIDATES["floor"].model.extras}
    nr_start = {"rubber.alpha": NR_ALPHA}
    thick = ("rubber.thickness",)
    floor = ("floor_t40", "floor_beta")
    return {
        "paper_nr_1s": Candidate(
            "paper_nr_1s", "(m) paper's model, paper protocol, fixed natural-rubber connector (eta100 0.1, a 0.5)",
            ModelSpec("paper_nr_1s", predict_lf_paper, nr_ex, "one-mass rig, fixed rubber, 1 s"), thick, B, nr_start,
            min_starts=NR_STARTS),
        "floor_nr_1s": Candidate(
            "floor_nr_1s", "(m1) the paper's one-mass rig with a fixed natural-rubber connector, paper protocol, seen "
            "through a measurement floor",
            ModelSpec("floor_nr_1s", predict_floor_lf_paper, fl_ex, "one-mass rig, fixed rubber, 1 s, floor"),
            thick + floor, B, nr_start, min_starts=NR_STARTS),
        "floor_nr": Candidate(
            "floor_nr", "(m2) as (m1), steady state",
            ModelSpec("floor_nr", predict_floor_lf, fl_ex, "one-mass rig, fixed rubber, steady, floor"),
            thick + floor, B, nr_start, min_starts=NR_STARTS),
        "floor_lf_1s": Candidate(
            "floor_lf_1s", "(m3) as (m1), the rubber's loss factor at 100 Hz fitted (at most 1)",
            ModelSpec("floor_lf_1s", predict_floor_lf_paper, fl_ex, "one-mass rig, bounded rubber, 1 s, floor"),
            ("rubber_eta100",) + thick + floor, B, nr_start, min_starts=NR_STARTS),
        "two_mass_nr_1s": Candidate(
            "two_mass_nr_1s", "(n) payload on a natural-rubber pad (zeta 0.05), fixed rubber, paper protocol",
            ModelSpec("two_mass_nr_1s", predict_lf_paper, nr_ex, "two-mass rig, fixed rubber and pad, 1 s"),
            thick + ("rig.platform_mass", "rig.mount_stiffness"),
            {**B, "rig.platform_mass": (0.0, 20.0), "rig.mount_stiffness": (1e5, 1e8)},
            {**nr_start, "rig.mount_stiffness": 1e6, "rig.mount_damping_ratio": PAD_ZETA}, min_starts=NR_STARTS),
    }


def new_candidates() -> dict[str, Candidate]:
    """The candidates added to :data:`pneustudy.studies.table2.CANDIDATES` (see the module doc).

    Returns
    -------
    dict of str to Candidate
    """
    B = dict(BASE_BOUNDS)
    tm = CANDIDATES["two_mass_phys"]
    zener_ex = {"zener_k1": Extra(1e4, 1.0, 1e7, "N/m", True, "relaxing arm stiffness of the Zener rubber"),
                "zener_tau": Extra(1e-3, 1e-6, 10.0, "s", True, "relaxation time of the Zener rubber")}
    zfree = ("rubber.thickness", "zener_k1", "zener_tau")
    lf_ex = {"rubber_eta100": Extra(0.3, 0.0, 1.0, "-", False, "rubber loss factor at 100 Hz (sets rubber.b)")}
    lf_free = ("rubber.alpha", "rubber_eta100", "rubber.thickness", "rig.platform_mass", "rig.mount_stiffness",
               "rig.mount_damping_ratio")
    lf_bounds = {**tm.bounds, "rubber.alpha": (0.05, 1.0)}
    return {
        "paper_1s": Candidate(
            "paper_1s", "(h) paper's model, paper protocol (1 s from rest, Eq 28 over the record)",
            ModelSpec("paper_1s", predict_linear_paper_rational, {}, "linear rig, 1 s from rest"), BASE_FREE, B),
        "two_mass_phys_1s": Candidate(
            "two_mass_phys_1s", "(h') payload on a compliant mount, plausible bounds, paper protocol",
            ModelSpec("two_mass_phys_1s", predict_linear_paper_rational, {}, "two-mass rig, 1 s from rest"), tm.free, tm.bounds,
            tm.start),
        "two_mass_lf": Candidate(
            "two_mass_lf", "(l) payload on a compliant mount, rubber loss factor <= 1 (b from eta at 100 Hz)",
            ModelSpec("two_mass_lf", predict_lf, lf_ex, "two-mass rig, loss-factor-bounded rubber"), lf_free,
            lf_bounds, tm.start),
        "two_mass_lf_1s": Candidate(
            "two_mass_lf_1s", "(l') as (l), paper protocol (1 s from rest)",
            ModelSpec("two_mass_lf_1s", predict_lf_paper, lf_ex, "two-mass rig, bounded rubber, 1 s"), lf_free,
            lf_bounds, tm.start),
        "two_mass_kv_1s": Candidate(
            "two_mass_kv_1s", "(l'') as (l'), classical Kelvin-Voigt rubber (a = 1: a dashpot), 5 parameters",
            ModelSpec("two_mass_kv_1s", predict_lf_paper, lf_ex, "two-mass rig, viscous rubber, 1 s"),
            tuple(k for k in lf_free if k != "rubber.alpha"), {k: v for k, v in lf_bounds.items() if k != "rubber.alpha"},
            {**tm.start, "rubber.alpha": 1.0}),
        "zener": Candidate(
            "zener", "(i) standard linear solid (Zener) rubber",
            ModelSpec("zener", _zener, zener_ex, "k_g + k_x + k1 tau s/(1 + tau s), one mass"), zfree, B,
            {"rubber.b": 0.0}),
        "zener_mount": Candidate(
            "zener_mount", "(i'') Zener rubber, payload on a compliant mount",
            ModelSpec("zener_mount", _zener, zener_ex, "Zener rubber, two-mass rig"),
            zfree + ("rig.platform_mass", "rig.mount_stiffness", "rig.mount_damping_ratio"),
            {**B, "rig.platform_mass": (0.0, 20.0), "rig.mount_stiffness": (1e5, 1e8),
             "rig.mount_damping_ratio": (0.02, 0.5)},
            {"rubber.b": 0.0, "rig.mount_stiffness": 1e6, "rig.mount_damping_ratio": 0.05}),
        "liftoff": Candidate(
            "liftoff", "(j) payload plates lift off above 1 g (unilateral contact)",
            ModelSpec("liftoff", _liftoff, {
                "liftoff_kappa": Extra(1.0, 0.05, 2.0, "-", False, "contact-force fundamental / (m0 g)")},
                "describing function of a loose payload; 40/100 Hz at the measured source velocity, 3-10 Hz at 5 mm"),
            BASE_FREE + ("rig.platform_mass", "liftoff_kappa"), {**B, "rig.platform_mass": (0.0, 20.0)},
            {"rig.platform_mass": 2.0}),
        **_fixed_rubber_candidates(B),
        "drive_path": Candidate(
            "drive_path", "(k) drive-path resonance, source sensor off the bogie",
            ModelSpec("drive_path", _drive_path, {
                "drive_fn": Extra(100.0, 5.0, 5000.0, "Hz", True, "drive-path resonance"),
                "drive_zeta": Extra(0.1, 0.005, 1.0, "-", True, "drive-path damping ratio")},
                "T x |H_d(f)|"),
            BASE_FREE + ("drive_fn", "drive_zeta"), B),
    }


def all_candidates() -> dict[str, Candidate]:
    """Every candidate of the comparison: the linear ones of table2 and :func:`new_candidates`.

    The nonlinear ``h0_slack`` (minutes per fit) is left out of the selection.

    Returns
    -------
    dict of str to Candidate
    """
    out = {k: c for k, c in CANDIDATES.items() if not c.slow}
    out.update(new_candidates())
    return out


# --------------------------------------------------------------------------------------------
# gates
# --------------------------------------------------------------------------------------------

def loss_factor_max(result: calibrate.FitResult, freq_hz: Sequence[float] | None = None) -> float:
    """Largest loss factor ``Im K_r / Re K_r`` of the connector over ``freq_hz`` (default 1-100 Hz).

    ``K_r`` is the rubber's own stiffness: ``k_x + b (j w)^a`` (Eq 12, 15; ``k_x`` of Eq 17 at
    the equilibrium height, 0 if slack), or ``k_x + k1 j w tau / (1 + j w tau)`` for a Zener
    rubber. A non-positive storage part counts as an infinite loss factor.

    Parameters
    ----------
    result : pneustudy.calibrate.FitResult
    freq_hz : sequence of float, optional

    Returns
    -------
    float
    """
    p = result.pset
    if "rubber_eta100" in result.extras:
        p = with_eta(p, result.extras)
    f = LOSS_BAND_HZ if freq_hz is None else np.asarray(freq_hz, float)
    w = 2 * math.pi * f
    kx = spring.rubber_stiffness(p.geometry, p.rubber) if p.geometry.L2 > p.rubber.h0 else 0.0
    if "zener_k1" in result.extras and p.rubber.b == 0.0:
        tau = result.extras["zener_tau"]
        K = kx + result.extras["zener_k1"] * 1j * w * tau / (1 + 1j * w * tau)
    else:
        K = kx + p.rubber.b * (1j * w) ** p.rubber.alpha
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(K.real > 0, K.imag / K.real, np.inf)
    return float(np.max(eta))


def _nll(n: int, rss: float) -> float:
    return 0.5 * n * math.log(max(rss, 1e-300) / n)


def profile(cand: Candidate, result: calibrate.FitResult, key: str, *, points: int = 4,
            max_nfev: int = REFIT_NFEV) -> pd.DataFrame:
    """Profile likelihood of one free parameter: refit the others with it fixed on a grid.

    Parameters
    ----------
    cand : Candidate
    result : pneustudy.calibrate.FitResult
        The full-data fit of ``cand``.
    key : str
        One of ``result.free``.
    points : int
        Grid points on each side of the optimum (in the fitting coordinates, to the bounds).
    max_nfev : int
        Evaluations per refit.

    Returns
    -------
    pandas.DataFrame
        ``value``, ``nll`` (``n/2 ln(RSS/n)``), ``rise`` (above the optimum's); a grid value at
        which no refit is admissible (every start raises) is left out.
    """
    frees = calibrate.parse_free(cand.model, list(cand.free), cand.bounds)
    fr = next(f for f in frees if f.key == key)
    others = [f.key for f in frees if f.key != key]
    u_opt = fr.to_u(result.values[key])
    lo, hi = fr.to_u(fr.lo), fr.to_u(fr.hi)
    grid = np.concatenate([np.linspace(lo, u_opt, points + 1)[:-1], np.linspace(u_opt, hi, points + 1)[1:]])
    rows = result.rows[["freq_hz", "mass_kg", "pressure_bar", "target_pct"]]
    nll0 = _nll(result.n, result.rss)
    out = []
    for u in grid:
        v = fr.to_x(u)
        base, ex = _fixed(result, key, v)
        if others:
            try:
                r = calibrate.fit(rows, others, {k: b for k, b in cand.bounds.items() if k in others}, cand.model,
                                  starts=1, base=base, extras=ex, max_nfev=max_nfev)
            except (RuntimeError, ValueError):  # no admissible refit at this value: leave the point out
                continue
            rss = r.rss
        else:
            T = calibrate.predict_pct(base, rows, cand.model, ex) / rows["target_pct"].to_numpy(float)
            rss = float(np.sum(np.log(T) ** 2))
        out.append({"value": v, "nll": _nll(result.n, rss), "rise": _nll(result.n, rss) - nll0})
    return pd.DataFrame(out)


def _fixed(result: calibrate.FitResult, key: str, value: float) -> tuple[ParameterSet, dict]:
    ex = dict(result.extras)
    base = result.pset
    if key in ex:
        ex[key] = value
    else:
        base = base.with_values({key: value}, source="calibrated", note="profile")
    return base, ex


def at_bound(cand: Candidate, values: Mapping[str, float]) -> list[str]:
    """Free parameters of ``cand`` whose fitted value sits at a fitting bound.

    At a bound means within :data:`AT_BOUND_REL` of the fitting range from ``lo`` or ``hi``,
    in the fitting coordinates (log10 for a log-scaled parameter).

    Parameters
    ----------
    cand : Candidate
    values : mapping
        Fitted value (SI) of every free parameter (``FitResult.values``).

    Returns
    -------
    list of str
        The keys, in the candidate's order.
    """
    out = []
    for fr in calibrate.parse_free(cand.model, list(cand.free), cand.bounds):
        if fr.key not in values:
            continue
        u, lo, hi = fr.to_u(float(values[fr.key])), fr.to_u(fr.lo), fr.to_u(fr.hi)
        tol = AT_BOUND_REL * (hi - lo)
        if u - lo <= tol or hi - u <= tol:
            out.append(fr.key)
    return out


def gates(key: str, cand: Candidate, result: calibrate.FitResult, *, with_profile: bool = True
          ) -> dict[str, Any]:
    """The plausibility gates of the module doc for one fitted candidate.

    Parameters
    ----------
    key : str
        Candidate key.
    cand : Candidate
    result : pneustudy.calibrate.FitResult
        Its full-data fit.
    with_profile : bool
        Compute the profile likelihood of parameters at a bound (:func:`at_bound`) or whose
        standard error is not below their value (only when every other gate passes: otherwise
        the candidate fails anyway, and the identifiability gate names them alone).

    Returns
    -------
    dict
        ``loss_factor`` (the maximum), ``gate_loss``, ``gate_ranges``, ``gate_hypotheses``,
        ``gate_identifiable``, ``gate_runnable`` (bools), ``gates_ok`` and ``why`` (one line per
        failure), ``hypotheses`` (the declared elements), ``at_bound`` (the parameters at a
        bound, comma-separated) and ``profile_ok`` (True/False when a profile was computed,
        None when none was needed or another gate fails).
    """
    why = []
    eta = loss_factor_max(result)
    g_loss = eta <= LOSS_FACTOR_MAX
    if not g_loss:
        why.append(f"rubber loss factor up to {eta:.3g} > {LOSS_FACTOR_MAX:g} over 1-100 Hz")
    g_rng = True
    for k, v in result.values.items():
        if k in RANGES:
            lo, hi, reason = RANGES[k]
            if not lo <= v <= hi:
                g_rng = False
                why.append(f"{k} = {v:.4g} outside [{lo:g}, {hi:g}] ({reason})")
    hyp = [k for k in cand.free if k not in PAPER_UNKNOWNS]
    undeclared = [k for k in hyp if k not in HYPOTHESES]
    g_hyp = not undeclared
    if undeclared:
        why.append("undeclared hypothesis: " + ", ".join(undeclared))
    g_run = key in RUNNABLE
    if not g_run:
        why.append("not the toolbox's rig (linear/simulate/active cannot run it from a parameter set)")
    g_id, checked, prof_ok = True, "stderr", None
    bound = at_bound(cand, result.values)
    big = [k for k in result.free
           if not (math.isfinite(result.stderr[k]) and result.stderr[k] < abs(result.values[k]))]
    weak = [k for k in result.free if k in bound or k in big]
    others_ok = g_loss and g_rng and g_hyp and g_run
    if weak and with_profile and others_ok:
        checked, prof_ok = "profile", True
        for k in weak:
            prof = profile(cand, result, k)
            v0 = result.values[k]
            left = prof[prof["value"] < v0]["rise"]
            right = prof[prof["value"] > v0]["rise"]
            if not (len(left) and len(right) and left.max() >= PROFILE_RISE and right.max() >= PROFILE_RISE):
                g_id = prof_ok = False
                rise = [f"{x.max():.3g}" if len(x) else "none" for x in (left, right)]
                why.append(f"{k}: " + ("at its fitting bound" if k in bound else
                                       f"standard error {result.stderr[k]:.3g} >= value {v0:.3g}")
                           + f" and the profile likelihood is not bounded within the fitting range (largest rise "
                           f"below / above the optimum {rise[0]} / {rise[1]}, needed {PROFILE_RISE:g})")
    elif weak:
        g_id = False
        parts = []
        if bound:
            parts.append("at a fitting bound: " + ", ".join(bound))
        if [k for k in big if k not in bound]:
            parts.append("standard error >= value for " + ", ".join(k for k in big if k not in bound))
        why.append("; ".join(parts)
                   + (" (profile likelihood not computed: another gate fails)" if with_profile else ""))
    ok = bool(g_loss and g_rng and g_hyp and g_id and g_run)
    return {"loss_factor": eta, "gate_loss": bool(g_loss), "gate_ranges": bool(g_rng),
            "gate_hypotheses": bool(g_hyp), "gate_identifiable": bool(g_id), "gate_runnable": bool(g_run),
            "gates_ok": ok, "identifiable_by": checked, "why": "; ".join(why), "hypotheses": ", ".join(hyp),
            "at_bound": ", ".join(bound), "profile_ok": prof_ok}


# --------------------------------------------------------------------------------------------
# out-of-sample errors
# --------------------------------------------------------------------------------------------

def _refit_predict(cand: Candidate, result: calibrate.FitResult, keep: np.ndarray, *, starts: int = 6,
                   seed: int = 0, max_nfev: int = 2000) -> np.ndarray:
    """Refit on rows ``keep`` with the candidate's own procedure and predict every row (%).

    The refit repeats the full-data fit exactly (same base set, same ``starts`` and seed), never
    starting from the full-data optimum, which would leak the removed rows into the refit.
    """
    rows = result.rows[["freq_hz", "mass_kg", "pressure_bar", "target_pct"]]
    sub = rows[keep].reset_index(drop=True)
    r = fit_candidate(cand, sub, starts=starts, seed=seed, max_nfev=max_nfev)
    return calibrate.predict_pct(r.pset, rows, cand.model, r.extras)


def loo(cand: Candidate, result: calibrate.FitResult, **kw) -> np.ndarray:
    """Leave-one-out prediction errors (%), one per row: refit without the row, predict it.

    Parameters
    ----------
    cand : Candidate
    result : pneustudy.calibrate.FitResult
        The full-data fit (start of every refit).
    **kw
        ``starts``, ``seed``, ``max_nfev`` of the refits.

    Returns
    -------
    numpy.ndarray
        ``100 (predicted / measured - 1)`` per row.
    """
    n = result.n
    y = result.rows["target_pct"].to_numpy(float)
    err = np.empty(n)
    for i in range(n):
        keep = np.ones(n, bool)
        keep[i] = False
        err[i] = 100 * (_refit_predict(cand, result, keep, **kw)[i] / y[i] - 1)
    return err


def lofo(cand: Candidate, result: calibrate.FitResult, **kw) -> np.ndarray:
    """Leave-one-frequency-out prediction errors (%): refit without all rows of a frequency.

    Parameters
    ----------
    cand : Candidate
    result : pneustudy.calibrate.FitResult
    **kw
        As :func:`loo`.

    Returns
    -------
    numpy.ndarray
        Per row.
    """
    f = result.rows["freq_hz"].to_numpy(float)
    y = result.rows["target_pct"].to_numpy(float)
    err = np.empty(len(f))
    for fi in np.unique(f):
        out = f == fi
        pred = _refit_predict(cand, result, ~out, **kw)
        err[out] = 100 * (pred[out] / y[out] - 1)
    return err


# --------------------------------------------------------------------------------------------
# the rule and the table
# --------------------------------------------------------------------------------------------

def score(table: pd.DataFrame) -> pd.Series:
    """The rule's out-of-sample score (%): the worse of ``loo_max_err_pct`` and ``lofo_max_err_pct``.

    Parameters
    ----------
    table : pandas.DataFrame
        Columns ``loo_max_err_pct`` and (if present) ``lofo_max_err_pct``.

    Returns
    -------
    pandas.Series
    """
    loo_ = table["loo_max_err_pct"].astype(float)
    if "lofo_max_err_pct" not in table:
        return loo_
    return np.maximum(loo_, table["lofo_max_err_pct"].astype(float))


def ranking(table: pd.DataFrame, tie_pct: float = TIE_PCT) -> pd.DataFrame:
    """The candidates passing every gate, ranked by :func:`score`, with the ties marked.

    Parameters
    ----------
    table : pandas.DataFrame
        Columns ``candidate``, ``gates_ok``, ``loo_max_err_pct`` (and ``lofo_max_err_pct``),
        ``n_params``, ``aicc``.
    tie_pct : float
        Tie tolerance (percentage points of the score), default :data:`TIE_PCT`.

    Returns
    -------
    pandas.DataFrame
        ``candidate``, ``score_pct``, ``n_params``, ``aicc`` and ``tied_with_best`` (score
        within ``tie_pct`` of the best), best first; empty when none passes.
    """
    ok = table[table["gates_ok"].astype(bool)]
    out = pd.DataFrame({"candidate": ok["candidate"].astype(str), "score_pct": score(ok),
                        "n_params": ok["n_params"], "aicc": ok["aicc"]})
    out = out.sort_values(["score_pct", "n_params", "aicc"], kind="stable").reset_index(drop=True)
    out["tied_with_best"] = out["score_pct"] - (out["score_pct"].iloc[0] if len(out) else 0.0) <= tie_pct
    return out


def adoption_rule(table: pd.DataFrame, tie_pct: float = TIE_PCT) -> str | None:
    """The candidate to adopt: the best :func:`score` among those with ``gates_ok``, if alone.

    ``None`` when no candidate passes every gate, or when another passing candidate scores
    within ``tie_pct`` of the best (a tie: :func:`ranking` names the tied ones).

    Parameters
    ----------
    table : pandas.DataFrame
        Columns ``candidate``, ``gates_ok``, ``loo_max_err_pct`` (and ``lofo_max_err_pct``),
        ``n_params``, ``aicc``.
    tie_pct : float
        Tie tolerance (percentage points), default :data:`TIE_PCT`.

    Returns
    -------
    str or None
    """
    r = ranking(table, tie_pct)
    if r.empty or int(r["tied_with_best"].sum()) > 1:
        return None
    return str(r.iloc[0]["candidate"])


def outcome(table: pd.DataFrame, tie_pct: float = TIE_PCT) -> str:
    """The rule's result in one sentence (Markdown), as computed from ``table``.

    Parameters
    ----------
    table : pandas.DataFrame
        The candidates table.
    tie_pct : float
        Tie tolerance (percentage points).

    Returns
    -------
    str
    """
    r = ranking(table, tie_pct)
    if r.empty:
        return (f"No candidate of the {len(table)} passes every gate: no single candidate is adopted.")
    tied = r[r["tied_with_best"]]
    names = ", ".join(f"`{c}` ({v:.1f} %)" for c, v in zip(tied["candidate"], tied["score_pct"]))
    if len(tied) > 1:
        return (f"{len(r)} of the {len(table)} candidates pass every gate and the best scores tie within "
                f"{tie_pct:g} points ({names}): no single candidate is adopted.")
    return (f"{len(r)} of the {len(table)} candidates pass every gate; the rule adopts {names}, the next "
            + (f"scoring {r['score_pct'].iloc[1]:.1f} %." if len(r) > 1 else "candidate failing a gate."))


@dataclass
class Evaluation:
    """Everything computed for one candidate (:func:`evaluate`).

    Attributes
    ----------
    key : str
        Candidate key.
    result : pneustudy.calibrate.FitResult
        The full-data fit (with its bootstrap, if run).
    loo_err, lofo_err : numpy.ndarray
        Leave-one-out and leave-one-frequency-out prediction errors (%), per row.
    gates : dict
        Output of :func:`gates`.
    n_starts : int
        Starts of the full-data fit and of every refit.
    """

    key: str
    result: calibrate.FitResult
    loo_err: np.ndarray
    lofo_err: np.ndarray
    gates: dict[str, Any]
    n_starts: int = 0

    def row(self) -> dict[str, Any]:
        """One row of the candidates table (all columns, CLI ones first)."""
        r, g = self.result, self.gates
        out = {"candidate": self.key, "n_params": r.k, "n_starts": int(self.n_starts),
               "loo_lofo_starts": int(self.n_starts), "rss": r.rss, "aicc": r.aicc, "bic": r.bic,
               "in_sample_within20": r.count_within(20),
               "loo_within20": int(np.sum(np.abs(self.loo_err) <= 20 + 1e-9)),
               "loo_max_err_pct": float(np.max(np.abs(self.loo_err))),
               "lofo_within20": int(np.sum(np.abs(self.lofo_err) <= 20 + 1e-9)),
               "lofo_max_err_pct": float(np.max(np.abs(self.lofo_err))),
               "at_bound": g["at_bound"], "profile_ok": g["profile_ok"],
               "gates_ok": g["gates_ok"], "adopted": False,
               "aic": r.aic, "in_sample_max_err_pct": r.max_abs_err_pct,
               **{k: v for k, v in g.items() if k not in ("gates_ok", "at_bound", "profile_ok")},
               "values": json.dumps({k: float(v) for k, v in r.values.items()}),
               "stderr": json.dumps({k: float(v) for k, v in r.stderr.items()}),
               "loo_err_pct": json.dumps([round(float(e), 4) for e in self.loo_err]),
               "lofo_err_pct": json.dumps([round(float(e), 4) for e in self.lofo_err]),
               "model_pct": json.dumps([round(float(e), 6) for e in r.rows["model_pct"]])}
        if r.boot is not None and len(r.boot):
            out["boot_draws"] = int(len(r.boot))
            out["boot_2.5"] = json.dumps({k: float(np.percentile(r.boot[k], 2.5)) for k in r.free})
            out["boot_97.5"] = json.dumps({k: float(np.percentile(r.boot[k], 97.5)) for k in r.free})
        return out


def evaluate(key: str, cand: Candidate | None = None, *, starts: int = STARTS, seed: int = 0,
             bootstrap: int = BOOT_DRAWS, with_profile: bool = True, boot_always: bool = False) -> Evaluation:
    """Fit one candidate to the experimental column and compute its LOO, LOFO and gates.

    Parameters
    ----------
    key : str
        Candidate key of :func:`all_candidates`.
    cand : Candidate, optional
        The candidate (default looked up by ``key``).
    starts, seed : int
        Starts of the full-data fit and of every refit (default :data:`STARTS`; at least the
        candidate's ``min_starts``), and their seed.
    bootstrap : int
        Bootstrap draws (0: none), run for candidates that pass every gate (or all, with
        ``boot_always``).
    with_profile : bool
        Profile likelihood in the identifiability gate.
    boot_always : bool
        Bootstrap even a candidate that fails a gate.

    Returns
    -------
    Evaluation
    """
    c = all_candidates()[key] if cand is None else cand
    starts = max(starts, c.min_starts)
    res = fit_candidate(c, "exp", starts=starts, seed=seed)
    g = gates(key, c, res, with_profile=with_profile)
    if bootstrap and (g["gates_ok"] or boot_always):
        rows = res.rows[["freq_hz", "mass_kg", "pressure_bar", "target_pct"]]
        prev = calibrate.BOOT_NFEV
        calibrate.BOOT_NFEV = REFIT_NFEV
        try:
            again = calibrate.fit(rows, list(c.free), c.bounds, c.model, starts=1, seed=seed, base=res.pset,
                                  extras=res.extras, bootstrap=bootstrap, max_nfev=REFIT_NFEV)
        finally:
            calibrate.BOOT_NFEV = prev
        res.boot = again.boot
    return Evaluation(key, res, loo(c, res, starts=starts, seed=seed), lofo(c, res, starts=starts, seed=seed), g,
                      starts)


def recompute_command(keys: Sequence[str] | None = None) -> str:
    """The command that regenerates :data:`STORE` (all candidates, or only ``keys``).

    Parameters
    ----------
    keys : sequence of str, optional
        The candidates recomputed (default all).
    """
    return "pneustudy table2 --candidates --recompute" + (f" --only {','.join(keys)}" if keys else "")


#: Version of the gates and the rule a stored row was computed with: ``uniform`` is this
#: module's (at-bound parameters profiled, one start budget, LOFO in the score).
GATES_VERSION = "uniform"


def _evaluate_row(args: tuple) -> dict[str, Any]:
    """Worker of :func:`compute_table` (top level so that it pickles); with a cache folder, a
    finished candidate is written there and read back instead of recomputed."""
    key, starts, seed, bootstrap, boot_always, cache = args
    import time
    from pathlib import Path

    tag = f"{key}_s{starts}_seed{seed}_b{bootstrap}_{int(boot_always)}_n{REFIT_NFEV}_{GATES_VERSION}.json"
    if cache is not None and (Path(cache) / tag).exists():
        return json.loads((Path(cache) / tag).read_text())
    t0 = time.perf_counter()
    row = evaluate(key, starts=starts, seed=seed, bootstrap=bootstrap, boot_always=boot_always).row()
    row["seconds"] = time.perf_counter() - t0
    row = {k: (v.item() if hasattr(v, "item") else v) for k, v in row.items()}
    if cache is not None:
        Path(cache).mkdir(parents=True, exist_ok=True)
        (Path(cache) / tag).write_text(json.dumps(row))
    return row


def compute_table(keys: Sequence[str] | None = None, *, starts: int = STARTS, seed: int = 0,
                  bootstrap: int = BOOT_DRAWS, boot_also: Sequence[str] = ("two_mass_phys",),
                  n_jobs: int = 2, progress: bool = False, cache: str | None = None) -> pd.DataFrame:
    """Evaluate every candidate and apply :func:`adoption_rule`.

    Parameters
    ----------
    keys : sequence of str, optional
        Candidates (default all of :func:`all_candidates`).
    starts, seed, bootstrap : int
        As :func:`evaluate`.
    boot_also : sequence of str
        Candidates bootstrapped even if they fail a gate (default the default set's own candidate).
    n_jobs : int
        Worker processes (one candidate each at a time); 1 runs in this process.
    progress : bool
        Print one line per candidate on stderr.
    cache : str, optional
        Folder where each finished candidate is kept (a rerun after an interruption reads them
        instead of refitting); default none.

    Returns
    -------
    pandas.DataFrame
        One row per candidate in the order of ``keys``, :data:`CLI_COLUMNS` first, then the
        gate details, LOFO, fitted values, standard errors, bootstrap percentiles and per-row
        errors (JSON), and the compute time.
    """
    import sys

    cands = all_candidates()
    keys = list(cands) if keys is None else list(keys)
    for k in keys:
        if k not in cands:
            raise ValueError(f"keys: candidate {k!r} is unknown; allowed: {', '.join(cands)}")
    jobs = [(k, starts, seed, bootstrap, k in boot_also, cache) for k in keys]
    rows: dict[str, dict] = {}
    if n_jobs <= 1:
        for job in jobs:
            rows[job[0]] = _evaluate_row(job)
            if progress:
                print(f"candidates: {job[0]} done in {rows[job[0]]['seconds']:.0f} s", file=sys.stderr, flush=True)
    else:
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(max_workers=n_jobs) as pool:
            futs = {pool.submit(_evaluate_row, job): job[0] for job in jobs}
            for fut in as_completed(futs):
                rows[futs[fut]] = fut.result()
                if progress:
                    print(f"candidates: {futs[fut]} done in {rows[futs[fut]]['seconds']:.0f} s", file=sys.stderr,
                          flush=True)
    df = pd.DataFrame([rows[k] for k in keys])
    winner = adoption_rule(df)
    df["adopted"] = df["candidate"] == winner
    return df


_RULE_TEXT = (f"adoption_rule: among candidates passing every gate (a parameter at a bound profiled), the smallest "
              f"max(loo_max_err_pct, lofo_max_err_pct); scores within {TIE_PCT:g} points are a tie and adopt nothing")


def _git_commit() -> str:
    import subprocess

    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], cwd=DATA_DIR, capture_output=True, text=True,
                              check=False).stdout.strip()
    except OSError:  # pragma: no cover
        return ""


def _now() -> str:
    import datetime

    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M")


def _store(df: pd.DataFrame, settings: Mapping[str, Any], per: Mapping[str, Any] | None = None,
           command: str | None = None) -> None:
    from ..io import write_atomic

    STORE.parent.mkdir(parents=True, exist_ok=True)
    commit, now = _git_commit(), _now()
    if per is None:
        per = {k: {"computed_utc": now, "git_commit": commit, "n_starts": int(n), "gates": GATES_VERSION}
               for k, n in zip(df["candidate"], df["n_starts"])}
    # the starts of the LOO/LOFO refits, beside n_starts (those of the full-data fit and gates)
    df = df.drop(columns=[c for c in ("loo_lofo_starts",) if c in df.columns])
    at = list(df.columns).index("n_starts") + 1 if "n_starts" in df.columns else len(df.columns)
    df.insert(at, "loo_lofo_starts", [int(per.get(k, {}).get("loo_lofo_starts", per.get(k, {}).get("n_starts", 0)))
                                      for k in df["candidate"]])
    write_atomic(STORE, df.to_csv(index=False, float_format="%.10g"))
    stale = [k for k, v in per.items() if v.get("gates") != GATES_VERSION or int(v.get("n_starts", 0)) < STARTS
             or int(v.get("loo_lofo_starts", STARTS)) < STARTS]
    meta = {"command": command or recompute_command(), "settings": dict(settings), "git_commit": commit,
            "computed_utc": now,
            "target": "Table 2 experimental column (data/paper/table2.csv), log-ratio least squares",
            "rule": _RULE_TEXT, "stale": stale, "candidates": dict(per)}
    write_atomic(STORE_META, json.dumps(meta, indent=1) + "\n")


def _restale(row: dict[str, Any], old_meta: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """A stored row computed before :data:`GATES_VERSION`, with the columns the uniform gates add
    (``n_starts`` from its settings, ``at_bound`` from its fitted values) and its identifiability
    gate failed if a parameter sits at a bound that no profile test cleared; and its provenance."""
    key = str(row["candidate"])
    per = dict((old_meta.get("candidates") or {}).get(key, {}))
    if per.get("gates") == GATES_VERSION:
        row = dict(row)
        row["loo_lofo_starts"] = int(per.get("loo_lofo_starts", per.get("n_starts", 0)))
        return row, per
    settings = old_meta.get("settings", {})
    c = all_candidates()[key]
    if "n_starts" in per:       # re-gated already: its own record
        n = int(per["n_starts"])
    else:
        n = max(int(settings.get("starts", 3)), int((settings.get("min_starts") or {}).get(key, c.min_starts)))
    row = dict(row)
    row["n_starts"] = n
    row["loo_lofo_starts"] = n
    bound = at_bound(c, json.loads(row["values"]))
    row["at_bound"] = ", ".join(bound)
    row["profile_ok"] = None
    if bound:
        row["gate_identifiable"] = False
        row["gates_ok"] = False
        row["why"] = "; ".join(x for x in (str(row.get("why") or ""), "at a fitting bound: " + ", ".join(bound)
                               + " (profile likelihood not computed in this stored row)") if x and x != "nan")
    per = {"computed_utc": per.get("computed_utc", old_meta.get("computed_utc", "?")),
           "git_commit": per.get("git_commit", old_meta.get("git_commit", "?")),
           "n_starts": n, "gates": "before the uniform gates (at-bound parameters not profiled; the rule on LOO alone)"}
    return row, per


def screen_store(keys: Sequence[str], *, starts: int = STARTS, seed: int = 0, progress: bool = True) -> pd.DataFrame:
    """Refit stored candidates with ``starts`` starts and re-apply the gates, keeping their LOO and LOFO.

    A candidate that fails a gate on its full-data fit cannot be adopted whatever its
    out-of-sample errors, so this decides the rule's outcome for a fraction of the cost of
    :func:`update_store` (one fit and the profiles instead of 17 refits). Each row gets the
    new fit's values, RSS, information criteria and gates, ``n_starts`` = ``starts``; its LOO
    and LOFO columns are kept from the stored row, and :data:`STORE_META` records, per
    candidate, with how many starts those were computed (``loo_lofo_starts``): a row whose
    LOO and LOFO used fewer starts than :data:`STARTS` stays listed as stale. The store is
    written after every candidate.

    Parameters
    ----------
    keys : sequence of str
        Stored candidates to screen.
    starts, seed : int
        Starts of the full-data fit and the seed.
    progress : bool
        One line per candidate on stderr.

    Returns
    -------
    pandas.DataFrame
        The stored table after the last candidate.
    """
    import sys
    import time

    cands = all_candidates()
    for k in keys:
        if k not in cands:
            raise ValueError(f"keys: candidate {k!r} is unknown; allowed: {', '.join(cands)}")
    df = None
    for k in keys:
        old_meta = json.loads(STORE_META.read_text()) if STORE_META.exists() else {}
        tab = pd.read_csv(STORE, keep_default_na=False, na_values=[""])
        rows, per = {}, {}
        for r in tab.to_dict("records"):
            rows[str(r["candidate"])], per[str(r["candidate"])] = _restale(r, old_meta)
        if k not in rows:
            raise ValueError(f"keys: candidate {k!r} is not in the stored table; recompute it with update_store")
        t0 = time.perf_counter()
        c = cands[k]
        n = max(starts, c.min_starts)
        res = fit_candidate(c, "exp", starts=n, seed=seed)
        g = gates(k, c, res)
        old = rows[k]
        loo_starts = int(per[k].get("loo_lofo_starts", per[k].get("n_starts", old.get("n_starts", 0))))
        ev = Evaluation(k, res, np.array(json.loads(old["loo_err_pct"])), np.array(json.loads(old["lofo_err_pct"])), g, n)
        new = ev.row()
        new = {kk: (v.item() if hasattr(v, "item") else v) for kk, v in new.items()}
        for kk in ("loo_within20", "loo_max_err_pct", "lofo_within20", "lofo_max_err_pct", "loo_err_pct",
                   "lofo_err_pct"):
            new[kk] = old[kk]           # kept exactly as stored
        new["seconds"] = time.perf_counter() - t0
        new["loo_lofo_starts"] = loo_starts
        rows[k] = new
        per[k] = {"computed_utc": _now(), "git_commit": _git_commit(), "n_starts": n, "gates": GATES_VERSION,
                  "loo_lofo_starts": loo_starts,
                  "loo_lofo_computed_utc": per[k].get("loo_lofo_computed_utc", per[k].get("computed_utc", "?"))}
        order = [kk for kk in cands if kk in rows]
        df = pd.DataFrame([rows[kk] for kk in order])
        df = df[CLI_COLUMNS + [cc for cc in df.columns if cc not in CLI_COLUMNS]]
        winner = adoption_rule(df)
        df["adopted"] = df["candidate"] == winner
        settings = dict(old_meta.get("settings", {}))
        _store(df, settings, {kk: per[kk] for kk in order},
               f"python -c 'from pneustudy.studies import selection; selection.screen_store({json.dumps(list(keys))})'")
        if progress:
            print(f"screen: {k} refitted with {n} starts in {new['seconds']:.0f} s: gates "
                  f"{'pass' if g['gates_ok'] else 'fail'}; rss {res.rss:.4g} (stored {old['rss']:.4g})",
                  file=sys.stderr, flush=True)
    return df


def update_store(keys: Sequence[str], *, starts: int = STARTS, seed: int = 0, bootstrap: int = BOOT_DRAWS,
                 n_jobs: int = 2, progress: bool = True, cache: str | None = None) -> pd.DataFrame:
    """Recompute the candidates ``keys`` and merge them into :data:`STORE`; reapply the rule.

    The other stored rows are kept as they were computed, with ``n_starts`` and ``at_bound``
    added from their own settings and values (a row with a parameter at a bound and no profile
    test fails the identifiability gate); :data:`STORE_META` records, per candidate, when, at
    which commit, with how many starts and under which gates it was computed, and lists the
    stale ones (fewer starts than :data:`STARTS`, or older gates).

    Parameters
    ----------
    keys : sequence of str
        Candidates to recompute.
    starts, seed, bootstrap, n_jobs, progress, cache
        As :func:`compute_table`.

    Returns
    -------
    pandas.DataFrame
        The merged table (every candidate of :func:`all_candidates` that is stored or recomputed).
    """
    keys = list(keys)
    new = (compute_table(keys, starts=starts, seed=seed, bootstrap=bootstrap, n_jobs=n_jobs, progress=progress,
                         cache=cache) if keys else pd.DataFrame({"candidate": []}))
    old_meta = json.loads(STORE_META.read_text()) if STORE_META.exists() else {}
    rows: dict[str, dict] = {}
    per: dict[str, dict] = {}
    if STORE.exists():
        old = pd.read_csv(STORE, keep_default_na=False, na_values=[""])
        for r in old.to_dict("records"):
            if str(r["candidate"]) in all_candidates():
                rows[str(r["candidate"])], per[str(r["candidate"])] = _restale(r, old_meta)
    commit, now = _git_commit(), _now()
    for r in new.to_dict("records"):
        rows[r["candidate"]] = r
        per[r["candidate"]] = {"computed_utc": now, "git_commit": commit, "n_starts": int(r["n_starts"]),
                               "gates": GATES_VERSION}
    order = [k for k in all_candidates() if k in rows]
    df = pd.DataFrame([rows[k] for k in order])
    df = df[CLI_COLUMNS + [c for c in df.columns if c not in CLI_COLUMNS]]
    winner = adoption_rule(df)
    df["adopted"] = df["candidate"] == winner
    settings = {"starts": starts, "seed": seed, "bootstrap": bootstrap, "refit_nfev": REFIT_NFEV,
                "tie_pct": TIE_PCT, "at_bound_rel": AT_BOUND_REL}
    _store(df, settings, {k: per[k] for k in order}, recompute_command(keys))
    return df


def candidates_table(recompute: bool = False, *, store: bool = True, **kw) -> tuple[pd.DataFrame, str]:
    """The candidates table, read from :data:`STORE` or recomputed.

    Parameters
    ----------
    recompute : bool
        Run :func:`compute_table` (minutes) instead of reading the stored result.
    store : bool
        With ``recompute``, write the result to :data:`STORE` (and its provenance).
    **kw
        Passed to :func:`compute_table`.

    Returns
    -------
    (pandas.DataFrame, str)
        The table and one line saying whether it was recomputed or read (with the stored
        provenance).
    """
    if recompute:
        settings = {"starts": kw.get("starts", STARTS), "seed": kw.get("seed", 0),
                    "bootstrap": kw.get("bootstrap", BOOT_DRAWS), "refit_nfev": REFIT_NFEV,
                    "tie_pct": TIE_PCT, "at_bound_rel": AT_BOUND_REL}
        kw.setdefault("progress", True)
        if kw.get("keys") is not None and store:
            df = update_store(**kw)
            return df, f"candidates: recomputed {len(kw['keys'])} candidates, merged into {STORE.name}"
        df = compute_table(**kw)
        if store:
            _store(df, settings)
        return df, f"candidates: recomputed ({len(df)} candidates)" + (f", stored in {STORE.name}" if store else "")
    if not STORE.exists():
        raise ValueError(f"candidates: no stored result {STORE}; run `{recompute_command()}`")
    df = pd.read_csv(STORE, keep_default_na=False, na_values=[""])
    meta = json.loads(STORE_META.read_text()) if STORE_META.exists() else {}
    # the commit stays in the metadata file for provenance; the book speaks of the study, not of its history
    stale = meta.get("stale") or []
    return df, (f"candidates: read from data/candidates/{STORE.name} (computed {meta.get('computed_utc', '?')}"
                + (f"; {len(stale)} stale rows, computed with fewer starts or older gates: {', '.join(stale)}"
                   if stale else "")
                + f"; `{recompute_command()}` recomputes)")


# --------------------------------------------------------------------------------------------
# the low-frequency bound under the paper protocol
# --------------------------------------------------------------------------------------------

def sdof_transient_pct(f_n_hz: float, zeta: float, freq_hz, duration: float | None = None) -> np.ndarray:
    """T (%) of a viscous single resonance under the paper protocol (1 s from rest).

    ``T(s) = (2 zeta w_n s + w_n^2) / (s^2 + 2 zeta w_n s + w_n^2)``, closed form
    (:func:`pneustudy.protocol.transient_ratio_ss`).

    Parameters
    ----------
    f_n_hz, zeta : float
        Undamped natural frequency (Hz) and damping ratio.
    freq_hz : array_like
        Excitation frequencies (Hz).
    duration : float, optional
        Record (s), default 1 s.
    """
    from scipy import signal

    wn = 2 * math.pi * f_n_hz
    A, B, C, D = signal.tf2ss([2 * zeta * wn, wn**2], [1.0, 2 * zeta * wn, wn**2])
    return 100 * protocol.transient_ratio_ss(A, B[:, 0], C[0], float(D[0, 0]), freq_hz, duration)


def low_frequency_bound_paper(column: str = "exp", seed: int = 0) -> pd.DataFrame:
    """The bound of inconsistency 3 retested under the paper protocol (1 s from rest).

    The best viscous single resonance (``f_n``, ``zeta``) for the three 10 kg / 1.2 bar rows
    at 3, 7, 10 Hz, minimising the largest relative error, by differential evolution (seeded)
    and a Nelder-Mead polish, each T computed with :func:`sdof_transient_pct`.

    Parameters
    ----------
    column : {'exp', 'sim'}
    seed : int

    Returns
    -------
    pandas.DataFrame
        One row: ``f_n_hz``, ``zeta``, the model T and errors per frequency, ``max_abs_err_pct``.
    """
    from scipy.optimize import differential_evolution, minimize

    from .. import paperdata

    if column not in ("exp", "sim"):
        raise ValueError(f"column: {column!r} is not allowed; allowed: 'exp', 'sim'")
    t2 = paperdata.table2()
    low = t2[t2["freq_hz"] < 40].sort_values("freq_hz")
    f = low["freq_hz"].to_numpy(float)
    Tt = low[f"{column}_pct"].to_numpy(float)

    def obj(th):
        fn, z = th
        if not (0.5 <= fn <= 20 and 0.0 <= z <= 3.0):
            return 1e9
        e = np.max(np.abs(sdof_transient_pct(fn, z, f) / Tt - 1))
        return float(e) if np.isfinite(e) else 1e9

    de = differential_evolution(obj, [(0.5, 20.0), (0.0, 3.0)], seed=seed, tol=1e-8, maxiter=200, popsize=15,
                                polish=False)
    nm = minimize(obj, de.x, method="Nelder-Mead", options=dict(xatol=1e-8, fatol=1e-10, maxiter=4000))
    th = nm.x if nm.fun <= de.fun else de.x
    T = sdof_transient_pct(th[0], th[1], f)
    row: dict[str, Any] = {"column": column, "protocol": "paper", "spring": "viscous k + j w c",
                           "f_n_hz": th[0], "zeta": th[1]}
    for fi, ti, ei in zip(f, T, 100 * (T / Tt - 1)):
        row[f"T_{fi:g}Hz_pct"] = ti
        row[f"err_{fi:g}Hz_pct"] = ei
    row["max_abs_err_pct"] = float(100 * np.max(np.abs(T / Tt - 1)))
    return pd.DataFrame([row])


# --------------------------------------------------------------------------------------------
# re-adoption
# --------------------------------------------------------------------------------------------

def protocol_of(key: str) -> str:
    """The protocol a candidate is fitted under: ``'paper'`` for the 1 s candidates, else ``'steady'``.

    Parameters
    ----------
    key : str
        Candidate key.
    """
    return "paper" if key.endswith("_1s") else "steady"


def adopt_candidate(key: str, name: str = "adopted", *, starts: int | None = None, seed: int = 0,
                    table: pd.DataFrame | None = None) -> calibrate.FitResult:
    """Refit candidate ``key`` (its own procedure) and save it as ``data/params/NAME.toml``.

    The saved set is a plain rig (``[meta] model = "linear"``; a loss-factor parameter is turned
    into ``rubber.b``), with ``[meta]`` keys ``candidate``, ``protocol`` (the one it was fitted
    under), the rule, and the candidate's row of the selection (LOO and LOFO worst errors,
    rows within 20 %), so that every consumer runs the same rig.

    Parameters
    ----------
    key : str
        A runnable candidate (:data:`RUNNABLE`).
    name : str
        Set name (default ``'adopted'``).
    starts : int, optional
        Starts of the fit (default: the stored table's setting, else 4).
    seed : int
    table : pandas.DataFrame, optional
        The candidates table whose row is recorded (default the stored one).

    Returns
    -------
    pneustudy.calibrate.FitResult
        The refit (its ``pset`` is the saved set).
    """
    import dataclasses

    if key not in RUNNABLE:
        raise ValueError(f"key: {key!r} is not runnable by the toolbox; allowed: {', '.join(RUNNABLE)}")
    if table is None:
        table = candidates_table()[0]
    if starts is None:
        starts = int(json.loads(STORE_META.read_text())["settings"]["starts"]) if STORE_META.exists() else 3
    c = all_candidates()[key]
    res = fit_candidate(c, "exp", starts=max(starts, c.min_starts), seed=seed)
    pset = res.pset
    fixed = {k: v for k, v in FIXED.items() if k not in c.free and (k in c.model.extras or k in c.start)}
    if "rubber_eta100" in res.extras:
        pset = with_eta(pset, res.extras)
        if "rubber_eta100" in fixed:
            pset = pset.with_values({"rubber.b": pset.rubber.b}, source="assumed", note=(
                f"from the assumed loss factor {res.extras['rubber_eta100']:g} at 100 Hz and the calibrated "
                f"k_x (rubber.thickness), Eq 15 solved for b ({fixed['rubber_eta100'][1]})"))
    for k, (v, reason) in fixed.items():
        if k in c.start:
            pset = pset.with_values({k: v}, source="assumed", note=reason)
    if key in MEASUREMENT_MODELS:
        model = c.model
    else:
        model = calibrate.LINEAR
        res = dataclasses.replace(res, extras={})
    res = dataclasses.replace(res, pset=pset, model=model)
    row = table.set_index("candidate").loc[key]
    path = calibrate.save(res, name, description=(
        f"adopted for Table 2 by the selection rule (smallest leave-one-out worst error among the candidates "
        f"passing every gate): candidate '{key}' ({c.title}), fitted to the 11 experimental rows under the "
        f"'{protocol_of(key)}' protocol (log-ratio least squares); see the chapter 'Reconciling Table 2'"))
    append_meta(path, {
        "selection": key, "candidate": key, "protocol": protocol_of(key),
        "rule": "smallest loo_max_err_pct among candidates passing every gate (studies.selection.adoption_rule)",
        "loo_max_err_pct": f"{row['loo_max_err_pct']:.4f}", "loo_within20": f"{int(row['loo_within20'])}",
        "lofo_max_err_pct": f"{row['lofo_max_err_pct']:.4f}",
        "in_sample_within20": f"{int(row['in_sample_within20'])}"})
    return res


def record_outcome(name: str = "adopted", table: pd.DataFrame | None = None) -> str:
    """Write the rule's current outcome into a saved candidate set's ``[meta]``.

    Replaces ``selection`` (the adopted candidate, or ``none``), ``rule``, ``outcome`` (the
    sentence of :func:`outcome`) and the set's own row of the table (``loo_*``, ``lofo_*``,
    ``in_sample_within20``, ``n_starts``, ``at_bound``, ``profile_ok``); the fitted values are
    left as they are. When the rule adopts another candidate or none, the description says so.

    Parameters
    ----------
    name : str
        Set name in ``data/params`` whose ``[meta] candidate`` is a row of the table.
    table : pandas.DataFrame, optional
        The candidates table (default the stored one).

    Returns
    -------
    str
        The outcome sentence.
    """
    from .. import params as _params
    from ..io import write_atomic

    if table is None:
        table = candidates_table()[0]
    path = _params.PARAMS_DIR / f"{name}.toml"
    meta = calibrate.read_meta(name)
    key = meta.get("candidate")
    if not key or key not in set(table["candidate"]):
        raise ValueError(f"name: set {name!r} names no candidate of the table ([meta] candidate = {key!r})")
    winner = adoption_rule(table)
    row = table.set_index("candidate").loc[key]
    said = outcome(table)
    new = {"selection": winner if winner is not None else "none", "rule": _RULE_TEXT, "outcome": said,
           "n_starts": f"{int(row['n_starts'])}", "loo_max_err_pct": f"{row['loo_max_err_pct']:.4f}",
           "loo_within20": f"{int(row['loo_within20'])}", "lofo_max_err_pct": f"{row['lofo_max_err_pct']:.4f}",
           "lofo_within20": f"{int(row['lofo_within20'])}",
           "in_sample_within20": f"{int(row['in_sample_within20'])}",
           "at_bound": row["at_bound"] if isinstance(row["at_bound"], str) else "",
           "profile_ok": "" if row["profile_ok"] is None or (isinstance(row["profile_ok"], float)
                                                            and math.isnan(row["profile_ok"])) else str(row["profile_ok"])}
    if winner != key:
        c = all_candidates()[key]
        new["description"] = (f"candidate '{key}' ({c.title}), fitted to the 11 experimental rows under the "
                              f"'{protocol_of(key)}' protocol (log-ratio least squares); not adopted by the selection "
                              f"rule as it stands ({said[0].lower() + said[1:].rstrip('.')}); see the chapter 'Reconciling Table 2'")
    lines = path.read_text(encoding="utf-8").splitlines()
    start = lines.index("[meta]")
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("[")), len(lines))
    keep = [ln for ln in lines[start + 1:end] if ln.split("=", 1)[0].strip() not in new]
    q = {k: v.replace("\\", "\\\\").replace('"', '\\"') for k, v in new.items()}
    body = [f'{k} = "{v}"' for k, v in q.items()] + keep
    write_atomic(path, "\n".join(lines[:start + 1] + body + lines[end:]) + "\n")
    return said


# --------------------------------------------------------------------------------------------
# the family of hypotheses: each member's numbers, the floor's size, the protocol assumption
# --------------------------------------------------------------------------------------------

def floor_size(name: str = "adopted") -> pd.DataFrame:
    """What a fitted measurement floor must be, in platform motion, at the quoted source velocities.

    The floor ``T_fl = floor_t40 (f / 40 Hz)^-floor_beta`` of a saved set's ``[meta]`` is a
    share of the source signal. With the source peak velocities the paper quotes at 40 and
    100 Hz (:func:`pneustudy.paperdata.experiments`) it is a platform-sensor reading of
    velocity ``T_fl V_s`` (peak), i.e. an RMS velocity ``T_fl V_s / sqrt 2`` and an RMS
    acceleration ``2 pi f`` times that, in m/s^2 and in g: the size a sensor's noise or
    cross-talk would need to have, or the motion an unmeasured path would have to carry.

    Parameters
    ----------
    name : str
        Set name in ``data/params`` whose ``[meta]`` has ``extra_floor_t40`` and ``extra_floor_beta``.

    Returns
    -------
    pandas.DataFrame
        One row per quoted frequency: ``freq_hz``, ``floor_pct``, ``source_peak_m_s``,
        ``floor_rms_m_s``, ``floor_rms_m_s2``, ``floor_rms_g``.
    """
    from .. import paperdata

    meta = calibrate.read_meta(name)
    if "extra_floor_t40" not in meta:
        raise ValueError(f"name: set {name!r} has no measurement floor in its [meta] (extra_floor_t40)")
    t40, beta = float(meta["extra_floor_t40"]), float(meta["extra_floor_beta"])
    src = paperdata.experiments().groupby("freq_hz")["source_peak_velocity_m_s"].first()
    f = src.index.to_numpy(float)
    T = t40 * (f / 40.0) ** (-beta)
    v = T * src.to_numpy(float) / math.sqrt(2.0)
    a = 2 * math.pi * f * v
    return pd.DataFrame({"freq_hz": f, "floor_pct": 100 * T, "source_peak_m_s": src.to_numpy(float),
                         "floor_rms_m_s": v, "floor_rms_m_s2": a, "floor_rms_g": a / units.G})


def protocol_assumption(name: str = "adopted") -> pd.DataFrame:
    """A set fitted under the paper protocol, its Table 2 rows under both protocols.

    The 1 s from-rest protocol is what the paper states for its simulations; applying it to
    the measurements is an assumption. This gives, per row, the set's T as fitted (its
    ``[meta]`` candidate, ``paper`` protocol) and the same rig, floor and values in steady
    state (the candidate's steady twin, ``*_1s`` without the suffix), with the errors
    against the experiment.

    Parameters
    ----------
    name : str
        A saved set whose ``[meta] candidate`` ends in ``_1s`` and has a steady twin among
        :func:`all_candidates`.

    Returns
    -------
    pandas.DataFrame
        ``freq_hz, mass_kg, pressure_bar, exp_pct, paper_pct, steady_pct, err_paper_pct,
        err_steady_pct``.
    """
    from .. import paperdata
    from .. import params as _params

    meta = calibrate.read_meta(name)
    key = str(meta.get("candidate", ""))
    cands = all_candidates()
    twin = key[:-3] if key.endswith("_1s") else ""
    if twin not in cands:
        raise ValueError(f"name: set {name!r} (candidate {key!r}) has no steady-state twin among the candidates")
    ex = {k[len("extra_"):]: float(v) for k, v in meta.items() if k.startswith("extra_")}
    pset = _params.load(name)
    t2 = paperdata.table2()
    rows = t2[["freq_hz", "mass_kg", "pressure_bar"]]
    out = rows.copy()
    out["exp_pct"] = t2["exp_pct"].to_numpy(float)
    out["paper_pct"] = calibrate.predict_pct(pset, rows, cands[key].model, ex)
    out["steady_pct"] = calibrate.predict_pct(pset, rows, cands[twin].model, ex)
    out["err_paper_pct"] = 100 * (out["paper_pct"] / out["exp_pct"] - 1)
    out["err_steady_pct"] = 100 * (out["steady_pct"] / out["exp_pct"] - 1)
    return out.reset_index(drop=True)


# --------------------------------------------------------------------------------------------
# the adopted set in words
# --------------------------------------------------------------------------------------------

def describe_set(pset_or_name: ParameterSet | str = "adopted") -> str:
    """One sentence (Markdown) saying what a Table 2 set's rig is, computed from the set.

    The rig (one mass, or the payload on a compliant mount on a platform), the rubber (order,
    loss factor at 10 and 100 Hz, ``k_x``) and, for a saved set whose ``[meta]`` model
    includes one, the measurement floor (a hypothesis). Chapters glue it instead of typing a
    set's values.

    Parameters
    ----------
    pset_or_name : ParameterSet or str
        A set, or a set name in ``data/params`` (default ``'adopted'``).

    Returns
    -------
    str
    """
    meta: dict = {}
    if isinstance(pset_or_name, str):
        from .. import params as _params

        meta = calibrate.read_meta(pset_or_name)
        pset = _params.load(pset_or_name)
    elif isinstance(pset_or_name, ParameterSet):
        pset = pset_or_name
    else:
        raise ValueError(f"pset_or_name: expected a ParameterSet or a set name, got {type(pset_or_name).__name__}")
    p, r = pset, pset.rig
    kx = spring.rubber_stiffness(p.geometry, p.rubber) if p.geometry.L2 > p.rubber.h0 else 0.0
    w = 2 * math.pi * np.array([10.0, 100.0])
    K = kx + p.rubber.b * (1j * w) ** p.rubber.alpha
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(K.real > 0, K.imag / K.real, np.inf)
    if r.has_mount:
        rig_txt = (f"the payload on a compliant mount ({r.mount_stiffness / 1e3:.0f} kN/m, damping ratio "
                   f"{100 * r.mount_damping_ratio:.1f} %) on a {r.platform_mass:.2f} kg platform")
    else:
        rig_txt = ("the paper's one-mass rig (the payload rigidly on the platform"
                   + (f", platform {r.platform_mass:.2f} kg" if r.platform_mass > 0 else "") + ")")
    if np.all(np.isfinite(eta)):
        loss = f"loss factor {eta[0]:.2g} at 10 Hz, {eta[1]:.2g} at 100 Hz"
    else:
        loss = "a storage stiffness that turns negative with frequency (no loss factor)"
    txt = (f"{rig_txt}, a fractional Kelvin-Voigt rubber of order $a$ = {p.rubber.alpha:.3g} with "
           f"$k_x$ = {kx / 1e3:.2f} kN/m and {loss}")
    if "extra_floor_t40" in meta:
        fl = floor_size(pset_or_name).set_index("freq_hz")
        g = ", ".join(f"{r.floor_rms_g:.1f} g at {f:g} Hz" for f, r in fl.iterrows())
        txt += (f"; the measured $T$ is the rig's combined in power with an unmeasured additive path of "
                f"{100 * float(meta['extra_floor_t40']):.1f} % of the source at 40 Hz falling as "
                f"$f^{{-{float(meta['extra_floor_beta']):.2f}}}$, at the quoted source velocities a platform motion of "
                f"{g} RMS (frame flanking, payload-plate chatter or the data processing, not sensor noise: a "
                "hypothesis; the linear model and the simulator run the rig alone)")
    if meta.get("candidate"):
        proto = meta.get("protocol", "steady")
        txt += (f" (candidate `{meta['candidate']}`, fitted to Table 2 under the `{proto}` protocol"
                + (": 1 s from rest, Eq 28 over the record" if proto == "paper" else ": transient discarded") + ")")
    return txt
