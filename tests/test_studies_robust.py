"""The stored tables of studies.robust: columns, a recomputed sample, the goals and the VC columns."""

from __future__ import annotations

import numpy as np
import pytest

from pneustudy import active
from pneustudy.studies import robust as rb


def test_stored_tables_have_their_columns():
    fam = rb.load("robust_family")
    assert list(fam.columns) == active.FAMILY_COLUMNS
    assert set(fam.actuator) == {"force", "valve"} and set(fam.controller) == set(rb.FAMILY_CONTROLLERS)
    members, _ = active.family_sets(rb.FAMILY)
    assert set(fam.member) == set(members)
    assert sorted(set(fam.freq_hz)) == sorted(rb.FREQS)
    # every point: the members plus 8 corners, at every frequency, for each controller and actuator
    assert len(fam) == 2 * len(rb.FAMILY_CONTROLLERS) * (len(members) + 8) * len(rb.FREQS)
    floor = rb.load("floor")
    assert list(floor.columns) == active.FLOOR_COLUMNS
    for (c, m), g in floor.groupby(["controller", "member"]):
        assert g.vc_active.iloc[0] == active.vc_class(g.active_um_s.to_numpy() * 1e-6)
        assert g.vc_passive.iloc[0] == active.vc_class(g.passive_um_s.to_numpy() * 1e-6)
    curve = rb.load("ff_mismatch")
    assert set(curve.controller) == {"ff", "robust"} and sorted(set(curve.scale)) == sorted(rb.SCALES)


def test_family_rows_recomputed():
    fam = rb.load("robust_family")
    plant = active.force_plant(*rb.OPERATING_POINT)
    new = active.evaluate_family(plant, "robust", [3.0], family=rb.FAMILY, n_jobs=2)
    old = fam[(fam.actuator == "force") & (fam.controller == "robust") & (fam.freq_hz == 3.0) & (fam.mismatch == "0")]
    old = old.set_index("member").loc[new.member]
    assert np.allclose(new.T_payload_pct.to_numpy(), old.T_payload_pct.to_numpy(), rtol=1e-4, atol=1e-6)
    assert np.allclose(new.passive_T_pct.to_numpy(), old.passive_T_pct.to_numpy(), rtol=1e-4)


def test_ff_mismatch_curve_recomputed_and_ff_residual_follows_dk():
    curve = rb.load("ff_mismatch")
    new = rb.ff_mismatch_curve([1.2])
    old = curve[curve.scale == 1.2].set_index("controller").loc[new.controller]
    assert np.allclose(new.T_pct.to_numpy(), old.T_pct.to_numpy(), rtol=1e-4, atol=1e-6)
    # ff's residual is of the order of T_passive |dK/K| (issue 21) away from the nominal spring
    ff = curve[(curve.controller == "ff") & (abs(curve.scale - 1) >= 0.1)]
    ratio = ff.T_pct / ff.predicted_pct
    assert ((ratio > 0.4) & (ratio < 2.5)).all(), ratio.tolist()


def test_stiffness_error_is_zero_at_scale_one_and_linear():
    plant = active.force_plant(*rb.OPERATING_POINT)
    assert rb.stiffness_error(plant, 1.0) == 0.0
    assert rb.stiffness_error(plant, 1.2) == pytest.approx(2 * rb.stiffness_error(plant, 1.1))
    with pytest.raises(ValueError, match="^name"):
        rb.data_path("nope")
