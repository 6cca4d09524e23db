"""A planetary stage beside shafts (docs/planetary.md, "A stage beside shafts").

Sources of truth:
* torsional modes: a second assembly written here, the Lin-Parker core's M and K
  (:mod:`herringbone.model.planetary.matrices`, checked against Lin and Parker's published Table 2) plus the
  shafts' inertias and the couplings added by hand on the coupled coordinates: u = r theta, so a coupling
  k between theta_shaft and theta_sun has the energy k (theta_shaft - u_s / r_s)^2 / 2;
* speeds: Willis' equation Z_s (w_s - w_c) = -Z_r (w_r - w_c) and the parallel mesh's tooth ratio, by hand;
* statics: the moment balance of sun and pinion by hand (F_sn = T_sun / (N r_bs), T_sun the input torque
  through the parallel meshes' tooth ratios; the pinion's mesh force T_in / (r_b1 cos beta_b));
* the compiled right-hand side against the NumPy forces of the same spec (a second implementation);
* bad input: the messages name the coupling or member and the reason.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from herringbone.config.train import load_train, parse_train
from herringbone.errors import ConfigError
from herringbone.model.gyroscopic import gyroscopic_modes
from herringbone.model.planetary import matrices as lp
from herringbone.model.train import build_train
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import modal_analysis, static_equilibrium

from ._benchmark import R_C, R_S, lin_parker_data

TEETH = {"sun": 26, "ring": 94, "planet": 34}
J_IN, J_OUT, K_IN, K_OUT, K_BRAKE = 0.02, 0.5, 2.0e5, 1.0e6, 3.0e5


def quill_train(brake: bool = False, **stage) -> dict:
    """Input shaft (one torsional station) -> quill coupling -> sun; carrier -> coupling -> output shaft; ring held
    on its torsional spring (Lin and Parker's k_ru); the output shaft on a torsional brake spring if ``brake``."""
    st = {"name": "s", **lin_parker_data(3, teeth=TEETH), **stage}
    d = {"name": "quill", "gravity_m_s2": 0.0,
         "shafts": [{"name": "in", "stations": [{"name": "in.a", "dofs": "t", "inertia_kg_m2": J_IN}]},
                    {"name": "out", "stations": [{"name": "out.a", "dofs": "t", "inertia_kg_m2": J_OUT}]}],
         "couplings": [{"name": "quill", "between": ["in.a", "s.sun"], "torsional_Nm_per_rad": K_IN},
                       {"name": "output", "between": ["s.carrier", "out.a"], "torsional_Nm_per_rad": K_OUT}],
         "load": {"input_stations": ["in.a"], "output_stations": ["out.a"], "input_torque_Nm": 0.0},
         "planetary": [st]}
    if brake:
        d["springs"] = [{"name": "brake", "between": ["out.a", "ground"], "torsional_Nm_per_rad": K_BRAKE}]
    return d


def star_train() -> dict:
    """The quill train with the carrier held by a torsional spring (a star stage) and the output torque on the ring
    itself (no output shaft: the ring turns against the sun, which a coupling to a shaft of the sun's sense cannot
    join)."""
    d = quill_train()
    d["shafts"], d["couplings"] = d["shafts"][:1], d["couplings"][:1]
    d["planetary"][0]["carrier"]["support"] = {"translational_N_per_m": 1e8, "torsional_Nm_per_rad": K_OUT}
    d["load"]["output_stations"] = ["s.ring"]
    return d


def _hand_frequencies(stage, brake: bool, out_shaft: bool = True, carrier_speed: float = 0.0) -> np.ndarray:
    """[Hz] of the Lin-Parker core's M, K with theta_in (and theta_out) appended and the couplings added by hand;
    at a carrier speed [rad/s] with the core's Omega G and -Omega^2 K_Omega on the stage's coordinates."""
    free = lp.free_dofs(stage)
    M, K = lp.mass_matrix(stage)[np.ix_(free, free)], lp.stiffness_matrix(stage)[np.ix_(free, free)]
    K = K - carrier_speed**2 * lp.centripetal_matrix(stage)[np.ix_(free, free)]
    G = carrier_speed * lp.gyroscopic_matrix(stage)[np.ix_(free, free)]
    names = [n for n, f in zip(lp.dof_names(stage), free) if f]
    n = len(names)
    m = n + 1 + out_shaft
    Mf, Kf = np.zeros((m, m)), np.zeros((m, m))
    Mf[:n, :n], Kf[:n, :n] = M, K
    Mf[n, n] = J_IN
    if out_shaft:
        Mf[n + 1, n + 1] = J_OUT
    for k, shaft, u, r in ((K_IN, n, names.index("sun.u"), R_S), (K_OUT, n + 1, names.index("carrier.u"), R_C)):
        if shaft >= m:
            continue
        g = np.zeros(m)
        g[shaft], g[u] = 1.0, -1.0 / r  # theta_shaft - u / r
        Kf += k * np.outer(g, g)
    if brake:
        Kf[n + 1, n + 1] += K_BRAKE
    if carrier_speed:
        Gf = np.zeros((m, m))
        Gf[:n, :n] = G
        return gyroscopic_modes(Mf, Kf, Gf)[0] / (2.0 * np.pi)
    lam = scipy.linalg.eigh(Kf, Mf, eigvals_only=True)
    return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)


