"""A train that is one planetary stage: its topology, line elements, supports, loads and scales.

:func:`build_planetary_stage` turns the ``[[planetary]]`` section of a
:class:`~herringbone.config.train.TrainConfig` (:class:`~herringbone.config.planetary.PlanetarySpec`)
into a :class:`~herringbone.model.spec.DynamicsSpec` made of elements: the bodies are nodes of the
topology (sun, ring, carrier and planets with x, y, theta in the carrier frame; a grounded support
removes its DOFs; each body scales its rotation by its radius, so theta_bar = u / L with Lin and
Parker's u = r theta), the meshes and planet bearings are the line elements of
:mod:`herringbone.model.elements.planet_bearing` (the meshes a block of the helical mesh family, the
planet bearings one of the planet bearing family), the finite supports and the train's springs are the
linear element table. Its linear part at the mean stiffness is Lin and Parker's model of
:mod:`herringbone.model.planetary.matrices` (the tests compare the two).

Kinematics (fixed frame, counter-clockwise positive, per unit input speed) from Willis' equation
Z_s (w_s - w_c) = -Z_r (w_r - w_c) with the member that is neither input nor output held (w = 0);
the mesh frequency is Z_s |w_s - w_c| per unit input speed. The output torque balances the input
torque on the stage's free rotation phi (if it has one: the held member on a spring or grounded and
the other two free), T_out = -T_in theta_in / theta_out of phi, so that a static equilibrium exists
even where the radii are not those the tooth numbers give (Lin and Parker's benchmark radii are not:
its free rotation has theta_s / theta_c = r_c (cos alpha_s + cos alpha_r) / r_s = 4.15, its tooth
numbers 1 + Z_r / Z_s); without a free rotation, T_out = -T_in w_in / w_out of Willis' speeds
(:func:`herringbone.model.elements.loads.torque_vectors`).
The equations of motion are those of a stationary carrier frame (Lin and Parker's Omega_c = 0: no
gyroscopic or centripetal terms), and gravity acts along -y of that frame at its reference position
(``gravity_m_s2``, as on a parallel-axis train; with the carrier turning it would turn with it, the
same approximation); the mesh excitation runs at the mesh frequency of the configured speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ...config.planetary import CENTRAL, PlanetarySpec
from ...config.train import TrainConfig
from ...errors import ConfigError
from ..elements import carrier_frame, helical_mesh, planet_bearing, planet_rolling
from ..elements.linear import LinearElement, linear_table
from ..elements.loads import gravity_vector, torque_vectors
from ..elements.planet_bearing import LineElement
from ..mesh_stiffness import RectangularMeshStiffness
from ..spec import DynamicsSpec, Scales
from ..topology import Node, Topology
from .phasing import mesh_phases

__all__ = ["build_planetary_stage", "StagePart", "stage_part", "stage_info", "structural_stiffness", "stage_speeds", "stage_topology", "line_elements", "stage_wave",
           "lin_parker_coordinates", "classify_modes", "stagger_phase",
           "StageLoads", "stage_loads"]


def stage_speeds(p: PlanetarySpec, input_member: str, output_member: str) -> dict[str, float]:
    """Speed of sun, ring and carrier (fixed frame, counter-clockwise) per unit input speed, the third member held."""
    z = p.teeth
    held = next(m for m in CENTRAL if m not in (input_member, output_member))
    order = {"sun": 0, "ring": 1, "carrier": 2}
    a = np.zeros((3, 3))
    a[0] = (z.sun, z.ring, -(z.sun + z.ring))           # Willis
    a[1, order[held]] = 1.0
    a[2, order[input_member]] = 1.0
    w = np.linalg.solve(a, np.array([0.0, 0.0, 1.0]))
    return {m: float(w[order[m]]) for m in CENTRAL}


def stage_topology(p: PlanetarySpec) -> Topology:
    """Nodes of the stage's bodies (each its own 'shaft', scale radius its u = r theta radius)."""
    nodes, radius = [], {}
    for m in CENTRAL:
        body, name = p.member(m), p.central_members[m]
        dirs = p.member_directions(m)
        if dirs:
            nodes.append(Node(name, name, dirs, body.mass_kg, body.inertia_kg_m2))
            radius[name] = body.base_radius_m
    for name in p.planet_names:
        nodes.append(Node(name, name, p.planet_directions, p.planets.mass_kg, p.planets.inertia_kg_m2))
        radius[name] = p.planets.base_radius_m
    return Topology(tuple(nodes), radius)


