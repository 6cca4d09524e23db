"""The dynamic part of the element contract (force, jacobian, observe_dynamic; DynamicsSpec.dynamic_*).

Sources of the expected values:

* forces: the compiled right-hand side of :mod:`herringbone.kernels.train_rk4` through
  ``TrainBatch.rhs`` (a second, independent implementation: per-point loops, angle addition and
  recurrences for the trigonometric terms, block-local rescaled linear coefficients), which
  tests/train/test_train_kernel.py checks against the 24-DOF reference trajectories and a dense
  evaluation. Its acceleration gives the restoring force as f_ext - M y''. Agreement to 1e-12 of
  the largest force term of a sample: the two differ only in the order of the floating-point
  operations (measured: below 1.5e-14);
* jacobians: central finite differences of the NumPy force, step h = 1e-6 (relative to the state
  scale), truncation error O(h^2) ~ 1e-12 and round-off ~ eps/h ~ 1e-10 of the force scale; the
  samples compared lie at least 1e-3 max|q| (1000 h) from every kink (backlash edges, rolling-element
  contact), so the piecewise smooth force is smooth over the stencil; tolerance 1e-7 of the largest
  entry;
* observe_dynamic: the definitions in the family docstrings, rebuilt by hand here from the spec's
  arrays (G q, the TE formula) and cross-checked against the generalised force they must assemble to.
"""

from __future__ import annotations

import numpy as np
import pytest

from herringbone.config.train import TrainConfig, load_train, parse_train
from herringbone.model.elements import helical_mesh, rolling
from herringbone.model.train import build_train
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import static_equilibrium

N_PSI, N_STATE = 6, 12  # phases x states per phase = 72 samples


def _two_stage_variant() -> TrainConfig:
    """Two-stage with a static helix error, contact-only damping, and stage 1 half-backlash 13.6 um (helix 1
    just inside its backlash at the static state, helix 2 outside: as tests/train/test_train_kernel.py)."""
    data = load_train("two-stage").model_dump()
    data["meshes"][1]["static_error_um"] = [2.0, -1.0]
    data["meshes"][0]["damping_in_contact_only"] = True
    data["meshes"][0]["half_backlash_um"] = 13.6
    data["cage_phase_deg"] = 17.0
    return parse_train(data)


def _config(name: str, cage: str) -> TrainConfig:
    cfg = _two_stage_variant() if name == "two-stage*" else load_train(name)
    return TrainConfig.model_validate({**cfg.model_dump(), "cage": cage})


CASES = [(p, c) for p in ("paper", "two-stage", "two-stage*", "floating-pinion") for c in ("rotating", "frozen")]


@pytest.fixture(scope="module", params=CASES, ids=[f"{p}-{c}" for p, c in CASES])
def case(request):
    """spec, phases psi (N,), positions q and velocities v (n, N): random states about the static equilibrium,
    of sizes log-uniform in [0.003, 0.3] max|q_static|, so that teeth separate and rolling elements leave contact
    in part of the samples."""
    name, cage = request.param
    spec = build_train(_config(name, cage))
    eq = static_equilibrium(spec)
    assert eq.success, eq.message
    rng = np.random.default_rng(hash(request.param) % 2**32)
    scale = np.abs(eq.q).max()
    psi = np.repeat(rng.uniform(0.0, 40.0, N_PSI), N_STATE)
    amp = scale * 10.0 ** rng.uniform(-2.5, -0.5, psi.size)  # per-sample size of the excursion
    q = eq.q[:, None] + amp * rng.standard_normal((spec.n_dof, psi.size))
    v = amp * spec.omega * rng.standard_normal((spec.n_dof, psi.size))
    return spec, psi, q, v


