"""Regenerate docs/overview.png, the README's figure: linear T of the set two_mass_phys with Table 2.

The set ``two_mass_phys`` is the family ``experiment``'s member ``mount`` (the payload on a
compliant mount, a rig that the linear model runs as it is); the member ``flanking``'s rig needs
its model of the measurement, which the linear model leaves out.

Run: .venv/bin/python tools/readme_figure.py
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from pneustudy import linear, paperdata, params

p = params.load("two_mass_phys")
f = np.logspace(0, np.log10(200), 300)
t2 = paperdata.table2()
fig, ax = plt.subplots(figsize=(7, 3.6))
for (m, pb), style in zip([(10, 1.2), (10, 2.0), (50, 1.2), (50, 2.0)], ["-", "--", "-.", ":"]):
    ax.loglog(f, 100 * linear.transmissibility(p.operating_point(mass_kg=m, pressure_bar=pb), f), style,
              label=f"model {m} kg, {pb} bar")
ax.loglog(t2.freq_hz, t2.exp_pct, "ko", ms=4, label="paper, experiment (Table 2)")
ax.axhline(100, color="gray", lw=0.7)
ax.set(xlabel="frequency (Hz)", ylabel="transmissibility T (%)", title="pneustudy: set two_mass_phys (member mount), linear, vs Table 2")
ax.legend(fontsize=7, ncol=2)
fig.tight_layout()
out = Path(__file__).resolve().parents[1] / "docs" / "overview.png"
fig.savefig(out, dpi=110)
print(out)