def stage_wave(p: PlanetarySpec, which: str, phase: float) -> RectangularMeshStiffness:
    """The rectangular stiffness wave [N/m] of one helix of a ``"sun_planet"`` or ``"ring_planet"`` mesh at ``phase``
    (mesh periods).

    Mean k = the mesh's stiffness of ``meshes`` over its helices (n = 1 spur, 2 herringbone), step
    k_double - k_single = v k (v = ``stiffness_variation``), contact ratio eps: k_single = k (1 - v (eps - floor(eps))),
    so that the mean k_single + (k_double - k_single)(eps - floor(eps)) = k.
    """
    k = getattr(p.meshes, f"{which}_N_per_m") / p.n_helices
    eps = getattr(p, f"{which}_contact_ratio")
    e = eps - math.floor(eps)
    k_s = k * (1.0 - p.stiffness_variation * e)
    return RectangularMeshStiffness(k_single=k_s, k_double=k_s + p.stiffness_variation * k, eps_alpha=eps,
                                    phase=float(phase))


def _equivalent_mass(p: PlanetarySpec, member: str) -> float:
    return p.member(member).equivalent_mass_kg


def stagger_phase(p: PlanetarySpec) -> float:
    """Phase of helix 2 against helix 1 of every mesh [mesh periods, in [0, 1)]: stagger tan(beta_b) / p_bt mod 1.

    An axial offset s of helix 2 moves its contact lines along the plane of action by s tan(beta_b), i.e.
    by s tan(beta_b) / p_bt base pitches (p_bt = 2 pi r_s / Z_s, the sun's transverse base pitch), as for
    the parallel-axis herringbone mesh (:func:`herringbone.model.train.stagger_phase`).
    """
    if p.kind != "herringbone" or p.stagger_mm == 0.0:
        return 0.0
    pbt = 2.0 * math.pi * p.sun.base_radius_m / p.teeth.sun
    ph = (p.stagger_mm * 1e-3 * math.tan(math.radians(p.base_helix_angle_deg)) / pbt) % 1.0
    return 0.0 if ph >= 1.0 else ph


