"""Assemble a :class:`~herringbone.config.train.TrainConfig` into a :class:`~herringbone.model.spec.DynamicsSpec`.

Order of work: the gear-pair geometry and ISO 6336 stiffness of every mesh; the topology (masses
of stations, gears and segments; scale radius of each shaft: the pitch radius of its first gear);
the shaft speeds and senses of rotation along the torque path; the scales from the reference
helix (k_ref its unscaled mean stiffness, m_e = J_d J_n/(J_d r_n^2 + J_n r_d^2), Eq. 31); the
linear elements, the element families and the loads; then the check that no shaft floats freely.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..config.train import GROUND, CouplingSpec, MeshSpec, TrainConfig
from ..errors import ConfigError
from .elements import FAMILIES, ball_bearing, helical_mesh, journal_bearing, roller_bearing
from .elements.helical_mesh import Helix
from .elements.linear import LinearElement, linear_table
from .elements.loads import gravity_vector, torque_vectors
from .elements.shaft import segment_properties
from .geometry import GearPairGeometry, gear_pair_geometry
from .iso6336 import Iso6336Stiffness, iso6336_stiffness
from .mesh_stiffness import RectangularMeshStiffness, mesh_stiffness_wave, normal_line_factor
from .spec import DynamicsSpec, Scales
from .te_curve import fit_te_curve
from .topology import Node, Topology

__all__ = ["build_train", "MeshRecord", "mesh_phases", "stagger_phase"]

_DIR_OF = {"lateral_N_per_m": ("x", "y"), "axial_N_per_m": ("z",), "torsional_Nm_per_rad": ("theta",)}


@dataclass(frozen=True)
class MeshRecord:
    """SI data of one configured mesh: its geometry and the raw (unscaled) wave of each helix."""

    spec: MeshSpec
    geometry: GearPairGeometry
    raw_waves: tuple[RectangularMeshStiffness, ...]
    iso: Iso6336Stiffness


_MESH_ARGS = {"normal_module": "normal_module_mm", "face_width": "face_width_mm", "helix_angle": "helix_angle_deg",
              "normal_pressure_angle": "normal_pressure_angle_deg", "addendum_coeff": "addendum_coeff",
              "dedendum_coeff": "dedendum_coeff", "root_radius_coeff": "root_radius_coeff",
              "working_centre_distance": "working_centre_distance_mm", "c_m_factor": "c_m_factor",
              "rim_thickness": "rim_thickness_mm", "web_thickness": "web_thickness_mm", "cb_variant": "cb_variant",
              "virtual_teeth": "virtual_teeth", "variant": "wave", "wave": "wave"}
_BEARING_ARGS = {"n_balls": "n_balls", "ball_diameter": "ball_diameter_mm", "pitch_diameter": "pitch_diameter_mm",
                 "inner_conformity": "inner_conformity", "outer_conformity": "outer_conformity",
                 "contact_angle": "contact_angle_deg", "n_rollers": "n_rollers", "roller_diameter": "roller_diameter_mm",
                 "effective_length": "effective_length_mm"}
_MATERIAL_ARGS = {"youngs_modulus": "material.youngs_modulus_GPa", "poisson_ratio": "material.poisson_ratio"}


def _fields_of(owner: str, cfg: TrainConfig | None) -> tuple[dict[str, str], str]:
    """Argument name -> configuration path of an element's builder, and the paths that decide a derived check."""
    kind, _, rest = owner.partition(" '")
    name = rest.rstrip("'")
    if kind == "mesh" and cfg is not None:
        m = next(x for x in cfg.meshes if x.name == name)
        fields = {a: f"meshes.{name}.{f}" for a, f in _MESH_ARGS.items()}
        fields.update(z1=f"gears.{m.driver[0]}.teeth", z2=f"gears.{m.driven[0]}.teeth",
                      x1=f"gears.{m.driver[0]}.profile_shift", x2=f"gears.{m.driven[0]}.profile_shift")
        geo = ("normal_module_mm", "normal_pressure_angle_deg", "helix_angle_deg", "face_width_mm", "addendum_coeff",
               "dedendum_coeff", "root_radius_coeff", "working_centre_distance_mm", "c_m_factor")
        deciding = [f"meshes.{name}.{f}" for f in geo] + [f"gears.{g}.{f}" for g in (m.driver[0], m.driven[0])
                                                          for f in ("teeth", "profile_shift")]
        return fields, ", ".join(deciding)
    if kind in ("ball bearing", "roller bearing"):
        table = "ball_bearings" if kind == "ball bearing" else "roller_bearings"
        fields = {a: f"{table}.{name}.{f}" for a, f in _BEARING_ARGS.items()}
        geo = (("n_balls", "ball_diameter_mm") if table == "ball_bearings" else ("n_rollers", "roller_diameter_mm"))
        deciding = [f"{table}.{name}.{f}" for f in (*geo, "pitch_diameter_mm")] + list(_MATERIAL_ARGS.values())
        return fields | _MATERIAL_ARGS, ", ".join(deciding)
    return {}, ""


