"""Compiled (numba) time-stepping kernels of :mod:`pneustudy.simulate`; private.

Everything here works on packed float arrays so that one call covers one run or one step with
little dispatch overhead. The numerical method is documented in :mod:`pneustudy.simulate`;
the reference implementation that this kernel must reproduce is :mod:`pneustudy._reference`.

One loop serves the rigid rig and the payload on a compliant mount (``prm[I_KC] > 0``): the
mount enters the platform's implicit step as an affine impulse ``c1 - dm v`` (zero for a
rigid mount), so the two cannot drift apart. :func:`run_mount` and :func:`step_mount` are
the same functions under their older names.

The implicit step (:func:`advance`) evaluates the spring forces (one polytropic power and one
logarithm) once per step, at an extrapolated velocity, and takes one Newton correction; it
falls back to the safeguarded Newton iteration of ``_step.advance_iter`` (the first solver of this
kernel, unchanged) whenever the a-priori bound of the linearisation error, from the
curvature of the spring force, is not below :data:`PREDICT_TOL`, whenever a stick/slip
decision is within that bound of its threshold, at the rubber's activation kink, and always
for the tanh friction model.

A run can be continued: :func:`run` keeps its whole state (the ring of exact history terms,
the exponential sums, the last step's forces) in ``state`` and resumes from step ``i0``,
which is how :func:`pneustudy.simulate.sweep` extends a run that has not settled without
simulating its first periods again.

``@njit(cache=True, nogil=True, fastmath=FM)``: compiled once per machine (a few seconds),
loaded from the cache afterwards; the GIL is released so that threads run runs in parallel.
"""

from __future__ import annotations

from ._layout import (  # noqa: F401  (the layouts, constants and status codes of the kernels)
    BAD_VOLUME, FM, I_AEF, I_ALPHA, I_C2, I_CC, I_CIN, I_CR, I_FF, I_FMOD, I_FON, I_FPRE, I_G, I_H0, I_HMAX,
    I_HMIN, I_KC, I_KS, I_L2, I_LAM, I_M, I_M0, I_N, I_NB, I_PATM, I_PEQ, I_VCON, I_VEQ, I_VS, I_VSL, LAYOUT,
    NEWTON_TOL, NONFINITE, NO_CONVERGENCE, N_PRM, N_STATE, OK, PREDICT_TOL, STOP_HIGH, STOP_LOW, S_F, S_FC,
    S_FG, S_FM, S_FR, S_P, S_PTR, S_Q, S_TAIL, S_V, S_VI, S_VP, S_VPREV, S_X, S_XI, S_Z, state_size)
from ._loop import run, run_batch, run_mount, step, step_mount  # noqa: F401
from ._step import advance, advance_mount, mount_pre  # noqa: F401
