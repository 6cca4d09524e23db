"""
Stiffness of your own gear pair
===============================

From the data of a gear drawing (teeth, module, pressure and helix angle, face width, profile
shifts) to the ISO 6336-1 method B stiffness and the time-varying mesh-stiffness wave that the
dynamic model uses. The same numbers come from ``herringbone stiffness my.toml`` on the command
line.
"""

# %%
# Start from the built-in ``paper`` configuration and replace the gear data. Keys carry their unit
# in the name; a wrong value gives a message that names the field and its valid range.
import matplotlib.pyplot as plt
import numpy as np

import herringbone as hb
from herringbone.model.stiffness_report import stiffness_report

drawing = {
    "gears.teeth_pinion": 19,
    "gears.teeth_gear": 57,
    "gears.normal_module_mm": 3.0,
    "gears.normal_pressure_angle_deg": 20.0,
    "gears.helix_angle_deg": 25.0,
    "gears.face_width_mm": 40.0,  # of ONE helix
    "gears.profile_shift_pinion": 0.3,
    "gears.profile_shift_gear": -0.1,
    "stiffness.plane": "transverse",  # ISO's stiffness is a transverse-plane quantity
}
run = hb.load_run("paper", drawing)
spec = run.spec()  # the assembled train: here the paper's two shafts with the new pair

# %%
# The stiffness report: geometry, ISO 6336 quantities, the mesh wave and its Fourier series.
report = stiffness_report(spec)
for section, rows in report.items():
    print(section)
    for key, value, unit, meaning in rows:
        print(f"  {key:<16} {value:12.6g} {unit:<12} {meaning}")

# %%
# One mesh period of the rectangular stiffness wave of each helix (normal mesh line, N/m), and
# the truncated Fourier series the equations of motion use. Both helices have the same mesh phase
# here (``stiffness.mesh_phase_line2 = 0.5`` would stagger them by half a mesh period), so the
# two helices' curves lie on top of each other.
s = np.linspace(0.0, 2.0, 801)  # time in mesh periods
fig, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
for helix in spec.info["helices"]:
    ax.plot(s, helix.wave.value(s % 1.0) / 1e6, label=f"helix {helix.name}, rectangular wave")
    ax.plot(s, helix.wave.series(s, helix.fourier_order) / 1e6, "--",
            label=f"helix {helix.name}, {helix.fourier_order} harmonics")
ax.set_xlabel("time / mesh period")
ax.set_ylabel("mesh stiffness [N/um]")
ax.legend(fontsize="small")
plt.show()