def _wrap(owner: str, fn, *args, cfg: TrainConfig | None = None, **kwargs):
    """Call a physics constructor, turning its ValueError into a ConfigError naming ``owner``; argument names in the
    message are followed by the configuration path they come from."""
    import re

    try:
        return fn(*args, **kwargs)
    except ValueError as err:
        text = str(err)
        fields, deciding = _fields_of(owner, cfg)
        if fields:
            names = "|".join(sorted(fields, key=len, reverse=True))
            text = re.sub(rf"(?<![\w.])({names})(?![\w])", lambda mt: f"{mt.group(1)} [{fields[mt.group(1)]}]", text)
            if "[" not in text and deciding:
                text += f" (decided by the settings {deciding})"
        raise ConfigError([f"{owner}: {text}"]) from None


def _mesh_record(cfg: TrainConfig, m: MeshSpec, load_per_width: float | None = None) -> MeshRecord:
    """Geometry, ISO 6336-1 stiffness and raw waves of mesh ``m``; ``load_per_width`` [N/m] (F_t/b of one
    helix) applies the low-load factor when the mesh asks for it."""
    zd = {cfg.gear(g).teeth for g in m.driver}
    zn = {cfg.gear(g).teeth for g in m.driven}
    xd = {cfg.gear(g).profile_shift for g in m.driver}
    xn = {cfg.gear(g).profile_shift for g in m.driven}
    if len(zd) > 1 or len(zn) > 1 or len(xd) > 1 or len(xn) > 1:
        raise ConfigError([f"mesh '{m.name}': the two helices of a herringbone gear must have the same teeth and "
                           f"profile shift (driver {m.driver}, driven {m.driven})"])
    a_w = None if m.working_centre_distance_mm is None else m.working_centre_distance_mm * 1e-3
    geom = _wrap(f"mesh '{m.name}'", gear_pair_geometry, cfg=cfg, z1=zd.pop(), z2=zn.pop(),
                 normal_module=m.normal_module_mm * 1e-3,
                 normal_pressure_angle=math.radians(m.normal_pressure_angle_deg),
                 helix_angle=math.radians(m.helix_angle_deg), face_width=m.face_width_mm * 1e-3, x1=xd.pop(),
                 x2=xn.pop(), addendum_coeff=m.addendum_coeff, dedendum_coeff=m.dedendum_coeff,
                 root_radius_coeff=m.root_radius_coeff, working_centre_distance=a_w)
    low = m.low_load_correction and load_per_width is not None and load_per_width > 0.0
    iso = _wrap(f"mesh '{m.name}'", iso6336_stiffness, geom, cfg=cfg, c_m_factor=m.c_m_factor, cb_variant=m.cb_variant,
                rim_thickness=None if m.rim_thickness_mm is None else m.rim_thickness_mm * 1e-3,
                web_thickness=None if m.web_thickness_mm is None else m.web_thickness_mm * 1e-3,
                virtual_teeth=m.virtual_teeth, low_load_correction=low,
                tangential_load_per_width=load_per_width if low else None)
    factor = normal_line_factor(geom.beta_b, m.plane)  # ISO's transverse c on the normal line (model.md §2)
    waves = tuple(_wrap(f"mesh '{m.name}'", mesh_stiffness_wave, iso, geom.face_width, variant=m.wave,
                        phase=p).scaled(factor)
                  for p in mesh_phases(m, geom))
    return MeshRecord(spec=m, geometry=geom, raw_waves=waves, iso=iso)


