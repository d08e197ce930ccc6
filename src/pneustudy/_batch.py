"""Batch runner of :func:`pneustudy.simulate.sweep`: many sine runs in one compiled call; private."""

from __future__ import annotations

import functools
import math
from typing import Any, Mapping, Sequence

import numpy as np

from . import linear, params as _params, units
from ._grid import (AUTO_EXTEND, MEMORY, decay_duration, rig_error, status_of, summarize, time_grid, unresolved_message,
                    unresolved_mode_hz)
from ._packing import model_kwargs, pack_rig
from .fractional import exact_weights, soe_tail
from .params import ParameterSet
from .rig import RigModel


@functools.lru_cache(maxsize=1)
def baseline() -> ParameterSet:
    """The ``baseline`` set, loaded once (the warm-up run).

    Returns
    -------
    pneustudy.params.ParameterSet
    """
    return _params.load("baseline")


def run_chunk(specs: Sequence[tuple[ParameterSet, float, dict]], opts: Mapping[str, Any]
               ) -> list[dict[str, Any]]:
    """Run a list of ``(params, freq_hz, label)`` sine runs; top level so that it pickles.

    With an automatic duration, runs that have not settled are continued to twice the number
    of periods, at most ``auto_extend`` times.

    Parameters
    ----------
    specs : sequence of (ParameterSet, float, dict)
        Operating point, frequency (Hz) and the label columns of each run.
    opts : mapping
        Run options of :func:`pneustudy.simulate.sweep` (``duration``, ``on_error`` ...).

    Returns
    -------
    list of dict
        One summary row per run.
    """
    results = batch(specs, opts)
    rows = []
    on_error = opts.get("on_error", "flag")
    for (p, f, label), res in zip(specs, results):
        head = {"freq_hz": float(f), "mass_kg": p.rig.payload,
                "pressure_bar": p.gas.pressure_abs / units.BAR, "eps2": p.geometry.eps2,
                "model": "nonlinear", **label}
        code, s = res
        where = f" at {f:g} Hz, {p.rig.payload:g} kg, {p.gas.pressure_abs / units.BAR:g} bar"
        if code != 0:
            err = rig_error(code, s["step"], s["dt_s"], where)
            if on_error == "raise":
                raise err
            rows.append({**head, "T_pct": math.nan, "status": status_of(code), "error": str(err)})
            continue
        f_mode = unresolved_mode_hz(p, s["dt_s"])
        if f_mode is not None:  # the step misses the fastest mode: its T is the step's artefact
            s = {**s, "settled": False, "status": "not settled"}
        row = {**head, **s}
        if s["status"] != "ok":  # no steady window: no T to report
            msg = (unresolved_message(f_mode, s["dt_s"], where) if f_mode is not None else
                   f"simulate: not settled{where}: the per-period T still changed by more than "
                   f"tol = {float(opts.get('tol', 1e-3)):g} after {s['duration_s']:.6g} s")
            if on_error == "raise":
                raise RuntimeError(msg)
            if on_error == "keep":  # the caller judges steadiness itself: T of the last periods, flagged
                row["error"] = ""
            else:
                row.update({"T_pct": math.nan, "error": msg})
        elif on_error in ("flag", "keep"):
            row["error"] = ""
        rows.append(row)
    return rows


