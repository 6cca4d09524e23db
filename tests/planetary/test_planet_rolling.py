"""Rolling-element planet bearings (family ``planet_rolling_bearing``, model/elements/planet_rolling.py).

Sources of truth, per test:
* the rolling law Q_k = K_n [delta_k]_+^n, delta_k = d . e_k - c_r, evaluated by hand here (a loop over the
  elements in plain Python), with d the planet centre minus the pin centre from Lin and Parker's (1999)
  bearing deflections d_rad, d_tan (docs/planetary.md) rotated by psi_n, written out here;
* the linear planet bearing elements' rows (model/elements/planet_bearing.py, validated against Lin and
  Parker's published frequencies in tests/test_planetary_train.py) rotated by psi_n, for G;
* central differences of the force, for the tangent and the Jacobian;
* the NumPy force, for the compiled kernel;
* the planet's force balance by hand (spur, alpha_s = alpha_r: the pin carries 2 F cos(alpha) tangentially,
  F = T_s / (N r_bs)) and the inverse of the rolling law for that load solved here by Newton on the hand law;
* Willis' equation and the rolling-without-slip cage speed (w_i (1 - gamma) + w_o (1 + gamma)) / 2 (Harris
  and Kotzalas, Rolling Bearing Analysis, Vol. 1) for the cage rate.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from herringbone.config.train import load_train, parse_train
from herringbone.model.elements import planet_rolling
from herringbone.model.planetary.train_stage import stage_loads
from herringbone.model.train import build_train
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import static_equilibrium

FAM = planet_rolling.FAMILY
# planetary-spur (Lin and Parker 1999, Table 1): T_s = 200 N m, r_bs = 38.7 mm, N = 3, alpha = 24.6 deg,
# r_c = 88.4 mm, Z_s / Z_r / Z_p = 26 / 94 / 34, planets at 0, 120, 240 deg
T_S, R_BS, N, ALPHA, R_C = 200.0, 0.0387, 3, math.radians(24.6), 0.0884
PSI = np.radians([0.0, 120.0, 240.0])
KN = 8.0e9        # N/m^1.5, given (not computed from the geometry) so that the hand law is independent
BALL = {"kind": "ball", "n_balls": 9, "ball_diameter_mm": 9.525, "pitch_diameter_mm": 46.0, "clearance_um": 5.0,
        "contact_constant_N_per_m1p5": KN}
KR = 5.0e8        # N/m^(10/9)
ROLLER = {"kind": "roller", "n_rollers": 12, "roller_diameter_mm": 7.0, "pitch_diameter_mm": 45.0,
          "effective_length_mm": 10.0, "clearance_um": 10.0, "contact_constant_N_per_m10_9": KR}


def rolling_data(bearing=None, **stage) -> dict:
    d = load_train("planetary-spur").model_dump(mode="json", exclude_none=True)
    st = d["planetary"][0]
    del st["planets"]["bearing_N_per_m"]
    st["planets"]["bearing"] = dict(BALL if bearing is None else bearing)
    st.update(stage)
    return d


def rolling_spec(bearing=None, **stage):
    return build_train(parse_train(rolling_data(bearing, **stage)))


def _index(spec, node, d):
    return spec.topology.index(f"stage1.{node}", d)


def _hand_force(d, kn, c, n, z, phase=0.0):
    """F = sum_k Q_k e_k over the elements' law directions phi_k = pi + 2 pi k / Z + phase (a plain loop)."""
    fx = fy = 0.0
    for k in range(z):
        phi = math.pi + 2.0 * math.pi * k / z + phase
        delta = d[0] * math.cos(phi) + d[1] * math.sin(phi) - c
        if delta > 0.0:
            q = kn * delta ** n
            fx += q * math.cos(phi)
            fy += q * math.sin(phi)
    return np.array([fx, fy])