def stagger_phase(stagger: float, geom: GearPairGeometry) -> float:
    """The mesh phase [mesh periods, in [0, 1)] of an axial offset ``stagger`` [m] between two helices.

    An axial offset moves the contact lines along the plane of action by stagger tan(beta_b), i.e. by
    stagger tan(beta_b)/p_bt transverse base pitches (= stagger tan(beta)/p_t = stagger sin(beta)/(pi m_n),
    the overlap ratio eps_beta of a face width ``stagger``, ISO 21771 / ISO 6336-1), taken mod 1.
    """
    ph = (stagger * math.tan(geom.beta_b) / geom.p_bt) % 1.0
    return 0.0 if ph >= 1.0 else ph  # a tiny negative offset rounds to 1.0


def mesh_phases(m: MeshSpec, geom: GearPairGeometry) -> list[float]:
    """Per helix, the phase of the stiffness wave [mesh periods]: ``mesh_phase``, or [0, the stagger's phase]."""
    if m.stagger_mm is not None:
        return [0.0, stagger_phase(m.stagger_mm * 1e-3, geom)]
    return m.helix_values("mesh_phase")


def _error_terms(m: MeshSpec, geom: GearPairGeometry, h: int, nz: float) -> float:
    """e0 [m] of helix ``h`` with axial normal component ``nz``: static error, lead error and axial misalignment.

    delta = G q - e0: an axial offset z of the driver against the driven gear adds n_z z to G q, so it
    enters as -n_z z; a helix slope deviation f_Hbeta (transverse plane, base tangent; linear over the
    face, zero at the apex end) has the mean f_Hbeta/2 over the face, cos(beta_b) f_Hbeta/2 on the normal
    line, and with + for surplus material it compresses the helix: -cos(beta_b) f_Hbeta/2 (docs/trains.md).
    """
    e0 = m.helix_values("static_error_um")[h] * 1e-6
    lead = m.helix_values("lead_error_um")[h] * 1e-6
    return e0 - 0.5 * math.cos(geom.beta_b) * lead - nz * m.axial_misalignment_um * 1e-6


def _te_curves(m: MeshSpec, geom: GearPairGeometry) -> list:
    """The fitted TE curve of each helix (None for a helix without one)."""
    out, seen = [], {}
    for h, path in enumerate(m.helix_values("te_curve")):
        if path == "":
            out.append(None)
            continue
        if path not in seen:
            seen[path] = fit_te_curve(path, teeth=geom.z1, period=m.te_curve_period, harmonics=m.te_curve_harmonics,
                                      field=f"meshes.{m.name}.te_curve")
        out.append(seen[path])
    return out


def _gear_radii(cfg: TrainConfig, meshes: dict[str, MeshRecord]) -> dict[str, float]:
    """Pitch radius [m] of every meshing gear."""
    out = {}
    for rec in meshes.values():
        for g in rec.spec.driver:
            out[g] = rec.geometry.r1
        for g in rec.spec.driven:
            out[g] = rec.geometry.r2
    return out


def _gear_inertia(cfg: TrainConfig, radii: dict[str, float]) -> dict[str, float]:
    out = {}
    for g in cfg.gears:
        if g.inertia_kg_m2 is not None:
            out[g.name] = g.inertia_kg_m2
        elif g.name in radii:
            out[g.name] = 0.5 * g.mass_kg * radii[g.name] ** 2  # solid disc (docs/model.md §11)
        else:
            raise ConfigError([f"gear '{g.name}' is in no mesh, so its pitch radius is unknown: give inertia_kg_m2"])
    return out


def _topology(cfg: TrainConfig, radii: dict, inertia: dict) -> Topology:
    mat = cfg.material
    extra_m: dict[str, float] = {}
    extra_j: dict[str, float] = {}
    for g in cfg.gears:
        extra_m[g.station] = extra_m.get(g.station, 0.0) + g.mass_kg
        extra_j[g.station] = extra_j.get(g.station, 0.0) + inertia[g.name]
    for sh in cfg.shafts:
        for seg in sh.segments:
            p = _wrap(f"segment '{seg.name}'", segment_properties, seg.diameter_mm * 1e-3, seg.length_mm * 1e-3,
                      mat.youngs_modulus_GPa * 1e9, mat.poisson_ratio, mat.density_kg_m3)
            for st in seg.between:
                extra_m[st] = extra_m.get(st, 0.0) + 0.5 * p.mass
                extra_j[st] = extra_j.get(st, 0.0) + 0.5 * p.inertia
    nodes = []
    for sh in cfg.shafts:
        for st in sh.stations:
            node = Node(st.name, sh.name, st.directions, st.mass_kg + extra_m.get(st.name, 0.0),
                        st.inertia_kg_m2 + extra_j.get(st.name, 0.0))
            for d, v in (("x", node.mass), ("theta", node.inertia)):
                if d in node.directions and not v > 0.0:
                    what = "mass" if d == "x" else "inertia"
                    raise ConfigError([f"station '{st.name}' (shaft '{sh.name}') has no {what}: give its "
                                       f"{'mass_kg' if d == 'x' else 'inertia_kg_m2'} or mount a gear or segment"])
            nodes.append(node)
    fallback = next(iter(radii.values()), 1.0)
    scale_radius = {}
    for sh in cfg.shafts:
        gears = [g for st in sh.stations for g in cfg.gears if g.station == st.name and g.name in radii]
        scale_radius[sh.name] = radii[gears[0].name] if gears else fallback
    return Topology(tuple(nodes), scale_radius)


