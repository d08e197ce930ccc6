"""studies.beyond: the chapter's figures carry labelled axes with units; frames have their columns."""

import matplotlib
import pandas as pd
import pytest

matplotlib.use("Agg")

from pneustudy import design, params, plotting, sensitivity  # noqa: E402
from pneustudy.studies import beyond  # noqa: E402


@pytest.fixture(scope="module")
def base():
    return params.load("adopted")


def test_figures_have_labelled_axes(base):
    r = design.optimise(10.0, base=base, starts=1)
    figs = [beyond.plot_sections([("paper", design.paper_design(base, 10.0)), ("optimum", r.design)]),
            beyond.plot_curves([r], base, n_nonlinear=3),
            beyond.plot_tradeoff(pd.DataFrame({"payload_kg": [10.0, 10.0], "stroke_mm": [2.0, 5.0],
                                               "band_T_opt_pct": [7.0, 5.0]})),
            beyond.plot_sobol(sensitivity.sobol([3.0, 40.0], 10, 1.2, n=4, model="linear", progress=False))]
    for fig in figs:
        assert plotting.unlabelled_axes(fig) == []


def test_table2_band_frame(base):
    df = beyond.table2_band(base)
    assert list(df.columns) == ["freq_hz", "mass_kg", "pressure_bar", "exp_pct", "model_pct", "lo_pct", "hi_pct",
                                "covered"]
    assert (df.lo_pct < df.model_pct).all() and (df.model_pct < df.hi_pct).all()
    assert plotting.unlabelled_axes(beyond.plot_parity(df)) == []


def test_sobol_map_drops_mount_for_rigid_set():
    res = beyond.sobol_map("baseline", [40.0], 4, model="linear", progress=False)
    assert not any(r.key.startswith("rig.mount") for r in res.ranges)
