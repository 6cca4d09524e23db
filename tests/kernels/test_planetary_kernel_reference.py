"""The batched train kernel of a planetary stage against states stored before its speed-up (issue 15).

Sources of truth:

* ``tests/reference/planetary_kernel_reference.npz``, written by
  ``tests/reference/make_planetary_kernel_reference.py`` on commit 1e7d644 (before the dedicated kernel of the
  ``planet_bearing`` family, when the planet bearings ran through the helical mesh family's compiled
  functions): six excitation periods of the ``planetary`` and ``planetary-spur`` presets from their static
  equilibria at three frequency ratios. The faster kernel may order its operations differently, so the states
  must agree to round-off (1e-12 of the largest state entry of the point), not bit for bit;
* the NumPy forces of the element families and the linear table (:meth:`DynamicsSpec.dynamic_force`, a second
  implementation) for the compiled right-hand side, on random states of a stage with planet pin errors and
  bearing stiffnesses that differ per point.
"""

from __future__ import annotations

import os
import sys
from dataclasses import replace

import numpy as np
import pytest

from herringbone.config.train import load_train, parse_train
from herringbone.model.train import build_train
from herringbone.systems.train_batch import train_batch

REF_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "reference")
sys.path.insert(0, REF_DIR)
from make_planetary_kernel_reference import PRESETS, RATIOS, equilibrium, key, simulate  # noqa: E402

RTOL = 1e-12


@pytest.fixture(scope="module")
def ref():
    return dict(np.load(os.path.join(REF_DIR, "planetary_kernel_reference.npz")))


def _assert_states_close(got, want, what):
    """Each point's state (..., 2 n, P) to RTOL of its largest entry in the reference."""
    scale = np.abs(want).max(axis=tuple(range(want.ndim - 1)))  # (P,)
    err = np.abs(got - want).max(axis=tuple(range(want.ndim - 1))) / scale
    assert np.all(err <= RTOL), f"{what}: relative deviation {err} from the stored states"


@pytest.mark.parametrize("preset", PRESETS)
def test_batch_reproduces_the_stored_states(ref, preset):
    """Three points through the batched kernel: the six per-period records equal the stored ones to 1e-12."""
    k = key(preset)
    y0 = ref[f"{k}_y0"]
    # the model and preset must be those of the reference (else the file is stale, not the kernel wrong)
    np.testing.assert_allclose(equilibrium(preset), y0, rtol=0, atol=1e-10 * np.abs(y0).max(),
                               err_msg=f"the static equilibrium of '{preset}' changed since the reference")
    np.testing.assert_array_equal(ref[f"{k}_ratios"], RATIOS)
    rec = simulate(preset, y0)
    _assert_states_close(rec, ref[f"{k}_records"], preset)
    n = y0.shape[0] // 2
    assert np.abs(rec[-1, :n] - y0[:n, None]).max() > 1e-2 * np.abs(y0[:n]).max()  # the points did move


def test_single_point_reproduces_the_stored_states(ref):
    """One point (the kernel's variant without point loops): the stored column of its frequency ratio."""
    k = key(PRESETS[0])
    rec = simulate(PRESETS[0], ref[f"{k}_y0"], ratios=RATIOS[1:2])
    _assert_states_close(rec, ref[f"{k}_records"][..., 1:2], "single point")


