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


def test_grouped_deflections_with_a_measured_te_curve_equal_the_point_by_point_evaluation(tmp_path):
    """The same with a measured TE curve on both helices (its harmonic series, whose rate term depends on omega_e),
    on the floating pinion (one group of three frequencies)."""
    from herringbone.config.train import load_train, parse_train
    from herringbone.model.train import build_train

    deg = np.arange(36) * (360.0 / 22) / 36  # one mesh cycle of the 22-tooth driver
    te = 0.3 * np.sin(2 * np.pi * deg * 22 / 360) + 0.1 * np.cos(4 * np.pi * deg * 22 / 360 + 0.3)
    path = tmp_path / "te.csv"
    path.write_text("roll_angle_deg,te_um\n" + "".join(f"{float(a)!r},{float(t)!r}\n" for a, t in zip(deg, te)))
    data = load_train("floating-pinion").model_dump()
    data["meshes"][0].update(te_amplitude_um=0.0, te_curve=[str(path)] * 2, te_curve_harmonics=3)
    base = build_train(parse_train({**data, "cage": "frozen"}))
    assert base.families[helical_mesh.FAMILY].per_point["te_a"].shape == (2, 3)
    specs = [base.at_excitation(w) for w in (0.7, 1.3, 2.1)]
    rng = np.random.default_rng(6)
    N, n = 41, base.n_dof
    psi = np.sort(rng.uniform(0.0, 30.0, N))
    Y = rng.normal(size=(N, 2 * n, len(specs)))
    got = mesh_observables(train_batch(specs), psi, Y)
    for p, spec in enumerate(specs):
        q, v = np.ascontiguousarray(Y[:, :n, p].T), np.ascontiguousarray(Y[:, n:, p].T)
        delta, rate = helical_mesh.dynamic_deflections(spec.families[helical_mesh.FAMILY], psi, q, v, spec.omega)
        for e, h in enumerate(spec.families[helical_mesh.FAMILY].names):
            assert np.array_equal(got[f"delta.{h}"][:, p], delta[e])
            assert np.array_equal(got[f"ddelta.{h}"][:, p], rate[e])