def _hand_d(x, psi):
    """Planet minus pin [m] from Lin and Parker's d_rad, d_tan of physical coordinates x = {dof name: value}
    (x, y [m], theta [rad]) rotated by psi: (d_rad cos - d_tan sin, d_rad sin + d_tan cos)."""
    c, s = math.cos(psi), math.sin(psi)
    xn, yn, xc, yc, uc = x["p.x"], x["p.y"], x["carrier.x"], x["carrier.y"], R_C * x["carrier.theta"]
    d_rad = (xn * c + yn * s) - (xc * c + yc * s)
    d_tan = (-xn * s + yn * c) - (-xc * s + yc * c + uc)
    return np.array([d_rad * c - d_tan * s, d_rad * s + d_tan * c])


def test_one_ball_in_contact_is_the_hertz_law_exactly():
    """Planet 1 (psi = 0) displaced 6 um along -x from its pin, clearance 5 um, cage phase 0: the ball at
    theta_0 = 0 (law direction phi_0 = pi) is compressed by 1 um, its neighbours at +-40 deg by
    6 cos(40 deg) - 5 < 0 (out of contact): the planet pushes its pin with K_n (1 um)^1.5 along -x, the
    generalised force is +F on the planet's x and -F on the carrier's x; planets 2 and 3 carry nothing."""
    spec = rolling_spec()
    blk, L, S = spec.families[FAM], spec.scales.length, spec.topology.scale
    q = np.zeros(spec.n_dof)
    q[_index(spec, "p1", "x")] = -4.0e-6 / L
    q[_index(spec, "carrier", "x")] = 2.0e-6 / L
    f = planet_rolling.observe(blk, q)["bearing_force"] * spec.scales.force
    hand = KN * (1.0e-6) ** 1.5  # 8 N
    np.testing.assert_allclose(f[0], [-hand, 0.0], rtol=1e-13, atol=1e-12 * hand)
    np.testing.assert_array_equal(f[1:], 0.0)
    gen = planet_rolling.static_force(blk, q) * spec.scales.force / S  # [N] on x, y
    i = [_index(spec, "p1", "x"), _index(spec, "carrier", "x")]
    np.testing.assert_allclose(gen[i], [-hand, hand], rtol=1e-13)
    assert np.count_nonzero(np.abs(gen) > 1e-12 * hand) == 2


@pytest.mark.parametrize("bearing", [BALL, ROLLER], ids=["ball", "roller"])
def test_force_on_a_general_state_is_the_hand_law(bearing):
    """Random planet and carrier displacements and carrier rotation, mesh phase 0.7 rad: every bearing's force
    (planet on pin) is the hand law on the hand d at the element angles turned by rho psi; the generalised
    force is the virtual work F . dd/dq (on the carrier's rotation r_c (F_x sin psi - F_y cos psi) [N m])."""
    spec = rolling_spec(bearing)
    blk, L, S = spec.families[FAM], spec.scales.length, spec.topology.scale
    rng = np.random.default_rng(7)
    is_theta = np.array([name.endswith(".theta") for name in spec.dof_names])
    x_si = rng.normal(scale=8e-6, size=spec.n_dof) / np.where(is_theta, R_C, 1.0)  # [m], rotations [rad] ~ 8 um / r_c
    q = x_si / (L * S)
    psi = 0.7
    gen = planet_rolling.force(blk, np.array([psi]), q[:, None], np.zeros((spec.n_dof, 1)), spec.omega)[:, 0]
    got = planet_rolling.observe_dynamic(blk, np.array([psi]), q[:, None], np.zeros((spec.n_dof, 1)), spec.omega)
    n = 1.5 if bearing is BALL else 10.0 / 9.0
    z = bearing.get("n_balls", bearing.get("n_rollers"))
    kn = KN if bearing is BALL else KR
    gamma = (bearing.get("ball_diameter_mm") or bearing.get("roller_diameter_mm")) / bearing["pitch_diameter_mm"]
    rho = -(1.0 + gamma) / (2 * 34)  # the cage rate of test_cage_rate_and_frozen_cage
    hand_gen = np.zeros(spec.n_dof)
    loaded = 0
    for k, ps in enumerate(PSI):
        x = {"p.x": x_si[_index(spec, f"p{k + 1}", "x")], "p.y": x_si[_index(spec, f"p{k + 1}", "y")],
             **{f"carrier.{d}": x_si[_index(spec, "carrier", d)] for d in ("x", "y", "theta")}}
        d = _hand_d(x, ps)
        F = _hand_force(d, kn, bearing["clearance_um"] * 1e-6, n, z, rho * psi)
        loaded += np.any(F != 0.0)
        np.testing.assert_allclose(got["bearing_force"][k, :, 0] * spec.scales.force, F, rtol=1e-12,
                                   atol=1e-12 * max(np.abs(F).max(), 1.0))
        np.testing.assert_allclose(got["deflection"][k, :, 0] * L, d, rtol=1e-12, atol=1e-20)
        for name, val in ((f"p{k + 1}.x", F[0]), (f"p{k + 1}.y", F[1]), ("carrier.x", -F[0]), ("carrier.y", -F[1]),
                          ("carrier.theta", R_C * (F[0] * math.sin(ps) - F[1] * math.cos(ps)))):
            node, dd = name.split(".")
            hand_gen[_index(spec, node, dd)] += val
    assert loaded >= 2  # the random state loads some bearings
    np.testing.assert_allclose(gen * spec.scales.force / S, hand_gen, rtol=1e-11,
                               atol=1e-11 * np.abs(hand_gen).max())


