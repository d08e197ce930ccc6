"""The packed layouts the kernels work on, their constants and status codes, numba's cache stamp and the force laws made callable from compiled code."""

from __future__ import annotations

import os

from numba.extending import register_jitable

from .. import laws


def _install_cache_stamp() -> None:
    """Make numba's on-disk cache of the kernels depend on all the files they compile.

    numba stamps a cached function with its own source file only; the kernels also compile
    :mod:`pneustudy.laws` and call each other across files (:mod:`pneustudy.active._kernel`
    calls :func:`step`), so an edit of one of those files would leave a stale cache. The
    locators below (numba's own, first in its list, for these files only) stamp the cache with
    all of them.
    """
    from numba.core import caching

    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(here)
    deps = tuple(os.path.join(root, *f) for f in (("laws.py",), ("_kernel", "__init__.py"), ("_kernel", "_layout.py"),
                                                  ("_kernel", "_step.py"), ("_kernel", "_loop.py"),
                                                  ("active", "_kernel.py")))
    ours = {os.path.realpath(f) for f in deps}
    if any(getattr(c, "_pneustudy", False) for c in caching.CacheImpl._locator_classes):
        return

    def make(base):
        class Locator(base):
            _pneustudy = True

            @classmethod
            def from_function(cls, py_func, py_file):
                if os.path.realpath(py_file) not in ours:
                    return None
                return super().from_function(py_func, py_file)

            def get_source_stamp(self):
                extra = tuple((os.stat(f).st_mtime, os.stat(f).st_size) for f in deps if os.path.exists(f))
                return (super().get_source_stamp(), extra)

        Locator.__name__ = f"Pneustudy{base.__name__}"
        return Locator

    caching.CacheImpl._locator_classes[:0] = [make(caching.InTreeCacheLocator),
                                              make(caching.UserWideCacheLocator)]


_install_cache_stamp()

#: The packed parameter vector, slot by slot: a copy of :data:`pneustudy._packing.RIG_LAYOUT`
#: (generated from the fields of :class:`pneustudy.rig.RigModel`; a test checks the copy, which
#: is kept here so that numba's on-disk cache sees a change of layout). Indices by name below.
LAYOUT = (
    'm_total', 'm0', 'n', 'L2', 'A_ef', 'V_con', 'V_slope', 'P_eq', 'V_eq', 'lam', 'p_atm',
    'C_rub', 'c2_rub', 'h0', 'b', 'alpha', 'k_support', 'c_inlet', 'F_fric', 'F_pre', 'g',
    'H_min', 'H_max', 'v_smooth', 'k_mount', 'c_mount', 'm_platform', 'm_plat', 'nb',
    'relative_friction', 'tanh_friction'
)
I_M = LAYOUT.index("m_plat")  # the mass of the platform's equation
I_N, I_L2, I_VCON, I_VSL = (LAYOUT.index(k) for k in ("n", "L2", "V_con", "V_slope"))
I_PEQ, I_VEQ, I_LAM, I_PATM, I_AEF = (LAYOUT.index(k) for k in ("P_eq", "V_eq", "lam", "p_atm", "A_ef"))
I_CR, I_C2, I_H0, I_NB, I_ALPHA = (LAYOUT.index(k) for k in ("C_rub", "c2_rub", "h0", "nb", "alpha"))
I_KS, I_CIN, I_FF, I_FPRE, I_G = (LAYOUT.index(k) for k in ("k_support", "c_inlet", "F_fric", "F_pre", "g"))
I_HMIN, I_HMAX, I_VS = (LAYOUT.index(k) for k in ("H_min", "H_max", "v_smooth"))
I_FON, I_FMOD = LAYOUT.index("relative_friction"), LAYOUT.index("tanh_friction")
# compliant mount: payload mass, mount stiffness and viscous coefficient (k_mount = 0: rigid)
I_M0, I_KC, I_CC = (LAYOUT.index(k) for k in ("m0", "k_mount", "c_mount"))
N_PRM = len(LAYOUT)

# layout of the resumable run state (see run): scalars, then the ring zz (2K), then y (L)
S_X, S_V, S_Z, S_F, S_XI, S_VI, S_FC, S_FG, S_FR, S_P, S_PTR, S_TAIL, S_Q, S_VP, S_FM, S_VPREV = range(16)
N_STATE = 16

#: Newton step tolerance of the iteration, relative to |v| + 1 mm/s.
NEWTON_TOL = 1e-6
#: The one-correction step is accepted when its error bound is below this, relative to
#: |v| + 1 mm/s (a thousandth of the iteration's tolerance).
PREDICT_TOL = 1e-9

# status codes
OK, STOP_LOW, STOP_HIGH, BAD_VOLUME, NONFINITE, NO_CONVERGENCE = 0, 1, 2, 3, 4, 5

#: fast-math flags: reassociation and contraction only (vectorised sums), NaN/inf kept.
FM = {"reassoc", "contract"}

# the force laws of pneustudy.laws become callable from compiled code (they stay plain
# Python for numpy and casadi callers): the same source for rig.forces, the casadi models and
# these kernels
for _law in laws.__all__:
    register_jitable(getattr(laws, _law))
pressure = laws.polytropic_pressure
gas_force = laws.gas_force
gas_force_dz = laws.gas_force_dz
rubber_force = laws.rubber_elastic_force
rubber_dz = laws.rubber_elastic_dz
rubber_curvature = laws.rubber_curvature_bound
friction_smooth = laws.friction_smooth
friction_smooth_dv = laws.friction_smooth_dv


def state_size(K: int, L: int) -> int:
    """Length of the ``state`` vector of :func:`run` for ``K`` exact terms and ``L`` exponentials.

    Parameters
    ----------
    K : int
        Exact history terms.
    L : int
        Exponentials of the tail.

    Returns
    -------
    int
    """
    return N_STATE + 2 * int(K) + int(L)
