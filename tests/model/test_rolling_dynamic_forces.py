"""The rolling bearings' dynamic forces (all bearings of one element count and exponent in one call of the law, the
angles' cosines and sines by angle addition) against the law called bearing by bearing with the angles themselves
(herringbone.model.bearing.bearing_force), to round-off (1e-12 of the largest force: the trigonometric functions of
a sum and the sum of their products differ in the last bits), on the two-stage train (ball and roller bearings) at
random states and phases."""

from __future__ import annotations

import numpy as np

from herringbone.config.run import load_run
from herringbone.model.bearing import bearing_force
from herringbone.model.elements import rolling


def test_dynamic_forces_equal_the_law_bearing_by_bearing():
    spec = load_run("two-stage").spec()
    rng = np.random.default_rng(11)
    psi = rng.uniform(0.0, 40.0, 17)
    clear = max(float(spec.families[f].per_point["clear"].max()) for f in ("ball_bearing", "roller_bearing"))
    q = rng.normal(scale=3.0 * clear + 1.0, size=(spec.n_dof, psi.size))  # beyond the clearances
    checked = 0
    for fam in ("ball_bearing", "roller_bearing"):
        blk = spec.families.get(fam)
        if blk is None:
            continue
        got = rolling.dynamic_forces(blk, psi, q)
        p, s = blk.per_point, blk.shared
        for e in range(len(blk)):
            ix, iy = blk.dof[e]
            want = bearing_force(q[ix], q[iy], rolling.element_angles_over(blk, e, psi), p["kn"][e], p["clear"][e],
                                 s["exp"][e])
            scale = 1e-12 * max(np.abs(want[0]).max(), np.abs(want[1]).max(), 1e-300)
            np.testing.assert_allclose(got[e, 0], want[0], rtol=0, atol=scale)
            np.testing.assert_allclose(got[e, 1], want[1], rtol=0, atol=scale)
            checked += 1
        assert np.abs(got).max() > 0.0  # some elements in contact
    assert checked >= 4