def line_elements(p: PlanetarySpec, topo: Topology, structural_damping_ratio: float) -> list[LineElement]:
    """The sun-planet and ring-planet meshes (one element per helix) and the planet bearings (radial,
    tangential) of every planet, SI; no planet bearings when they are rolling bearings (``planets.bearing``,
    :func:`herringbone.model.elements.planet_rolling.stage_bearings`).

    A helix of a herringbone mesh acts along its normal line: cos(beta_b) times the transverse deflection of
    Lin and Parker (the :mod:`~herringbone.model.elements.planet_bearing` rows) plus a sin(beta_b) (z_sun - z_n)
    for the sun mesh and -a sin(beta_b) (z_ring - z_n) for the ring mesh, a = +1 on helix 1 and -1 on
    helix 2 (opposite hands). The ring mesh has the opposite sign because a planet meshes with sun and ring
    by the same helix, of the planet's hand, on opposite flanks: its two axial mesh forces cancel (the
    textbook couple on a helical planet), and the sun's thrust is the ring's, reversed.
    """
    a_s = math.radians(p.meshes.sun_pressure_angle_deg)
    a_r = math.radians(p.meshes.ring_pressure_angle_deg)
    ph = mesh_phases(p)
    ring_phase = ph.ring_relative_to_sun1()
    sun, ring, car = (p.central_members[m] for m in ("sun", "ring", "carrier"))
    r = {m: p.member(m).base_radius_m for m in CENTRAL}
    rp, mp = p.planets.base_radius_m, p.planets.equivalent_mass_kg
    out = []

    def terms(*items):
        return tuple((n, d, c) for n, d, c in items if topo.has(n, d))

    beta = math.radians(p.base_helix_angle_deg)
    cb, sb = math.cos(beta), math.sin(beta)
    stagger = stagger_phase(p)
    for k, (psi, pl) in enumerate(zip(p.angles_rad, p.planet_names)):
        tag = pl.rsplit(".", 1)[1]
        for which, member, ang, sign, gamma in (("sun_planet", "sun", psi - a_s, 1.0, ph.sun[k]),
                                                ("ring_planet", "ring", psi + a_r, -1.0, ring_phase[k])):
            body = p.central_members[member]
            s, c = math.sin(ang), math.cos(ang)
            me = _equivalent_mass(p, member) * mp / (_equivalent_mass(p, member) + mp)
            for h in range(p.n_helices):
                a = (1.0 if h == 0 else -1.0) * sign  # axial sense of the normal: the hand, flipped on the ring
                gam = float((gamma + (stagger if h == 1 else 0.0)) % 1.0)
                gam = 0.0 if gam >= 1.0 else gam
                wave = stage_wave(p, which, gam)
                axial = ((body, "z", a * sb), (pl, "z", -a * sb)) if p.n_helices == 2 else ()
                out.append(LineElement(
                    name=f"{body}-{tag}" + (f".{h + 1}" if p.n_helices == 2 else ""), kind=which,
                    terms=terms((body, "x", -s * cb), (body, "y", c * cb), *axial[:1], (body, "theta", r[member] * cb),
                                (pl, "x", s * cb), (pl, "y", -c * cb), *axial[1:], (pl, "theta", sign * rp * cb)),
                    mean_stiffness=wave.mean, wave=wave, fourier_order=p.fourier_order,
                    damping=2.0 * p.mesh_damping_ratio * math.sqrt(wave.mean * me),
                    half_backlash=p.half_backlash_um * 1e-6, te_amplitude=p.te_amplitude_um * 1e-6,
                    te_phase=-2.0 * math.pi * gam))
        if p.planets.bearing is not None:  # rolling planet bearings: the planet_rolling family, not line elements
            continue
        zeta_b = structural_damping_ratio if p.bearing_damping_ratio is None else p.bearing_damping_ratio
        c_b = 2.0 * zeta_b * math.sqrt(p.planets.bearing_N_per_m * min(p.planets.mass_kg, p.carrier.mass_kg))
        s, c = math.sin(psi), math.cos(psi)
        err = (0.0, 0.0) if p.pin_errors_um is None else p.pin_errors_um[k]
        for kind, items, e in (("bearing_radial", ((pl, "x", c), (pl, "y", s), (car, "x", -c), (car, "y", -s)), err[0]),
                               ("bearing_tangential", ((pl, "x", -s), (pl, "y", c), (car, "x", s), (car, "y", -c),
                                                       (car, "theta", -r["carrier"])), err[1])):
            out.append(LineElement(name=f"{car}-{tag}.{kind.split('_')[1]}", kind=kind, terms=terms(*items),
                                   mean_stiffness=p.planets.bearing_N_per_m, wave=None, fourier_order=0, damping=c_b,
                                   static_error=e * 1e-6))
    return out


def _supports(p: PlanetarySpec, topo: Topology, zeta: float) -> list[LinearElement]:
    """Finite non-zero supports of sun, ring and carrier as springs to ground (torsional in N m/rad on theta), and
    the planet bearings' axial springs (planet z minus carrier z; to ground if the carrier is held axially)."""
    out = []
    for m in CENTRAL:
        name, sup = p.central_members[m], p.member(m).support
        for d, k in (("x", sup.k_translational), ("y", sup.k_translational), ("z", sup.k_axial),
                     ("theta", sup.k_torsional)):
            if topo.has(name, d) and 0.0 < k < math.inf:
                i = topo.index(name, d)
                out.append(LinearElement(f"{name}.support.{d}", i, -1, k, 2.0 * zeta * math.sqrt(k * topo.masses[i])))
    k = p.planets.bearing_axial_N_per_m
    car = p.central_members["carrier"]
    if p.kind == "herringbone" and k > 0.0:
        for pl in p.planet_names:
            i = topo.index(pl, "z")
            j = topo.index(car, "z") if topo.has(car, "z") else -1
            m = topo.masses[i] if j < 0 else min(topo.masses[i], topo.masses[j])
            out.append(LinearElement(f"{car}-{pl.rsplit('.', 1)[1]}.axial", i, j, k, 2.0 * zeta * math.sqrt(k * m)))
    return out


