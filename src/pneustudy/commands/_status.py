"""The ``status`` column of a scan on the command line: ``--strict`` and the count on stderr (private)."""

from __future__ import annotations

import argparse
import warnings


def add_strict(p: argparse.ArgumentParser) -> None:
    """``--strict``: a point that reaches an end stop or does not settle is an error (exit 1).

    Parameters
    ----------
    p : argparse.ArgumentParser
    """
    p.add_argument("--strict", action="store_true",
                   help="exit 1 (no output) if any point reaches an end stop or does not settle; by default "
                        "such points are rows with T empty and their status, counted on stderr")


def check_status(df, args: argparse.Namespace):
    """Count the points whose ``status`` is not ``ok``: a warning on stderr, or with ``--strict`` an error.

    Parameters
    ----------
    df : pandas.DataFrame
        The scan, with a ``status`` column.
    args : argparse.Namespace
        The parsed command (``strict``).

    Returns
    -------
    pandas.DataFrame
        ``df`` unchanged.

    Raises
    ------
    RuntimeError
        With ``--strict``, if any point is not ``ok`` (exit status 1).
    """
    bad = df[df["status"] != "ok"]
    if bad.empty:
        return df
    counts = ", ".join(f"{n} {s}" for s, n in bad["status"].value_counts(sort=False).items())
    where = ", ".join(f"{f:g}" for f in bad["freq_hz"].drop_duplicates()[:10])
    more = " ..." if bad["freq_hz"].nunique() > 10 else ""
    msg = f"{len(bad)} of {len(df)} points have no T ({counts}; at {where}{more} Hz)"
    if getattr(args, "strict", False):
        raise RuntimeError(f"{msg}; --strict")
    warnings.warn(f"{msg}: their T is empty, see the status column")
    return df