def test_carrier_frame_modes_beside_shafts():
    """carrier_frame_terms on the braked quill train at 9000 rpm of the input shaft (the carrier at 26/120 of it,
    Willis): the train's frequencies equal the hand assembly with the core's gyroscopic and centripetal matrices on
    the stage's coordinates (nothing on the shafts') to 1e-9."""
    d = quill_train(brake=True, carrier_frame_terms=True)
    d["excitation"] = {"input_speed_rpm": 9000.0}
    cfg = parse_train(d)
    spec = build_train(cfg)
    wc = 9000.0 * 2.0 * math.pi / 60.0 * 26.0 / 120.0
    f = modal_analysis(spec.with_clearance_scale(0.0)).frequency_hz
    ref = _hand_frequencies(cfg.planetary[0], True, carrier_speed=wc)
    np.testing.assert_allclose(f, ref, rtol=1e-9, atol=0.0)
    assert np.max(np.abs(ref - _hand_frequencies(cfg.planetary[0], True))) > 5.0  # the terms matter here (Hz)


@pytest.mark.parametrize("brake", [False, True])
def test_torsional_modes_equal_a_hand_assembly(brake):
    """Frequencies of input shaft + quill + stage + output shaft equal the hand assembly to 1e-9; without the brake
    the train turns freely (ring held, the rest free): one rigid mode."""
    cfg = parse_train(quill_train(brake))
    spec = build_train(cfg)
    assert spec.n_dof == 3 * 6 + 2 and spec.rigid_modes.shape[1] == (0 if brake else 1)
    f = modal_analysis(spec.with_clearance_scale(0.0)).frequency_hz
    ref = _hand_frequencies(cfg.planetary[0], brake)
    if not brake:
        assert f[0] < 1e-3 and ref[0] < 1e-3
        f, ref = f[1:], ref[1:]
    np.testing.assert_allclose(f, ref, rtol=1e-9, atol=0.0)


def test_star_stage_modes_and_speeds():
    """Carrier held on its torsional spring (Lin and Parker's support stiffness k_theta / r_c^2 in the core), output
    on the ring: frequencies equal the hand assembly to 1e-9; Willis with w_c = 0: w_r = -Z_s/Z_r per unit input."""
    cfg = parse_train(star_train())
    spec = build_train(cfg)
    assert spec.rigid_modes.shape[1] == 0  # the carrier's spring and the ring's (Table 1) hold the rotation
    f = modal_analysis(spec.with_clearance_scale(0.0)).frequency_hz
    np.testing.assert_allclose(f, _hand_frequencies(cfg.planetary[0], False, out_shaft=False), rtol=1e-9, atol=0.0)
    w = spec.info["shaft_speed"]
    assert w["s.ring"] == pytest.approx(-26.0 / 94.0, rel=1e-12) and w["s.carrier"] == 0.0 and w["in"] == 1.0