def test_g_is_the_linear_elements_rows_rotated_by_psi():
    """Rows d_x, d_y of every rolling bearing over the train's DOFs equal the linear planet bearing's radial and
    tangential rows (same stage with bearing_N_per_m) rotated: d_x = cos psi d_rad - sin psi d_tan,
    d_y = sin psi d_rad + cos psi d_tan. The builder's free rotation (sun and carrier, ring held) is the linear
    stage's: it leaves every bearing undeformed, so it does not depend on the bearing law."""
    lin = build_train(load_train("planetary-spur"))
    roll = rolling_spec()
    assert lin.dof_names == roll.dof_names
    assert roll.rigid_modes.shape == lin.rigid_modes.shape == (roll.n_dof, 1)
    np.testing.assert_allclose(roll.rigid_modes * np.sign(roll.rigid_modes[8, 0]),
                               lin.rigid_modes * np.sign(lin.rigid_modes[8, 0]), rtol=0, atol=1e-12)
    n = lin.n_dof
    pb, pr = lin.families["planet_bearing"], roll.families[FAM]

    def full(dof, g):
        out = np.zeros(n)
        np.add.at(out, dof, g)
        return out

    for k, ps in enumerate(PSI):
        rad = full(pb.dof[pb.names.index(f"stage1.carrier-p{k + 1}.radial")],
                   pb.per_point["g"][pb.names.index(f"stage1.carrier-p{k + 1}.radial")])
        tan = full(pb.dof[pb.names.index(f"stage1.carrier-p{k + 1}.tangential")],
                   pb.per_point["g"][pb.names.index(f"stage1.carrier-p{k + 1}.tangential")])
        e = pr.names.index(f"stage1.carrier-p{k + 1}")
        gx, gy = full(pr.dof[e], pr.per_point["g"][e, 0]), full(pr.dof[e], pr.per_point["g"][e, 1])
        np.testing.assert_allclose(gx, math.cos(ps) * rad - math.sin(ps) * tan, rtol=0, atol=1e-15)
        np.testing.assert_allclose(gy, math.sin(ps) * rad + math.cos(ps) * tan, rtol=0, atol=1e-15)


