"""The flat single-stage configuration (``HerringboneConfig``, config/schema.py) as a train.

The flat format describes the paper's transmission with named sections (``gears``, ``mesh``,
``shafts.pinion`` ...): one herringbone pair on two shafts, each helix a node with x y z theta,
four ball (or roller) bearing nodes. It stays a first-class input: every command reads it, its
``--set`` paths and messages are unchanged, and :func:`flat_to_train` turns it into the equivalent
:class:`~herringbone.config.train.TrainConfig`, which is what the model is built from. For the
built-in ``paper`` configuration the result equals the ``paper`` train preset field by field
(tests/config/test_flat.py).

Element names of the converted train: shafts ``pinion`` and ``wheel``; stations ``g1`` ``g3`` (pinion
halves), ``g2`` ``g4`` (wheel halves), ``nA1`` ``nA2`` ``nB1`` ``nB2`` (bearing nodes); mesh ``main``
with helices ``main.1`` (gears 1-2) and ``main.2`` (gears 3-4); bearings ``A1`` ``A2`` ``B1`` ``B2``.
"""

from __future__ import annotations

import re

from ..errors import ConfigError
from .schema import BearingConfig, HerringboneConfig
from .train import TrainConfig

__all__ = ["flat_to_train", "flat_error", "flat_message", "FLAT_STATIONS"]

#: Station of the old 24-DOF node numbering: gears 1-4 and the bearing nodes.
FLAT_STATIONS = {"gear1": "g1", "gear2": "g2", "gear3": "g3", "gear4": "g4",
                 "A1": "nA1", "A2": "nA2", "B1": "nB1", "B2": "nB2"}


def _shaft(name: str, gears: tuple[str, str], nodes: tuple[str, str], node_mass: float) -> dict:
    return {"name": name, "stations": [{"name": g, "dofs": "xyzt"} for g in gears]
            + [{"name": n, "dofs": "xy", "mass_kg": node_mass} for n in nodes]}


def _springs(side: str, gears: tuple[str, str], nodes: tuple[str, str], sh) -> list[dict]:
    out = [{"name": f"{side}-support-{k + 1}", "between": [g, n], "lateral_N_per_m": sh.lateral_stiffness_N_per_m}
           for k, (g, n) in enumerate(zip(gears, nodes))]
    for k, g in enumerate(gears):
        spring = {"name": f"{side}-axial-{k + 1}", "between": [g, "ground"], "axial_N_per_m": sh.axial_stiffness_N_per_m}
        if sh.grounded_torsional_stiffness_Nm_per_rad:
            spring["torsional_Nm_per_rad"] = sh.grounded_torsional_stiffness_Nm_per_rad
        out.append(spring)
    out.append({"name": f"{side}-intermediate", "between": list(gears),
                "lateral_N_per_m": sh.intermediate_lateral_stiffness_N_per_m,
                "axial_N_per_m": sh.intermediate_axial_stiffness_N_per_m,
                "torsional_Nm_per_rad": sh.intermediate_torsional_stiffness_Nm_per_rad})
    return out


def _bearing(name: str, station: str, b: BearingConfig) -> tuple[str, dict]:
    """(table, entry): a ball bearing, or a roller bearing for ``rolling_element = "roller"`` (whose
    contact constant the flat format requires; the roller table then takes it as given)."""
    if b.rolling_element == "ball":
        entry = {"name": name, "station": station, "n_balls": b.n_balls, "ball_diameter_mm": b.ball_diameter_mm,
                 "pitch_diameter_mm": b.pitch_diameter_mm, "inner_conformity": b.inner_conformity,
                 "outer_conformity": b.outer_conformity, "clearance_um": b.clearance_um,
                 "damping_ratio": b.damping_ratio}
        if b.contact_angle_deg:
            entry["contact_angle_deg"] = b.contact_angle_deg
        if b.clearance_kind != "radial":
            entry["clearance_kind"] = b.clearance_kind
        if b.contact_constant_N_per_m1p5 is not None:
            entry["contact_constant_N_per_m1p5"] = b.contact_constant_N_per_m1p5
        return "ball_bearings", entry
    if b.contact_constant_N_per_m1p5 is None:
        raise ConfigError([f"bearings.{name[0]}.contact_constant_N_per_m1p5 must be given for rolling_element = "
                           "'roller' (the flat format's Hertz point-contact calculation is for balls; a train's "
                           "[[roller_bearings]] table computes a line-contact constant from the roller length)"])
    entry = {"name": name, "station": station, "n_rollers": b.n_balls, "roller_diameter_mm": b.ball_diameter_mm,
             "pitch_diameter_mm": b.pitch_diameter_mm, "effective_length_mm": b.width_mm,
             "clearance_um": b.clearance_um, "clearance_kind": b.clearance_kind, "damping_ratio": b.damping_ratio,
             "contact_constant_N_per_m10_9": b.contact_constant_N_per_m1p5}
    return "roller_bearings", entry


