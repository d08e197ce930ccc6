"""Global sensitivity of the transmissibility to the unreported parameters (Sobol indices).

:func:`sobol` estimates the first-order (``S1``) and total (``ST``) Sobol indices of ``T``
(Eq 28, in %) at chosen frequencies, one operating point (payload, absolute pressure), to the
parameters and ranges of a TOML file (default ``data/sensitivity/ranges.toml``, one note per
range; :func:`load_ranges`). The design is Saltelli's (SALib ``sobol`` sampling, scrambled
Sobol' sequence, seeded): ``N (k + 2)`` parameter points for ``k`` parameters and ``N`` base
samples (a power of two), each simulated at every frequency by the **nonlinear** rig
(the batch runner of :func:`pneustudy.simulate.sweep`), or by the exact linear model for a
quick look (``model='linear'``). Indices and their bootstrap confidence intervals (95 %,
seeded) come from SALib's ``sobol.analyze``.

``S1`` is the share of the variance of ``T`` that a parameter explains alone, ``ST`` the
share it explains with all its interactions; ``ST - S1`` measures the interactions, and a
parameter with ``ST ~ 0`` can be fixed anywhere in its range.

The ranges follow the set
-------------------------
A range belongs to a *part* of the rig (:data:`PARTS`): the payload mount
(``rig.mount_stiffness``, ``rig.mount_damping_ratio``) exists only in a set with
``rig.mount_stiffness > 0``, the parallel support path only with ``rig.support_stiffness > 0``,
the bearing friction only with ``rig.friction > 0``. Sampling a part the set does not have
would analyse a different rig, so :func:`resolve` leaves the default file's ranges for absent
parts out (and says which, :attr:`SobolResult.left_out`) and refuses a range of the user's
own file for an absent part (``ValueError``, one line; the CLI exits 2).

A range may be **relative** (``relative = true``: ``lo`` and ``hi`` are factors of the set's
value) and may be on a **product** of fields, ``"rubber.E*rubber.thickness"``: only the product
enters the model (Eq 17), and a calibration that fits the thickness with ``E`` fixed fixes the
product, not the factors. The product is sampled (a relative range, about the set's product);
a sample moves the first factor, ``E = P / thickness``, and leaves the others at the set's
values.

Runs that hit an end stop or do not settle
------------------------------------------
Every run has a status (:data:`STATUS`): ``settled``; ``unsettled`` (the per-period ``T``
still changed by more than the simulator's tolerance after the auto-extension to 8x the
default duration; its ``T`` over the last periods is used, as :func:`pneustudy.simulate.simulate`
reports it); ``endstop`` (the platform reached an end stop, or the state left the admissible
region: ``T`` is not defined). Nothing is dropped: a frequency at which some samples hit an
end stop is analysed, and the counts are columns of the result (``n_endstop``,
``n_unsettled``).

The Saltelli estimator needs an output at every point, so an end-stop sample enters as a
**censored** value: ``T`` clipped to ``T_cap``, the largest ``T`` of the samples of that
frequency that stayed within the stroke. An end stop is reached by a response larger than
the stroke allows, so the clipped value keeps the samples' order (an end-stop sample ranks at
the top) without inventing a number beyond what was observed; the indices are those of the
output ``min(T, T_cap)``, i.e. of ``T`` where it is defined and of "at least the largest
defined response" where it is not. Which parameters drive the end stops is reported
separately: ``ST_endstop`` is the total index of the end-stop indicator (1 for an end-stop
sample, 0 otherwise), NaN when no sample reached one. With more than :data:`MAX_ENDSTOP_SHARE`
of a frequency's samples at an end stop the censored output is mostly the cap and its indices
say little; :func:`sobol` still returns them and the count says so.

``settle='flag'`` (default) keeps an unsettled run after the auto-extension; the simulator's
own last resort (running again for as long as the rig's slowest linear mode needs to decay,
up to 300 s; ``settle='decay'``) made the whole analysis about 3.3 times slower and changed
``T`` of the flagged runs by at most 0.5 % (measured on the default ranges and set, 16 base
samples at 3, 10, 20, 40 and 100 Hz; a test checks 2 % at 10 Hz).

Execution
---------
The points are split into tasks of about :data:`TASK_SECONDS` of compiled work (from the
steps per point at the given frequencies); each task is one call of the batch runner
(every frequency, one compiled call per task) submitted to a
:class:`concurrent.futures.Executor`: none (serial, in this process), a process pool, or a
dask cluster (:func:`executor`: a ``dask.distributed.LocalCluster`` of ``workers``
processes, or an existing scheduler at ``tcp://host:port``). The operating point is sent to a
dask cluster once (scattered to every worker); a task carries its array of values. On a
cluster a worker that dies is replaced and its tasks are run again by the scheduler, and
since every run is deterministic the indices do not change. A progress bar on stderr counts
the runs.

Examples
--------
>>> from pneustudy import sensitivity
>>> res = sensitivity.sobol([3.0, 40.0], mass_kg=10, pressure_bar=1.2, n=64)   # doctest: +SKIP
>>> res.indices                                                               # doctest: +SKIP
"""

