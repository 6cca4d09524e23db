"""Generate ``flat_variants.npz``: the 24-DOF model's arrays for variants of the flat configuration (issue 9).

Run ONCE, on commit 58ebd0d (before the 24-DOF path was removed), from /work/main::

    PYTHONPATH=src NUMBA_NUM_THREADS=1 .venv/bin/python tests/reference/make_flat_variants.py

For every entry of :data:`VARIANTS` (overrides of the built-in ``paper`` configuration, chosen to
exercise every field the flat-to-train conversion maps: torque or mean load, speed in rpm,
diametral clearance, contact angle, frozen cage, roller bearings with a given constant, grounded
torsion, profile shifts, low-load factor, input-only fluctuation, given inertias, stiffness scale,
mesh and TE phases, contact-only damping, rim and web, transverse plane) it stores, prefixed
``<k>_``: the dimensionless mass diagonal, K, C, G, f_const, f_fluct, the mesh arrays (kap0, kap_a,
kap_b, mesh_c, mesh_b, te_amp, te_phase), the bearing arrays (brg_kn, brg_clear, brg_exp,
cage_ratio, cage_phase), omega, the scales (L, omega_n, m_e, k_ref) and the 24 undamped natural
frequencies omega/omega_n at the static equilibrium. The script refuses to overwrite the file.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

OUT = Path(__file__).with_name("flat_variants.npz")

VARIANTS = (
    {},
    {"stiffness.plane": "normal", "load.input_torque_Nm": 500.0, "excitation.input_speed_rpm": 3000.0},
    {"bearings.cage": "frozen", "bearings.A.clearance_kind": "diametral", "bearings.B.contact_angle_deg": 10.0,
     "bearings.cage_phase_deg": 7.0, "load.gravity_m_s2": 0.0},
    {"bearings.A.rolling_element": "roller", "bearings.A.contact_constant_N_per_m1p5": 3.0e9,
     "shafts.gear.grounded_torsional_stiffness_Nm_per_rad": 2.0e5, "gears.profile_shift_pinion": 0.3,
     "gears.profile_shift_gear": -0.1, "stiffness.low_load_correction": True, "load.input_torque_Nm": 50.0,
     "load.fluctuation": "input_only", "load.fluctuation_ratio": 0.3},
    {"gears.inertia_pinion_kg_m2": 0.02, "gears.inertia_gear_kg_m2": 0.2, "stiffness.scale": 1.3,
     "stiffness.mesh_phase_line1": 0.25, "stiffness.mesh_phase_line2": 0.75, "mesh.te_phase_line1_deg": 30.0,
     "mesh.te_phase_line2_deg": -60.0, "mesh.damping_in_contact_only": True, "gears.rim_thickness_mm": 20.0,
     "gears.web_thickness_mm": 15.0, "bearings.B.contact_constant_N_per_m1p5": 8.0e9, "scaling.length_um": 2.0},
)


def _arrays(overrides: dict) -> dict:
    from herringbone.config import load_config, with_values
    from herringbone.model.assembly import build_model
    from herringbone.model.nondim import nondimensionalise
    from herringbone.systems.modal import modal_analysis

    model = build_model(with_values(load_config("paper"), overrides))
    dm = nondimensionalise(model)
    out = {"M_diag": np.diag(dm.M), "K": dm.K, "C": dm.C, "G": dm.G, "f_const": dm.f_const, "f_fluct": dm.f_fluct,
           "omega": np.array(dm.omega),
           "scales": np.array([model.length_scale, model.omega_n, model.m_e, model.k_ref]),
           "modes_omega": modal_analysis(dm).omega}
    for name in ("kap0", "kap_a", "kap_b", "mesh_c", "mesh_b", "te_amp", "te_phase", "brg_kn", "brg_clear",
                 "brg_exp", "cage_ratio", "cage_phase"):
        out[name] = np.asarray(getattr(dm, name), dtype=float)
    return out


def main() -> None:
    if OUT.exists():
        sys.exit(f"{OUT} exists: it records the model before the redesign and must not be regenerated")
    data = {"commit": np.array(subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                                              check=True).stdout.strip())}
    for k, ov in enumerate(VARIANTS):
        for name, arr in _arrays(ov).items():
            data[f"{k}_{name}"] = arr
    np.savez_compressed(OUT, **data)


if __name__ == "__main__":
    main()
