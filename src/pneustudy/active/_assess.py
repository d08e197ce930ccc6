"""Judging a controller: stability margins on the linear loop, and one score against the built-ins.

Two questions a designer asks of a new law, answered on the same plant as the built-ins
(private module; the functions are exported by :mod:`pneustudy.active`):

:func:`stability_margins`
    Is the linear closed loop stable, and by how much? The evaluation model of
    :func:`~pneustudy.active.linear_loop` carries the bogie velocity as a state driven only
    by the measured bogie acceleration (``vi' = ai - 2 pi leak vi``); its pole
    ``exp(-2 pi leak Ts)`` (0.999994 at 1 kHz) is in every closed loop, whatever the
    controller, and says nothing about the design. Such *fixed* modes (a state whose row of
    the closed-loop matrix has only its diagonal entry) are set apart; the verdict uses the
    others. The margins break the loop at the actuator command: ``L(z) = -K(z) P(z)`` with
    ``P`` the plant from command to measurements ``[a0, ai, z, p - P_eq]`` (the truth
    filter and the one-sample delay included) and ``K`` the controller's
    ``linear_system()``; gain margin, phase margin and the modulus margin ``min |1 + L|``
    (the inverse of the peak sensitivity) by :func:`control.stability_margins`.
:func:`score`
    How good is it? Every controller, the reader's and the built-ins, is run on the same
    nonlinear closed loop (:func:`~pneustudy.active.evaluate`, same noise seed) at the same
    frequencies; the score is the geometric mean over the frequencies of ``T / T_passive``
    (below 1: better than the passive spring; 0.5: half the transmissibility on average).
    A controller that violates a limit (stroke, force, pressure) or whose linear loop is
    unstable ranks after all that do not.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from ._linear_loop import controller_matrices
from ._design_model import design_model
from ._plants import Plant

__all__ = ["gain_range", "fixed_modes", "loop_transfer", "loop_response", "margins_from_response", "stability_margins", "score", "SCORE_AGAINST", "SCORE_FREQS"]

#: Built-in controllers :func:`score` ranks a design against by default (the fast ones).
SCORE_AGAINST = ("passive", "skyhook", "pid", "lqr")
#: Default frequencies of :func:`score` (Hz): below, at and above the suspension resonance.
SCORE_FREQS = (1.0, 3.0, 7.0, 10.0, 20.0, 40.0, 100.0)


def fixed_modes(A: np.ndarray, tol: float = 0.0) -> np.ndarray:
    """States of ``A`` no other state drives: their row holds only the diagonal entry.

    Such a state evolves on its own (the measured bogie velocity, driven by the bogie
    acceleration alone), so its eigenvalue ``A[i, i]`` is a pole of every closed loop.

    Parameters
    ----------
    A : numpy.ndarray
        Square state matrix.
    tol : float
        Off-diagonal entries with ``|a| <= tol`` count as zero.

    Returns
    -------
    numpy.ndarray of bool
        One flag per state.
    """
    A = np.asarray(A, float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A: expected a square matrix, got shape {A.shape}")
    off = np.abs(A - np.diag(np.diag(A))) > tol
    return ~off.any(axis=1)


def loop_transfer(plant: Plant, controller: Any):
    """The loop broken at the actuator command, ``L(z) = -K(z) P(z)`` (negative-feedback convention).

    Parameters
    ----------
    plant : Plant
    controller : Controller
        Must provide ``linear_system()`` (every built-in causal controller and
        :class:`~pneustudy.active.LinearController` do).

    Returns
    -------
    control.StateSpace
        Discrete SISO system (sample time ``plant.Ts``); the closed loop is stable iff
        ``1 + L`` has no zeros outside the unit circle.
    """
    import control

    Ac, Bc, Cc, Dc = controller_matrices(controller)
    nc = Ac.shape[0]
    # the evaluation model of linear_loop: the truth filter, the delay, a slow leak on vi
    m = design_model(plant, order=plant.truth_order, band=plant.truth_band, leak_hz=1e-3)
    Cy = np.vstack([m.out["a0"], np.zeros(m.nx), m.out["z"], m.out["p"]])
    P = control.ss(m.A, m.B, Cy, np.zeros((4, 1)), plant.Ts)
    if nc:
        K = control.ss(Ac, Bc, Cc, Dc, plant.Ts)
    else:
        K = control.ss([], [], [], Dc, plant.Ts)
    return -control.series(P, K)


def loop_response(plant: Plant, controller: Any, n: int = 6000, f_lo_hz: float = 0.01
                  ) -> tuple[np.ndarray, np.ndarray]:
    """``L(exp(j w Ts))`` of :func:`loop_transfer` on a dense log grid up to the Nyquist frequency.

    Parameters
    ----------
    plant : Plant
    controller : Controller
    n : int
        Number of frequencies.
    f_lo_hz : float
        Lowest frequency (Hz).

    Returns
    -------
    f_hz, L : numpy.ndarray
        Frequencies (Hz) and the complex loop response.
    """
    L = loop_transfer(plant, controller)
    f = np.geomspace(f_lo_hz, 0.5 / plant.Ts, n)
    z = np.exp(2j * math.pi * f * plant.Ts)
    A, B, C, D = (np.asarray(x) for x in (L.A, L.B, L.C, L.D))
    nx = A.shape[0]
    I = np.eye(nx)
    out = np.empty(n, complex)
    for i, zi in enumerate(z):
        out[i] = (C @ np.linalg.solve(zi * I - A, B))[0, 0] + D[0, 0] if nx else D[0, 0]
    return f, out


def margins_from_response(f_hz: np.ndarray, L: np.ndarray) -> dict[str, float]:
    """Gain, phase and modulus margins of a loop response (negative feedback, ``1 + L``).

    Gain crossovers (``|L| = 1``) give the phase margin: at each, the smallest phase change
    that puts ``L`` on -1, ``180 deg - |arg L|`` with ``arg L`` in (-180, 180] deg; the
    smallest over the crossovers is reported, with ``phase_margin_lead`` True when that change
    is a lead (``L`` in the upper half-plane there: a loop that crosses ``|L| = 1`` upwards at
    low frequency with a leading phase, as an acceleration-fed loop does below its band).
    python-control's :func:`control.stability_margins` reports the same crossover as
    ``remainder(arg L, 360) - 180``, the lag convention, which is negative at a leading
    crossover even when the loop is stable; the magnitude is the same.
    :func:`stability_margins`, which knows whether the loop is stable, gives the margin a
    minus sign for an unstable loop. Phase crossovers (``L`` real and negative) give the gain
    margin ``-20 log10 |L|`` in dB
    (the one nearest 0 dB: positive means the gain may grow by that much, negative that it
    may only shrink by that much: a conditionally stable loop); the modulus margin is
    ``min |1 + L|``. Crossings are located by linear interpolation between grid points.

    Parameters
    ----------
    f_hz : numpy.ndarray
        Increasing frequencies (Hz).
    L : numpy.ndarray
        Complex loop response at ``f_hz``.

    Returns
    -------
    dict
        ``gain_margin_db``, ``phase_margin_deg`` (>= 0; ``inf`` without a crossover),
        ``phase_margin_lead`` (the margin is to a phase lead; False without a crossover),
        ``modulus_margin``, ``f_phase_crossover_hz``, ``f_gain_crossover_hz``, ``f_modulus_hz``.
    """
    f = np.asarray(f_hz, float)
    L = np.asarray(L, complex)
    mag = np.abs(L)
    out = {"gain_margin_db": float("inf"), "phase_margin_deg": float("inf"), "phase_margin_lead": False,
           "f_phase_crossover_hz": float("nan"), "f_gain_crossover_hz": float("nan")}
    lm = np.log(np.maximum(mag, 1e-300))
    for i in np.flatnonzero(np.sign(lm[:-1]) != np.sign(lm[1:])):
        w = lm[i] / (lm[i] - lm[i + 1])
        Li = L[i] + w * (L[i + 1] - L[i])
        arg = float(np.degrees(np.angle(Li)))  # (-180, 180]
        pm = 180.0 - abs(arg)  # the smaller of the lag (180 + arg) and the lead (180 - arg) to -1
        if pm < out["phase_margin_deg"]:
            out["phase_margin_deg"] = pm
            out["phase_margin_lead"] = bool(arg > 0)
            out["f_gain_crossover_hz"] = float(f[i] + w * (f[i + 1] - f[i]))
    im = L.imag
    for i in np.flatnonzero((np.sign(im[:-1]) != np.sign(im[1:])) & (im[:-1] != 0)):
        w = im[i] / (im[i] - im[i + 1])
        re = L.real[i] + w * (L.real[i + 1] - L.real[i])
        if re < 0:
            gm = -20 * math.log10(-re)
            if abs(gm) < abs(out["gain_margin_db"]):
                out["gain_margin_db"] = gm
                out["f_phase_crossover_hz"] = float(f[i] + w * (f[i + 1] - f[i]))
    d = np.abs(1 + L)
    j = int(np.argmin(d))
    out["modulus_margin"] = float(d[j])
    out["f_modulus_hz"] = float(f[j])
    return out


def _scaled(plant: Plant, lin, k: float):
    from ._controllers import LinearController

    Ac, Bc, Cc, Dc = lin
    return LinearController(plant, Ac, Bc, np.asarray(Cc, float) * k, np.asarray(Dc, float) * k, clip=False)


def _max_pole(A: np.ndarray) -> float:
    keep = ~fixed_modes(A)
    p = np.linalg.eigvals(A[np.ix_(keep, keep)])
    return float(np.max(np.abs(p))) if p.size else 0.0


def gain_range(plant: Plant, controller: Any, *, k_max: float = 100.0, rtol: float = 1e-3) -> tuple[float, float]:
    """Factors ``k`` on the controller's output for which the linear closed loop stays stable.

    The loop's own answer to "how far is this design from instability": the controller's
    command is scaled by ``k`` (``u = k K(z) y``) and the closed-loop poles, fixed modes set
    apart (:func:`fixed_modes`), are computed on a log grid from 1 outwards to ``1/k_max``
    and ``k_max``; the first unstable factor on each side is refined by bisection. Unlike a
    gain margin read off one phase crossover, this holds for a conditionally stable loop too.

    Parameters
    ----------
    plant : Plant
    controller : Controller
        With ``linear_system()``; its loop must be stable at ``k = 1``.
    k_max : float
        Largest factor searched (and ``1/k_max`` the smallest).
    rtol : float
        Relative accuracy of the bounds.

    Returns
    -------
    k_low, k_high : float
        Stable for ``k_low < k < k_high``; ``0.0`` / ``inf`` if no instability within the search.
    """
    from ._linear_loop import linear_loop

    sysc = getattr(controller, "linear_system", None)
    lin = sysc() if callable(sysc) else None
    if lin is None:
        raise ValueError(f"controller: {getattr(controller, 'name', controller)!r} has no linear_system()")

    def stable(k: float) -> bool:
        return _max_pole(linear_loop(plant, _scaled(plant, lin, k))[0]) < 1.0

    if not stable(1.0):
        raise ValueError("controller: the linear closed loop is unstable at k = 1 (no stable gain range around it)")
    out = []
    for direction in (-1, 1):
        ks = np.geomspace(1.0, k_max ** direction, 25)[1:]
        good, bad = 1.0, None
        for k in ks:
            if stable(float(k)):
                good = float(k)
            else:
                bad = float(k)
                break
        if bad is None:
            out.append(0.0 if direction < 0 else float("inf"))
            continue
        while abs(bad / good - 1) > rtol:
            mid = math.sqrt(good * bad)
            if stable(mid):
                good = mid
            else:
                bad = mid
        out.append(math.sqrt(good * bad))
    return out[0], out[1]


def stability_margins(plant: Plant, controller: Any) -> dict[str, Any]:
    """Stability of the linear closed loop without its fixed pole, and the loop's margins.

    Parameters
    ----------
    plant : Plant
    controller : Controller
        With ``linear_system()``.

    Returns
    -------
    dict
        ``stable`` (bool: every pole but the fixed ones inside the unit circle), ``max_pole``
        (largest ``|p|`` of those), ``fixed_poles`` (the controller-independent poles set
        apart), ``gain_margin_db`` (``inf`` if the phase never crosses -180 deg),
        ``phase_margin_deg`` (:func:`margins_from_response`: the smallest phase change, lag or
        lead, that puts ``L`` on -1 at a gain crossover; positive for a stable loop, negative
        for an unstable one; ``inf`` if ``|L|`` never crosses 1), ``phase_margin_lead`` (that
        change is a lead), ``modulus_margin``
        (``min |1 + L|`` over the frequency axis; 1/it is the peak sensitivity), and the
        frequencies (Hz) of the phase crossover, the gain crossover and the modulus minimum,
        and ``gain_range_db`` (:func:`gain_range` in dB: the loop stays stable for output
        factors between these two; NaN if unstable).

    Examples
    --------
    >>> from pneustudy import active
    >>> plant = active.force_plant(mass_kg=10, pressure_bar=1.2)
    >>> sm = active.stability_margins(plant, active.make_controller("skyhook", plant))
    >>> bool(sm["stable"]), bool(sm["gain_margin_db"] > 0), bool(sm["phase_margin_deg"] > 0)
    (True, True, True)
    """
    from ._linear_loop import linear_loop

    A = linear_loop(plant, controller)[0]
    fixed = fixed_modes(A)
    keep = ~fixed
    poles = np.linalg.eigvals(A[np.ix_(keep, keep)])
    # a fixed state's row is diagonal, so after a permutation A is block triangular and the
    # other poles are those of A[keep, keep]
    f, Lw = loop_response(plant, controller)
    m = margins_from_response(f, Lw)
    stable = bool(np.max(np.abs(poles)) < 1.0) if poles.size else True
    if not stable and math.isfinite(m["phase_margin_deg"]):
        m["phase_margin_deg"] = -m["phase_margin_deg"]
    if stable:
        k_lo, k_hi = gain_range(plant, controller)
        m["gain_range_db"] = (20 * math.log10(k_lo) if k_lo > 0 else -float("inf"),
                              20 * math.log10(k_hi) if np.isfinite(k_hi) else float("inf"))
    else:
        m["gain_range_db"] = (float("nan"), float("nan"))
    return {
        "stable": stable,
        "max_pole": float(np.max(np.abs(poles))) if poles.size else 0.0,
        "fixed_poles": np.diag(A)[fixed].copy(),
        **m,
    }


def score(plant: Plant, controller: Any, freqs_hz: Sequence[float] = SCORE_FREQS, *,
          against: Sequence[str] | dict = SCORE_AGAINST, name: str | None = None, seed: int = 0):
    """Rank a controller against the built-ins on the nonlinear closed loop: one table, best first.

    Parameters
    ----------
    plant : Plant
        The plant every controller runs on (the built-ins are designed for it).
    controller : controller or callable, or dict of name to controller
        The design(s) to rank.
    freqs_hz : sequence of float
        Excitation frequencies (Hz); default ``SCORE_FREQS``.
    against : sequence of str or dict
        Built-in names (:func:`~pneustudy.active.make_controller`) or ``{name: controller}``;
        ``passive`` is always included (it is the reference of the score).
    name : str, optional
        Name of ``controller`` in the table (default its ``name`` attribute).
    seed : int
        Noise seed, the same for every controller.

    Returns
    -------
    pandas.DataFrame
        One row per controller, sorted by ``rank``: ``controller``, ``score`` (geometric mean
        of ``T / T_passive`` over ``freqs_hz``; lower is better), ``worst_ratio`` (largest
        ``T / T_passive``), ``T_pct@<f>`` per frequency, ``rms_force_n`` and ``peak_stroke_mm``
        (largest over the frequencies), ``violations`` (limit violations, summed) and
        ``violations_at_hz`` (the frequencies with any, comma-separated), ``failed_at_hz``
        (the frequencies whose run reached an end stop or did not settle, with the status:
        no T there; the score and ``worst_ratio`` use the frequencies where both the controller
        and the passive reference have a T, and a controller failing where the passive
        reference did not ranks after all that do not),
        ``stable`` and ``gain_margin_db``, ``phase_margin_deg``, ``modulus_margin``
        (:func:`stability_margins`; NaN for a law without ``linear_system()``), ``rank``.
    """
    import pandas as pd

    from ._evaluate import evaluate
    from ._registry import make_controller

    mine = dict(controller) if isinstance(controller, dict) else \
        {name or getattr(controller, "name", None) or getattr(controller, "__name__", "yours"): controller}
    builtins = dict(against) if isinstance(against, dict) else {n: make_controller(n, plant) for n in against}
    if "passive" not in builtins:
        builtins = {"passive": make_controller("passive", plant), **builtins}
    ctrls = {**builtins, **{k: v for k, v in mine.items() if k not in builtins}}
    f = [float(x) for x in freqs_hz]
    runs = {n: evaluate(plant, c, f, seed=seed, extra=True, name=n) for n, c in ctrls.items()}
    Tp = runs["passive"]["T_pct"].to_numpy()
    ref_ok = np.isfinite(Tp)
    rows = []
    for n, r in runs.items():
        T = r["T_pct"].to_numpy(float)
        use = ref_ok & np.isfinite(T)
        ratio = T[use] / Tp[use]
        row = {"controller": n,
               "score": float(np.exp(np.mean(np.log(ratio)))) if ratio.size else float("nan"),
               "worst_ratio": float(ratio.max()) if ratio.size else float("nan")}
        row.update({f"T_pct@{fi:g}": float(t) for fi, t in zip(f, T)})
        row.update({"rms_force_n": float(np.nanmax(r["rms_force_n"])) if r["rms_force_n"].notna().any() else float("nan"),
                    "peak_stroke_mm": float(np.nanmax(r["peak_stroke_mm"])) if r["peak_stroke_mm"].notna().any()
                    else float("nan"),
                    "violations": int(np.nansum(r["violations"].to_numpy(float))),
                    "violations_at_hz": ", ".join(f"{fi:g}" for fi, v in zip(f, r["violations"]) if v > 0),
                    "failed_at_hz": ", ".join(f"{fi:g} ({s})" for fi, s in zip(f, r["status"]) if s != "ok")})
        try:
            sm = stability_margins(plant, ctrls[n])
            row.update({"stable": sm["stable"], "gain_margin_db": sm["gain_margin_db"],
                        "phase_margin_deg": sm["phase_margin_deg"], "modulus_margin": sm["modulus_margin"]})
        except ValueError:  # no linear_system(): a nonlinear or function law
            row.update({"stable": None, "gain_margin_db": float("nan"), "phase_margin_deg": float("nan"),
                        "modulus_margin": float("nan")})
        rows.append(row)
    df = pd.DataFrame(rows)
    # a controller that fails a point the passive reference measured ranks after those that do not
    own_fail = [any(s != "ok" for s, ok in zip(runs[n]["status"], ref_ok) if ok) for n in df["controller"]]
    bad = (df["violations"] > 0) | (df["stable"] == False) | np.array(own_fail, bool)  # noqa: E712 (None: unknown)
    order = df.assign(_bad=bad).sort_values(["_bad", "score"]).index
    df["rank"] = 0
    df.loc[order, "rank"] = np.arange(1, len(df) + 1)
    return df.sort_values("rank").reset_index(drop=True)
