"""Table 2 study: the one registry of candidate explanations and readings, with what their parameters may be; private.

Every model of Table 2 the study fits is one :class:`Candidate` in ``REGISTRY``, in one of
three groups: ``compare`` (the first comparison, :func:`~pneustudy.studies.table2.compare`),
``selection`` (added for the model selection) and ``reading`` (the paper's own model read one
way, fitted to the simulated column by :mod:`pneustudy.studies.readings`). :data:`CANDIDATES`,
:func:`all_candidates` and ``READINGS`` are views of it. The physics of every candidate (its
predictor) is :mod:`pneustudy.mechanisms`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from ... import mechanisms as mech
from ...calibrate import NONLINEAR, Extra, ModelSpec

#: The rubber parameters every candidate fits.
BASE_FREE = ("rubber.alpha", "rubber.b", "rubber.thickness")

#: Bounds of the fits narrower than ``pneustudy.calibrate.PHYSICAL_BOUNDS`` (SI): a rubber
#: wall between 0.5 and 10 mm (with the assumed E = 2 MPa).
BASE_BOUNDS = {"rubber.thickness": (0.5e-3, 10e-3)}

#: Plausible ranges (SI) of fitted values, with the reason; outside means implausible.
PLAUSIBLE: dict[str, tuple[float, float, str]] = {
    "rubber.alpha": (0.0, 1.0, "a fractional Kelvin-Voigt solid is thermodynamically admissible "
                     "for 0 < a <= 1 (Bagley and Torvik), a > 1 gives a storage stiffness falling with frequency"),
    "rubber.b": (0.0, 1e4, "fractional damping of a small rubber cone, b <= 1e4 N s^a/m"),
    "rubber.thickness": (0.5e-3, 10e-3, "rubber wall of a 80 mm connector, 0.5-10 mm"),
    "rig.platform_mass": (0.0, 20.0, "a bench isolation platform with bearings weighs well under 20 kg"),
    "mass_coupling": (0.8, 1.0, "payload plates bolted to the platform move with it (c near 1)"),
    "rig.support_stiffness": (0.0, 2e4, "four soft support springs, below ~20 kN/m in total"),
    "rig.mount_stiffness": (1e5, 1e9, "payload plates on a mount sagging at most 5 mm under 50 kg"),
    "rig.mount_damping_ratio": (0.02, 0.5, "a rubber-padded mount: damping ratio 2-50 %"),
    "rubber.h0": (0.0, 0.056, "an activation length inside the cavity, 0 <= h0 <= L2"),
    "rig.friction": (0.0, 0.1, "linear ball bearing friction coefficient 0.002-0.1"),
    "c_par": (0.0, 500.0, "no viscous element is described; a parasitic dashpot below 500 N s/m"),
    "floor_t40": (0.0, 0.25, "accelerometer floor or cross-talk; 25 % is the largest credible"),
    "floor_beta": (0.0, 2.0, "floor falling no faster than 1/f^2 (acceleration-type)"),
    "friction_rel": (0.0, 0.1, "linear ball bearing friction coefficient 0.002-0.1"),
}

#: Stated physical ranges (SI) of fitted values: :data:`PLAUSIBLE` plus the selection's parameters.
RANGES: dict[str, tuple[float, float, str]] = {
    **PLAUSIBLE,
    "zener_k1": (0.0, 1e6, "relaxing arm of a small rubber cone, below 1 MN/m"),
    "zener_tau": (1e-5, 1.0, "relaxation time of an elastomer, 10 us to 1 s"),
    "liftoff_kappa": (0.5, 2.0, "fundamental of the contact force of a bouncing payload: between "
                      "m0 g / 2 (rests part of the cycle) and 2 m0 g (one impulse per cycle)"),
    "drive_fn": (20.0, 2000.0, "a bolted exciter-bogie drive path resonates above 20 Hz"),
    "drive_zeta": (0.01, 0.5, "structural damping of a bolted drive path, 1-50 %"),
}

#: Parameters the paper leaves unstated for elements it describes (not hypotheses).
PAPER_UNKNOWNS = ("rubber.alpha", "rubber.b", "rubber_eta100", "rubber.thickness", "rubber.E", "rubber.h0", "rig.friction",
                  "gas.polytropic_index", "geometry.lm", "rig.platform_mass", "friction_rel")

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

#: Loss factor at 100 Hz of the fixed "natural rubber" connector of the ``*_nr*`` candidates.
NR_ETA100 = 0.1
#: Fractional order of that connector.
NR_ALPHA = 0.5
#: Damping ratio of the natural-rubber pad of ``two_mass_nr_1s`` (zeta = eta / 2).
PAD_ZETA = 0.05
#: Least starts of the ``*_nr*`` candidates' fits (about 1 s per fit): with 3, floor_nr_1s
#: stopped at a local optimum (thickness on its 10 mm bound, RSS 5.36); 8 and 16 starts find
#: the same optimum (RSS 0.184).
NR_STARTS = 8

#: Values the ``*_nr*`` candidates fix instead of fitting: key -> (SI value, reason). They
#: were chosen from the physics before those candidates were fitted; a set written from such a
#: candidate records them with provenance ``assumed`` and this reason.
FIXED: dict[str, tuple[float, str]] = {
    "rubber_eta100": (NR_ETA100, "natural rubber at room temperature has a loss factor of about 0.05-0.15 "
                      "(a rubber isolator's damping ratio about 0.05); 0.1 at 100 Hz, not fitted"),
    "rubber.alpha": (NR_ALPHA, "mid value of the admissible fractional order (0, 1]: the loss factor then rises "
                     "as about f^0.5 (0.01 at 1 Hz, 0.06 at 40 Hz, 0.1 at 100 Hz), not fitted"),
    "rig.mount_damping_ratio": (PAD_ZETA, "a natural-rubber pad: damping ratio eta / 2 = 0.05, not fitted"),
}

#: Groups of ``REGISTRY``.
GROUPS = ("compare", "selection", "reading")


@dataclass(frozen=True)
class Candidate:
    """A candidate explanation of Table 2 (or a reading of the paper's model): a model and what it fits.

    Parameters
    ----------
    key : str
        Short name (``'paper'``, ``'mass'`` ...).
    title : str
        One-line description for tables.
    model : ModelSpec
        The transmissibility model (its predictor is :mod:`pneustudy.mechanisms`).
    free : tuple of str
        Free parameters (ParameterSet keys and model extras).
    bounds : mapping
        Bounds narrower than the physical defaults, ``{key: (lo, hi)}`` (SI).
    start : mapping
        Values ``{key: SI value}`` set on the base set before the fit (its start 0).
    base : str
        Name of the base set whose other values are kept (``'baseline'`` or ``'two_mass_phys'``).
    slow : bool
        The model is the nonlinear simulator: :func:`compare` and the selection skip it unless named.
    min_starts : int
        Fewest starts of its fit and of every refit (LOO, LOFO) in the selection; 0 keeps the
        selection's setting.
    group : {'compare', 'selection', 'reading'}
        Its group in ``REGISTRY``.
    protocol : {'steady', 'paper'}
        How T is read (default: ``'paper'`` for a key ending in ``_1s``, else ``'steady'``).
    runnable : bool
        Its rig is the toolbox's rig, run from a parameter set alone (the selection's
        ``runnable`` gate); a model of the measurement on top (``measurement``) is allowed.
    measurement : bool
        Its model includes a model of the measurement (a floor, a drive path), kept with a set
        written from it.
    friction_on : str
        A reading's friction: ``'none'``, ``'absolute'`` or ``'relative'``.
    source : str
        A reading's source: ``'amplitude'`` (5 mm) or ``'velocity'`` (quoted peak velocities).
    """

    key: str
    title: str
    model: ModelSpec
    free: tuple[str, ...]
    bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    start: Mapping[str, float] = field(default_factory=dict)
    base: str = "baseline"
    slow: bool = False
    min_starts: int = 0
    group: str = "compare"
    protocol: str = ""
    runnable: bool = False
    measurement: bool = False
    friction_on: str = "none"
    source: str = "amplitude"

    def __post_init__(self):
        if not self.protocol:
            object.__setattr__(self, "protocol", "paper" if self.key.endswith("_1s") else "steady")
        if self.group not in GROUPS:
            raise ValueError(f"group: {self.group!r} is not allowed; allowed: {', '.join(GROUPS)}")


def _spec(name: str, predict, description: str, **extras: Extra) -> ModelSpec:
    return ModelSpec(name, predict, extras, description)


_FLOOR = {"floor_t40": Extra(0.0, 0.0, 1.0, "-", False, "floor at 40 Hz, as a ratio"),
          "floor_beta": Extra(0.5, 0.0, 3.0, "-", False, "floor ~ f^-beta")}
_FRICTION = Extra(0.005, 0.0, 5.0, "-", False, "bearing friction coefficient on relative velocity")
_MOUNT = ("rig.platform_mass", "rig.mount_stiffness", "rig.mount_damping_ratio")
_MOUNT_BOUNDS = {"rig.platform_mass": (0.0, 20.0), "rig.mount_stiffness": (1e5, 1e8),
                 "rig.mount_damping_ratio": (0.02, 0.5)}
_MOUNT_START = {"rig.mount_stiffness": 1e6, "rig.mount_damping_ratio": 0.05}


def _compare() -> list[Candidate]:
    B = dict(BASE_BOUNDS)
    mount_free = BASE_FREE + _MOUNT
    two_mass_desc = "payload on a compliant mount on the platform (rig.mount_*); sensor on the platform"
    fr_desc = "describing function of 2 mu m0 g sign(z'), Y = "
    return [
        Candidate("paper", "(a) paper's model, free alpha, b, thickness",
                  _spec("paper", mech.predict_linear, "linearised paper model"), BASE_FREE, B, runnable=True),
        Candidate("mass", "(b) moving mass = platform + c x payload",
                  _spec("mass", mech.predict_mass, "moving mass platform_mass + mass_coupling * payload",
                        mass_coupling=Extra(1.0, 0.0, 1.0, "-", False, "fraction of the payload moving with the "
                                            "platform")),
                  BASE_FREE + ("rig.platform_mass", "mass_coupling"), B),
        Candidate("two_mass", "(b') payload on a compliant mount, platform mass",
                  _spec("two_mass", mech.predict_linear, two_mass_desc), mount_free,
                  {**B, "rig.platform_mass": (0.0, 100.0)}, _MOUNT_START, runnable=True),
        Candidate("two_mass_phys", "(b') payload on a compliant mount, plausible bounds",
                  _spec("two_mass_phys", mech.predict_linear, two_mass_desc), mount_free,
                  {**B, "rubber.alpha": (0.05, 1.0), **_MOUNT_BOUNDS}, _MOUNT_START, runnable=True),
        Candidate("parallel", "(c) parallel support spring + dashpot",
                  _spec("parallel", mech.predict_parallel, "k_eff + k_support + j w c_par",
                        c_par=Extra(0.0, 0.0, 1e4, "N*s/m", False, "parallel viscous path bogie-platform")),
                  BASE_FREE + ("rig.support_stiffness", "c_par"), B),
        Candidate("floor", "(d) measurement floor sqrt(T^2 + T_fl^2)",
                  _spec("floor", mech.predict_floor, "measured T = sqrt(T^2 + (T_fl40 (f/40 Hz)^-beta)^2)", **_FLOOR),
                  BASE_FREE + tuple(_FLOOR), B, runnable=True, measurement=True),
        Candidate("friction", "(e+f) relative Coulomb friction, velocity-limited source",
                  _spec("friction", mech.predict_friction, fr_desc + "min(5 mm, Vmax/w)", friction_rel=_FRICTION),
                  BASE_FREE + ("friction_rel",), B),
        Candidate("friction_5mm", "(e) relative Coulomb friction, 5 mm source",
                  _spec("friction_5mm", mech.predict_friction_5mm, fr_desc + "5 mm", friction_rel=_FRICTION),
                  BASE_FREE + ("friction_rel",), B),
        Candidate("h0_slack", "(g) two_mass_phys set + rubber slack below h0 near L2, bearing friction (nonlinear)",
                  _spec("h0_slack", NONLINEAR.predict, NONLINEAR.description),
                  ("rubber.h0", "rig.friction"), {"rubber.h0": (0.040, 0.056), "rig.friction": (0.0, 0.1)},
                  {"rubber.h0": 0.052}, base="two_mass_phys", slow=True),
    ]


def _fixed_rubber(B: Mapping[str, tuple[float, float]]) -> list[Candidate]:
    """The candidates with a fixed natural-rubber connector (:data:`FIXED`): they fit only what the
    data determine (the 4.5 Hz resonance through ``k_x``; the 40/100 Hz levels through a floor
    or a payload mount)."""
    nr_ex = {"rubber_eta100": Extra(NR_ETA100, 0.0, 1.0, "-", False, "rubber loss factor at 100 Hz (sets rubber.b)")}
    fl_ex = {**nr_ex, **_FLOOR}
    nr = {"bounds": B, "start": {"rubber.alpha": NR_ALPHA}, "min_starts": NR_STARTS, "group": "selection",
          "runnable": True}
    thick, floor = ("rubber.thickness",), tuple(_FLOOR)
    return [
        Candidate("paper_nr_1s", "(m) paper's model, paper protocol, fixed natural-rubber connector (eta100 0.1, a 0.5)",
                  _spec("paper_nr_1s", mech.predict_lf_paper, "one-mass rig, fixed rubber, 1 s", **nr_ex), thick, **nr),
        Candidate("floor_nr_1s", "(m1) the paper's one-mass rig with a fixed natural-rubber connector, paper protocol, "
                  "seen through a measurement floor",
                  _spec("floor_nr_1s", mech.predict_floor_lf_paper, "one-mass rig, fixed rubber, 1 s, floor", **fl_ex),
                  thick + floor, measurement=True, **nr),
        Candidate("floor_nr", "(m2) as (m1), steady state",
                  _spec("floor_nr", mech.predict_floor_lf, "one-mass rig, fixed rubber, steady, floor", **fl_ex),
                  thick + floor, measurement=True, **nr),
        Candidate("floor_lf_1s", "(m3) as (m1), the rubber's loss factor at 100 Hz fitted (at most 1)",
                  _spec("floor_lf_1s", mech.predict_floor_lf_paper, "one-mass rig, bounded rubber, 1 s, floor", **fl_ex),
                  ("rubber_eta100",) + thick + floor, measurement=True, **nr),
        Candidate("two_mass_nr_1s", "(n) payload on a natural-rubber pad (zeta 0.05), fixed rubber, paper protocol",
                  _spec("two_mass_nr_1s", mech.predict_lf_paper, "two-mass rig, fixed rubber and pad, 1 s", **nr_ex),
                  thick + ("rig.platform_mass", "rig.mount_stiffness"),
                  **{**nr, "bounds": {**B, "rig.platform_mass": (0.0, 20.0), "rig.mount_stiffness": (1e5, 1e8)},
                     "start": {**nr["start"], "rig.mount_stiffness": 1e6, "rig.mount_damping_ratio": PAD_ZETA}}),
    ]


def _selection(tm: Candidate) -> list[Candidate]:
    B = dict(BASE_BOUNDS)
    zener_ex = {"zener_k1": Extra(1e4, 1.0, 1e7, "N/m", True, "relaxing arm stiffness of the Zener rubber"),
                "zener_tau": Extra(1e-3, 1e-6, 10.0, "s", True, "relaxation time of the Zener rubber")}
    zfree = ("rubber.thickness", "zener_k1", "zener_tau")
    lf_ex = {"rubber_eta100": Extra(0.3, 0.0, 1.0, "-", False, "rubber loss factor at 100 Hz (sets rubber.b)")}
    lf_free = ("rubber.alpha", "rubber_eta100", "rubber.thickness") + _MOUNT
    lf_bounds = {**tm.bounds, "rubber.alpha": (0.05, 1.0)}
    sel = {"group": "selection"}
    run = {"group": "selection", "runnable": True}
    return [
        Candidate("paper_1s", "(h) paper's model, paper protocol (1 s from rest, Eq 28 over the record)",
                  _spec("paper_1s", mech.predict_linear_paper_rational, "linear rig, 1 s from rest"), BASE_FREE, B,
                  **run),
        Candidate("two_mass_phys_1s", "(h') payload on a compliant mount, plausible bounds, paper protocol",
                  _spec("two_mass_phys_1s", mech.predict_linear_paper_rational, "two-mass rig, 1 s from rest"),
                  tm.free, tm.bounds, tm.start, **run),
        Candidate("two_mass_lf", "(l) payload on a compliant mount, rubber loss factor <= 1 (b from eta at 100 Hz)",
                  _spec("two_mass_lf", mech.predict_lf, "two-mass rig, loss-factor-bounded rubber", **lf_ex), lf_free,
                  lf_bounds, tm.start, **run),
        Candidate("two_mass_lf_1s", "(l') as (l), paper protocol (1 s from rest)",
                  _spec("two_mass_lf_1s", mech.predict_lf_paper, "two-mass rig, bounded rubber, 1 s", **lf_ex),
                  lf_free, lf_bounds, tm.start, **run),
        Candidate("two_mass_kv_1s", "(l'') as (l'), classical Kelvin-Voigt rubber (a = 1: a dashpot), 5 parameters",
                  _spec("two_mass_kv_1s", mech.predict_lf_paper, "two-mass rig, viscous rubber, 1 s", **lf_ex),
                  tuple(k for k in lf_free if k != "rubber.alpha"),
                  {k: v for k, v in lf_bounds.items() if k != "rubber.alpha"}, {**tm.start, "rubber.alpha": 1.0}, **run),
        Candidate("zener", "(i) standard linear solid (Zener) rubber",
                  _spec("zener", mech.predict_zener, "k_g + k_x + k1 tau s/(1 + tau s), one mass", **zener_ex), zfree,
                  B, {"rubber.b": 0.0}, **sel),
        Candidate("zener_mount", "(i'') Zener rubber, payload on a compliant mount",
                  _spec("zener_mount", mech.predict_zener, "Zener rubber, two-mass rig", **zener_ex), zfree + _MOUNT,
                  {**B, **_MOUNT_BOUNDS}, {"rubber.b": 0.0, **_MOUNT_START}, **sel),
        Candidate("liftoff", "(j) payload plates lift off above 1 g (unilateral contact)",
                  _spec("liftoff", mech.predict_liftoff, "describing function of a loose payload; 40/100 Hz at the "
                        "measured source velocity, 3-10 Hz at 5 mm",
                        liftoff_kappa=Extra(1.0, 0.05, 2.0, "-", False, "contact-force fundamental / (m0 g)")),
                  BASE_FREE + ("rig.platform_mass", "liftoff_kappa"), {**B, "rig.platform_mass": (0.0, 20.0)},
                  {"rig.platform_mass": 2.0}, **sel),
        *_fixed_rubber(B),
        Candidate("drive_path", "(k) drive-path resonance, source sensor off the bogie",
                  _spec("drive_path", mech.predict_drive_path, "T x |H_d(f)|",
                        drive_fn=Extra(100.0, 5.0, 5000.0, "Hz", True, "drive-path resonance"),
                        drive_zeta=Extra(0.1, 0.005, 1.0, "-", True, "drive-path damping ratio")),
                  BASE_FREE + ("drive_fn", "drive_zeta"), B, runnable=True, measurement=True, group="selection"),
    ]


#: Rubber parameters every reading fits (E fixed at the assumed 2 MPa: only E x thickness enters).
READING_RUBBER = ("rubber.alpha", "rubber.b", "rubber.thickness")


def _readings() -> list[Candidate]:
    fr = READING_RUBBER + ("rig.friction",)
    rd = {"group": "reading", "start": {"rig.friction": 0.0}}
    nl = {**rd, "slow": True, "bounds": {"rig.friction": (0.0, 1.0)}, "start": {"rig.friction": 0.05}}
    out = [
        Candidate("steady", "linear, steady state",
                  _spec("paper_steady", mech.predict_linear, "linearised paper model, steady state"), READING_RUBBER,
                  protocol="steady", **rd),
        Candidate("1s", "linear, 1 s from rest",
                  _spec("paper_1s", mech.predict_linear_paper_rational, "linear, 1 s from rest"), READING_RUBBER,
                  protocol="paper", **rd),
        Candidate("steady_fric_rel", "relative friction (describing function), steady state, 5 mm",
                  _spec("paper_steady_fric_rel", mech.predict_steady_friction, "describing function, 5 mm"), fr,
                  protocol="steady", friction_on="relative", **{**nl, "slow": False}),
    ]
    for key, on, src, what in (("1s_fric_abs", "absolute", "amplitude", "friction on the platform velocity (Eq 19), 5 mm"),
                               ("1s_fric_rel", "relative", "amplitude", "friction on the relative velocity, 5 mm"),
                               ("1s_fric_rel_vq", "relative", "velocity", "relative friction, quoted source velocities")):
        out.append(Candidate(key, f"nonlinear, 1 s, {what}",
                             _spec(f"paper_{key}", mech.nonlinear_predictor(on, src), "nonlinear, 1 s"), fr,
                             protocol="paper", friction_on=on, source=src, **nl))
    out.append(Candidate("1s_time_integral", "Eq 21-22 integrated over time (unstable rig), 1 s from rest",
                         _spec("paper_1s_time_integral", mech.predict_time_integral_1s,
                               "K_t = (k + n b s^a)/s, 1 s from rest"), READING_RUBBER, protocol="paper", **rd))
    return out


def _registry() -> dict[str, Candidate]:
    compare = _compare()
    tm = next(c for c in compare if c.key == "two_mass_phys")
    out: dict[str, Candidate] = {}
    for c in compare + _selection(tm) + _readings():
        if c.key in out:
            raise ValueError(f"key: {c.key!r} is registered twice")
        out[c.key] = c
    return out


#: Every model the Table 2 study fits, by key (the one registry).
REGISTRY: dict[str, Candidate] = _registry()

#: The candidate explanations of the first comparison, by key.
CANDIDATES: dict[str, Candidate] = {k: c for k, c in REGISTRY.items() if c.group == "compare"}

#: The readings of the paper's model (fitted to the simulated column), by key.
READINGS: dict[str, Candidate] = {k: c for k, c in REGISTRY.items() if c.group == "reading"}

#: Candidates whose rig is the toolbox's rig, run from a parameter set alone.
RUNNABLE = tuple(k for k, c in REGISTRY.items() if c.runnable)

#: Runnable candidates whose model includes a model of the measurement (kept with a set written from it).
MEASUREMENT_MODELS = tuple(k for k, c in REGISTRY.items() if c.measurement)


def all_candidates() -> dict[str, Candidate]:
    """Every candidate of the model selection: the fast ones of :data:`CANDIDATES`, then the selection's.

    The nonlinear ``h0_slack`` (minutes per fit) is left out.

    Returns
    -------
    dict of str to Candidate
    """
    return {k: c for k, c in REGISTRY.items() if c.group in ("compare", "selection") and not c.slow}


def new_candidates() -> dict[str, Candidate]:
    """The candidates added for the model selection (group ``selection``).

    Returns
    -------
    dict of str to Candidate
    """
    return {k: c for k, c in REGISTRY.items() if c.group == "selection"}


def candidate(key: str | Candidate) -> Candidate:
    """The candidate of that key (a Candidate is returned as is).

    Parameters
    ----------
    key : str or Candidate
        Key of a candidate of ``REGISTRY`` (not a reading).

    Returns
    -------
    Candidate
    """
    if isinstance(key, Candidate):
        return key
    pool = {k: c for k, c in REGISTRY.items() if c.group != "reading"}
    if key not in pool:
        raise ValueError(f"candidate: {key!r} is unknown; allowed: {', '.join(pool)}")
    return pool[key]