def batch(specs: Sequence[tuple[ParameterSet, float, dict]],
           opts: Mapping[str, Any]) -> list[tuple[int, dict[str, Any]]]:
    """Run a batch in one compiled call per attempt; unsettled runs are continued from their
    state (the first periods are not simulated again).

    Parameters
    ----------
    specs : sequence of (ParameterSet, float, dict)
        Operating point, frequency (Hz) and label of each run.
    opts : mapping
        Run options (``decay_rerun=False``: no rerun of a run still unsettled after the
        extensions).

    Returns
    -------
    list of (int, dict)
        Status code (0 = ok) and the summary (or the failing step) of each run.
    """
    from . import _kernel  # numba: compiling/loading the kernels costs seconds, only when running

    R = len(specs)
    memory = int(opts.get("memory", MEMORY))
    scheme = opts.get("scheme", "wsgd")
    extend = int(opts.get("auto_extend", AUTO_EXTEND)) if opts.get("duration") is None else 0
    tol = float(opts.get("tol", 1e-3))
    discard = opts.get("discard")
    mkw = model_kwargs(opts)
    prms = np.zeros((R, _kernel.N_PRM))
    hs = np.zeros(R)
    nsteps = np.zeros(R, dtype=np.int64)
    nper = np.zeros(R, dtype=np.int64)
    nblk = np.zeros(R, dtype=np.int64)
    amps = np.zeros(R)
    omegas = np.zeros(R)
    w_ex = np.zeros((R, memory + 1))
    soes = []
    for i, (p, f, _) in enumerate(specs):
        model = RigModel.from_params(p, **mkw)
        h, npp, nP = time_grid(f, opts.get("duration"), opts.get("dt"),
                               steps_per_period=opts.get("steps_per_period"))
        prms[i] = pack_rig(model)
        hs[i], nper[i], nblk[i], nsteps[i] = h, npp, nP, npp * nP
        amps[i] = p.excitation.amplitude_at(f)
        omegas[i] = 2.0 * math.pi * f
        w_ex[i] = exact_weights(model.alpha, memory, scheme)
        soes.append(soe_tail(model.alpha, memory, int(nsteps[i]) << extend, scheme)[:2])
    Ls = np.array([len(r) for r, _ in soes], dtype=np.int64)
    L = int(Ls.max())
    soe_r = np.zeros((R, L))
    soe_d = np.zeros((R, L))
    for i, (r, d) in enumerate(soes):
        soe_r[i, : len(r)] = r
        soe_d[i, : len(d)] = d
    acc = np.zeros((R, 6, int(nblk.max()) << extend))
    scal = np.zeros((R, 3))
    status = np.zeros((R, 2), dtype=np.int64)
    states = np.zeros((R, _kernel.state_size(memory, L)))
    i0s = np.zeros(R, dtype=np.int64)
    rigid = prms[:, _kernel.I_KC] <= 0.0
    out: list[tuple[int, dict[str, Any]]] = [None] * R  # type: ignore[list-item]
    todo = np.arange(R, dtype=np.int64)
    for attempt in range(extend + 1):
        _kernel.run_batch(todo, prms, hs, i0s, nsteps, amps, omegas, w_ex, soe_r, soe_d, Ls, nper,
                          nblk, acc, scal, status, states)
        again = []
        for i in todo:
            if status[i, 0] != 0:
                out[i] = (int(status[i, 0]), {"step": int(status[i, 1]), "dt_s": float(hs[i])})
                continue
            a = acc[i, :, : nblk[i]]
            if rigid[i]:
                a[4], a[5] = a[2], a[0]
            s, _ = summarize(a, scal[i], int(nper[i]), float(hs[i]), tol, discard)
            out[i] = (0, s)
            if not s["settled"] and attempt < extend:
                again.append(i)
        if not again:
            break
        todo = np.array(again, dtype=np.int64)
        i0s[todo] = nsteps[todo]
        nblk[todo] *= 2
        nsteps[todo] = nper[todo] * nblk[todo]
    if extend > 0 and opts.get("decay_rerun", True):
        # still not settled after the extensions: run again for as long as the slowest mode
        # needs to decay (a lightly damped rig), if that is longer than what was run;
        # ``decay_rerun=False`` (the Sobol analysis) leaves the run flagged not settled
        for i, (p, f, label) in enumerate(specs):
            code, s = out[i]
            if code != 0 or s["settled"]:
                continue
            need = decay_duration(p, f)
            if need > s["duration_s"] * (1 + 1e-9):
                out[i] = batch([(p, f, label)], {**opts, "duration": need, "auto_extend": 0})[0]
    return out


def linear_rows(specs: Sequence[tuple[ParameterSet, float, dict]]) -> list[dict[str, Any]]:
    """Sweep rows of the linear model (:func:`pneustudy.linear.transmissibility`).

    Parameters
    ----------
    specs : sequence of (ParameterSet, float, dict)
        Operating point, frequency (Hz) and label of each run.

    Returns
    -------
    list of dict
    """
    rows = []
    for p, f, label in specs:
        T = float(np.asarray(linear.transmissibility(p, np.array([f])), dtype=float).ravel()[0])
        Tp = float(np.asarray(linear.transmissibility(p, np.array([f]), "payload"), dtype=float).ravel()[0])
        vs = 2.0 * math.pi * f * p.excitation.amplitude_at(f)
        rows.append({"freq_hz": float(f), "mass_kg": p.rig.payload,
                     "pressure_bar": p.gas.pressure_abs / units.BAR, "eps2": p.geometry.eps2,
                     "model": "linear", **label, "T_pct": 100.0 * T,
                     "v_source_peak_mps": vs, "v_platform_peak_mps": T * vs, "v_payload_peak_mps": Tp * vs,
                     "v_source_rms_mps": vs / math.sqrt(2), "v_platform_rms_mps": T * vs / math.sqrt(2),
                     "pressure_peak_bar": math.nan, "pressure_min_bar": math.nan,
                     "stroke_mm": math.nan, "settled": True, "window_start_s": math.nan,
                     "window_end_s": math.nan, "duration_s": math.nan, "dt_s": math.nan, "status": "ok"})
    return rows