def _mesh_records(p: PlanetarySpec, helices: list[LineElement]) -> dict[str, tuple[LineElement, ...]]:
    """Mesh name -> its helices' elements (one, or two named ``<mesh>.1``, ``<mesh>.2``)."""
    out: dict[str, list] = {}
    for e in helices:
        out.setdefault(e.name if p.n_helices == 1 else e.name.rsplit(".", 1)[0], []).append(e)
    return {k: tuple(v) for k, v in out.items()}


def _check_translations(p: PlanetarySpec, topo: Topology, k_total: np.ndarray) -> None:
    """Refuse a stage that translates freely as a whole (laterally or, herringbone, axially), naming the supports."""
    problems = []
    for dirs, field in ((("x", "y"), "translational_N_per_m"), (("z",), "axial_N_per_m")):
        for d in dirs:
            t = np.array([1.0 if name.endswith(f".{d}") and name.startswith(f"{p.name}.") else 0.0
                          for name in topo.dof_names])  # the stage's bodies (a train may hold shafts too)
            if t.any() and np.abs(k_total @ t).max() <= 1e-12 * np.abs(k_total).max():
                problems.append(f"planetary.{p.name}: the whole stage translates freely along {d}: give sun, ring or "
                                f"carrier a support.{field} (all are 'free')")
                break
    if problems:
        raise ConfigError(problems)


def _rigid_rotation(spec_k: np.ndarray) -> np.ndarray:
    """The null vectors of the stage's stiffness (unit norm, (n, k)): its free rotation, if any."""
    lam, vec = np.linalg.eigh(0.5 * (spec_k + spec_k.T))
    null = vec[:, lam < 1e-10 * max(lam.max(), 1e-300)]
    return null[:, :1]


def _frame_bodies(p: PlanetarySpec, topo: Topology) -> list[tuple]:
    """The carrier frame's bodies (:func:`herringbone.model.elements.carrier_frame.build`): every body with both
    translations; a planet's d also moves with the carrier's rotation, (sin psi_n, -cos psi_n) u_c."""
    car = p.central_members["carrier"]
    it = topo.index(car, "theta") if topo.has(car, "theta") else -1
    angle = dict(zip(p.planet_names, p.angles_rad))
    out = []
    for nd in topo.nodes:
        if topo.has(nd.name, "x") and topo.has(nd.name, "y"):
            psi = angle.get(nd.name)
            a = (0.0, 0.0) if psi is None or it < 0 else (math.sin(psi), -math.cos(psi))
            out.append((nd.name, topo.index(nd.name, "x"), topo.index(nd.name, "y"), it if psi is not None else -1,
                        *a, float(nd.mass)))
    return out


def _input_torque(cfg: TrainConfig, p: PlanetarySpec, member_in: str, k_ref: float, L: float) -> float:
    ld = cfg.load
    if ld.input_torque_Nm is not None:
        return float(ld.input_torque_Nm)
    if member_in != "sun":
        raise ConfigError([f"load.mean_load = {ld.mean_load}: the mean load of a planetary stage is that of one "
                           f"sun-planet mesh and needs the input on {p.central_members['sun']}; give "
                           "load.input_torque_Nm instead"])
    return float(p.n_planets * ld.mean_load * k_ref * L * p.sun.base_radius_m)


@dataclass(frozen=True)
class StagePart:
    """The elements of one planetary stage in a train's topology, scaled (:func:`stage_part`).

    Attributes
    ----------
    families : dict
        ``helical_mesh`` (the stage's meshes) and ``planet_bearing`` or ``planet_rolling_bearing`` blocks.
    frame : FamilyBlock or None
        The ``carrier_frame`` block (``carrier_frame_terms``), kept apart: it restrains nothing, so the
        caller adds it after its stiffness checks.
    supports : list of LinearElement
        The stage's finite supports and axial planet bearings (SI, DOF indices of the train's topology).
    elements : list of LineElement
        The meshes and linear planet bearings (SI).
    meshes : list of LineElement
        The meshes among ``elements``.
    """

    families: dict
    frame: object
    supports: list
    elements: list
    meshes: list