def _shaft(name: str, teeth: int, mass: float, kind: str = "xyzt") -> tuple[dict, dict, list[dict]]:
    """A gear shaft with one station (all DOFs) on lateral and axial springs to ground, and its gear."""
    shaft = {"name": name, "stations": [{"name": f"{name}.g", "dofs": kind}]}
    gear = {"name": f"{name}-gear", "station": f"{name}.g", "teeth": teeth, "mass_kg": mass}
    springs = [{"name": f"{name}-support", "between": [f"{name}.g", "ground"], "lateral_N_per_m": 1.0e9,
                "axial_N_per_m": 5.0e8}]
    return shaft, gear, springs


def _mesh(name: str, driver: str, driven: str, **kw) -> dict:
    return {"name": name, "kind": "helical", "driver": [driver], "driven": [driven], "normal_module_mm": 2.0,
            "helix_angle_deg": 15.0, "face_width_mm": 30.0, "half_backlash_um": 0.0, "te_amplitude_um": 0.0, **kw}


def wind_train(torque: float = 0.0, **stage) -> dict:
    """Rotor on the carrier (input), ring held on its spring, the sun on a quill to the pinion of a parallel
    helical stage (22 -> 41 teeth), the wheel the output."""
    st = {"name": "s", **lin_parker_data(3, teeth=TEETH), **stage}
    shafts, gears, springs = zip(_shaft("hs", 22, 2.0), _shaft("ls", 41, 6.0))
    return {"name": "wind", "gravity_m_s2": 0.0, "shafts": list(shafts), "gears": list(gears),
            "springs": [s for ss in springs for s in ss],
            "meshes": [_mesh("par", "hs-gear", "ls-gear")],
            "couplings": [{"name": "quill", "between": ["s.sun", "hs.g"], "torsional_Nm_per_rad": 5.0e5}],
            "load": {"input_stations": ["s.carrier"], "output_stations": ["ls.g"], "input_torque_Nm": torque},
            "excitation": {"input_speed_rpm": 300.0}, "planetary": [st]}


def test_speeds_willis_through_a_parallel_mesh():
    """Carrier input, ring held: w_s = 1 + Z_r/Z_s (Willis), the pinion at w_s, the wheel at w_s 22/41; the stage's
    meshes at Z_s |w_s - w_c| / (22 w_s) of the parallel mesh frequency; omega_m = 22 w_s 300 rpm."""
    spec = build_train(parse_train(wind_train()))
    w = spec.info["shaft_speed"]
    ws = 1.0 + 94.0 / 26.0
    for body, want in (("s.carrier", 1.0), ("s.ring", 0.0), ("s.sun", ws), ("hs", ws), ("ls", ws * 22.0 / 41.0)):
        assert w[body] == pytest.approx(want, rel=1e-12, abs=1e-14), body
    assert spec.info["shaft_sense"]["hs"] == 1.0 and spec.info["shaft_sense"]["ls"] == -1.0
    blk = spec.families["helical_mesh"]
    ratio = dict(zip(blk.names, blk.shared["freq_ratio"]))
    assert ratio["par"] == pytest.approx(1.0, rel=1e-14)
    for name in ("s.sun-p1", "s.ring-p2"):
        assert ratio[name] == pytest.approx(26.0 * (ws - 1.0) / (22.0 * ws), rel=1e-12)
    assert spec.scales.omega_m == pytest.approx(22.0 * ws * 300.0 * 2.0 * math.pi / 60.0, rel=1e-12)


def idler_train(torque: float) -> dict:
    """Input pinion (20 teeth) -> idler (two gears, 31 and 29 teeth) -> gear of 47 teeth on a quill to the sun;
    ring held on its spring, carrier output. Two meshes keep the sun's shaft turning about +z."""
    st = {"name": "s", **lin_parker_data(3, teeth=TEETH)}
    a, b, c = _shaft("a", 20, 1.0), _shaft("b", 31, 2.0), _shaft("c", 47, 3.0)
    gears = [a[1], b[1], {"name": "b-gear2", "station": "b.g", "teeth": 29, "mass_kg": 2.0}, c[1]]
    return {"name": "idler", "gravity_m_s2": 0.0, "shafts": [a[0], b[0], c[0]], "gears": gears,
            "springs": a[2] + b[2] + c[2],
            "meshes": [_mesh("m1", "a-gear", "b-gear"), _mesh("m2", "b-gear2", "c-gear", centre_angle_deg=90.0)],
            "couplings": [{"name": "quill", "between": ["c.g", "s.sun"], "torsional_Nm_per_rad": 5.0e5}],
            "load": {"input_stations": ["a.g"], "output_stations": ["s.carrier"], "input_torque_Nm": torque},
            "planetary": [st]}