def _kernel_force(spec, psi, q, v):
    """f_ext - M y'' from the compiled right-hand side, phase by phase (all states of a phase as points)."""
    batch = train_batch([spec] * N_STATE)
    n = spec.n_dof
    out = np.empty_like(q)
    for k in range(0, psi.size, N_STATE):
        cols = slice(k, k + N_STATE)
        dy = batch.rhs(psi[k], np.concatenate([q[:, cols], v[:, cols]]))
        assert np.array_equal(dy[:n], v[:, cols])
        out[:, cols] = spec.external_force(psi[cols]) - spec.mass[:, None] * dy[n:]
    return out


def _force_scale(spec, psi, q, v):
    """Largest magnitude of any force term of each sample (linear, family, external), (N,)."""
    terms = [spec.K @ q, spec.C @ v, spec.external_force(psi)]
    terms += [spec.dynamic_force(psi, q, v, linear=False)]
    for name, blk in spec.families.items():
        obs = spec.observe_dynamic(psi, q, v)[name]
        terms += [np.abs(x).reshape(-1, psi.size) for x in obs.values() if x.ndim >= 2]
    return np.max([np.abs(t).max(axis=0) for t in terms], axis=0)


def test_states_cover_both_sides_of_every_kink(case):
    """The random states separate the teeth and unload rolling elements in some samples, not all."""
    spec, psi, q, v = case
    mesh = spec.families["helical_mesh"]
    delta, _ = helical_mesh.dynamic_deflections(mesh, psi, q, v, spec.omega)
    inside = np.abs(delta) <= mesh.per_point["b"][:, None]
    assert 0.05 < inside.mean() < 0.95, inside.mean()
    for fam in ("ball_bearing", "roller_bearing"):
        blk = spec.families.get(fam)
        if blk is None:
            continue
        d = _element_deflections(blk, psi, q)
        loaded = np.mean([np.mean(x > 0) for x in d])
        assert 0.05 < loaded < 0.95, (fam, loaded)


def test_numpy_force_equals_compiled_rhs(case):
    spec, psi, q, v = case
    want = _kernel_force(spec, psi, q, v)
    got = spec.dynamic_force(psi, q, v)
    err = np.abs(got - want).max(axis=0) / _force_scale(spec, psi, q, v)
    assert err.max() <= 1e-12, err.max()


def _element_deflections(blk, psi, q):
    """Rolling-element deflections x cos + y sin - c of every bearing, list of (N, Z)."""
    out = []
    for e in range(len(blk)):
        ix, iy = blk.dof[e]
        ang = rolling.element_angles_over(blk, e, psi)
        out.append(q[ix][:, None] * np.cos(ang) + q[iy][:, None] * np.sin(ang) - blk.per_point["clear"][e])
    return out


def _far_from_kinks(spec, psi, q, v, margin):
    """Samples whose helices are `margin` from the backlash edges and whose rolling elements are `margin`
    from contact (N,) bool."""
    mesh = spec.families["helical_mesh"]
    delta, _ = helical_mesh.dynamic_deflections(mesh, psi, q, v, spec.omega)
    b = mesh.per_point["b"][:, None]
    ok = np.all(np.minimum(np.abs(delta - b), np.abs(delta + b)) > margin, axis=0)
    for fam in ("ball_bearing", "roller_bearing"):
        if fam in spec.families:
            for d in _element_deflections(spec.families[fam], psi, q):
                ok &= np.all(np.abs(d) > margin, axis=1)
    return ok


def test_jacobian_equals_central_differences(case):
    spec, psi, q, v = case
    scale = np.abs(q).max()
    keep = _far_from_kinks(spec, psi, q, v, 1e-3 * scale)
    assert keep.sum() >= 8, keep.sum()
    psi, q, v = psi[keep], q[:, keep], v[:, keep]
    dq, dv = spec.dynamic_jacobian(psi, q, v)
    for x, J, other in ((q, dq, "q"), (v, dv, "v")):
        h = 1e-6 * np.abs(x).max()
        fd = np.empty_like(J)
        for l in range(spec.n_dof):
            xp, xm = x.copy(), x.copy()
            xp[l] += h
            xm[l] -= h
            args_p = (psi, xp, v) if other == "q" else (psi, q, xp)
            args_m = (psi, xm, v) if other == "q" else (psi, q, xm)
            fd[:, :, l] = ((spec.dynamic_force(*args_p) - spec.dynamic_force(*args_m)) / (2 * h)).T
        err = np.abs(fd - J).max()
        assert err <= 1e-7 * np.abs(J).max(), (other, err, np.abs(J).max())


