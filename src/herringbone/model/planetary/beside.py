"""A planetary stage beside shafts: one train of parallel-axis shafts and one ``[[planetary]]`` stage.

The stage's lateral DOFs are in the carrier frame, the shafts' in the fixed frame; rotations theta and
axial displacements z (deviations from the nominal rotation, along the common axis) are the same in
both. So the stage joins the shafts only through ``[[couplings]]`` between a shaft station and a central
member that are torsional and/or axial (a lateral one is refused by the configuration,
:meth:`herringbone.config.train.TrainConfig._check_beside_shafts`). The stage's rotation coordinates
are counter-clockwise in its own frame, which is the fixed frame, or the fixed frame seen from -z
(x' = x, y' = -y, z' = -z) when the shaft that reaches it turns about -z: a torsional coupling then joins
two coordinates of one sense, an axial coupling z_shaft and -z'_body (:func:`_mirror`), and gravity acts
along +y' on the stage's bodies; the stage's angles and helices are read in its own frame.

Kinematics (:func:`train_kinematics`): one speed table per unit input speed, the stage's central
members as their own 'shafts' (signed, counter-clockwise): meshes and couplings as in
:func:`herringbone.model.train._shaft_kinematics`, a torsional coupling to a central member with ratio 1
and the shaft's sense, the held member (neither coupled in rotation nor loaded) at rest, and Willis' equation
Z_s (w_s - w_c) = -Z_r (w_r - w_c) for the third. Scales (:func:`build_with_stage`): those of the shafts'
reference mesh (``scaling.reference_mesh`` or the first mesh; the stage's sun-planet mesh without shaft
meshes); the stage's meshes run at Z_s |w_s - w_c| / (z_1 w_1 of the reference mesh) times the reference
mesh frequency. Loads: the output torque balances the input torque on the train's free rotation (the
kinematic rotation projected on the null space of the assembled stiffness, which the stage's radii may
make differ from the tooth numbers' ratios), or on the speeds without one.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ...config.planetary import CENTRAL
from ...config.train import TrainConfig
from ...errors import ConfigError
from ..elements import FAMILIES, ball_bearing, carrier_frame, helical_mesh, journal_bearing, roller_bearing
from ..elements.linear import linear_table
from ..elements.loads import gravity_vector, torque_vectors
from ..elements.merge import merge_blocks
from ..spec import DynamicsSpec, Scales
from ..topology import Topology
from .train_stage import (_check_translations, _mesh_records, stage_info, stage_part, stage_speeds, stage_topology,
                          structural_stiffness)
from .train_stage import _input_torque as _stage_input_torque

__all__ = ["train_kinematics", "stage_frame", "build_with_stage"]


def _willis(p, member: str, value: float, held: str) -> dict[str, float]:
    """Speeds of sun, ring, carrier with ``held`` at rest and ``member`` at ``value``."""
    other = next(m for m in CENTRAL if m not in (member, held))
    return {m: value * w for m, w in stage_speeds(p, member, other).items()}


def train_kinematics(cfg: TrainConfig, meshes: dict) -> tuple[dict, dict, dict]:
    """Speeds per unit input speed of every shaft (in its own sense) and central member (signed, counter-clockwise
    in the stage's frame), their senses (+1: about +z; the central members that of the stage's frame), and the
    members' speeds by member (sun, ring, carrier).

    The stage's frame turns with the first shaft that reaches it through a torsional coupling (or +z when the
    input is on the stage): its rotation coordinates are about that shaft's sense, so a coupling joins two
    coordinates of one sense.

    Raises
    ------
    ConfigError
        A shaft coupled to a central member that turns against the stage's frame, or a loop of meshes, couplings
        and the stage whose speed ratios or senses disagree.
    """
    p = cfg.planetary[0]
    held = cfg.held_member()
    from ..train import propagate_speeds, speed_edges  # the train builder imports this module on use

    shaft_of = cfg.station_shaft()
    member_of = {v: k for k, v in p.central_members.items()}
    edges = speed_edges(cfg, meshes, skip={c.name for c, _, _ in cfg.stage_couplings()})
    stage_edges = [(c.name, shaft_of[st], body) for c, st, body in cfg.stage_couplings() if c.torsional_Nm_per_rad > 0.0]
    start = shaft_of[cfg.load.input_stations[0]]
    speed, sense, member_speed = {}, {}, {}

    def set_stage(member: str, value: float, frame: float) -> None:
        member_speed.update(_willis(p, member, value, held))
        for m, w in member_speed.items():
            speed[p.central_members[m]], sense[p.central_members[m]] = w, frame

    if start in member_of:
        set_stage(member_of[start], 1.0, 1.0)
    else:
        speed[start], sense[start] = 1.0, 1.0
    changed = True
    while changed:
        changed = propagate_speeds(edges, speed, sense)
        for name, shaft, body in stage_edges:
            if shaft in speed and body not in speed:
                set_stage(member_of[body], speed[shaft], sense[shaft])
                changed = True
            elif body in speed and shaft not in speed:
                if not speed[body] > 0.0:
                    raise ConfigError([f"coupling '{name}': '{body}' turns against the stage's frame (speed "
                                       f"{speed[body]:.6g} per unit input speed, the frame turning with the first "
                                       f"coupled shaft), so shaft '{shaft}' would turn backwards in its coordinate; a "
                                       "stage's coupled members must turn the same way (not supported yet)"])
                speed[shaft], sense[shaft] = speed[body], sense[body]
                changed = True
            elif shaft in speed and (abs(speed[shaft] - speed[body]) > 1e-9 * abs(speed[body])
                                     or sense[shaft] != sense[body]):
                raise ConfigError([f"coupling '{name}' closes a loop through stage '{p.name}' whose speeds or senses "
                                   f"disagree (shaft '{shaft}' {sense[shaft] * speed[shaft]:.6g}, '{body}' "
                                   f"{sense[body] * speed[body]:.6g} about +z per unit input speed)"])
    if not member_speed:
        raise ConfigError([f"planetary.{p.name}: no torsional coupling or load joins the stage to the input"])
    geared = {shaft_of[g.station] for g in cfg.gears}
    lost = [sh.name for sh in cfg.shafts if sh.name not in speed and sh.name in geared]
    if lost:
        raise ConfigError([f"shafts {', '.join(lost)}: no chain of meshes and torsional couplings joins them to the "
                           f"input or to stage '{p.name}', so their speeds are unknown (couple one to a central "
                           "member with torsional_Nm_per_rad)"])
    return speed, sense, member_speed


def stage_frame(cfg: TrainConfig, sense: dict) -> float:
    """+1 if the stage's frame is the fixed one, -1 if it is seen from -z (x' = x, y' = -y, z' = -z)."""
    return sense[cfg.planetary[0].central_members["sun"]]


def _mirror(table, topo: Topology, p, frame: float, gravity: np.ndarray) -> tuple:
    """With the stage's frame seen from -z: its z' = -z, y' = -y, so a linear element between a shaft's z and a stage
    body's z acts on z_shaft + z'_body (the stage's coefficient flipped), and gravity (along -y) is along +y' on
    the stage's bodies."""
    if frame > 0:
        return table, gravity
    body = np.array([n.startswith(f"{p.name}.") for n in topo.dof_names])
    z = body & np.array([n.endswith(".z") for n in topo.dof_names])
    gi, gj = table.gi.copy(), table.gj.copy()
    for e in range(len(table.names)):
        i, j = table.i[e], table.j[e]
        if j >= 0 and body[i] != body[j]:
            gi[e] *= -1.0 if z[i] else 1.0
            gj[e] *= -1.0 if z[j] else 1.0
    return replace(table, gi=gi, gj=gj), np.where(body, -gravity, gravity)


def _rotation(topo: Topology, speed: dict, k_total: np.ndarray) -> np.ndarray:
    """The train's free rotation (n, 1) or (n, 0): the kinematic rotation (theta_bar = w r_s on every shaft and
    central member) projected on the null space of ``k_total``, if it keeps most of it."""
    phi0 = np.zeros(topo.n_dof)
    for sh, w in speed.items():
        for i in topo.shaft_dofs(sh, "theta"):
            phi0[i] = w * topo.scale_radius[sh]
    phi0 /= np.linalg.norm(phi0)
    lam, vec = np.linalg.eigh(0.5 * (k_total + k_total.T))
    null = vec[:, lam < 1e-10 * max(lam.max(), 1e-300)]
    phi = null @ (null.T @ phi0)
    n = np.linalg.norm(phi)
    return (phi / n)[:, None] if n > 0.5 else np.zeros((topo.n_dof, 0))


def build_with_stage(cfg: TrainConfig) -> DynamicsSpec:
    """The dimensionless spec of shafts and one planetary stage (module docstring); the caller checks restraints."""
    from .. import train as tr

    p = cfg.planetary[0]
    meshes = {m.name: tr._mesh_record(cfg, m) for m in cfg.meshes}
    radii = tr._gear_radii(cfg, meshes)
    gear_j = tr._gear_inertia(cfg, radii)
    shafts = tr._topology(cfg, radii, gear_j)
    stage = stage_topology(p)
    topo = Topology(shafts.nodes + stage.nodes, {**shafts.scale_radius, **stage.scale_radius})
    speed, sense, member_speed = train_kinematics(cfg, meshes)
    shaft_of = cfg.station_shaft()
    L = cfg.scaling.length_um * 1e-6
    stage_teeth = p.teeth.sun * abs(member_speed["sun"] - member_speed["carrier"])
    ref = None
    if meshes:
        ref = meshes[cfg.scaling.reference_mesh or cfg.meshes[0].name]
        k_ref = ref.raw_waves[0].mean
        jd, jn = gear_j[ref.spec.driver[0]], gear_j[ref.spec.driven[0]]
        m_e = jd * jn / (jd * ref.geometry.r2**2 + jn * ref.geometry.r1**2)  # Eq. 31
        ref_shaft = shaft_of[cfg.gear(ref.spec.driver[0]).station]
        ref_teeth_speed = ref.geometry.z1 * speed[ref_shaft]
    else:  # the stage's sun-planet mesh is the reference
        k_ref = p.meshes.sun_planet_N_per_m
        ms, mp = p.sun.equivalent_mass_kg, p.planets.equivalent_mass_kg
        m_e, ref_shaft, ref_teeth_speed = ms * mp / (ms + mp), None, stage_teeth
    omega_n = math.sqrt(k_ref / m_e)
    ex = cfg.excitation
    omega_m = (ex.frequency_ratio * omega_n if ex.frequency_ratio is not None
               else ref_teeth_speed * ex.input_speed_rpm * 2.0 * math.pi / 60.0)
    tr._check_speed(cfg, omega_m / omega_n, omega_n, ref_teeth_speed)
    scales = Scales(length=L, k_ref=float(k_ref), m_e=float(m_e), omega_n=omega_n, omega_m=float(omega_m))
    c_ref = m_e * omega_n
    ld = cfg.load
    if ld.input_torque_Nm is not None:
        t_in = float(ld.input_torque_Nm)
    elif ref is not None:
        t_in = tr._input_torque(cfg, ref, k_ref, L, ref_shaft)
    else:
        member_in = {v: k for k, v in p.central_members.items()}.get(ld.input_stations[0], "")
        t_in = _stage_input_torque(cfg, p, member_in, k_ref, L)
    helices, balls, rollers, families = tr.shaft_families(cfg, meshes, t_in, speed, sense, ref_teeth_speed, gear_j,
                                                          topo, scales, c_ref)
    part = stage_part(cfg, p, topo, member_speed, ref_teeth_speed, scales)
    for name, blk in part.families.items():
        families[name] = merge_blocks(families[name], blk) if name in families else blk
    linear = linear_table(tr._linear_elements(cfg, topo, omega_n) + part.supports, topo.scale, k_ref, c_ref)
    linear, gravity = _mirror(linear, topo, p, stage_frame(cfg, sense), gravity_vector(topo, cfg.gravity_m_s2))
    k_total = structural_stiffness(linear, {f: b for f, b in families.items()
                                            if f in (helical_mesh.FAMILY, "planet_bearing", "planet_rolling_bearing")},
                                   topo.n_dof)
    _check_translations(p, topo, k_total)
    phi = _rotation(topo, speed, k_total + _bearing_structure(families, topo.n_dof))
    if part.frame is not None:
        families[carrier_frame.FAMILY] = part.frame
    families = {n: families[n] for n in FAMILIES if n in families}
    S = topo.scale
    balance = speed
    if phi.shape[1]:  # balance the torques on the train's own free rotation (phi . f = 0)
        balance = {shaft_of[st]: float(phi[topo.index(st, "theta"), 0] * S[topo.index(st, "theta")])
                   for st in (ld.input_stations[0], ld.output_stations[0])}
    t_mean, t_fluct, t_out = torque_vectors(topo, ld.input_stations, ld.output_stations, t_in, balance,
                                            ld.fluctuation_ratio, ld.fluctuation == "balanced")
    info = {"shaft_speed": speed, "shaft_sense": sense, "helices": helices, "ball_bearings": balls,
            "roller_bearings": rollers, "meshes": {**meshes, **_mesh_records(p, part.meshes)},
            "gear_inertia": gear_j, "ref_teeth_speed": ref_teeth_speed, "input_torque": float(t_in),
            "output_torque": t_out,
            "planetary": {**stage_info(p, part, member_speed, ref_teeth_speed), "frame": stage_frame(cfg, sense)}}
    return DynamicsSpec(
        name=cfg.name, topology=topo, mass=topo.masses * S**2 / m_e, linear=linear, families=families,
        f_const=(t_mean + gravity) * S / (k_ref * L),
        f_fluct=t_fluct * S / (k_ref * L), fluct_ratio=float(ld.fluctuation_frequency_ratio),
        omega=omega_m / omega_n, scales=scales, rigid_modes=phi, info=info)


def _bearing_structure(families: dict, n: int) -> np.ndarray:
    """Unit stiffness on x and y of every station bearing (a Hertz contact or an oil film restrains them but has
    no stiffness at rest), as the train's restraint check counts them."""
    out = np.zeros((n, n))
    for name in (ball_bearing.FAMILY, roller_bearing.FAMILY, journal_bearing.FAMILY):
        blk = families.get(name)
        for e in range(len(blk) if blk is not None else 0):
            for i in blk.dof[e]:
                out[i, i] += 1.0
    return out