def _shaft_kinematics(cfg: TrainConfig, meshes: dict[str, MeshRecord]) -> tuple[dict, dict]:
    """Speed of every shaft in its own sense per unit input-shaft speed, and its sense (+1: about +z)."""
    shaft_of = cfg.station_shaft()
    start = shaft_of[cfg.load.input_stations[0]] if cfg.load else cfg.shafts[0].name
    speed, sense = {start: 1.0}, {start: 1.0}
    edges = speed_edges(cfg, meshes)
    while propagate_speeds(edges, speed, sense):
        pass
    return speed, sense


def speed_edges(cfg: TrainConfig, meshes: dict[str, MeshRecord], skip=()) -> list[tuple]:
    """``(name, shaft a, shaft b, speed ratio b/a, sense flip)`` of every parallel mesh and of every coupling not in
    ``skip`` (names), for :func:`propagate_speeds`."""
    shaft_of = cfg.station_shaft()
    edges = []
    for rec in meshes.values():
        a, b = shaft_of[cfg.gear(rec.spec.driver[0]).station], shaft_of[cfg.gear(rec.spec.driven[0]).station]
        edges.append((rec.spec.name, a, b, rec.geometry.lever1 / rec.geometry.lever2, -1.0))
    for c in cfg.couplings:
        if c.name not in skip:
            a, b = (shaft_of[s] for s in c.between)
            edges.append((c.name, a, b, 1.0, 1.0))
    return edges


def propagate_speeds(edges: list[tuple], speed: dict, sense: dict) -> bool:
    """One pass over ``edges`` (:func:`speed_edges`): each edge with one known end sets the other (in place);
    True if anything was set. An edge whose two known ends disagree is refused, naming it."""
    changed = False
    for name, a, b, ratio, flip in edges:
        for u, v, r in ((a, b, ratio), (b, a, 1.0 / ratio)):
            if u in speed and v not in speed:
                speed[v], sense[v] = speed[u] * r, sense[u] * flip
                changed = True
            elif u in speed and v in speed and (abs(speed[v] - speed[u] * r) > 1e-9 * abs(speed[v])
                                                or sense[v] != sense[u] * flip):
                raise ConfigError([f"'{name}' closes a loop of meshes and couplings whose speed ratios "
                                   f"disagree (shafts '{u}' and '{v}')"])
    return changed


