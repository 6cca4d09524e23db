"""The train kernel generated per family set (herringbone.kernels.codegen, systems/train_batch.py).

* The ``paper`` preset reproduces the stored pre-redesign 1,000-step trajectories (frozen and
  rotating cage) to round-off (tests/reference/paper_reference.npz; tolerance as stated in
  tests/reference/test_paper_reference.py).
* Its right-hand side equals a dense NumPy evaluation written here from docs/model.md §4-6 for
  the two-stage train (two mesh frequencies, ball and roller bearings, a static helix error,
  contact-only damping).
* Linear undamped unforced two-stage train: RK4 multiplies each mode's energy by exactly
  |R(i h omega_k)|^2 per step, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 (the method's stability
  polynomial), so the energy after N steps is predicted mode by mode.
* Each point's trajectory is bit-identical whatever batch it is integrated in and however the
  run is cut into calls.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from herringbone.config.train import TrainConfig, load_train, parse_train
from herringbone.model.bearing import bearing_force
from herringbone.model.train import build_train
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import static_equilibrium

from ..reference.test_paper_reference import REF
from .test_paper_preset import OLD_NAMES, _new_name


def _run(batch, y0, n_steps, spp=256, record_every=5, step0=0, out=None, rec0=0):
    y = np.ascontiguousarray(np.array(y0, dtype=float))
    if out is None:
        out = np.full((n_steps // record_every, y.shape[0], y.shape[1]), np.nan)
    div = np.full(y.shape[1], -1, dtype=np.int64)
    batch.advance(y, step0, n_steps, spp, out, rec0, record_every, div)
    assert np.all(div < 0)
    return y, out


@pytest.mark.parametrize("cage", ["rotating", "frozen"])
def test_paper_trajectory_matches_reference(cage):
    cfg = TrainConfig.model_validate({**load_train("paper").model_dump(), "cage": cage})
    spec = build_train(cfg)
    perm = np.array([spec.dof_names.index(_new_name(o)) for o in OLD_NAMES])
    perm2 = np.concatenate([perm, perm + spec.n_dof])
    y0 = np.zeros((2 * spec.n_dof, 1))
    y0[perm2, 0] = REF["traj_y0"]
    _, out = _run(train_batch([spec]), y0, int(REF["n_steps"]), int(REF["steps_per_period"]),
                  int(REF["record_every"]))
    ref = REF[f"traj_{cage}"]
    err = (np.abs(out[:, perm2, 0] - ref) / np.abs(ref).max(axis=0)).max()
    assert err <= 1e-10, err


def _variant(**changes) -> TrainConfig:
    data = load_train("two-stage").model_dump()
    for k, v in changes.items():
        data[k] = v
    return parse_train(data)


def _dense_rhs(spec, psi, y):
    """dy/dtau from docs/model.md: M q'' + C q' + K q + sum G^T F_m + F_b = f_const + f_fluct cos(r psi)."""
    n = spec.n_dof
    q, v = y[:n], y[n:]
    f = spec.f_const + spec.f_fluct * math.cos(spec.fluct_ratio * psi) - spec.K @ q - spec.C @ v
    mesh = spec.families["helical_mesh"]
    p, s = mesh.per_point, mesh.shared
    for h in range(len(mesh)):
        G = np.zeros(n)
        G[mesh.dof[h]] = p["g"][h]
        r = s["freq_ratio"][h]
        kappa = p["kap0"][h] + sum(p["kap_a"][h, l] * math.cos((l + 1) * r * psi)
                                   + p["kap_b"][h, l] * math.sin((l + 1) * r * psi) for l in range(p["kap_a"].shape[1]))
        delta = G @ q - p["e0"][h] - p["te_amp"][h] * math.sin(r * psi + s["te_phase"][h])
        ddelta = G @ v - p["te_amp"][h] * r * spec.omega * math.cos(r * psi + s["te_phase"][h])
        gd = np.sign(delta) * max(abs(delta) - p["b"][h], 0.0)
        damp = p["c"][h] * ddelta if (gd != 0.0 or not s["contact_only"][h]) else 0.0
        f -= G * (kappa * gd + damp)
    for fam in ("ball_bearing", "roller_bearing"):
        blk = spec.families[fam]
        for e in range(len(blk)):
            z = blk.shared["n_balls"][e]
            ang = blk.shared["cage_phase"][e] + 2 * np.pi * np.arange(z) / z + blk.shared["cage_ratio"][e] * psi
            ix, iy = blk.dof[e]
            fx, fy = bearing_force(q[ix], q[iy], ang, blk.per_point["kn"][e], blk.per_point["clear"][e],
                                   blk.shared["exp"][e])
            f[ix] -= fx
            f[iy] -= fy
    return np.concatenate([v, f / spec.mass])


