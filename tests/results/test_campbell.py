"""The Campbell diagram: order lines and crossing speeds against hand-derived kinematics (issue 10).

Sources: the tooth numbers and bearing geometry are read from the preset files themselves; the orders
follow from gear kinematics (a mesh of driving gear z_d on a shaft turning s times the input speed has
order k z_d s; for two-stage s = 23/71 on the intermediate shaft) and from the textbook bearing kinematics
(Harris & Kotzalas, Rolling Bearing Analysis, 5th ed., Vol. 1, ch. 7: BPFO = Z/2 (1 - D cos(a)/d_m) per
revolution of the inner ring, outer ring fixed). A crossing is where f_mode = order n/60, by hand.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from herringbone.config.run import load_run
from herringbone.config.train import PRESET_DIR
from herringbone.errors import ConfigError
from herringbone.results.campbell import campbell
from herringbone.systems.train_statics import modal_analysis


def _preset(name):
    return tomllib.loads((PRESET_DIR / f"{name}.toml").read_text(encoding="utf-8"))


def test_two_stage_orders_by_hand():
    data = _preset("two-stage")
    teeth = {g["name"]: g["teeth"] for g in data["gears"]}
    res = campbell("two-stage", (100.0, 5000.0), mesh_harmonics=2)
    order = dict(zip(res.dataset.line.values, res.dataset.order.values))
    z1, z2, z3 = teeth["pinion1-right"], teeth["wheel1-right"], teeth["pinion2-left"]
    assert order["stage1 x1"] == pytest.approx(z1, rel=1e-14)
    assert order["stage1 x2"] == pytest.approx(2 * z1, rel=1e-14)
    assert order["stage2 x1"] == pytest.approx(z3 * z1 / z2, rel=1e-12)  # 21 x 23/71
    assert order["shaft intermediate"] == pytest.approx(z1 / z2, rel=1e-12)
    ball = data["ball_bearings"][0]
    gamma = ball["ball_diameter_mm"] * math.cos(math.radians(ball.get("contact_angle_deg", 0.0))) / ball["pitch_diameter_mm"]
    assert order[f"{ball['name']} BPFO"] == pytest.approx(ball["n_balls"] / 2 * (1 - gamma), rel=1e-12)  # input shaft
    assert order[f"{ball['name']} BPFI"] == pytest.approx(ball["n_balls"] / 2 * (1 + gamma), rel=1e-12)
    assert order[f"{ball['name']} FTF"] == pytest.approx((1 - gamma) / 2, rel=1e-12)


def test_crossing_speeds_are_where_the_mesh_order_meets_each_mode():
    res = campbell("paper", (100.0, 20000.0), mesh_harmonics=3, critical_share=0.2)
    modes = modal_analysis(load_run("paper").spec())
    rows = [r for r in res.crossings() if r["line"] == "main x1"]
    want = [60.0 * f / 22 for f, rigid in zip(modes.frequency_hz, modes.rigid)
            if not rigid and 100.0 <= 60.0 * f / 22 <= 20000.0]  # pinion z = 22, first mesh order
    np.testing.assert_allclose(sorted(r["rpm"] for r in rows), sorted(want), rtol=1e-12)
    share = modes.mesh_energy_share.sum(axis=1)
    for r in res.crossings():
        assert r["critical"] == (r["kind"] == "mesh" and share[r["mode"] - 1] >= 0.2)
    # the crossing of the first mesh order with the mode of largest mesh energy is among the critical ones
    top = int(np.argmax(share)) + 1
    assert any(r["critical"] and r["mode"] == top and r["line"] == "main x1" for r in res.crossings())


@pytest.mark.parametrize("rpm, msg", [((0.0, 100.0), "need 0 < first < last"), ((500.0, 100.0), "need 0 < first"),
                                      ((1.0, math.inf), "both finite")])
def test_bad_speed_ranges_are_refused(rpm, msg):
    with pytest.raises(ConfigError, match=msg):
        campbell("paper", rpm)


def test_the_figure_draws_every_kind():
    fig = campbell("single-helical", (100.0, 8000.0)).plot_campbell(kinds=("mesh", "shaft", "cage", "ball_pass_outer",
                                                                           "ball_pass_inner"))
    labels = {t.get_text() for t in fig.axes[0].get_legend().get_texts()}
    assert {"mesh", "shaft", "cage", "ball pass outer", "ball pass inner"} <= labels
