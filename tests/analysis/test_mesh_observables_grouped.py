"""mesh_observables evaluates points that share their mesh block together (their records side by side); source of
truth: the deflections evaluated point by point with each point's own omega_e
(helical_mesh.dynamic_deflections, the evaluation it replaced), to the last bit, on a batch of two groups (two mesh
damping ratios, three frequencies each, by at_excitation) with a transmission-error wave (rates depend on omega)."""

from __future__ import annotations

import numpy as np

from herringbone.analysis.pipeline import mesh_observables
from herringbone.config.run import load_run
from herringbone.model.elements import helical_mesh
from herringbone.systems.train_batch import train_batch


def test_grouped_deflections_equal_the_point_by_point_evaluation():
    run = load_run("paper", {"bearings.cage": "frozen", "mesh.te_amplitude_um": 0.2})
    bases = [run.spec(), run.with_values({"mesh.damping_ratio": 0.11}).spec()]
    specs = [b.at_excitation(w) for w in (0.7, 1.3, 2.1) for b in bases]  # the groups interleaved
    batch = train_batch(specs)
    rng = np.random.default_rng(5)
    N, n = 37, specs[0].n_dof
    psi = np.sort(rng.uniform(0.0, 30.0, N))
    Y = rng.normal(size=(N, 2 * n, len(specs)))
    got = mesh_observables(batch, psi, Y)
    names = [h for h in got if h.startswith("delta.")]
    assert len(names) == 2
    for p, spec in enumerate(specs):
        q, v = np.ascontiguousarray(Y[:, :n, p].T), np.ascontiguousarray(Y[:, n:, p].T)
        delta, rate = helical_mesh.dynamic_deflections(spec.families[helical_mesh.FAMILY], psi, q, v, spec.omega)
        for e, name in enumerate(names):
            h = name.split(".", 1)[1]
            assert np.array_equal(got[f"delta.{h}"][:, p], delta[e])
            assert np.array_equal(got[f"ddelta.{h}"][:, p], rate[e])
    assert np.abs(got[f"ddelta.{names[0].split('.', 1)[1]}"]).max() > 0