@pytest.mark.parametrize("bearing", [BALL, ROLLER], ids=["ball", "roller"])
def test_tangent_and_jacobian_against_central_differences(bearing):
    """static_tangent = d static_force / dq and jacobian = d force / d(q, v) by central differences (step 1e-5 of
    the length scale) at the loaded static state moved by a random offset, mesh phase 1.3, damping on."""
    spec = rolling_spec({**bearing, "damping_ratio": 0.05})
    blk, n = spec.families[FAM], spec.n_dof
    eq = static_equilibrium(spec)
    rng = np.random.default_rng(3)
    q = eq.q + rng.normal(scale=0.5, size=n)
    v = rng.normal(scale=0.5, size=n)
    h = 1e-5
    J = planet_rolling.static_tangent(blk, q, n)
    psi = np.array([1.3])
    dq, dv = planet_rolling.jacobian(blk, psi, q[:, None], v[:, None], spec.omega)
    Jfd, dqfd, dvfd = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        Jfd[:, i] = (planet_rolling.static_force(blk, q + e) - planet_rolling.static_force(blk, q - e)) / (2 * h)
        for out, (a, b) in ((dqfd, ((q + e, v), (q - e, v))), (dvfd, ((q, v + e), (q, v - e)))):
            fp = planet_rolling.force(blk, psi, a[0][:, None], a[1][:, None], spec.omega)[:, 0]
            fm = planet_rolling.force(blk, psi, b[0][:, None], b[1][:, None], spec.omega)[:, 0]
            out[:, i] = (fp - fm) / (2 * h)
    scale = np.abs(J).max()
    assert scale > 0.0 and np.abs(dv).max() > 0.0
    np.testing.assert_allclose(J, Jfd, rtol=0, atol=1e-7 * scale)
    np.testing.assert_allclose(dq[0], dqfd, rtol=0, atol=1e-7 * np.abs(dq).max())
    np.testing.assert_allclose(dv[0], dvfd, rtol=0, atol=1e-9 * np.abs(dv).max())
    np.testing.assert_allclose(J, J.T, rtol=0, atol=1e-12 * scale)  # a potential's Hessian


def test_kernel_rhs_equals_numpy_forces():
    """The compiled right-hand side against M^-1 (f - K q - C v - family forces) of the NumPy functions on random
    states (some elements in contact, some not), three points differing in clearance and damping, and a roller
    batch (exponent 10/9), at three mesh phases."""
    for bearing in (BALL, ROLLER):
        specs = [rolling_spec({**bearing, "clearance_um": c, "damping_ratio": z})
                 for c, z in ((0.0, 0.0), (5.0, 0.05), (20.0, 0.2))]
        batch = train_batch(specs)
        rng = np.random.default_rng(11)
        n = specs[0].n_dof
        y = rng.normal(scale=15.0, size=(2 * n, len(specs)))
        for psi in (0.0, 0.37, 2.9):
            got = batch.rhs(psi, y)
            for p, spec in enumerate(specs):
                q, v = y[:n, p:p + 1], y[n:, p:p + 1]
                f = spec.external_force(np.array([psi]))[:, 0] - spec.dynamic_force(np.array([psi]), q, v)[:, 0]
                np.testing.assert_allclose(got[n:, p], f / spec.mass, rtol=1e-12,
                                           atol=1e-12 * np.abs(f / spec.mass).max())
            fam = np.concatenate([planet_rolling.force(s.families[FAM], np.array([psi]), y[:n, p:p + 1],
                                                       y[n:, p:p + 1], s.omega)[:, 0] for p, s in enumerate(specs)])
            assert np.abs(fam).max() > 1.0  # the bearings are loaded in these states


def _hand_inverse(load, kn, c, n, z):
    """d [m] with the hand law F(d) = load [N] (Newton on the convex potential, analytic Jacobian)."""
    d = load / np.linalg.norm(load) * (c + (np.linalg.norm(load) / kn) ** (1.0 / n))
    for _ in range(100):
        F = _hand_force(d, kn, c, n, z)
        H = np.zeros((2, 2))
        for k in range(z):
            phi = math.pi + 2.0 * math.pi * k / z
            e = np.array([math.cos(phi), math.sin(phi)])
            delta = d @ e - c
            if delta > 0.0:
                H += n * kn * delta ** (n - 1.0) * np.outer(e, e)
        step = np.linalg.solve(H, load - F)
        d = d + step
        if np.abs(step).max() < 1e-16:
            break
    return d