def _linear_elements(cfg: TrainConfig, topo: Topology, omega_n: float) -> list[LinearElement]:
    masses = topo.masses
    out: list[LinearElement] = []

    def add(owner: str, name: str, a: str, b: str, direction: str, k: float, zeta: float | None) -> None:
        if k == 0.0:
            return
        for st in (a, b):
            if st != GROUND and not topo.has(st, direction):
                raise ConfigError([f"{owner}: station '{st}' has no '{direction}' DOF for its stiffness"])
        i = topo.index(a, direction)
        j = -1 if b == GROUND else topo.index(b, direction)
        m_eff = masses[i] if j < 0 else min(masses[i], masses[j])
        z = cfg.structural_damping_ratio if zeta is None else zeta
        out.append(LinearElement(name, i, j, k, 2.0 * z * math.sqrt(k * m_eff)))

    for s in (*cfg.springs, *cfg.couplings):
        kind = "coupling" if isinstance(s, CouplingSpec) else "spring"
        a, b = s.between
        if a == GROUND:
            a, b = b, a
        for fld, dirs in _DIR_OF.items():
            for d in dirs:
                add(f"{kind} '{s.name}'", f"{s.name}.{d}", a, b, d, getattr(s, fld), s.damping_ratio)
    mat = cfg.material
    for sh in cfg.shafts:
        for seg in sh.segments:
            p = segment_properties(seg.diameter_mm * 1e-3, seg.length_mm * 1e-3, mat.youngs_modulus_GPa * 1e9,
                                   mat.poisson_ratio, mat.density_kg_m3)
            a, b = seg.between
            for d, k in (("x", p.k_lateral), ("y", p.k_lateral), ("z", p.k_axial), ("theta", p.k_torsion)):
                if topo.has(a, d) and topo.has(b, d):
                    add(f"segment '{seg.name}'", f"{seg.name}.{d}", a, b, d, k, None)
    for b in (*cfg.ball_bearings, *cfg.roller_bearings):
        c = 2.0 * b.damping_ratio * topo.node_by_name[b.station].mass * omega_n  # paper normalisation
        if c > 0.0:
            for d in ("x", "y"):
                out.append(LinearElement(f"{b.name}.c{d}", topo.index(b.station, d), -1, 0.0, c))
    return out


def _helices(cfg, meshes, speed, sense, ref_dr_speed_teeth, gear_j) -> list[Helix]:
    shaft_of = cfg.station_shaft()
    out = []
    for rec in meshes.values():
        m, geom = rec.spec, rec.geometry
        d_shaft = shaft_of[cfg.gear(m.driver[0]).station]
        ratio = geom.z1 * speed[d_shaft] / ref_dr_speed_teeth
        te_phase = m.helix_values("te_phase_deg")
        te_amp = m.helix_values("te_amplitude_um")
        curves = _te_curves(m, geom)
        for h, (dg, ng) in enumerate(zip(m.driver, m.driven)):
            raw = rec.raw_waves[h]
            wave = RectangularMeshStiffness(k_single=raw.k_single * m.stiffness_scale,
                                            k_double=raw.k_double * m.stiffness_scale, eps_alpha=raw.eps_alpha,
                                            phase=raw.phase)
            jd, jn = gear_j[dg], gear_j[ng]
            m_e = jd * jn / (jd * geom.r2**2 + jn * geom.r1**2)
            hand = (1.0 if m.hand == "right" else -1.0) * (1.0 if h == 0 else -1.0)
            cv = curves[h]
            out.append(Helix(
                name=m.name if m.n_helices == 1 else f"{m.name}.{h + 1}",
                driver=cfg.gear(dg).station, driven=cfg.gear(ng).station, geometry=geom, wave=wave,
                fourier_order=m.fourier_order, damping=2.0 * m.damping_ratio * math.sqrt(wave.mean * m_e),
                half_backlash=m.half_backlash_um * 1e-6, te_amplitude=te_amp[h] * 1e-6,
                static_error=_error_terms(m, geom, h, hand * sense[d_shaft] * geom.s),
                te_phase=math.radians(te_phase[h]), contact_only=m.damping_in_contact_only, hand_sign=hand,
                driver_sense=sense[d_shaft], centre_angle=math.radians(m.centre_angle_deg), frequency_ratio=ratio,
                te_cos=() if cv is None else tuple(map(float, cv.cos)),
                te_sin=() if cv is None else tuple(map(float, cv.sin)),
                te_cycles_per_mesh=1.0 if cv is None else cv.cycles_per_mesh))
    return out


