"""
Simulate the paper configuration
================================

One operating point of the built-in ``paper`` configuration, integrated by
the compiled RK4 from the static equilibrium, and the paper's mesh-response figures (Figs. 9-13
layout). The command line equivalent is ``herringbone simulate paper -o out/run``.

The run here is short (100 transient and 20 recorded excitation periods at 128 steps per
period); the README and ``make demo`` use the configuration's defaults.
"""

# %%
import matplotlib.pyplot as plt

import herringbone as hb

run = hb.load_run("paper", {"excitation.frequency_ratio": 1.0})
result = hb.simulate(run, steps_per_period=128, transient_periods=100, recorded_periods=20)
print(result)

# %%
# The result is a labelled :class:`xarray.Dataset`, with units in the attributes and the elements'
# names as coordinates: helices ``main.1`` and ``main.2``, bearings ``A1`` ... ``B2``.
ds = result.dataset
delta1 = ds.mesh_deflection.sel(helix="main.1")
print(delta1.attrs.get("units"), float(delta1.min()), float(delta1.max()))

# %%
# Mesh deflection, its phase portrait and spectrum (the paper's Figs. 9-13 layout).
result.plot_mesh_response()
plt.show()

# %%
# Dynamic mesh forces of both helices.
result.plot_mesh_force()
plt.show()