def stage_part(cfg: TrainConfig, p: PlanetarySpec, topo: Topology, member_speed: dict, ref_teeth_speed: float,
               scales: Scales) -> StagePart:
    """The scaled elements of stage ``p`` in the train topology ``topo`` (which holds its bodies).

    Parameters
    ----------
    member_speed : dict
        Signed speed of sun, ring and carrier (fixed frame, counter-clockwise) per unit input speed.
    ref_teeth_speed : float
        The reference mesh frequency per unit input speed (teeth times speed of its driver); the stage's
        meshes run at ``Z_s |w_s - w_c| / ref_teeth_speed`` times the reference mesh frequency (1 for a
        stage alone), their rolling planet bearings' cages and the carrier frame at their rates per
        reference mesh phase.
    scales : Scales
        The train's one set of scales (k_ref, m_e, omega_n, omega_m).
    """
    L, k_ref, m_e = scales.length, scales.k_ref, scales.m_e
    c_ref = m_e * scales.omega_n
    ratio = p.teeth.sun * abs(member_speed["sun"] - member_speed["carrier"]) / ref_teeth_speed
    elements = line_elements(p, topo, cfg.structural_damping_ratio)
    meshes = [e for e in elements if e.kind in ("sun_planet", "ring_planet")]
    bearings = [e for e in elements if e not in meshes]
    mesh = planet_bearing.build(meshes, topo, k_ref, c_ref, L, family=helical_mesh.FAMILY)
    if ratio != 1.0:
        mesh = replace(mesh, shared={**mesh.shared, "freq_ratio": np.full(len(meshes), ratio),
                                     "te_rate": np.full(len(meshes), ratio)})
    families = {helical_mesh.FAMILY: mesh}
    if bearings:
        families[planet_bearing.FAMILY] = planet_bearing.build(bearings, topo, k_ref, c_ref, L)
    else:
        rolling = planet_rolling.stage_bearings(cfg, p, topo, member_speed, scales.omega_n)
        if ratio != 1.0:  # cage rate per unit reference mesh phase
            rolling = [replace(b, cage_ratio=b.cage_ratio * ratio) for b in rolling]
        families[planet_rolling.FAMILY] = planet_rolling.build(rolling, topo, k_ref, c_ref, L)
    frame = None
    if p.carrier_frame_terms:
        frame = carrier_frame.build(_frame_bodies(p, topo), member_speed["carrier"] / ref_teeth_speed,
                                    scales.omega_m / scales.omega_n, m_e)
    return StagePart(families=families, frame=frame, supports=_supports(p, topo, cfg.structural_damping_ratio),
                     elements=elements, meshes=meshes)


def structural_stiffness(linear, families: dict, n: int) -> np.ndarray:
    """K (n, n) of the linear table and the families at rest: the meshes' mean stiffness with the backlash
    closed, a rolling planet bearing's structure (a Hertz contact has no stiffness at rest)."""
    return linear.stiffness_matrix(n) + sum(
        planet_rolling.structural_stiffness(b, n) if f == planet_rolling.FAMILY
        else helical_mesh.static_tangent(helical_mesh.with_clearance_scale(b, 0.0), np.zeros(n), n)
        for f, b in families.items())