@pytest.mark.parametrize("contact_only", [False, True])
def test_kernel_rhs_with_pin_errors_equals_numpy_forces(contact_only):
    """The compiled right-hand side against M^-1 (f - K q - C v - family forces) on random states, for three
    points of the ``planetary`` preset that differ in their planet pin errors and bearing stiffness; also with
    the meshes' damping acting in contact only (set on the element block: no planetary option asks for it yet,
    but the kernel's paired helices have that branch)."""
    base = load_train("planetary").model_dump()
    st = base["planetary"][0]
    specs = []
    for errors, k_b in (([(0.0, 0.0)] * 3, 5e8), ([(5.0, -3.0), (0.0, 8.0), (-2.0, 0.0)], 2e8),
                        ([(-4.0, 1.0), (3.0, 0.0), (0.0, -6.0)], 9e8)):
        planets = {**st["planets"], "bearing_N_per_m": k_b}
        spec = build_train(parse_train({**base, "planetary": [{**st, "pin_errors_um": errors, "planets": planets}]}))
        if contact_only:
            mesh = spec.families["helical_mesh"]
            mesh = replace(mesh, shared={**mesh.shared, "contact_only": np.ones(len(mesh), dtype=bool)})
            spec = replace(spec, families={**spec.families, "helical_mesh": mesh})
        specs.append(spec)
    batch = train_batch(specs)
    n = specs[0].n_dof
    y = np.random.default_rng(1515).normal(scale=6.0, size=(2 * n, len(specs)))
    for psi in (0.0, 0.8, 4.1):
        got = batch.rhs(psi, y)
        for p, spec in enumerate(specs):
            q, v = y[:n, p:p + 1], y[n:, p:p + 1]
            a = (spec.external_force(np.array([psi])) - spec.dynamic_force(np.array([psi]), q, v))[:, 0] / spec.mass
            np.testing.assert_array_equal(got[:n, p], v[:, 0])
            np.testing.assert_allclose(got[n:, p], a, rtol=1e-12, atol=1e-12 * np.abs(a).max())


@pytest.mark.parametrize("field", ["b", "te_amp", "kap_a"])
def test_pack_refuses_nonlinear_bearing_elements(field):
    """The planet bearing kernel integrates linear springs only: a backlash, TE or stiffness harmonic is refused
    by name, not dropped."""
    from herringbone.model.elements import planet_bearing_kernel

    block = build_train(load_train("planetary-spur")).families["planet_bearing"]
    planet_bearing_kernel.pack([block])  # the preset's bearings pass
    arr = np.array(block.per_point[field] if field != "kap_a" else np.zeros((len(block), 1)))
    arr[(0,) * arr.ndim] = 1.0
    bad = block.with_per_point(**{field: arr})
    with pytest.raises(ValueError, match="planet bearing elements are linear springs"):
        planet_bearing_kernel.pack([bad])


def test_points_of_different_geometry_keep_their_single_point_bits():
    """Points whose line-element coefficients G differ (the sun's pressure angle): the helices whose G is not the
    same at every point of the block take the per-point slot loops, the ring-planet helices (a G independent of
    that angle) the scalar one; each point's trajectory must be bit-identical to the point run alone (a batch of
    one, where every G is uniform), since both paths do the same operations in the same order."""
    from herringbone.config.run import load_run
    from herringbone.systems.train_statics import static_equilibrium

    run = load_run("planetary")
    specs = [run.with_values({"planetary.stage1.meshes.sun_pressure_angle_deg": a,
                              "excitation.frequency_ratio": w}).spec() for a, w in ((21.8802, 1.1), (20.5, 1.3),
                                                                                    (23.0, 0.9))]
    mesh = specs[0].families["helical_mesh"]
    g = np.stack([s.families["helical_mesh"].per_point["g"] for s in specs])  # (P, H, 8)
    sun = [k for k, name in enumerate(mesh.names) if ".sun-" in name]
    assert sun and all(np.any(g[1:, k] != g[0, k]) for k in sun)  # the per-point path is taken
    assert all(np.array_equal(g[1:, k], g[:1, k].repeat(2, 0)) for k in range(len(mesh.names)) if k not in sun)
    y0 = np.tile(static_equilibrium(specs[0]).state[:, None], (1, 3))
    n = specs[0].n_dof
    y0[n:, :] += 0.05 * np.cos(np.arange(3 * n)).reshape(n, 3)  # a kick: meshes through their backlash

    def run_(batch, y):
        y = np.ascontiguousarray(y.copy())
        out = np.empty((4, y.shape[0], y.shape[1]))
        d = np.full(y.shape[1], -1, dtype=np.int64)
        batch.advance(y, 0, 4 * 64, 64, out, 0, 64, d)
        assert (d < 0).all()
        return out

    out = run_(train_batch(specs), y0)
    for p in range(3):
        assert np.array_equal(run_(train_batch([specs[p]]), y0[:, p:p + 1])[..., 0], out[..., p]), p