def test_family_only_jacobian_removes_the_linear_part(case):
    """linear=False drops exactly K and C (the f_nl of harmonic balance)."""
    spec, psi, q, v = case
    dq, dv = spec.dynamic_jacobian(psi, q, v)
    nq, nv = spec.dynamic_jacobian(psi, q, v, linear=False)
    np.testing.assert_allclose(dq - nq, np.broadcast_to(spec.K, dq.shape), rtol=0, atol=1e-14 * np.abs(dq).max())
    np.testing.assert_allclose(dv - nv, np.broadcast_to(spec.C, dv.shape), rtol=0, atol=1e-14 * np.abs(dv).max())
    f = spec.dynamic_force(psi, q, v) - spec.dynamic_force(psi, q, v, linear=False)
    np.testing.assert_allclose(f, spec.K @ q + spec.C @ v, rtol=0, atol=1e-13 * np.abs(f).max())


def test_observe_dynamic_definitions(case):
    """mesh_deflection = G q - e0 - e sin(r psi + phi), dynamic_te = G q, and sum G^T mesh_force plus the
    bearing forces at their DOFs rebuild the family force."""
    spec, psi, q, v = case
    obs = spec.observe_dynamic(psi, q, v)
    mesh = spec.families["helical_mesh"]
    p, s = mesh.per_point, mesh.shared
    total = np.zeros_like(q)
    for e in range(len(mesh)):
        Gq = p["g"][e] @ q[mesh.dof[e]]
        te = p["te_amp"][e] * np.sin(s["freq_ratio"][e] * psi + s["te_phase"][e])
        np.testing.assert_allclose(obs["helical_mesh"]["dynamic_te"][e], Gq, rtol=0, atol=1e-13 * np.abs(Gq).max())
        np.testing.assert_allclose(obs["helical_mesh"]["mesh_deflection"][e], Gq - p["e0"][e] - te, rtol=0,
                                   atol=1e-13 * np.abs(Gq).max())
        total[mesh.dof[e]] += p["g"][e][:, None] * obs["helical_mesh"]["mesh_force"][e]
    for fam in ("ball_bearing", "roller_bearing"):
        if fam in spec.families:
            blk = spec.families[fam]
            fb = obs[fam]["bearing_force"]
            assert fb.shape == (len(blk), 2, psi.size)
            for e in range(len(blk)):
                total[blk.dof[e]] += fb[e]
    want = spec.dynamic_force(psi, q, v, linear=False)
    np.testing.assert_allclose(total, want, rtol=0, atol=1e-13 * np.abs(want).max())


def test_frozen_cage_at_zero_phase_is_the_static_force():
    """With no TE, no stiffness harmonics and the rolling elements at their t = 0 angles (psi = 0), the dynamic
    force at rest is the static force of the contract (source: base.py's definition of static_force)."""
    data = load_train("paper").model_dump()
    data["cage"] = "frozen"
    for m in data["meshes"]:
        m.update(te_amplitude_um=0.0, fourier_order=0)
    spec = build_train(parse_train(data))
    eq = static_equilibrium(spec)
    rng = np.random.default_rng(3)
    q = eq.q[:, None] + 0.3 * np.abs(eq.q).max() * rng.standard_normal((spec.n_dof, 5))
    psi = rng.uniform(0, 30, 5)
    got = spec.dynamic_force(psi, q, np.zeros_like(q))
    want = np.stack([spec.static_force(q[:, j]) for j in range(5)], axis=1)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * np.abs(want).max())