def _bearings(cfg, speed, sense, ref_dr_speed_teeth):
    shaft_of = cfg.station_shaft()
    mat = cfg.material
    frozen = cfg.cage == "frozen"
    phase = math.radians(cfg.cage_phase_deg)

    def over_mesh(station):
        s = shaft_of[station]
        return sense.get(s, 1.0) * speed.get(s, 0.0) / ref_dr_speed_teeth

    balls = [_wrap(f"ball bearing '{b.name}'", ball_bearing.ball_bearing, b.name, b.station, cfg=cfg, n_balls=b.n_balls,
                   ball_diameter=b.ball_diameter_mm * 1e-3, pitch_diameter=b.pitch_diameter_mm * 1e-3,
                   inner_conformity=b.inner_conformity, outer_conformity=b.outer_conformity,
                   contact_angle=math.radians(b.contact_angle_deg), clearance=b.clearance_um * 1e-6,
                   clearance_kind=b.clearance_kind, youngs_modulus=mat.youngs_modulus_GPa * 1e9,
                   poisson_ratio=mat.poisson_ratio, shaft_speed_over_mesh=over_mesh(b.station), frozen_cage=frozen,
                   cage_phase=phase, contact_constant=b.contact_constant_N_per_m1p5)
             for b in cfg.ball_bearings]
    rollers = [_wrap(f"roller bearing '{b.name}'", roller_bearing.roller_bearing, b.name, b.station, cfg=cfg,
                     n_rollers=b.n_rollers, roller_diameter=b.roller_diameter_mm * 1e-3,
                     pitch_diameter=b.pitch_diameter_mm * 1e-3, effective_length=b.effective_length_mm * 1e-3,
                     clearance=b.clearance_um * 1e-6, clearance_kind=b.clearance_kind,
                     shaft_speed_over_mesh=over_mesh(b.station), frozen_cage=frozen, cage_phase=phase,
                     contact_constant=b.contact_constant_N_per_m10_9)
               for b in cfg.roller_bearings]
    return balls, rollers


def _rigid_modes(topo: Topology, speed: dict) -> np.ndarray:
    """The candidate rigid rotation in scaled coordinates (theta_bar = r_s theta / L), unit norm, (n, 1)."""
    phi = np.zeros(topo.n_dof)
    for sh, w in speed.items():
        for i in topo.shaft_dofs(sh, "theta"):
            phi[i] = w * topo.scale_radius[sh]
    n = np.linalg.norm(phi)
    return (phi / n)[:, None] if n > 0 else np.zeros((topo.n_dof, 0))


def _check_restrained(spec: DynamicsSpec) -> DynamicsSpec:
    """Refuse a train with a direction nothing restrains; keep the rigid rotation only if it is free.

    The check is structural: every element that is present counts with unit stiffness (a spring of any
    k > 0, a helix, a bearing on its x and y), so a very soft element is a restraint, not a free direction.
    """
    n = spec.n_dof
    Kc = spec.linear._assemble((np.asarray(spec.linear.k) != 0.0).astype(float), n)
    for name, blk in spec.families.items():
        if name == "carrier_frame":  # inertial terms of a turning frame restrain nothing
            continue
        if name in (helical_mesh.FAMILY, "planet_bearing", "planet_rolling_bearing"):  # G q elements: G^T G
            for e in range(len(blk)):
                d, g = blk.dof[e], np.atleast_2d(blk.per_point["g"][e])  # one row, or a rolling planet bearing's two
                Kc[np.ix_(d, d)] += g.T @ g
        else:  # a bearing (loaded, or any radial law) stiffens x and y
            for e in range(len(blk)):
                for i in blk.dof[e]:
                    Kc[i, i] += 1.0
    phi = spec.rigid_modes
    if phi.shape[1] and np.abs(Kc @ phi[:, 0]).max() > 1e-9 * np.abs(Kc).max():
        phi = np.zeros((n, 0))  # the rotation is restrained (grounded torsional springs)
    lam, vec = np.linalg.eigh(0.5 * (Kc + Kc.T) / max(np.abs(np.diag(Kc)).max(initial=0.0), 1e-300))
    null = vec[:, lam < 1e-10 * max(lam.max(), 1e-300)]
    if phi.shape[1]:
        null = null - phi @ (phi.T @ null)
    free = [v for v in null.T if np.linalg.norm(v) > 1e-6]
    if free:
        problems = []
        for v in free[:3]:
            big = np.flatnonzero(np.abs(v) > 0.3 * np.abs(v).max())
            by_shaft: dict[str, set] = {}
            for i in big:
                node, d = spec.dof_names[i].rsplit(".", 1)
                by_shaft.setdefault(spec.topology.node_by_name[node].shaft, set()).add((node, d))
            for sh, items in by_shaft.items():
                dirs = sorted({d for _, d in items})
                nodes = sorted({nd for nd, _ in items})
                problems.append(f"shaft '{sh}' floats freely along {'/'.join(dirs)} (stations {', '.join(nodes)}): "
                                "no bearing, spring, coupling or mesh restrains that direction")
        raise ConfigError(list(dict.fromkeys(problems)))
    return replace(spec, rigid_modes=phi)