def test_rhs_matches_dense_evaluation():
    data = load_train("two-stage").model_dump()
    data["meshes"][1]["static_error_um"] = [2.0, -1.0]
    data["meshes"][0]["damping_in_contact_only"] = True
    data["meshes"][0]["half_backlash_um"] = 13.6  # helix 1 of stage 1 just inside, helix 2 outside its backlash
    data["cage_phase_deg"] = 17.0
    spec = build_train(parse_train(data))
    eq = static_equilibrium(spec)
    rng = np.random.default_rng(1)
    batch = train_batch([spec])
    for psi in (0.0, 1.3, 4.0):
        y = np.concatenate([eq.q, np.zeros(spec.n_dof)]) + 0.5 * rng.standard_normal(2 * spec.n_dof)
        got = batch.rhs(psi, y[:, None])[:, 0]
        want = _dense_rhs(spec, psi, y)
        scale = np.abs(want[spec.n_dof:]).max()
        assert np.abs(got - want).max() <= 1e-12 * scale
    ratios = spec.families["helical_mesh"].shared["freq_ratio"]
    assert ratios[2] == pytest.approx(21 / 71, rel=1e-12)  # stage 2 meshes at z_3 Omega_2 = (21/71) omega_m


def test_linear_energy_follows_the_rk4_stability_polynomial():
    data = load_train("two-stage").model_dump()
    bearing_springs = [{"name": f"{b['name']}-linear", "between": [b["station"], "ground"], "lateral_N_per_m": 5e8}
                       for b in data["ball_bearings"] + data["roller_bearings"]]
    data.update(ball_bearings=[], roller_bearings=[], springs=data["springs"] + bearing_springs, gravity_m_s2=0.0,
                structural_damping_ratio=0.0)
    data["load"].update(input_torque_Nm=0.0, fluctuation_ratio=0.0)
    for m in data["meshes"]:
        m.update(half_backlash_um=0.0, te_amplitude_um=0.0, damping_ratio=0.0, fourier_order=0)
    spec = build_train(parse_train(data))
    mesh = spec.families["helical_mesh"]
    K = spec.K.copy()
    for h in range(len(mesh)):
        G = np.zeros(spec.n_dof)
        G[mesh.dof[h]] = mesh.per_point["g"][h]
        K += mesh.per_point["kap0"][h] * np.outer(G, G)
    import scipy.linalg

    lam, phi = scipy.linalg.eigh(K, spec.M)
    omega = np.sqrt(np.clip(lam, 0, None))
    rng = np.random.default_rng(2)
    q0 = rng.standard_normal(spec.n_dof)
    a = phi.T @ spec.M @ q0  # modal amplitudes (v0 = 0)
    spp, n_steps = 64, 640
    h = 2 * np.pi / (spp * spec.omega)
    z = 1j * h * omega
    R = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    e_pred = 0.5 * np.sum(lam * a**2 * np.abs(R) ** (2 * n_steps))
    y, _ = _run(train_batch([spec]), np.concatenate([q0, np.zeros(spec.n_dof)])[:, None], n_steps, spp, 64)
    q, v = y[: spec.n_dof, 0], y[spec.n_dof:, 0]
    e = 0.5 * v @ spec.M @ v + 0.5 * q @ K @ q
    e0 = 0.5 * q0 @ K @ q0
    assert e == pytest.approx(e_pred, rel=1e-10)
    assert 1e-8 < 1 - e / e0 < 0.05  # the method's numerical damping (order h^5 per unit time) is visible


def test_bit_identical_across_batches_and_chunks():
    specs = [build_train(_variant(excitation={"frequency_ratio": w})) for w in (0.7, 0.9, 1.1, 1.3, 1.6)]
    eq = static_equilibrium(specs[0])
    y0 = np.tile(np.concatenate([eq.q, np.zeros(specs[0].n_dof)])[:, None], (1, 5))
    y0[3, :] += 0.3
    y_all, out_all = _run(train_batch(specs), y0, 300, 128, 10)
    for p in (0, 3, 4):
        y_one, out_one = _run(train_batch([specs[p]]), y0[:, p:p + 1], 300, 128, 10)
        assert np.array_equal(y_one[:, 0], y_all[:, p])
        assert np.array_equal(out_one[:, :, 0], out_all[:, :, p])
    # the same run cut into two calls
    out = np.full_like(out_all, np.nan)
    y, _ = _run(train_batch(specs), y0, 130, 128, 10, out=out)
    y, _ = _run(train_batch(specs), y, 170, 128, 10, step0=130, out=out, rec0=13)
    assert np.array_equal(y, y_all) and np.array_equal(out, out_all)


def test_runs_leave_the_batch_unchanged():
    """The kernel rescales block-local copies only: a batch gives the same result every time."""
    batch = train_batch([build_train(load_train("paper"))])
    before = [a.copy() for a in batch.lin[4:]] + [batch.family_arrays("helical_mesh")[1].copy()]
    y0 = np.concatenate([static_equilibrium(batch.specs[0]).q, np.zeros(24)])[:, None]
    first = _run(batch, y0, 64, 64, 8)[0]
    rhs1 = batch.rhs(0.3, first)
    second = _run(batch, y0, 64, 64, 8)[0]
    assert np.array_equal(first, second)
    assert np.array_equal(rhs1, batch.rhs(0.3, first))
    for a, b in zip(before, [*batch.lin[4:], batch.family_arrays("helical_mesh")[1]]):
        assert np.array_equal(a, b)