def test_static_torque_path_through_parallel_meshes():
    """T_sun = T_in (31/20)(47/29) through the idler; every sun mesh carries F = T_sun / (3 r_bs) along its line
    (the sun's moment balance); the input pinion's mesh F = T_in / (r_b1 cos beta_b) on its normal line."""
    T = 120.0
    cfg = parse_train(idler_train(T))
    spec = build_train(cfg)
    eq = static_equilibrium(spec)
    assert eq.success, eq.message
    names = spec.families["helical_mesh"].names
    force = dict(zip(names, eq.outputs["helical_mesh"]["mesh_force"] * spec.scales.force))
    t_sun = T * (31.0 / 20.0) * (47.0 / 29.0)
    for k in (1, 2, 3):
        assert force[f"s.sun-p{k}"] == pytest.approx(t_sun / (3.0 * R_S), rel=1e-9)
    geom = spec.info["meshes"]["m1"].geometry
    assert force["m1"] == pytest.approx(T / (geom.r1 * math.cos(geom.alpha_t) * math.cos(geom.beta_b)), rel=1e-9)
    assert spec.info["output_torque"] > 0.0


def test_kernel_rhs_equals_numpy_forces():
    """The compiled right-hand side of a stage beside shafts (one merged helical mesh block: the parallel helix and
    the stage's meshes at their own frequency ratio, Fourier orders 5 and 7 padded) equals the NumPy forces on
    random states, two points differing in load."""
    specs = [build_train(parse_train(wind_train(t, stiffness_variation=0.3, te_amplitude_um=1.0, fourier_order=7,
                                                half_backlash_um=2.0)))
             for t in (0.0, 300.0)]
    blk = specs[0].families["helical_mesh"]
    assert blk.per_point["kap_a"].shape == (len(blk), 7) and not blk.per_point["kap_a"][0, 5:].any()
    batch = train_batch(specs)
    rng = np.random.default_rng(7)
    n = specs[0].n_dof
    y = rng.normal(scale=3.0, size=(2 * n, len(specs)))
    for psi in (0.0, 0.41, 2.3):
        got = batch.rhs(psi, y)
        for p, spec in enumerate(specs):
            q, v = y[:n, p:p + 1], y[n:, p:p + 1]
            f = spec.external_force(np.array([psi]))[:, 0] - spec.dynamic_force(np.array([psi]), q, v)[:, 0]
            np.testing.assert_allclose(got[n:, p], f / spec.mass, rtol=1e-12, atol=1e-12 * np.abs(f / spec.mass).max())


def test_lateral_coupling_to_a_stage_body_is_refused():
    d = quill_train()
    d["couplings"][0]["lateral_N_per_m"] = 1.0e8
    with pytest.raises(ConfigError) as err:
        parse_train(d)
    msg = str(err.value)
    assert "coupling 'quill'" in msg and "lateral_N_per_m = 1e+08" in msg and "carrier frame" in msg


def test_stage_without_a_held_member_is_refused():
    d = quill_train()
    d["couplings"].append({"name": "ring-q", "between": ["out.a", "s.ring"], "torsional_Nm_per_rad": 1.0e5})
    with pytest.raises(ConfigError) as err:
        parse_train(d)
    msg = str(err.value)
    assert "exactly one central member must be held" in msg and "s.ring" in msg and "s.sun" in msg


def test_free_held_member_and_planet_coupling_are_refused():
    d = quill_train()
    d["planetary"][0]["ring"]["support"] = {"translational_N_per_m": 1e8, "torsional_Nm_per_rad": "free"}
    with pytest.raises(ConfigError, match=r"planetary\.s\.ring\.support\.torsional_Nm_per_rad = 'free'"):
        parse_train(d)
    d = quill_train()
    d["couplings"][1]["between"] = ["s.p1", "out.a"]
    with pytest.raises(ConfigError, match=r"coupling 'output': 's\.p1' is a planet"):
        parse_train(d)