def build_planetary_stage(cfg: TrainConfig) -> DynamicsSpec:
    """The dimensionless spec of a train that is one planetary stage (module docstring).

    Scales: k_ref the mean sun-planet mesh stiffness, m_e = m_s m_p / (m_s + m_p) of the equivalent masses
    I / r^2 of sun and planet, omega_n = sqrt(k_ref / m_e).
    """
    from ..train import _check_speed, _linear_elements

    p = cfg.planetary[0]
    central = {v: k for k, v in p.central_members.items()}
    m_in, m_out = central[cfg.load.input_stations[0]], central[cfg.load.output_stations[0]]
    speed_m = stage_speeds(p, m_in, m_out)
    speed = {p.central_members[m]: w for m, w in speed_m.items()}
    teeth_speed = p.teeth.sun * abs(speed_m["sun"] - speed_m["carrier"])
    topo = stage_topology(p)
    L = cfg.scaling.length_um * 1e-6
    k_ref = p.meshes.sun_planet_N_per_m
    ms, mp = p.sun.equivalent_mass_kg, p.planets.equivalent_mass_kg
    m_e = ms * mp / (ms + mp)
    omega_n = math.sqrt(k_ref / m_e)
    ex = cfg.excitation
    omega_m = (ex.frequency_ratio * omega_n if ex.frequency_ratio is not None
               else teeth_speed * ex.input_speed_rpm * 2.0 * math.pi / 60.0)
    _check_speed(cfg, omega_m / omega_n, omega_n, teeth_speed)
    scales = Scales(length=L, k_ref=float(k_ref), m_e=float(m_e), omega_n=omega_n, omega_m=float(omega_m))
    c_ref = m_e * omega_n
    part = stage_part(cfg, p, topo, speed_m, teeth_speed, scales)
    families = dict(part.families)
    linear = linear_table(_linear_elements(cfg, topo, omega_n) + part.supports, topo.scale, k_ref, c_ref)
    S = topo.scale
    t_in = _input_torque(cfg, p, m_in, k_ref, L)
    ld = cfg.load
    k_total = structural_stiffness(linear, families, topo.n_dof)
    _check_translations(p, topo, k_total)
    phi = _rigid_rotation(k_total)
    if part.frame is not None:
        families[carrier_frame.FAMILY] = part.frame
    balance = speed
    if phi.shape[1]:  # balance the torques on the model's own free rotation (phi . f = 0)
        balance = {b: float(phi[topo.index(b, "theta"), 0] * S[topo.index(b, "theta")])
                   for b in (ld.input_stations[0], ld.output_stations[0])}
    t_mean, t_fluct, t_out = torque_vectors(topo, ld.input_stations, ld.output_stations, t_in, balance,
                                            ld.fluctuation_ratio, ld.fluctuation == "balanced")
    info = {"ref_teeth_speed": teeth_speed, "shaft_speed": speed, "shaft_sense": {b: 1.0 for b in speed}, "helices": [], "ball_bearings": [],
            "roller_bearings": [], "meshes": _mesh_records(p, part.meshes), "gear_inertia": {},
            "input_torque": float(t_in),
            "output_torque": t_out,
            "planetary": stage_info(p, part, speed_m, teeth_speed)}
    return DynamicsSpec(
        name=cfg.name, topology=topo, mass=topo.masses * S**2 / m_e, linear=linear,
        families=families, f_const=(t_mean + gravity_vector(topo, cfg.gravity_m_s2)) * S / (k_ref * L),
        f_fluct=t_fluct * S / (k_ref * L),
        fluct_ratio=float(ld.fluctuation_frequency_ratio), omega=omega_m / omega_n, scales=scales,
        rigid_modes=phi, info=info)


def stage_info(p: PlanetarySpec, part: StagePart, member_speed: dict, ref_teeth_speed: float) -> dict:
    """``spec.info["planetary"]``: the stage's name, elements, mesh phases, member speeds and mesh frequency per
    unit input speed, and that frequency over the reference mesh frequency (``mesh_frequency_ratio``)."""
    teeth_speed = p.teeth.sun * abs(member_speed["sun"] - member_speed["carrier"])
    return {"stage": p.name, "elements": part.elements, "mesh_phases": mesh_phases(p), "member_speed": member_speed,
            "mesh_teeth_speed": teeth_speed, "mesh_frequency_ratio": teeth_speed / ref_teeth_speed}


def lin_parker_coordinates(spec: DynamicsSpec, p: PlanetarySpec, q: np.ndarray) -> np.ndarray:
    """Dimensionless train coordinates ``q`` (n_dof, ...) as Lin and Parker's vector (3 (N + 3), ...) [m].

    x, y of the central members as they are, u = r theta (the train's theta_bar times L), planets'
    (zeta, eta) = (x cos psi + y sin psi, -x sin psi + y cos psi); grounded DOFs 0. The order is that of
    :func:`herringbone.model.planetary.matrices.dof_names`.
    """
    q = np.asarray(q)
    L = spec.scales.length
    out = np.zeros((3 * (p.n_planets + 3),) + q.shape[1:], dtype=q.dtype)
    topo = spec.topology
    bodies = [p.central_members[m] for m in CENTRAL] + p.planet_names
    for k, b in enumerate(bodies):
        for j, d in enumerate(("x", "y", "theta")):
            if topo.has(b, d):
                out[3 * k + j] = L * q[topo.index(b, d)]
    for n, psi in enumerate(p.angles_rad):
        i = 3 * (3 + n)
        x, y = out[i].copy(), out[i + 1].copy()
        out[i], out[i + 1] = x * math.cos(psi) + y * math.sin(psi), -x * math.sin(psi) + y * math.cos(psi)
    return out


