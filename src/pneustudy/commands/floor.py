"""``pneustudy floor``: the payload's velocity, band by band, on a floor that vibrates at every frequency.

The bogie (the floor under the spring) moves with a one-third-octave velocity spectrum,
``--spectrum vc-a`` (a generic floor at the VC-A level, 50 um/s in every band from 1 to
100 Hz) or a CSV file with the columns ``band_hz`` and ``velocity_um_s``, synthesised as a
random-phase multisine (seeded by ``--seed``; ``--multitone``: one tone per band centre). The
passive spring and, with ``--controller``, the controller (designed once on the nominal set or
the family's nominal member, with seismic-grade sensors) run on it twice: with the bearings'
Coulomb friction and without it (``_linear`` columns). One row per member and band:
``band_hz, floor_um_s, passive_um_s`` (and ``active_um_s``), plus the vibration criterion
(VC-A 50 ... VC-E 3.12 um/s, data/active/vibration_criteria.toml) that the floor, the passive
and the active payload meet.
"""

from __future__ import annotations

import argparse

from ._common import arguments, inputs

NAME = "floor"
HELP = "payload velocity per 1/3-octave band on a vibrating floor (VC criteria), passive and active"
TABULAR = True

#: Columns without ``--controller``.
PASSIVE_COLUMNS = ["member", "band_hz", "floor_um_s", "passive_um_s", "passive_linear_um_s", "vc_floor",
                   "vc_passive", "failed"]
#: Longest measuring record (s) accepted.
MAX_DURATION_S = 120.0


def _own(p: argparse.ArgumentParser) -> None:
    """``--spectrum``, ``--controller``, ``--family``, ``--duration``, ``--tones``, ``--multitone``, ``--seed``, ``--jobs``."""
    from .active import CONTROLLERS

    p.add_argument("--spectrum", required=True, metavar="vc-a|FILE",
                   help="floor spectrum: vc-a (50 um/s in every 1/3-octave band, 1-100 Hz) or a CSV "
                        "with columns band_hz, velocity_um_s (required)")
    p.add_argument("--controller", default=None, choices=CONTROLLERS, metavar="NAME",
                   help="controller to run beside the passive spring (a built-in name; default: passive only)")
    p.add_argument("--family", default=None, metavar="NAME",
                   help="run on every member of this family (the controller designed on its nominal member; "
                        "default: the one set of --set/--params)")
    p.add_argument("--duration", type=float, default=16.0, metavar="S",
                   help=f"measuring record in s, in [4, {MAX_DURATION_S:g}] (default 16; sets the "
                        "lowest band's resolution)")
    p.add_argument("--tones", type=int, default=8, metavar="N", help="tones per band, in [1, 64] (default 8)")
    p.add_argument("--multitone", action="store_true", help="one tone at each band centre instead (default: random tones)")
    p.add_argument("--seed", type=int, default=0, help="seed of the floor motion and the sensor noise, an integer in [0, 2**32) (default 0)")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="worker processes, an integer >= 1 (default: the usable CPUs)")


add_arguments = arguments("actuator", "point", _own, "source", "output")


def run(args: argparse.Namespace):
    """Run the passive spring (and the controller) on the floor motion; one row per member and band.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options.

    Returns
    -------
    pandas.DataFrame
        ``pneustudy.active.FLOOR_COLUMNS`` (without the active columns when no
        ``--controller`` is given).
    """
    base, m, pressure, _ = inputs(args, freq=False)
    if not 4.0 <= args.duration <= MAX_DURATION_S:
        raise ValueError(f"--duration: {args.duration:g} s is out of range; allowed [4, {MAX_DURATION_S:g}] s")
    if not 1 <= args.tones <= 64:
        raise ValueError(f"--tones: {args.tones} is out of range; allowed [1, 64]")
    if args.jobs is not None and args.jobs < 1:
        raise ValueError(f"--jobs: {args.jobs} is out of range; allowed an integer >= 1")
    if not 0 <= args.seed < 2**32:
        raise ValueError(f"--seed: {args.seed} is out of range; allowed [0, 2**32)")
    if args.family is not None and ({"set", "params"} & set(getattr(args, "_given", set()))):
        raise ValueError("--family: not with --set/--params (the family's nominal member is the design set)")
    from .. import active

    active.spectrum(args.spectrum)  # a bad file: one line before any run
    if args.family is not None:
        active.family_sets(args.family)
    plant = active.make_plant(args.actuator, m, pressure, params=base)
    table = active.floor_table(plant, args.controller, args.spectrum, family=args.family, seed=args.seed,
                               tones=args.tones, multitone=args.multitone, measure=args.duration, n_jobs=args.jobs)
    if args.controller is None:
        return table[PASSIVE_COLUMNS]
    return table