def _mesh(cfg: HerringboneConfig) -> dict:
    g, st, me = cfg.gears, cfg.stiffness, cfg.mesh
    mesh = {"name": "main", "kind": "herringbone", "driver": ["pinion-right", "pinion-left"],
            "driven": ["wheel-right", "wheel-left"], "hand": "right", "normal_module_mm": g.normal_module_mm,
            "normal_pressure_angle_deg": g.normal_pressure_angle_deg, "helix_angle_deg": g.helix_angle_deg,
            "face_width_mm": g.face_width_mm, "cb_variant": st.cb_variant, "virtual_teeth": st.virtual_teeth,
            "c_m_factor": st.c_m_factor, "wave": st.wave, "plane": st.plane, "fourier_order": st.fourier_order,
            "mesh_phase": [st.mesh_phase_line1, st.mesh_phase_line2],
            "te_phase_deg": [me.te_phase_line1_deg, me.te_phase_line2_deg],
            "half_backlash_um": me.half_backlash_um, "te_amplitude_um": me.te_amplitude_um,
            "damping_ratio": me.damping_ratio}
    optional = {"addendum_coeff": (g.addendum_coeff, 1.0), "dedendum_coeff": (g.dedendum_coeff, 1.25),
                "root_radius_coeff": (g.root_radius_coeff, 0.38),
                "working_centre_distance_mm": (g.working_centre_distance_mm, None),
                "rim_thickness_mm": (g.rim_thickness_mm, None), "web_thickness_mm": (g.web_thickness_mm, None),
                "stiffness_scale": (st.scale, 1.0), "low_load_correction": (st.low_load_correction, False),
                "damping_in_contact_only": (me.damping_in_contact_only, False)}
    mesh.update({k: v for k, (v, default) in optional.items() if v != default})
    return mesh


def _gears(cfg: HerringboneConfig) -> list[dict]:
    g = cfg.gears
    out = []
    for name, station, z, x, m, j in (("pinion-right", "g1", g.teeth_pinion, g.profile_shift_pinion, g.mass_pinion_kg,
                                       g.inertia_pinion_kg_m2),
                                      ("pinion-left", "g3", g.teeth_pinion, g.profile_shift_pinion, g.mass_pinion_kg,
                                       g.inertia_pinion_kg_m2),
                                      ("wheel-right", "g2", g.teeth_gear, g.profile_shift_gear, g.mass_gear_kg,
                                       g.inertia_gear_kg_m2),
                                      ("wheel-left", "g4", g.teeth_gear, g.profile_shift_gear, g.mass_gear_kg,
                                       g.inertia_gear_kg_m2)):
        gear = {"name": name, "station": station, "teeth": z, "mass_kg": m}
        if x:
            gear["profile_shift"] = x
        if j is not None:
            gear["inertia_kg_m2"] = j
        out.append(gear)
    return out


