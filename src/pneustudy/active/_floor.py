"""Broadband floor vibration and the vibration criteria (private module).

A precision machine stands on a floor that moves at every frequency at once, at micrometres
per second. :class:`FloorMotion` is such a motion of the bogie (the floor under the spring),
synthesised from a one-third-octave velocity spectrum as a sum of tones with seeded random
frequencies and phases (``tones`` per band; one tone at each band centre for a multi-tone
test); :func:`band_velocities` reads a velocity record back band by band; :func:`floor_table`
runs the passive spring and a controller on it, with and without the bearings' Coulomb
friction, and says which vibration criterion (:func:`vibration_criteria`, data/active) the
payload meets.
"""

from __future__ import annotations

import io
import math
import tomllib
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .. import params as _params
from .._validate import check_positive, check_range
from ._plants import Plant, Sensors, make_plant

#: The one-third-octave band centres of the study, 1-100 Hz (base ten: ``10^(n/10)``).
BANDS_HZ = tuple(10 ** (n / 10) for n in range(0, 21))

#: Sensors of the floor study: a seismic accelerometer (about 1 ug/sqrt(Hz), 2e-5 m/s^2 over
#: the 500 Hz band), a capacitive gap sensor (20 nm) and a 1 Pa pressure transducer; the rig's
#: default sensors (1 mg accelerometers) are noisier than a VC-A floor below 10 Hz.
FLOOR_SENSORS = Sensors(acc_noise=2e-5, z_noise=2e-8, p_noise=1.0)

#: Settling (s) and measuring time (s) of a floor run; the record sets the lowest band's resolution.
FLOOR_SETTLE_S = 3.0
FLOOR_MEASURE_S = 16.0

#: Columns of :func:`floor_table`.
FLOOR_COLUMNS = ["member", "band_hz", "floor_um_s", "passive_um_s", "passive_linear_um_s", "active_um_s",
                 "active_linear_um_s", "controller", "vc_floor", "vc_passive", "vc_active", "failed"]

_VC_FILE = "vibration_criteria.toml"


def vibration_criteria() -> dict[str, float]:
    """The generic vibration criteria: class name -> limit (m/s, one-third-octave RMS velocity).

    Read from ``data/active/vibration_criteria.toml`` (with its sources: Ungar and Gordon
    1983; Gordon 1991), most lenient class first.

    Returns
    -------
    dict
        ``{"VC-A": 50e-6, ...}`` in m/s.
    """
    data = tomllib.loads((_params.DATA_DIR / "active" / _VC_FILE).read_text(encoding="utf-8"))
    cls = {k: float(v) * 1e-6 for k, v in data["classes"].items()}
    return dict(sorted(cls.items(), key=lambda kv: -kv[1]))


def vc_class(band_velocity: Sequence[float]) -> str:
    """The most stringent vibration criterion every band meets, or ``"above VC-A"``.

    A band at a class limit (within a relative 1e-6) meets that class.

    Parameters
    ----------
    band_velocity : array_like
        One-third-octave RMS velocities (m/s).

    Returns
    -------
    str
    """
    v = float(np.nanmax(np.asarray(band_velocity, float)))
    reached = "above " + next(iter(vibration_criteria()))
    for name, lim in vibration_criteria().items():
        if v <= lim * (1 + 1e-6):  # a floor given at a class limit meets it (rounding)
            reached = name
    return reached


def band_edges(centre_hz: float) -> tuple[float, float]:
    """Lower and upper edge (Hz) of the one-third-octave band at ``centre_hz`` (base ten).

    Parameters
    ----------
    centre_hz : float
    """
    return centre_hz * 10 ** (-1 / 20), centre_hz * 10 ** (1 / 20)