def _check_speed(cfg: TrainConfig, ratio: float, omega_n: float, ref_teeth_speed: float) -> None:
    """omega_e from an input speed must obey the range of excitation.frequency_ratio."""
    ex = cfg.excitation
    if ex.frequency_ratio is not None:
        return
    meta = type(ex).model_fields["frequency_ratio"].metadata
    lo = next((m.ge for m in meta if getattr(m, "ge", None) is not None), 0.0)
    hi = next((m.le for m in meta if getattr(m, "le", None) is not None), math.inf)
    if not (lo <= ratio <= hi and math.isfinite(ratio)):
        rpm = 60.0 * omega_n / (2.0 * math.pi * ref_teeth_speed)
        raise ConfigError([f"excitation.input_speed_rpm = {ex.input_speed_rpm:g}: gives omega_e = omega_m/omega_n = "
                           f"{ratio:.4g} (omega_n = {omega_n:.6g} rad/s), outside the range of "
                           f"excitation.frequency_ratio (>= {lo} and <= {hi}); valid speeds for this train: "
                           f"{lo * rpm:.4g} to {hi * rpm:.4g} rpm"])


def _input_torque(cfg: TrainConfig, ref: MeshRecord | None, k_ref: float, L: float, ref_shaft) -> float | None:
    """The input torque [N m]: given, or from the mean load f_m of the reference mesh (None without a load)."""
    ld = cfg.load
    if ld is None:
        return None
    if ld.input_torque_Nm is not None:
        return float(ld.input_torque_Nm)
    if ref is None or cfg.station_shaft()[ld.input_stations[0]] != ref_shaft:
        raise ConfigError([f"load.mean_load needs the input stations {ld.input_stations} on the driving "
                           "shaft of the reference mesh; give load.input_torque_Nm instead"])
    lam_t = ref.geometry.lever1 / ref.geometry.r1
    t_in = ref.spec.n_helices * ld.mean_load * k_ref * L * ref.geometry.r1 / lam_t
    if not math.isfinite(t_in):
        raise ConfigError([f"load.mean_load = {ld.mean_load}: the derived input torque {t_in:.6g} N m is not finite"])
    return float(t_in)


def shaft_families(cfg, meshes: dict, t_in, speed, sense, ref_teeth_speed: float, gear_j: dict, topo, scales,
                   c_ref: float) -> tuple:
    """The shafts' element records and family blocks: each mesh's ISO low-load factor from its mean tangential load
    (``meshes`` updated in place, when ``t_in`` > 0), the helices, the ball, roller and journal bearings.

    Returns (helices, balls, rollers, families), the families in build order (for :func:`build_train` and a
    planetary stage beside shafts, :mod:`herringbone.model.planetary.beside`).
    """
    k_ref, L = scales.k_ref, scales.length
    shaft_of = cfg.station_shaft()
    if t_in is not None and t_in > 0.0:  # ISO's low-load factor needs the mean tangential load of each helix
        for name, rec in meshes.items():
            if rec.spec.low_load_correction:
                d_shaft = shaft_of[cfg.gear(rec.spec.driver[0]).station]
                f_t = t_in / speed[d_shaft] / (rec.spec.n_helices * rec.geometry.r1)  # power through the shaft
                meshes[name] = _mesh_record(cfg, rec.spec, f_t / rec.geometry.face_width)
    helices = _helices(cfg, meshes, speed, sense, ref_teeth_speed, gear_j)
    balls, rollers = _bearings(cfg, speed, sense, ref_teeth_speed)
    families = {}
    for name, items, build in ((helical_mesh.FAMILY, helices, lambda x: helical_mesh.build(x, topo, k_ref, c_ref, L)),
                               (ball_bearing.FAMILY, balls, lambda x: ball_bearing.build(x, topo, k_ref, L)),
                               (roller_bearing.FAMILY, rollers, lambda x: roller_bearing.build(x, topo, k_ref, L)),
                               (journal_bearing.FAMILY, cfg.journal_bearings, lambda x: journal_bearing.build_from_config(
                                   x, cfg, topo, speed, sense, ref_teeth_speed, scales))):
        if items:
            families[name] = build(items)
    return helices, balls, rollers, families


