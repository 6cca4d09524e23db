"""Configuration of rolling planet bearings (``[planetary.planets] bearing = { kind = ..., ... }``).

Sources of truth: the fields, ranges and defaults of a train's station bearings
(:class:`~herringbone.config.train.BallBearingSpec`, :class:`~herringbone.config.train.RollerBearingSpec`),
which the planet bearing tables must repeat; the rules of docs/planetary.md (exactly one of
``bearing_N_per_m`` and ``bearing``; the bearing inside the planet; ``bearing_damping_ratio`` only for linear
bearings); the ball-fit condition d_m sin(pi/Z) >= D_w of :class:`~herringbone.model.bearing.BallBearingGeometry`.
"""

from __future__ import annotations

import pytest

from herringbone.config.planetary import PlanetBallBearing, PlanetRollerBearing
from herringbone.config.train import BallBearingSpec, RollerBearingSpec, parse_train
from herringbone.errors import ConfigError
from herringbone.model.train import build_train

from .test_planet_rolling import BALL, ROLLER, rolling_data


@pytest.mark.parametrize("planet, station", [(PlanetBallBearing, BallBearingSpec),
                                             (PlanetRollerBearing, RollerBearingSpec)])
def test_fields_are_those_of_the_station_bearings(planet, station):
    """Same names, types, defaults and bounds as the station bearing, without name and station, plus kind."""
    want = {k: f for k, f in station.model_fields.items() if k not in ("name", "station")}
    got = {k: f for k, f in planet.model_fields.items() if k != "kind"}
    assert got.keys() == want.keys()
    for k in want:
        assert (got[k].annotation, got[k].default, got[k].metadata) == (want[k].annotation, want[k].default,
                                                                        want[k].metadata), k


def _message(data) -> str:
    with pytest.raises(ConfigError) as err:
        build_train(parse_train(data))
    return str(err.value)


def test_exactly_one_of_linear_and_rolling():
    both = rolling_data()
    both["planetary"][0]["planets"]["bearing_N_per_m"] = 1e8
    neither = rolling_data()
    del neither["planetary"][0]["planets"]["bearing"]
    for d, got in ((both, "bearing_N_per_m = 100000000.0 and bearing = a table"),
                   (neither, "bearing_N_per_m = None and bearing = None")):
        msg = _message(d)
        assert "planetary.stage1.planets" in msg and "exactly one of bearing_N_per_m" in msg and got in msg


@pytest.mark.parametrize("change, words", [
    ({"n_balls": 2}, ("n_balls = 2", "greater than or equal to 3")),
    ({"clearance_um": 1500.0}, ("clearance_um = 1500.0", "less than or equal to 1000")),
    ({"kind": "needle"}, ("planets.bearing", "'needle'", "'ball', 'roller'")),
    ({"speed": 1.0}, ("bearing.ball.speed", "Extra inputs")),
    ({"pitch_diameter_mm": 95.0}, ("95.0 + 9.525 = 104.525 mm", "base diameter", "100.3 mm")),
    ({"n_balls": 30}, ("planetary.stage1.planets.bearing", "n_balls = 30", "30 balls do not fit")),
])
def test_bad_ball_bearing_names_field_value_and_range(change, words):
    msg = _message(rolling_data({**BALL, **change}))
    for w in words:
        assert w in msg, (w, msg)


def test_bad_roller_bearing_and_damping_of_the_wrong_kind():
    msg = _message(rolling_data({**ROLLER, "n_rollers": 201}))
    assert "n_rollers = 201" in msg and "less than or equal to 200" in msg
    msg = _message(rolling_data(bearing_damping_ratio=0.1))
    assert "bearing_damping_ratio = 0.1" in msg and "planets.bearing.damping_ratio" in msg
