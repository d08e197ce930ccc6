"""Packing of :class:`pneustudy.rig.RigModel` into the compiled kernels' parameter vector; private."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from .rig import RigModel


def pack_rig(model: RigModel) -> np.ndarray:
    """The parameter vector of the compiled kernels (:mod:`pneustudy._kernel`) for ``model``.

    Parameters
    ----------
    model : pneustudy.rig.RigModel

    Returns
    -------
    numpy.ndarray
        ``_kernel.N_PRM`` floats in the order of the kernel's ``I_*`` indices.
    """
    return np.array([
        model.m_plat, model.n, model.L2, model.V_con, model.V_slope, model.P_eq, model.V_eq,
        model.lam, model.p_atm, model.A_ef, model.C_rub, model.c2_rub, model.h0,
        model.n * model.b, model.alpha, model.k_support, model.c_inlet, model.F_fric,
        model.F_pre, model.g, model.H_min, model.H_max,
        1.0 if model.friction_on == "relative" else 0.0,
        1.0 if model.friction_model == "tanh" else 0.0, model.v_smooth,
        model.m0, model.k_mount, model.c_mount], dtype=float)


#: Keywords of :meth:`pneustudy.rig.RigModel.from_params` that the run options may carry.
MODEL_KW = ("start", "friction_on", "friction_model", "v_smooth", "inlet_damping", "stroke")


def model_kwargs(opts: Mapping[str, Any]) -> dict[str, Any]:
    """The :data:`MODEL_KW` entries of ``opts``.

    Parameters
    ----------
    opts : mapping
        Run options.

    Returns
    -------
    dict
    """
    return {k: opts[k] for k in MODEL_KW if k in opts}
