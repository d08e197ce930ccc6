"""The design model by interconnection (rig block of pneustudy.linear + the actuator's block) equals
the hand-indexed linearisation it replaced (kept here as the reference, :func:`_reference`).

The states are the same up to their order (the mount's two states follow the filter's), so the
matrices agree entry by entry after the permutation by name (1e-12 relative to the largest entry;
measured at most 2e-15), and so do the transfer functions from the command ``u`` and the bogie
acceleration ``ai`` to every output row (``a0, z, p, v0, vi, w, force``, and ``vp, ap`` with a
mount) and the discrete poles. Tolerance: 1e-9 relative, entry by entry, on the
responses at 1, 3, 10, 40, 100 and 300 Hz (measured at most 1e-11), 1e-9 absolute on the discrete
poles (measured 4e-14).
"""

import math

import numpy as np
import pytest

from pneustudy import active, params
from pneustudy.active import _design_model, _plants


def _reference(plant, *, order=2, band=(1.0, 6.0e3), delay=None, leak_hz=0.1):
    """The hand-indexed design model as it was (states ``[z, v0, (q, vp), xf..., actuator, vi]``)."""
    import scipy.linalg

    delay = plant.sensors.delay_steps if delay is None else delay
    if delay not in (0, 1):
        raise ValueError(f"delay: {delay!r} is not allowed for design models; allowed 0, 1")
    Ts = plant.Ts
    zf, pf, gf = _plants.filter_zpk(plant.alpha, order, band)
    Af, Bf, Cf, Df = _design_model._cascade(zf, pf, gf)
    nf = len(pf)
    valve = not plant.actuator.sealed
    mount = plant.has_mount
    k = plant.k_rubber + plant.k_support + (0.0 if valve else plant.k_gas)
    nb = plant.n * plant.b
    m = plant.m
    names = ["z", "v0"] + (["q", "vp"] if mount else []) + [f"xf{i}" for i in range(nf)]
    names += ["dP", "md"] if valve else ["ua"]
    npx = len(names)
    names += ["vi"]
    nc = npx + 1
    iz, iv, ivi = 0, 1, npx
    ixf = [names.index(f"xf{i}") for i in range(nf)]
    ia = names.index("dP" if valve else "ua")
    Ac = np.zeros((nc, nc))
    Bc = np.zeros(nc)
    Gc = np.zeros(nc)
    unit = np.eye(nc)
    rel = unit[iv] - unit[ivi]  # z' = v0 - vi
    e = rel if plant.frac_input == 1 else unit[iz]
    fm = np.zeros(nc)  # mount force on the platform
    if mount:
        iq, ivp = names.index("q"), names.index("vp")
        fm = plant.k_mount * unit[iq] + plant.c_mount * (unit[ivp] - unit[iv])
    a0 = -k / m * unit[iz] - nb * Df / m * e + fm / m
    for j, i in enumerate(ixf):
        a0[i] += -nb * Cf[j] / m
    a0[ia] += plant.n * plant.A_ef / m if valve else 1.0 / m
    Ac[iz] = rel
    Ac[iv] = a0
    for j, i in enumerate(ixf):
        Ac[i, ixf] = Af[j]
        Ac[i] += Bf[j] * e
    if mount:
        Ac[iq] = unit[ivp] - unit[iv]
        Ac[ivp] = -fm / plant.m_payload
    if valve:
        Ac[ia, ia + 1] = plant.gas_gain
        Ac[ia] += -plant.lam * plant.P_eq * plant.V_slope / plant.V_eq * rel
        Ac[ia + 1, ia + 1] = -1.0 / plant.tau_valve
        Bc[ia + 1] = 1.0 / plant.tau_valve
    else:
        Ac[ia, ia] = -1.0 / plant.tau_force
        Bc[ia] = 1.0 / plant.tau_force
    Ac[ivi, ivi] = -2 * math.pi * leak_hz
    Gc[ivi] = 1.0
    M = np.zeros((nc + 2, nc + 2))
    M[:nc, :nc] = Ac
    M[:nc, nc] = Bc
    M[:nc, nc + 1] = Gc
    Md = scipy.linalg.expm(M * Ts)
    Ad, Bd, Gd = Md[:nc, :nc], Md[:nc, nc], Md[:nc, nc + 1]
    n = nc + delay
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    G = np.zeros((n, 1))
    A[:nc, :nc] = Ad
    G[:nc, 0] = Gd
    if delay:
        A[:nc, nc] = Bd
        B[nc, 0] = 1.0
    else:
        B[:nc, 0] = Bd
    names += ["uprev"] if delay else []

    def row(vec):
        r = np.zeros(n)
        r[:nc] = vec
        return r

    out = {"a0": row(a0), "z": row(unit[iz]), "v0": row(unit[iv]), "vi": row(unit[ivi]), "w": row(rel)}
    if mount:
        out["vp"] = row(unit[ivp])
        out["ap"] = row(-fm / plant.m_payload)
    if valve:
        out["p"] = row(unit[ia])
        out["force"] = row(plant.n * plant.A_ef * unit[ia])
    else:  # sealed chamber: dP = -(k_gas / (n A_ef)) z
        out["p"] = row(-plant.k_gas / (plant.n * plant.A_ef) * unit[iz])
        out["force"] = row(unit[ia])
    return dict(A=A, B=B, G=G, names=tuple(names), out=out, cont=(Ac, Bc, Gc), npx=npx)


def _responses(Ac, Bc, Gc, rows, freqs):
    out = {}
    n = Ac.shape[0]
    for f in freqs:
        s = 2j * math.pi * f
        X = np.linalg.solve(s * np.eye(n) - Ac, np.column_stack([Bc, Gc]))
        for k, r in rows.items():
            out[(k, f)] = r[:n] @ X
    return out


@pytest.mark.parametrize("name", params.available())
@pytest.mark.parametrize("actuator", ["force", "valve"])
def test_design_model_equals_the_hand_indexed_one(name, actuator):
    freqs = (1.0, 3.0, 10.0, 40.0, 100.0, 300.0)
    for m, pb in [(10.0, 1.2), (50.0, 2.0)]:
        pl = active.make_plant(actuator, m, pb, params=name)
        new = active.design_model(pl)
        old = _reference(pl)
        assert set(new.out) == set(old["out"]) and sorted(new.names) == sorted(old["names"])
        Hn = _responses(*new.cont, new.out, freqs)
        Ho = _responses(*old["cont"], old["out"], freqs)
        for key, h in Ho.items():
            assert np.all(np.abs(Hn[key] - h) <= 1e-9 * np.abs(h) + 1e-300), (name, actuator, m, pb, key)
        pn = np.sort_complex(np.linalg.eigvals(new.A))
        po = np.sort_complex(np.linalg.eigvals(old["A"]))
        assert np.max(np.abs(pn - po)) < 1e-9, (name, actuator, m, pb)
        assert new.names[new.npx - 1] == old["names"][old["npx"] - 1]
        perm = [new.names.index(n) for n in old["names"]]
        for got, ref in ((new.A[np.ix_(perm, perm)], old["A"]), (new.B[perm], old["B"]), (new.G[perm], old["G"]),
                         *((new.out[k][perm], old["out"][k]) for k in old["out"])):
            assert np.max(np.abs(got - ref)) <= 1e-12 * np.max(np.abs(ref)), (name, actuator, m, pb)