from __future__ import annotations

from typing import Callable

from .._api import adopt
from ..params import DATA_DIR, ParameterSet

RANGES_FILE = DATA_DIR / "sensitivity" / "ranges.toml"
#: Columns of :attr:`SobolResult.indices`.
COLUMNS = ["freq_hz", "parameter", "S1", "S1_conf", "ST", "ST_conf", "n_runs", "n_endstop", "n_unsettled",
           "ST_endstop"]
EXECUTORS = ("serial", "process", "dask")
#: Largest number of base samples :func:`sobol` accepts without ``allow_large=True``.
MAX_SAMPLES = 1024
#: Status codes of a run in :attr:`SobolResult.status`.
STATUS = {0: "settled", 1: "unsettled", 2: "endstop"}
#: Aimed compiled work of one task (s): long enough that shipping it costs little, short
#: enough that two workers end together and Ctrl-C does not wait long.
TASK_SECONDS = 0.1
#: Cost of one nominal step of the rig (s) for sizing the tasks, the auto-extension of the
#: unsettled runs included (measured on the default ranges: a point at 3, 10, 20, 40 and 100 Hz,
#: about 33 000 nominal steps, costs 10-40 ms of compiled work depending on the machine's load);
#: its accuracy only shifts the task length.
STEP_SECONDS = 3.0e-7
#: Run options :func:`evaluate` passes on to the simulator (those of :func:`pneustudy.simulate.sweep`).
RUN_OPTIONS = frozenset({"duration", "dt", "steps_per_period", "tol", "discard", "start", "friction_on",
                         "friction_model", "v_smooth", "inlet_damping", "stroke", "scheme", "memory", "auto_extend"})
#: Above this share of end-stop samples at a frequency its censored indices say little (module doc).
MAX_ENDSTOP_SHARE = 0.25

#: The parts of the rig a range can belong to: field -> (part, whether a set has it, what
#: the set says when it does not).
PARTS: dict[str, tuple[str, Callable[[ParameterSet], bool], str]] = {
    "rig.mount_stiffness": ("compliant payload mount", lambda p: p.rig.has_mount, "rig.mount_stiffness = 0"),
    "rig.mount_damping_ratio": ("compliant payload mount", lambda p: p.rig.has_mount, "rig.mount_stiffness = 0"),
    "rig.support_stiffness": ("parallel support path", lambda p: p.rig.support_stiffness > 0,
                              "rig.support_stiffness = 0"),
    "rig.friction": ("bearing friction", lambda p: p.rig.friction > 0, "rig.friction = 0"),
}

# the constants above come first: the submodules import them from the package
from ._analysis import SobolResult, censor, family_members, sobol  # noqa: E402
from ._executors import check_address, executor  # noqa: E402
from ._ranges import Range, load_ranges, resolve  # noqa: E402
from ._sampling import check_samples, evaluate, sample  # noqa: E402

__all__ = ["Range", "SobolResult", "RANGES_FILE", "COLUMNS", "EXECUTORS", "MAX_SAMPLES", "PARTS", "STATUS",
           "TASK_SECONDS", "MAX_ENDSTOP_SHARE", "load_ranges", "resolve", "sample", "evaluate", "sobol",
           "executor", "family_members", "censor"]

adopt(globals())