@pytest.mark.parametrize("bearing", [BALL, ROLLER], ids=["ball", "roller"])
def test_loaded_stage_bearing_loads_and_deflections(bearing):
    """planetary-spur with rolling planet bearings in static equilibrium: the meshes carry F = T_s / (N r_bs)
    each, every pin 2 F cos(alpha) tangentially and nothing radially (stage_loads; spur, alpha_s = alpha_r), and
    each bearing's deflection d is the inverse of the hand law for the load it carries (Newton here)."""
    spec = rolling_spec(bearing)
    eq = static_equilibrium(spec)
    assert eq.success, eq.message
    loads = stage_loads(spec, eq.q)
    F = T_S / (N * R_BS)
    np.testing.assert_allclose(loads.sun_mesh_N, F, rtol=1e-9)
    np.testing.assert_allclose(loads.bearing_N[:, 1], 2.0 * F * math.cos(ALPHA), rtol=1e-9)
    np.testing.assert_allclose(loads.bearing_N[:, 0], 0.0, atol=1e-9 * F)
    blk = spec.families[FAM]
    obs = planet_rolling.observe(blk, eq.q)
    n = 1.5 if bearing is BALL else 10.0 / 9.0
    z = bearing.get("n_balls", bearing.get("n_rollers"))
    kn = KN if bearing is BALL else KR
    for k, ps in enumerate(PSI):
        load = 2.0 * F * math.cos(ALPHA) * np.array([-math.sin(ps), math.cos(ps)])
        d = _hand_inverse(load, kn, bearing["clearance_um"] * 1e-6, n, z)
        np.testing.assert_allclose(obs["deflection"][k] * spec.scales.length, d, rtol=1e-8,
                                   atol=1e-8 * np.linalg.norm(d))
        assert np.linalg.norm(d) > bearing["clearance_um"] * 1e-6  # through the clearance


def test_cage_rate_and_frozen_cage():
    """Sun input, ring held: w_c = Z_s / (Z_s + Z_r) w_s (Willis), the planet turns relative to the carrier at
    -(Z_s / Z_p)(w_s - w_c), i.e. -1/Z_p per unit mesh phase Z_s (w_s - w_c), and the cage with the pin (inner
    ring) at rest at (1 + gamma)/2 of that: rho = -(1 + 9.525/46) / 68. ``cage = "frozen"`` gives 0."""
    blk = rolling_spec().families[FAM]
    np.testing.assert_allclose(blk.shared["cage_ratio"], -(1.0 + 9.525 / 46.0) / (2 * 34), rtol=1e-14)
    d = rolling_data()
    d["cage"] = "frozen"
    np.testing.assert_array_equal(build_train(parse_train(d)).families[FAM].shared["cage_ratio"], 0.0)


def test_pin_error_moves_the_pin():
    """A tangential pin error e = 3 um of planet 1 (psi = 0, tangential = +y): d = G q - (0, e); at q = 0 and no
    clearance the bearing force is the hand law on d = (0, -e)."""
    spec = rolling_spec({**BALL, "clearance_um": 0.0}, pin_errors_um=[(0.0, 3.0), (0.0, 0.0), (0.0, 0.0)])
    blk = spec.families[FAM]
    q = np.zeros(spec.n_dof)
    obs = planet_rolling.observe(blk, q)
    np.testing.assert_allclose(obs["deflection"][0] * spec.scales.length, [0.0, -3e-6], rtol=0, atol=1e-20)
    np.testing.assert_allclose(obs["bearing_force"][0] * spec.scales.force,
                               _hand_force(np.array([0.0, -3e-6]), KN, 0.0, 1.5, 9), rtol=1e-12, atol=1e-9)


