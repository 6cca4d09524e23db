"""
A two-stage reducer assembled from elements
===========================================

The built-in ``two-stage`` train: three shafts, two herringbone stages, ball and roller bearings,
every element named in ``herringbone config show two-stage``. The same commands and functions that
run the paper's pair run it: linear modes, the Campbell diagram and a simulation, whose outputs carry
the element names as coordinates.
"""

# %%
import matplotlib.pyplot as plt

import herringbone as hb
from herringbone.results.campbell import campbell

run = hb.load_run("two-stage")
spec = run.spec()
print(spec.n_dof, "DOFs;", {family: block.names for family, block in spec.families.items()})

# %%
# Modes with the largest mesh strain-energy share (by helix).
modes = hb.modal_analysis(spec)
for row in sorted(modes.table(), key=lambda r: -sum(r["mesh_energy"].values()))[:4]:
    shares = ", ".join(f"{h} {v:.2f}" for h, v in row["mesh_energy"].items())
    print(f"mode {row['mode']}: {row['frequency_hz']:.0f} Hz, mesh energy {shares}")

# %%
# The Campbell diagram over the input speed: both stages' mesh orders, the shafts and the
# ball-pass orders; circles mark mesh orders crossing modes with mesh energy.
result = campbell(run, (500.0, 6000.0))
result.plot_campbell()
plt.show()

# %%
# A short simulation at the configured speed: the dynamic force of every helix.
sim = hb.simulate(run, transient_periods=200, recorded_periods=10)
ds = sim.dataset
fig, ax = plt.subplots(figsize=(8, 3.5), layout="constrained")
for helix in ds.helix.values:
    ax.plot(ds.time * 1e3, ds.mesh_force.sel(helix=helix) / 1e3, label=str(helix))
ax.set_xlabel("time [ms]")
ax.set_ylabel("mesh force [kN]")
ax.legend(fontsize="small")
plt.show()