def build_train(cfg: TrainConfig) -> DynamicsSpec:
    """The dimensionless :class:`DynamicsSpec` of ``cfg``.

    Raises
    ------
    ConfigError
        A physically inconsistent element (gear geometry, bearing geometry ...) or a train in which
        some shaft direction is restrained by nothing; the message names the elements.

    Notes
    -----
    A train that is one planetary stage is built by :func:`herringbone.model.planetary.train_stage.build_planetary_stage`,
    shafts with a stage beside them by :func:`herringbone.model.planetary.beside.build_with_stage` (docs/planetary.md).
    """
    if cfg.planetary and cfg.shafts:  # shafts and a planetary stage (docs/planetary.md)
        from .planetary.beside import build_with_stage

        return _check_restrained(build_with_stage(cfg))
    if cfg.planetary:  # a train that is one planetary stage (docs/planetary.md)
        from .planetary.train_stage import build_planetary_stage

        return _check_restrained(build_planetary_stage(cfg))
    meshes = {m.name: _mesh_record(cfg, m) for m in cfg.meshes}
    radii = _gear_radii(cfg, meshes)
    gear_j = _gear_inertia(cfg, radii)
    topo = _topology(cfg, radii, gear_j)
    speed, sense = _shaft_kinematics(cfg, meshes)
    shaft_of = cfg.station_shaft()
    L = cfg.scaling.length_um * 1e-6
    if meshes:
        ref = meshes[cfg.scaling.reference_mesh or cfg.meshes[0].name]
        k_ref = ref.raw_waves[0].mean
        jd, jn = gear_j[ref.spec.driver[0]], gear_j[ref.spec.driven[0]]
        m_e = jd * jn / (jd * ref.geometry.r2**2 + jn * ref.geometry.r1**2)  # Eq. 31
        ref_shaft = shaft_of[cfg.gear(ref.spec.driver[0]).station]
        ref_teeth_speed = ref.geometry.z1 * speed[ref_shaft]
    else:
        k_ref, m_e = cfg.scaling.stiffness_N_per_m, cfg.scaling.mass_kg
        ref, ref_teeth_speed = None, 1.0
    omega_n = math.sqrt(k_ref / m_e)
    ex = cfg.excitation
    if ex.frequency_ratio is not None:
        omega_m = ex.frequency_ratio * omega_n
    else:  # omega_m = z_d Omega_d of the reference driver, Omega_d from the input speed
        omega_m = ref_teeth_speed * ex.input_speed_rpm * 2.0 * math.pi / 60.0
    _check_speed(cfg, omega_m / omega_n, omega_n, ref_teeth_speed)
    scales = Scales(length=L, k_ref=float(k_ref), m_e=float(m_e), omega_n=omega_n, omega_m=float(omega_m))
    c_ref = m_e * omega_n

    t_in = _input_torque(cfg, ref, k_ref, L, ref_shaft if ref is not None else None)
    helices, balls, rollers, families = shaft_families(cfg, meshes, t_in, speed, sense, ref_teeth_speed, gear_j, topo,
                                                       scales, c_ref)
    families = {n: families[n] for n in FAMILIES if n in families}

    S = topo.scale
    f_mean = gravity_vector(topo, cfg.gravity_m_s2)
    f_fluct = np.zeros(topo.n_dof)
    info = {"shaft_speed": speed, "shaft_sense": sense, "helices": helices, "ball_bearings": balls,
            "roller_bearings": rollers, "meshes": meshes, "gear_inertia": gear_j,
            "ref_teeth_speed": ref_teeth_speed}  # omega_m per unit input speed (1 without a mesh)
    if cfg.load is not None:
        ld = cfg.load
        t_mean, t_fluct, t_out = torque_vectors(topo, ld.input_stations, ld.output_stations, t_in, speed,
                                                ld.fluctuation_ratio, ld.fluctuation == "balanced")
        f_mean, f_fluct = f_mean + t_mean, t_fluct
        info.update(input_torque=float(t_in), output_torque=t_out)
    spec = DynamicsSpec(
        name=cfg.name, topology=topo, mass=topo.masses * S**2 / m_e,
        linear=linear_table(_linear_elements(cfg, topo, omega_n), S, k_ref, c_ref), families=families,
        f_const=f_mean * S / (k_ref * L), f_fluct=f_fluct * S / (k_ref * L),
        fluct_ratio=float(cfg.load.fluctuation_frequency_ratio if cfg.load else 1.0),
        omega=omega_m / omega_n, scales=scales, rigid_modes=_rigid_modes(topo, speed), info=info,
    )
    return _check_restrained(spec)