def spectrum(name_or_path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """A floor's one-third-octave velocity spectrum: ``vc-a`` (VC-A, 50 um/s in every band) or a CSV file.

    The CSV has the columns ``band_hz`` (a band centre, 1-100 Hz, one of ``BANDS_HZ``
    within 2 %) and ``velocity_um_s`` (RMS velocity in the band, >= 0, at most 1e5 um/s).

    Parameters
    ----------
    name_or_path : str or Path
        ``"vc-a"`` .. ``"vc-e"`` or a CSV file.

    Returns
    -------
    band_hz, velocity : numpy.ndarray
        Band centres (Hz) and RMS velocities (m/s).
    """
    text = str(name_or_path)
    crit = {k.lower(): v for k, v in vibration_criteria().items()}
    if text.lower() in crit:
        b = np.array(BANDS_HZ)
        return b, np.full(len(b), crit[text.lower()])
    import pandas as pd

    from .._files import read_text

    try:
        df = pd.read_csv(io.StringIO(read_text(text, option="spectrum")))
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as e:
        raise ValueError(f"spectrum: {text} is not a readable CSV ({str(e).splitlines()[0][:80]})") from None
    for col in ("band_hz", "velocity_um_s"):
        if col not in df.columns:
            raise ValueError(f"spectrum: column {col!r} missing in {text}; allowed columns band_hz, velocity_um_s")
    b = df["band_hz"].to_numpy(float)
    v = df["velocity_um_s"].to_numpy(float)
    if not len(b):
        raise ValueError(f"spectrum: no rows in {text}; allowed one row per band, 1-100 Hz")
    for fb in b:
        if not np.isfinite(fb) or min(abs(fb / np.array(BANDS_HZ) - 1)) > 0.02:
            raise ValueError(f"spectrum: band_hz {fb:g} is not a one-third-octave centre in 1-100 Hz; "
                             f"allowed {', '.join(f'{x:.3g}' for x in BANDS_HZ)}")
    if not np.all(np.isfinite(v)) or np.any(v < 0) or np.any(v > 1e5):
        raise ValueError(f"spectrum: velocity_um_s out of range in {text}; allowed [0, 1e5] um/s")
    if len(set(np.round(b, 1))) != len(b):
        raise ValueError(f"spectrum: a band is given twice in {text}; allowed one row per band")
    return b, v * 1e-6


def _derivative_method(n: int, name: str, summary: str):
    """The method ``name`` of :class:`FloorMotion`: the ``n``-th time derivative of its displacement."""
    def method(self, t: np.ndarray) -> np.ndarray:
        return self._derivative(t, n)

    method.__name__, method.__qualname__ = name, f"FloorMotion.{name}"
    method.__doc__ = f"{summary}\n\n        Parameters\n        ----------\n        t : numpy.ndarray\n        "
    return method


class FloorMotion:
    """Broadband bogie (floor) motion with a given one-third-octave velocity spectrum.

    ``v_i(t) = r(t) sum_k V_k cos(w_k t + phi_k)`` with ``tones`` tones per band at seeded
    random frequencies (uniform in the band on a log scale, or distinct bins of the grid
    ``1 / period``) and phases, ``V_k =
    v_band sqrt(2 / tones)`` (so each band's RMS velocity is ``v_band``), ``r`` a half-cosine
    ramp over ``ramp`` seconds (the rig starts from rest). ``multitone=True``: one tone at each
    band centre. Used by :func:`pneustudy.active.closed_loop` like :class:`Sine`.

    Parameters
    ----------
    band_hz, velocity : array_like
        Band centres (Hz) and RMS velocities (m/s).
    seed : int
        Seed of the tones' frequencies and phases.
    tones : int
        Tones per band (>= 1).
    multitone : bool
        One tone at each band centre instead.
    ramp : float
        Start-up ramp (s), > 0.
    period : float, optional
        Put the tones on the frequency grid ``k / period`` (a random-phase multisine periodic
        in ``period``): a record of that length holds each band's RMS exactly.

    Attributes
    ----------
    freq_hz : float
        The lowest band centre (Hz): what sets the run's default times.
    """

    def __init__(self, band_hz: Sequence[float], velocity: Sequence[float], *, seed: int = 0, tones: int = 8,
                 multitone: bool = False, ramp: float = 1.0, period: float | None = None) -> None:
        b = np.asarray(band_hz, float)
        v = np.asarray(velocity, float)
        if b.shape != v.shape or b.ndim != 1 or not len(b):
            raise ValueError("velocity: expected one value per band")
        if isinstance(tones, bool) or int(tones) != tones or tones < 1:
            raise ValueError(f"tones: {tones!r} is out of range; allowed an integer >= 1")
        self.ramp = check_positive("ramp", ramp, unit="s")
        self.period = None if period is None else check_positive("period", period, unit="s")
        rng = np.random.default_rng(seed)
        f, amp = [], []
        for fc, vb in zip(b, v):
            lo, hi = band_edges(fc)
            if multitone:
                fk = np.array([fc if self.period is None else max(1, round(fc * self.period)) / self.period])
            elif self.period is None:
                fk = np.exp(rng.uniform(math.log(lo), math.log(hi), int(tones)))
            else:  # on the record's frequency grid: the band's RMS over one period is exact
                ks = np.arange(math.ceil(lo * self.period), math.ceil(hi * self.period))
                if not len(ks):
                    ks = np.array([max(1, round(fc * self.period))])
                fk = np.sort(rng.choice(ks, size=min(int(tones), len(ks)), replace=False)) / self.period
            f.append(fk)
            amp.append(np.full(len(fk), vb * math.sqrt(2.0 / len(fk))))
        self.band_hz, self.velocity = b, v
        self.w = 2 * math.pi * np.concatenate(f)
        self.V = np.concatenate(amp)
        self.phase = rng.uniform(0, 2 * math.pi, len(self.w))
        self.freq_hz = float(b.min())
        self.amplitude = float(np.sqrt(np.sum((self.V / self.w) ** 2) / 2))
        self._cache: tuple | None = None

    def _sums(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``s = sum X_k sin``, ``s'`` and ``s''`` (displacement, velocity, acceleration without the ramp)."""
        t = np.asarray(t, float)
        key = (t.shape, float(t.reshape(-1)[0]) if t.size else 0.0, float(t.reshape(-1)[-1]) if t.size else 0.0)
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        out = [np.empty(t.shape) for _ in range(3)]
        X = self.V / self.w
        flat = t.reshape(-1)
        for i in range(0, len(flat), 20000):
            arg = np.outer(flat[i:i + 20000], self.w) + self.phase
            s, c = np.sin(arg), np.cos(arg)
            out[0].reshape(-1)[i:i + 20000] = s @ X
            out[1].reshape(-1)[i:i + 20000] = c @ self.V
            out[2].reshape(-1)[i:i + 20000] = -(s @ (self.V * self.w))
        self._cache = (key, (out[0], out[1], out[2]))
        return out[0], out[1], out[2]

    def _ramp(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(t, float)
        T = self.ramp
        inside = t < T
        x = np.where(inside, np.pi * np.clip(t, 0, T) / T, np.pi)
        r = 0.5 * (1 - np.cos(x))
        r1 = np.where(inside, 0.5 * np.pi / T * np.sin(x), 0.0)
        r2 = np.where(inside, 0.5 * (np.pi / T) ** 2 * np.cos(x), 0.0)
        return r, r1, r2

    def _derivative(self, t: np.ndarray, n: int) -> np.ndarray:
        """``d^n/dt^n`` (``n`` = 0, 1, 2) of the bogie displacement ``ramp(t) s(t)``, by Leibniz's rule."""
        s, r = self._sums(t), self._ramp(t)
        out = r[n] * s[0]
        for k in range(n - 1, -1, -1):
            out = out + math.comb(n, k) * r[k] * s[n - k]
        return out

    xi = _derivative_method(0, "xi", "Bogie displacement (m) at times ``t`` (s).")
    vi = _derivative_method(1, "vi", "Bogie velocity (m/s).")
    ai = _derivative_method(2, "ai", "Bogie acceleration (m/s^2).")


def band_velocities(v: np.ndarray, Ts: float, band_hz: Sequence[float] = BANDS_HZ, *, window: str = "hann"
                    ) -> np.ndarray:
    """One-third-octave RMS velocities (m/s) of a velocity record.

    Windowed spectrum (power-normalised), the power of the bins inside each band summed.

    Parameters
    ----------
    v : numpy.ndarray
        Velocity samples (m/s), period ``Ts``.
    Ts : float
        Sample period (s).
    band_hz : array_like
        Band centres (Hz).
    window : {'hann', 'rect'}
        ``rect`` for a record that is one period of the signal (no leakage).

    Returns
    -------
    numpy.ndarray
        RMS velocity in each band (m/s).
    """
    v = np.asarray(v, float)
    N = len(v)
    if window not in ("hann", "rect"):
        raise ValueError(f"window: {window!r} is not allowed; allowed 'hann', 'rect'")
    win = np.hanning(N) if window == "hann" else np.ones(N)
    V = np.fft.rfft((v - v.mean()) * win)
    P = 2 * np.abs(V) ** 2 / (N**2 * np.mean(win**2))
    f = np.fft.rfftfreq(N, Ts)
    out = []
    for fc in band_hz:
        lo, hi = band_edges(fc)
        out.append(math.sqrt(float(np.sum(P[(f >= lo) & (f < hi)]))))
    return np.array(out)


def _floor_run(task: dict) -> dict:
    """One floor run (worker): band velocities of the floor and the payload; ``failed`` on an end stop."""
    from ..rig import RigError
    from ._evaluate import closed_loop
    from ._family import controller_in_worker

    plant = task["plant"]
    exc = FloorMotion(task["band_hz"], task["velocity"], seed=task["seed"], tones=task["tones"],
                      multitone=task["multitone"], period=task["measure"])
    ctl = controller_in_worker(task["spec"])
    settle, measure = task["settle"], task["measure"]
    try:
        res = closed_loop(plant, ctl, exc, settle=settle, duration=settle + measure, seed=task["seed"],
                          friction_on="relative")
    except (RigError, RuntimeError) as e:
        return dict(task["key"], failed=True, error=str(e).splitlines()[0][:200], vp=None, vi=None)
    ts = res.timeseries
    w = ts["t"].to_numpy() > settle + 0.5 * plant.Ts
    bands = task["band_hz"]
    return dict(task["key"], failed=bool(res.summary["violations"] or res.summary["failures"]), error="",
                vp=band_velocities(ts["vp"].to_numpy()[w], plant.Ts, bands),
                # the floor motion is periodic in the record: its bands exactly, without a window
                vi=band_velocities(ts["vi"].to_numpy()[w], plant.Ts, bands, window="rect"))


def floor_table(plant: Plant, controller: Any = None, spectrum_name: str | Path = "vc-a", *, family: Any = None,
                seed: int = 0, tones: int = 8, multitone: bool = False, settle: float = FLOOR_SETTLE_S,
                measure: float = FLOOR_MEASURE_S, options: dict | None = None, n_jobs: int | None = None,
                sensors: Sensors | None = FLOOR_SENSORS):
    """Band-by-band payload velocity on a vibrating floor: passive and active, with and without friction.

    The controller is designed once on the nominal member (with the floor study's
    ``sensors``) and run on every member. "linear" columns: the same run with the bearing's
    friction coefficient set to zero; the others keep it, acting on the platform's velocity
    relative to the floor (``friction_on="relative"``: the guide stands on the floor).

    Parameters
    ----------
    plant : Plant
        Actuator, limits and operating point (its set is the nominal one without a family).
    controller : str or controller, optional
        A built-in name (designed on the nominal member) or a picklable controller; None:
        passive only.
    spectrum_name : str or Path
        ``"vc-a"`` or a CSV file (see :func:`spectrum`).
    family : optional
        See :func:`pneustudy.active.family_sets`.
    seed : int
        Seed of the floor motion and the sensor noise.
    tones : int
        Tones per band.
    multitone : bool
        One tone per band centre instead of random tones.
    settle, measure : float
        Settling and measuring time (s).
    options : dict, optional
        Keyword arguments of a built-in controller.
    n_jobs : int, optional
        Worker processes (default: the usable CPUs).
    sensors : Sensors or None
        Sensors of every plant (default ``FLOOR_SENSORS``; None: the plant's own).

    Returns
    -------
    pandas.DataFrame
        ``FLOOR_COLUMNS``: one row per member and band, velocities in um/s; ``vc_*`` the
        class the whole spectrum meets (the same on every row of a member).
    """
    import pandas as pd

    from ._family import controller_spec, default_jobs, design_plant, family_sets, plant_limits, run_all

    if not isinstance(plant, Plant):
        raise ValueError(f"plant: expected a Plant, got {type(plant).__name__}")
    settle = check_range("settle", settle, 0, 60, unit="s")
    measure = check_range("measure", measure, 1, 600, unit="s")
    b, v = spectrum(spectrum_name)
    lim = plant_limits(plant)
    if sensors is not None:
        lim["sensors"] = sensors
    base = make_plant(plant.actuator, plant.mass_kg, plant.pressure_bar, params=plant.params, **lim)
    members, nominal = family_sets(family) if family is not None else ({plant.params.name: plant.params},
                                                                         plant.params.name)
    dplant = design_plant(base, family)
    specs = {"passive": (("name", ("passive", {}, dplant)), "passive")}
    if controller is not None:
        specs["active"] = controller_spec(controller, dplant, options)
    order = [nominal] + [k for k in members if k != nominal]
    tasks = []
    for mem in order:
        for lin in (False, True):
            pset = members[mem].with_values({"rig.friction": 0.0}, note="linear: no friction") if lin \
                else members[mem]
            pl = make_plant(plant.actuator, plant.mass_kg, plant.pressure_bar, params=pset, **lim)
            for role, (spec, name) in specs.items():
                tasks.append(dict(plant=pl, spec=spec, band_hz=b, velocity=v, seed=seed, tones=tones,
                                  multitone=multitone, settle=settle, measure=measure,
                                  key=dict(member=mem, linear=lin, role=role, name=name)))
    res = run_all(_floor_run, tasks, default_jobs() if n_jobs is None else int(n_jobs))
    um = 1e6
    rows = []
    cname = specs["active"][1] if "active" in specs else ""
    for mem in order:
        got = {(r["linear"], r["role"]): r for r in res if r["member"] == mem}
        floor = got[(False, "passive")]["vi"]
        failed = any(r["failed"] for r in got.values())

        def col(lin, role):
            r = got.get((lin, role))
            return r["vp"] * um if r is not None and r["vp"] is not None else np.full(len(b), np.nan)

        cols = {"passive_um_s": col(False, "passive"), "passive_linear_um_s": col(True, "passive"),
                "active_um_s": col(False, "active"), "active_linear_um_s": col(True, "active")}
        fl = floor * um if floor is not None else v * um
        vcs = {k: (vc_class(c * 1e-6) if np.all(np.isfinite(c)) else "") for k, c in
               (("vc_floor", fl), ("vc_passive", cols["passive_um_s"]), ("vc_active", cols["active_um_s"]))}
        for i, fc in enumerate(b):
            rows.append(dict(member=mem, band_hz=float(fc), floor_um_s=float(fl[i]),
                             **{k: float(c[i]) for k, c in cols.items()}, controller=cname, **vcs, failed=failed))
    return pd.DataFrame(rows, columns=FLOOR_COLUMNS)


def worst_band_db(table) -> Any:
    """Per member: the worst band's velocity, passive and active, and the active one's margin in dB.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`floor_table`'s table (with a controller).

    Returns
    -------
    pandas.DataFrame
        ``member``, ``passive_worst_um_s``, ``active_worst_um_s``, ``worst_band_db``
        (``20 log10(active worst / passive worst)``, negative is better), ``worse_bands`` (bands
        where the active velocity exceeds the passive), each for the friction and the linear
        plants (``_linear`` suffix).
    """
    import pandas as pd

    rows = []
    for mem, g in table.groupby("member", sort=False):
        row = {"member": mem}
        for suf, p, a in (("", "passive_um_s", "active_um_s"), ("_linear", "passive_linear_um_s",
                                                                 "active_linear_um_s")):
            pw, aw = float(g[p].max()), float(g[a].max())
            row[f"passive_worst_um_s{suf}"] = pw
            row[f"active_worst_um_s{suf}"] = aw
            row[f"worst_band_db{suf}"] = 20 * math.log10(aw / pw) if pw > 0 and aw > 0 else math.nan
            row[f"worse_bands{suf}"] = int(np.sum(g[a].to_numpy() > g[p].to_numpy()))
        rows.append(row)
    return pd.DataFrame(rows)