def mirrored_train(torque: float) -> dict:
    """Input pinion (20 teeth) -> gear of 47 teeth, whose shaft turns about -z, on a quill (torsional and axial)
    to the sun of the herringbone ``planetary`` preset's stage; ring held, carrier output."""
    st = load_train("planetary").model_dump()["planetary"][0]
    a, c = _shaft("a", 20, 1.0), _shaft("c", 47, 3.0)
    return {"name": "mirrored", "gravity_m_s2": 0.0, "shafts": [a[0], c[0]], "gears": [a[1], c[1]],
            "springs": a[2] + c[2], "meshes": [_mesh("m1", "a-gear", "c-gear")],
            "couplings": [{"name": "quill", "between": ["c.g", "stage1.sun"], "torsional_Nm_per_rad": 5.0e5,
                           "axial_N_per_m": 2.0e8}],
            "load": {"input_stations": ["a.g"], "output_stations": ["stage1.carrier"], "input_torque_Nm": torque},
            "planetary": [st]}


def test_stage_seen_from_minus_z_behind_one_parallel_mesh():
    """The sun's shaft turns about -z: the stage's frame is the fixed one seen from -z (frame -1); T_sun = T_in 47/20
    (by hand) and every sun mesh carries T_sun / (3 r_bs cos beta_b) per mesh on its normal lines (both helices);
    the axial coupling acts on z_shaft + z'_sun (z' = -z): coefficients of one sign."""
    T = 80.0
    spec = build_train(parse_train(mirrored_train(T)))
    assert spec.info["planetary"]["frame"] == -1.0 and spec.info["shaft_sense"]["c"] == -1.0
    eq = static_equilibrium(spec)
    assert eq.success, eq.message
    names = spec.families["helical_mesh"].names
    force = dict(zip(names, eq.outputs["helical_mesh"]["mesh_force"] * spec.scales.force))
    t_sun = T * 47.0 / 20.0
    beta_b = math.radians(23.39896)
    for k in (1, 2, 3):
        total = force[f"stage1.sun-p{k}.1"] + force[f"stage1.sun-p{k}.2"]
        assert total == pytest.approx(t_sun / (3.0 * 0.0368603 * math.cos(beta_b)), rel=1e-9)
    lin = spec.linear
    e = lin.names.index("quill.z")
    assert lin.gi[e] == 1.0 and lin.gj[e] == 1.0  # S = 1 on translations: z_c - (-z'_sun)
    e = lin.names.index("quill.theta")
    assert lin.gi[e] * lin.gj[e] < 0.0  # the rotations of one sense


def test_preset_planetary_parallel_torque_path():
    """planetary-parallel at its loaded equilibrium: the stage's free rotation has theta_s / theta_c =
    r_c (cos alpha_s + cos alpha_r) / r_s (Lin and Parker's kinematics, docs/planetary.md), so by power
    T_sun = T_c r_s / (r_c (cos alpha_s + cos alpha_r)); the quill carries it to the wheel, whose mesh force is
    T_sun / (r_b1 cos beta_b); the sun's meshes carry -T_sun / (r_bs cos beta_b) in all (the driven sun: the
    other flank, compression negative)."""
    cfg = load_train("planetary-parallel")
    spec = build_train(cfg)
    eq = static_equilibrium(spec)
    assert eq.success, eq.message
    p = cfg.planetary[0]
    alpha = math.radians(p.meshes.sun_pressure_angle_deg)
    t_sun = 1900.0 * p.sun.base_radius_m / (p.carrier.base_radius_m * 2.0 * math.cos(alpha))
    names = spec.families["helical_mesh"].names
    force = dict(zip(names, eq.outputs["helical_mesh"]["mesh_force"] * spec.scales.force))
    geom = spec.info["meshes"]["is-hs"].geometry
    assert force["is-hs"] == pytest.approx(t_sun / (geom.r1 * math.cos(geom.alpha_t) * math.cos(geom.beta_b)),
                                           rel=1e-9)
    sun = sum(f for n, f in force.items() if n.startswith("stage1.sun-"))
    assert sun == pytest.approx(-t_sun / (p.sun.base_radius_m * math.cos(math.radians(p.base_helix_angle_deg))),
                                rel=1e-9)
    ws = 1.0 + 90.0 / 24.0
    assert spec.info["shaft_speed"]["hs"] == pytest.approx(ws * 71.0 / 25.0, rel=1e-12)