def classify_modes(spec: DynamicsSpec, p: PlanetarySpec, frequency_hz: np.ndarray, shapes: np.ndarray,
                   rel_tol: float = 1e-6) -> list[str]:
    """Lin and Parker's class of every mode of the train (rotational, translational, planet or mixed), or
    ``axial`` for a mode of a herringbone stage that moves only along the axis (z).

    Parameters
    ----------
    frequency_hz : ndarray (n_modes,), ascending
    shapes : ndarray (n_dof, n_modes)
        Mode shapes in the train's dimensionless coordinates (e.g. ``TrainModes.shapes``).

    Returns
    -------
    list of str, per mode: the class of its group of equal frequencies
    (:func:`herringbone.model.planetary.modes.classify` on the group's eigenspace).
    """
    from .modes import classify, frequency_groups

    phi = lin_parker_coordinates(spec, p, shapes)
    out = [""] * len(frequency_hz)
    tol = max(rel_tol, 1e-9) * 10.0
    planar = np.array([not d.endswith(".z") for d in spec.dof_names])
    sh = np.asarray(shapes)
    for grp in frequency_groups(np.asarray(frequency_hz), rel_tol):
        axial = np.linalg.norm(sh[planar][:, grp]) <= tol * np.linalg.norm(sh[:, grp])
        c = "axial" if axial else classify(p, phi[:, grp], tol=tol)
        for i in grp:
            out[i] = c
    return out


@dataclass(frozen=True)
class StageLoads:
    """Static loads of a stage's elements in planetary terms (SI), per planet in the order p1 .. pN.

    Attributes
    ----------
    sun_mesh_N, ring_mesh_N : ndarray (N,)
        Mesh force along the normal lines, summed over a mesh's helices [N] (compression positive).
    sharing_factor : ndarray (N,)
        N F_sn / sum_m F_sm, the load-sharing factor of each planet at the sun.
    bearing_N : ndarray (N, 2)
        Planet bearing force, radial (outward) and tangential (counter-clockwise) [N]: k_p times the
        planet's displacement from its pin, or the rolling law's force of a rolling planet bearing (the pin
        pushes the planet with minus this).
    """

    sun_mesh_N: np.ndarray
    ring_mesh_N: np.ndarray
    sharing_factor: np.ndarray
    bearing_N: np.ndarray


def stage_loads(spec: DynamicsSpec, q: np.ndarray) -> StageLoads:
    """The mesh and bearing forces and the load-sharing factors of the stage at the static state ``q`` (n_dof,)."""
    from ..elements import planet_bearing as pb

    p_name = spec.info["planetary"]["stage"]
    mesh = spec.families[helical_mesh.FAMILY]
    fm = helical_mesh.observe(mesh, q)["mesh_force"] * spec.scales.force
    mine = [k for k, n in enumerate(mesh.names) if n.startswith(f"{p_name}.")]  # not the shafts' helices
    fm = fm[mine]
    local = [mesh.names[k][len(p_name) + 1:].split(".")[0] for k in mine]  # "sun-p1" of "<stage>.sun-p1[.h]"
    planets = sorted({n.split("-")[1] for n in local}, key=lambda t: int(t[1:]))

    def total(member, tag):
        return sum(f for n, f in zip(local, fm) if n == f"{member}-{tag}")

    sun = np.array([total("sun", t) for t in planets])
    ring = np.array([total("ring", t) for t in planets])
    if pb.FAMILY in spec.families:
        brg = spec.families[pb.FAMILY]
        fb = pb.observe(brg, q)["force"] * spec.scales.force
        bearing = np.array([[fb[brg.names.index(f"{p_name}.carrier-{t}.{d}")] for d in ("radial", "tangential")]
                            for t in planets])
    else:
        brg = spec.families[planet_rolling.FAMILY]
        fb = planet_rolling.planet_frame_loads(brg, planet_rolling.observe(brg, q)["bearing_force"])
        fb = fb * spec.scales.force
        bearing = np.array([fb[brg.names.index(f"{p_name}.carrier-{t}")] for t in planets])
    return StageLoads(sun, ring, len(sun) * sun / sun.sum(), bearing)
