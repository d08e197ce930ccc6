"""Uncertainty of the transmissibility from the calibration of a parameter set.

A calibrated set (``data/params/NAME.toml`` written by :func:`pneustudy.calibrate.save`) keeps
its fit's record in ``[meta]``: the free parameters, the rows it was fitted to (frequency,
payload, pressure, target T) and the residuals. :func:`calibration` reads that record **at run
time** and rebuilds the fit's Jacobian covariance at the set's values, exactly as
:func:`pneustudy.calibrate.fit` defines it: residuals ``r_i = ln(T_model,i / T_target,i)`` of
the linear model (:func:`pneustudy.linear.transmissibility`), internal coordinates ``u``
(``log10`` of the parameters that span decades, ``pneustudy.calibrate.PHYSICAL_BOUNDS``),
``Sigma_u = s^2 (J^T J)^+`` with ``s^2 = RSS / (n - k)``. The residuals recomputed from the
set must match the stored ones (else the file's record is stale and an error says so), so a
set fitted anew brings its own covariance with it.

A set fitted with a model of the measurement on top of the rig records it in ``[meta]``, and
the residuals are rebuilt with it: ``protocol = "paper"`` (the rig's 1 s transient from rest,
:func:`pneustudy.protocol.transmissibility`, rational form, as fitted), ``extra_rubber_eta100``
(``rubber.b`` tied to the thickness and order by the loss factor at 100 Hz,
:func:`pneustudy.spring.damping_for_loss_factor`), ``extra_floor_t40`` / ``extra_floor_beta``
(the measurement floor, :func:`pneustudy.mechanisms.measurement_floor`); free extras are
coordinates of the covariance like the set's fields. The band (:func:`band`) is that of the
*rig's* steady-state ``T``: the extras of the measurement model do not enter it, so they are
marginalised out (their derivative is zero); the tie of ``rubber.b`` is kept.

Bands
-----
:func:`band` has two methods. ``method='delta'`` propagates ``Sigma_u`` to ``ln T(f)`` by the
delta method (first order, below). ``method='bootstrap'`` refits the calibration to
residual-bootstrap copies of its rows (:func:`bootstrap`: ``y*_i = T_fit,i exp(e*_i)``, ``e*``
drawn with replacement from the centred residuals scaled by ``sqrt(n / (n - k))``; the fit's
bounds, :attr:`Calibration.bounds`, hold in every refit) and takes the percentiles of ``T``
over the refits. The delta method needs an interior optimum: where a free parameter sits at a
bound of the fit (:attr:`Calibration.at_bound`) its standard error describes a Gaussian
that half lies outside the bounds, so ``method='auto'`` (default) uses the bootstrap then, and
:func:`intervals` gives each parameter's bootstrap percentile interval beside the standard
error.

A band compared with a *measurement* must include the measurement model the set was fitted
with: ``measurement=True`` gives the band of the measured ``T``: the rig under the fit's
protocol (the paper's 1 s record when ``protocol = "paper"``), seen through the fitted floor,
each refit with its own floor values, and (``noise=True``, default with ``measurement``) the
scatter of one new measurement about it, one bootstrap residual per refit: a prediction band.
Across a family of sets (:func:`family_band`) the band is the envelope of the members' bands
(lowest lower edge, highest upper edge), each member with its own calibration; a member
without a fit record contributes its curve.

Delta method
------------
:func:`band` with ``method='delta'`` propagates ``Sigma_u`` to ``ln T(f)`` by the delta method (first order):
``sigma_f^2 = g_f^T Sigma_u g_f`` with ``g_f = d ln T(f) / d u`` (central differences), and
returns ``T exp(-+ z sigma_f)``, ``z`` the normal quantile of the level. The band is the
uncertainty of the *model's prediction* given the fit (the parameters are strongly
correlated: individually their standard errors can be wider than their values while the
prediction at the fitted rows is pinned within a few per cent); it is linearised, and it says
nothing about model error beyond the scatter of the residuals (``s``). Where ``sigma_f``
exceeds about 0.5 the linearisation is no longer quantitative: the fit does not constrain
``T`` there (far from its rows) and the band only says so. (Sampling the Gaussian
approximation instead, truncated to physical values, was tried: it draws parameter sets that
miss the fitted rows by factors of 3 and gives bands wider than the data allow even at the
fitted rows, so it is not offered.)

Examples
--------
>>> from pneustudy import params, uncertainty
>>> cal = uncertainty.calibration("flanking")                                  # doctest: +SKIP
>>> p = params.load("flanking").operating_point(mass_kg=10, pressure_bar=1.2)   # doctest: +SKIP
>>> lo, T, hi = uncertainty.band(p, [3, 40, 100], 0.95, cal=cal)               # doctest: +SKIP
"""

from __future__ import annotations

from .._api import adopt

#: Central-difference step in the internal coordinates (log10 units or plain SI / value scale).
STEP = 1e-5
#: Bounds (SI) of the measurement model's extras in the bootstrap refits, unless the caller
#: gives the fit's own: loss factor, floor at 40 Hz (ratio), floor exponent.
EXTRA_BOUNDS = {"rubber_eta100": (0.0, 1.0), "floor_t40": (0.0, 1.0), "floor_beta": (0.0, 3.0)}
#: Methods of :func:`band`.
METHODS = ("auto", "delta", "bootstrap")


# the constants above come first: the submodules import them from the package
from ._bands import Bootstrap, band, bootstrap, family_band, intervals, measured_at  # noqa: E402
from ._calibration import Calibration, calibration, rig_at, sigma_log_T  # noqa: E402

__all__ = ["Calibration", "Bootstrap", "calibration", "bootstrap", "intervals", "band", "family_band",
           "sigma_log_T", "rig_at", "measured_at", "STEP", "EXTRA_BOUNDS", "METHODS"]

adopt(globals())