@pytest.mark.slow  # a transient of 400 periods and figures
def test_cli_modes_and_simulate_run_on_planetary_parallel(tmp_path):
    from typer.testing import CliRunner

    from herringbone.cli import app

    runner = CliRunner()
    r = runner.invoke(app, ["modes", "planetary-parallel", "--json"])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["simulate", "planetary-parallel", "--periods", "5", "-o", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "result.nc").is_file() and "helix is-hs" in r.output


def _preset(**stage) -> dict:
    d = load_train("planetary-parallel").model_dump()
    d["planetary"][0].update(stage)
    return d


def test_carrier_frame_and_rolling_planet_bearings_beside_shafts():
    """carrier_frame_terms: Omega_c / omega_n with Omega_c = 316 rpm of the carrier (the input speed, by hand); the
    frame restrains nothing (the free rotation stays). Rolling planet bearings: the cage rate per unit reference
    mesh phase is -sign(w_s - w_c)(1 + gamma)/(2 Z_p) (per stage mesh phase, docs/planetary.md) times the stage's
    mesh frequency over the parallel mesh's, 24 (4.75 - 1)/(71 * 4.75); gamma = D / d_m (no contact angle)."""
    spec = build_train(parse_train(_preset(carrier_frame_terms=True)))
    blk = spec.families["carrier_frame"]
    np.testing.assert_allclose(blk.per_point["speed"], 316.0 * 2.0 * math.pi / 60.0 / spec.scales.omega_n,
                               rtol=1e-12)
    assert spec.rigid_modes.shape[1] == 1 and static_equilibrium(spec).success
    d = _preset()
    planets = d["planetary"][0]["planets"]
    planets.pop("bearing_N_per_m", None)
    planets["bearing"] = {"kind": "ball", "n_balls": 9, "ball_diameter_mm": 12.0, "pitch_diameter_mm": 60.0,
                          "clearance_um": 5.0}
    spec = build_train(parse_train(d))
    rho = -(1.0 + 12.0 / 60.0) / (2.0 * 33.0) * 24.0 * 3.75 / (71.0 * 4.75)
    np.testing.assert_allclose(spec.families["planet_rolling_bearing"].shared["cage_ratio"], rho, rtol=1e-12)
    assert spec.rigid_modes.shape[1] == 1


def test_merged_mesh_block_pads_the_trailing_widths():
    """The merged helical_mesh block: the parallel helix first (order 5 of the preset's mesh, TE-curve width 0),
    the stage's meshes after it (order 9 here): kap_a/kap_b padded with zeros, each element's own DOF row
    (distinct slots), the stage's kinds kept and -1 on the helix."""
    from herringbone.model.elements import helical_mesh

    spec = build_train(parse_train(_preset(fourier_order=9)))
    blk = spec.families["helical_mesh"]
    assert blk.names[0] == "is-hs" and blk.per_point["kap_a"].shape == (len(blk), 9)
    assert not blk.per_point["kap_a"][0, 5:].any() and blk.per_point["kap_a"][0, :5].any()
    assert blk.per_point["kap_a"][1:, 5:].any() and blk.per_point["te_a"].shape == (len(blk), 0)
    assert all(len(set(row)) == 8 for row in blk.dof)
    assert blk.shared["kind"][0] == -1 and set(blk.shared["kind"][1:]) == {0, 1}
    # the helix's stiffness is its own wave: mean of kappa over its period equals kap0
    psi = np.linspace(0.0, 2.0 * np.pi, 257)[:-1]
    np.testing.assert_allclose(helical_mesh.stiffness(blk, psi)[0].mean(), blk.per_point["kap0"][0], rtol=1e-12)
