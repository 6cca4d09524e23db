"""The compiled train kernel against the SI equations of motion written out here from the configuration.

Ported from tests/kernels/test_kernel_vs_reference.py (the 24-DOF kernel, before issue 9). The
equations are assembled in this file from the configuration's own numbers (masses, spring
stiffnesses, damping ratios, loads, the mesh geometry of docs/model.md §4) and the SI element records
(ISO stiffness wave, Hertz constants): a wrong scale, mass ratio, lever or factor in the
nondimensionalisation or in the element assembly fails. State conversion (docs/model.md §7): q = L
q_bar for translations, theta = L theta_bar / r_s for the rotations of shaft s (r_s the pitch radius
of its first gear), d/dt = omega_n d/dtau, psi = omega_m t; back by q_bar'' = q'' r_s/(L omega_n^2).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from herringbone.config.run import load_run
from herringbone.systems.train_batch import train_batch

VARIANTS = [
    {},
    {"mesh.damping_in_contact_only": True, "mesh.half_backlash_um": 0.0},
    {"bearings.cage": "frozen", "stiffness.fourier_order": 0},
    {"bearings.A.rolling_element": "roller", "bearings.A.contact_constant_N_per_m1p5": 3e9,
     "bearings.B.rolling_element": "roller", "bearings.B.contact_constant_N_per_m1p5": 4e9},
    {"stiffness.wave": "consistent", "stiffness.mesh_phase_line2": 0.5, "mesh.te_phase_line2_deg": 90.0,
     "load.fluctuation": "input_only", "load.fluctuation_frequency_ratio": 0.5, "stiffness.fourier_order": 11},
]
DIRS = {"lateral_N_per_m": ("x", "y"), "axial_N_per_m": ("z",), "torsional_Nm_per_rad": ("theta",)}


def _mesh_rows(g, idx):
    """G of both helices on the full DOF vector, from the table of docs/model.md §4 (opposite axial signs)."""
    lever = math.cos(g.beta_b)
    rows = np.zeros((2, len(idx)))
    for k, (d, n, zs) in enumerate((("g1", "g2", 1.0), ("g3", "g4", -1.0))):
        for node, sign, rb in ((d, 1.0, g.rb1), (n, -1.0, g.rb2)):
            rows[k, idx[f"{node}.x"]] = sign * g.s_a
            rows[k, idx[f"{node}.y"]] = sign * g.lam
            rows[k, idx[f"{node}.z"]] = sign * zs * g.s
            rows[k, idx[f"{node}.theta"]] = sign * rb * lever
    return rows


def _si_acceleration(run, spec, t, q, qd):
    cfg, idx = run.train, {n: i for i, n in enumerate(spec.dof_names)}
    flat = run.flat
    g = spec.info["helices"][0].geometry
    n = spec.n_dof
    m = np.zeros(n)
    radius = {"g1": g.r1, "g3": g.r1, "g2": g.r2, "g4": g.r2}
    for gear in cfg.gears:
        jj = gear.inertia_kg_m2 if gear.inertia_kg_m2 is not None else 0.5 * gear.mass_kg * radius[gear.station] ** 2
        for d in "xyz":
            m[idx[f"{gear.station}.{d}"]] = gear.mass_kg
        m[idx[f"{gear.station}.theta"]] = jj
    for node, mass in (("nA1", flat.bearings.A.node_mass_kg), ("nA2", flat.bearings.A.node_mass_kg),
                       ("nB1", flat.bearings.B.node_mass_kg), ("nB2", flat.bearings.B.node_mass_kg)):
        m[idx[f"{node}.x"]] = m[idx[f"{node}.y"]] = mass
    wn, wm = spec.scales.omega_n, spec.scales.omega_m
    # external loads (docs/model.md §6): balanced torques T1 = T3 = T_p/2, T2 = T4 = -T1 r2/r1; weights along -y
    T = spec.info["input_torque"] / 2
    ld = flat.load
    f = np.zeros(n)
    fluct = ld.fluctuation_ratio * math.cos(ld.fluctuation_frequency_ratio * wm * t)
    for st, torque in (("g1", T), ("g3", T), ("g2", -T * g.r2 / g.r1), ("g4", -T * g.r2 / g.r1)):
        on_input = st in ("g1", "g3")
        f[idx[f"{st}.theta"]] = torque * (1 + (fluct if (ld.fluctuation == "balanced" or on_input) else 0.0))
    for name, i in idx.items():
        if name.endswith(".y"):
            f[i] -= m[i] * ld.gravity_m_s2
    zeta = flat.shafts.structural_damping_ratio
    for s in cfg.springs:  # springs with c = 2 zeta sqrt(k m_eff)
        a, b = s.between
        for fld, dirs in DIRS.items():
            k = getattr(s, fld)
            for d in dirs if k else ():
                i = idx[f"{a}.{d}"]
                j = None if b == "ground" else idx[f"{b}.{d}"]
                m_eff = m[i] if j is None else min(m[i], m[j])
                c = 2 * zeta * math.sqrt(k * m_eff)
                dq = q[i] - (0.0 if j is None else q[j])
                dv = qd[i] - (0.0 if j is None else qd[j])
                force = k * dq + c * dv
                f[i] -= force
                if j is not None:
                    f[j] += force
    for bb, node in (("A", "nA1"), ("A", "nA2"), ("B", "nB1"), ("B", "nB2")):  # c_b = 2 xi_b m_node omega_n
        c = 2 * getattr(flat.bearings, bb).damping_ratio * m[idx[f"{node}.x"]] * wn
        for d in "xy":
            f[idx[f"{node}.{d}"]] -= c * qd[idx[f"{node}.{d}"]]
    rows = _mesh_rows(g, idx)
    me = flat.mesh
    b, e = me.half_backlash_um * 1e-6, me.te_amplitude_um * 1e-6
    for k, h in enumerate(spec.info["helices"]):
        order = flat.stiffness.fourier_order
        a_l, b_l = h.wave.fourier(order) if order else ((), ())
        kt = h.wave.mean + sum(a_l[l] * math.cos((l + 1) * wm * t) + b_l[l] * math.sin((l + 1) * wm * t)
                               for l in range(order))
        phase = wm * t + math.radians((me.te_phase_line1_deg, me.te_phase_line2_deg)[k])
        delta = rows[k] @ q - e * math.sin(phase)
        ddelta = rows[k] @ qd - e * wm * math.cos(phase)
        elastic = delta - b if delta > b else (delta + b if delta < -b else 0.0)
        damp = 2 * me.damping_ratio * math.sqrt(h.wave.mean * spec.scales.m_e) * ddelta  # Eq. 12 corrected
        if me.damping_in_contact_only and abs(delta) <= b:
            damp = 0.0
        f -= rows[k] * (kt * elastic + damp)
    for brg in (*spec.info["ball_bearings"], *spec.info["roller_bearings"]):
        th = brg.cage_phase + 2 * np.pi * np.arange(brg.n_elements) / brg.n_elements + brg.cage_ratio * wm * t
        ix, iy = idx[f"{brg.node}.x"], idx[f"{brg.node}.y"]
        d = q[ix] * np.cos(th) + q[iy] * np.sin(th) - brg.clearance
        load = brg.contact_constant * np.where(d > 0, np.abs(d), 0.0) ** brg.exponent
        f[ix] -= np.sum(load * np.cos(th))
        f[iy] -= np.sum(load * np.sin(th))
    return f / m


@pytest.mark.parametrize("overrides", VARIANTS)
def test_rhs_matches_the_si_equations_of_motion(overrides):
    run = load_run("paper", {**overrides, "excitation.frequency_ratio": 1.3})
    spec = run.spec()
    batch = train_batch([spec])
    L, wn = spec.scales.length, spec.scales.omega_n
    g = spec.info["helices"][0].geometry
    arc = np.ones(spec.n_dof)
    for i, name in enumerate(spec.dof_names):
        if name.endswith(".theta"):
            arc[i] = g.r1 if name[:2] in ("g1", "g3") else g.r2
    rng = np.random.default_rng(3)
    for _ in range(5):
        y = rng.normal(scale=40.0, size=2 * spec.n_dof)  # deep into contact and clearance, both flanks
        psi = rng.uniform(-50, 500)
        t = psi / spec.scales.omega_m
        q, qd = L * y[: spec.n_dof] / arc, L * wn * y[spec.n_dof:] / arc
        want = np.concatenate([y[spec.n_dof:], _si_acceleration(run, spec, t, q, qd) * arc / (L * wn**2)])
        got = batch.rhs(psi, y[:, None])[:, 0]
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-10 * np.abs(want).max())


def test_batch_points_are_independent():
    """A point integrated inside a batch gives the same state as integrated alone (no cross-talk, any block)."""
    specs = [load_run("paper", {"mesh.damping_ratio": 0.03 + 0.01 * k}).spec() for k in range(11)]
    n = specs[0].n_dof
    y = np.zeros((2 * n, 11))
    y[1] = 1.0
    d = np.full(11, -1, dtype=np.int64)
    train_batch(specs).advance(y, 0, 500, 64, np.zeros((0, 2 * n, 11)), 0, 1, d)
    y9 = np.zeros((2 * n, 1))
    y9[1] = 1.0
    d1 = np.full(1, -1, dtype=np.int64)
    train_batch([specs[9]]).advance(y9, 0, 500, 64, np.zeros((0, 2 * n, 1)), 0, 1, d1)
    np.testing.assert_array_equal(y[:, 9], y9[:, 0])


def test_divergence_is_flagged_per_point():
    """A point whose step is far beyond RK4's stability limit is flagged; its neighbour is not."""
    ok = load_run("paper").spec()
    bad = load_run("paper", {"stiffness.scale": 100.0, "mesh.half_backlash_um": 0.0}).spec()  # linear, unstable step
    n = ok.n_dof
    y = np.zeros((2 * n, 2))
    d = np.full(2, -1, dtype=np.int64)
    train_batch([ok, bad]).advance(y, 0, 16 * 50, 16, np.zeros((0, 2 * n, 2)), 0, 1, d)
    assert d[0] == -1
    assert d[1] >= 0
