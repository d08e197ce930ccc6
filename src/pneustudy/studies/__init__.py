"""The paper's studies: each a function returning tidy :class:`pandas.DataFrame` objects.

This is the top layer of the toolbox, together with :mod:`pneustudy.plotting`; only the book
and the CLI call it. The package is import-light: import the submodule you need.

Submodules
----------
simulations
    Simulations 1-3 of Section 5.1 (Fig 9-13): eps2 sweep, frequency scan, 125-run grid.
experiments
    The experiments of Section 5.2 (Fig 14-15): simulated traces and peak velocities at the
    four payload/pressure cases, beside the paper's numbers.
reproduce
    Writes every figure (PNG, SVG) and table (CSV) of the study into a folder with an index.
findings
    Every claim of the paper beside ours, with a verdict by one stated rule (the book's
    findings page).
explorer
    The book's offline explorer page: linear transmissibility curves precomputed on a grid
    of sliders, drawn by plotly.
table2
    Table 2 reconciled and regenerated (the calibration itself is :mod:`pneustudy.calibrate`).
robust
    Active control across plants: the robust controller over a family and the rubber's
    mismatch corners, the vibrating floor, the feed-forward's mismatch curve (stored tables).
"""