@pytest.mark.slow  # compiles the RK4 loop of this family set (about 40 s cold); the kernel's forces are checked fast
def test_short_simulation_runs_and_reports_the_planet_bearings():
    """Ten mesh periods from the static state: finite, every planet bearing reported by name, its mean reaction
    about the static 2 F cos(alpha) (the stiffness wave and TE make it fluctuate by a few per cent)."""
    from herringbone.results.simulation import simulate

    ds = simulate(parse_train(rolling_data({**BALL, "damping_ratio": 0.02})), transient_periods=5,
                  recorded_periods=5).dataset
    assert list(ds.bearing.values) == ["stage1.carrier-p1", "stage1.carrier-p2", "stage1.carrier-p3"]
    mag = np.hypot(ds.bearing_force.sel(component="x"), ds.bearing_force.sel(component="y"))
    assert np.all(np.isfinite(mag.values))
    np.testing.assert_allclose(mag.mean("time").values, 2.0 * T_S / (N * R_BS) * math.cos(ALPHA), rtol=0.03)


def test_harmonic_balance_refuses_a_rotating_planet_cage():
    """A turning cage makes the forces quasi-periodic (ball-pass frequency Z |rho| not a harmonic of the mesh
    frequency): harmonic balance refuses it, as for the station bearings; a frozen cage is accepted."""
    from herringbone.errors import ConfigError
    from herringbone.resonance.train import check_periodic

    with pytest.raises(ConfigError, match="cage = 'frozen'"):
        check_periodic(rolling_spec())
    d = rolling_data()
    d["cage"] = "frozen"
    check_periodic(build_train(parse_train(d)))


def test_ball_pass_frequency_is_a_forcing_frequency():
    """The planet bearings' ball-pass frequency Z |rho| = 9 (1 + 9.525/46) / 68 cycles per mesh period is among
    the train's forcing frequencies (the response classification needs it), once per bearing."""
    from herringbone.analysis.pipeline import forcing_frequencies

    class _System:
        specs = [rolling_spec()]

    got = forcing_frequencies(_System())
    np.testing.assert_allclose(got, [[9 * (1.0 + 9.525 / 46.0) / 68.0] * 3], rtol=1e-14)


def test_herringbone_stage_with_roller_planet_bearings():
    """The ``planetary`` preset (herringbone, T_s = 400 N m, r_bs = 36.8603 mm, transverse pressure angles
    21.8802 deg) with roller planet bearings and no gravity: every pin carries 2 F cos(alpha_t) tangentially,
    F = T_s / (N r_bs) the transverse sun mesh force per planet (sun moment balance), nothing radially; the
    planets' axial DOFs stay on their linear springs (no z in the rolling bearings' G)."""
    d = load_train("planetary").model_dump(mode="json", exclude_none=True)
    d["gravity_m_s2"] = 0.0
    st = d["planetary"][0]
    st.pop("bearing_damping_ratio", None)
    del st["planets"]["bearing_N_per_m"]
    st["planets"]["bearing"] = dict(ROLLER)
    spec = build_train(parse_train(d))
    eq = static_equilibrium(spec)
    assert eq.success, eq.message
    F = 400.0 / (3 * 0.0368603)
    loads = stage_loads(spec, eq.q)
    np.testing.assert_allclose(loads.bearing_N[:, 1], 2.0 * F * math.cos(math.radians(21.8802)), rtol=1e-8)
    np.testing.assert_allclose(loads.bearing_N[:, 0], 0.0, atol=1e-8 * F)
    blk = spec.families[FAM]
    assert not any(spec.dof_names[i].endswith(".z") for i, g in zip(blk.dof.ravel(), blk.per_point["g"].transpose(
        0, 2, 1).reshape(-1, 2)) if np.any(g != 0.0))
