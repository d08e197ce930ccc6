"""Test-session set-up: figures are drawn headless (Agg), whatever the caller's environment."""

import os

os.environ["MPLBACKEND"] = "Agg"  # before any test imports matplotlib.pyplot

import matplotlib  # noqa: E402

matplotlib.use("Agg", force=True)