def flat_to_train(cfg: HerringboneConfig) -> TrainConfig:
    """The train that ``cfg`` describes (see the module docstring for the element names)."""
    ld, ex, br = cfg.load, cfg.excitation, cfg.bearings
    data: dict = {
        "name": cfg.name, "description": "single-stage herringbone pair (flat configuration)",
        "gravity_m_s2": ld.gravity_m_s2, "structural_damping_ratio": cfg.shafts.structural_damping_ratio,
        "cage": br.cage, "cage_phase_deg": br.cage_phase_deg, "scaling": {"length_um": cfg.scaling.length_um},
        "material": {"youngs_modulus_GPa": cfg.material.youngs_modulus_GPa,
                     "poisson_ratio": cfg.material.poisson_ratio},
        "load": {"input_stations": ["g1", "g3"], "output_stations": ["g2", "g4"],
                 "fluctuation_ratio": ld.fluctuation_ratio, "fluctuation": ld.fluctuation,
                 "fluctuation_frequency_ratio": ld.fluctuation_frequency_ratio},
        "excitation": ({"frequency_ratio": ex.frequency_ratio} if ex.frequency_ratio is not None
                       else {"input_speed_rpm": ex.input_speed_rpm}),
        "shafts": [_shaft("pinion", ("g1", "g3"), ("nA1", "nA2"), br.A.node_mass_kg),
                   _shaft("wheel", ("g2", "g4"), ("nB1", "nB2"), br.B.node_mass_kg)],
        "gears": _gears(cfg), "meshes": [_mesh(cfg)],
        "springs": _springs("pinion", ("g1", "g3"), ("nA1", "nA2"), cfg.shafts.pinion)
        + _springs("wheel", ("g2", "g4"), ("nB1", "nB2"), cfg.shafts.gear),
    }
    if ld.input_torque_Nm is not None:
        data["load"]["input_torque_Nm"] = ld.input_torque_Nm
    else:
        data["load"]["mean_load"] = ld.mean_load
    for name, bcfg in (("A1", br.A), ("A2", br.A), ("B1", br.B), ("B2", br.B)):
        table, entry = _bearing(name, FLAT_STATIONS[name], bcfg)
        data.setdefault(table, []).append(entry)
    return TrainConfig.model_validate(data)


_GEAR_FIELDS = {"teeth": "teeth_{side}", "profile_shift": "profile_shift_{side}", "mass_kg": "mass_{side}_kg",
                "inertia_kg_m2": "inertia_{side}_kg_m2"}
_MESH_SECTION = {"cb_variant": "stiffness.cb_variant", "virtual_teeth": "stiffness.virtual_teeth",
                 "c_m_factor": "stiffness.c_m_factor", "wave": "stiffness.wave", "fourier_order": "stiffness.fourier_order",
                 "plane": "stiffness.plane", "low_load_correction": "stiffness.low_load_correction",
                 "stiffness_scale": "stiffness.scale", "half_backlash_um": "mesh.half_backlash_um",
                 "te_amplitude_um": "mesh.te_amplitude_um", "damping_ratio": "mesh.damping_ratio",
                 "damping_in_contact_only": "mesh.damping_in_contact_only"}
_ROLLER = {"n_rollers": "n_balls", "roller_diameter_mm": "ball_diameter_mm", "effective_length_mm": "width_mm",
           "contact_constant_N_per_m10_9": "contact_constant_N_per_m1p5"}


def _flat_path(path: str) -> str:
    """The flat path of a path of the converted train (unchanged when it has none)."""
    parts = path.split(".")
    if parts[0] == "gears" and len(parts) == 3:
        side = "pinion" if parts[1].startswith("pinion") else "gear"
        return "gears." + _GEAR_FIELDS.get(parts[2], parts[2]).format(side=side)
    if parts[0] == "meshes" and len(parts) == 3:
        return _MESH_SECTION.get(parts[2], f"gears.{parts[2]}")
    if parts[0] in ("ball_bearings", "roller_bearings") and len(parts) == 3:
        return f"bearings.{parts[1][0]}.{_ROLLER.get(parts[2], parts[2])}"
    return path


def flat_message(text: str) -> str:
    """A message about the converted train with its element paths and owners named as the flat format names them."""
    text = re.sub(r"\b(?:gears|meshes|ball_bearings|roller_bearings)\.[\w-]+\.\w+",
                  lambda m: _flat_path(m.group(0)), text)
    text = re.sub(r"^mesh 'main'", "gears", text)
    return re.sub(r"^(?:ball|roller) bearing '([AB])\d'", r"bearings.\1", text)


def flat_error(err: ConfigError) -> ConfigError:
    """``err`` of the converted train, its element paths and owners named as the flat format names them."""
    return ConfigError([flat_message(p) for p in err.problems], err.source)
