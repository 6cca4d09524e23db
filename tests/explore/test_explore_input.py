"""Bad input of `herringbone explore` (clear messages, exit code 2, no traceback) and what the page may send.

Sources of truth: the diagram's grid is omega_e = 0.8, 0.9, ..., 1.6 (conftest.VALUES), so by hand
1.26 is nearest to 1.3 (index 5), 1.64 to 1.6 (index 8), and 1.66 lies more than half a step
(0.05) beyond the last value; the sliders' ranges are the diagram's axis and half to twice the
paper configuration's values (Table 3 of the paper: mesh damping 0.075).
"""

from __future__ import annotations

import asyncio
import socket
import threading
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from herringbone.cli import app
from herringbone.errors import ConfigError
from herringbone.explore.compute import ExploreSettings, config_at, controls_for
from herringbone.explore.sources import open_source

runner = CliRunner()


def _refused(args, *needles):
    r = runner.invoke(app, ["explore", *args, "--no-open"])
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    for n in needles:
        assert n in " ".join(r.output.split()), r.output
    return r.output


def test_not_a_herringbone_result(tmp_path):
    junk = tmp_path / "junk.nc"
    junk.write_text("hello")
    _refused([str(junk)], "is not a herringbone result or configuration", "expected a bifurcation diagram")
    other = tmp_path / "other.nc"
    xr.Dataset({"a": ("t", np.arange(3.0))}).to_netcdf(other)
    _refused([str(other)], "is a netCDF file but not a herringbone result", "config_toml")
    empty = tmp_path / "empty"
    empty.mkdir()
    _refused([str(empty)], "is a folder without a herringbone result")
    fake = tmp_path / "fake.zarr"
    fake.mkdir()
    (fake / "zarr.json").write_text('{"zarr_format": 3, "node_type": "group", "attributes": {}}')
    _refused([str(fake)], "not a herringbone map store")
    _refused([str(tmp_path / "missing.nc")], "no such file or folder")


def test_port_in_use():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        _refused(["paper", "--port", str(port)], f"--port {port} on 127.0.0.1 is in use", "--port 0")


def test_point_outside_the_diagram(diagram):
    _refused([str(diagram), "--at", "3.0"], "--at frequency = 3 is outside the diagram", "runs from 0.8 to 1.6")
    _refused([str(diagram), "--at", "1.0", "--at", "2.0"], "give 1 number(s)")
    _refused(["paper", "--at", "1.0"], "give 0 number(s)")
    src = open_source(str(diagram))
    assert src.snap([1.26]) == (5,) and src.snap([1.64]) == (8,) and src.snap([0.76]) == (0,)
    for bad in (1.66, 0.74, float("nan"), float("inf")):
        with pytest.raises(ConfigError, match="outside the diagram"):
            src.snap([bad])
    for bad in (None, "1.2; import os", [1.0]):
        with pytest.raises(ConfigError, match="are not numbers"):
            src.snap([bad])


def test_set_only_for_a_configuration(diagram):
    _refused([str(diagram), "--set", "mesh.damping_ratio=0.1"], "--set applies to a configuration")


def test_page_values_are_checked(diagram):
    src = open_source(str(diagram))
    controls = controls_for(src)
    by = {c.name: c for c in controls}
    assert list(by) == ["frequency", "mean_load", "mesh_damping", "backlash", "te_amplitude"]
    assert (by["frequency"].lo, by["frequency"].hi) == (0.8, 1.6)
    assert (by["mesh_damping"].lo, by["mesh_damping"].hi) == (0.0375, 0.15)
    for bad in (float("nan"), float("inf"), "1.2", "__import__('os')", None, True, 0.79, 1.61):
        with pytest.raises(ConfigError, match="slider frequency"):
            config_at(src, controls, {"frequency": bad})
    with pytest.raises(ConfigError, match="no slider named 'integration.steps_per_period'"):
        config_at(src, controls, {"integration.steps_per_period": 16})
    cfg = config_at(src, controls, {"frequency": 1.25, "mesh_damping": 0.1})
    assert cfg.get("excitation.frequency_ratio") == 1.25 and cfg.get("mesh.damping_ratio") == 0.1


def test_session_refuses_what_the_page_cannot_ask(diagram):
    """Callbacks fed as the page would feed them: a refused value starts no computation."""
    from bokeh.document import Document

    from herringbone.explore.app import ExplorerSession

    src = open_source(str(diagram))
    session = ExplorerSession(Document(), src, ExploreSettings(256, 200, 100))
    assert session.busy and session.pending is None  # the first point runs; nothing waits
    session._on_slider("frequency", "value_throttled", 1.0, float("nan"))
    session._on_slider("frequency", "value_throttled", 1.0, 7.0)
    session._on_tap(SimpleNamespace(x=9.0, y=0.0))
    session._on_helix("value", "main.1", "__import__('os').system('true')")
    assert session.pending is None and session.index == (4,)
    assert "no helix named" in session.status.text
    session._on_tap(SimpleNamespace(x=1.31, y=0.0))
    assert session.index == (5,) and session.pending["frequency"] == 1.3
    assert session.sliders["frequency"].value == 1.3
    session._show_progress(150, 300)  # what a long computation shows while it runs
    assert "150 of 300 periods (50 %)" in session.status.text and "frequency = 1.2," in session.status.text


def test_loopback_only_and_foreign_origin_refused():
    """The server listens on 127.0.0.1 only, and refuses the websocket of a page from another origin."""
    from tornado.httpclient import HTTPClientError, HTTPRequest
    from tornado.websocket import websocket_connect

    from herringbone.explore.server import ExplorerServer

    server = ExplorerServer(open_source("paper"), ExploreSettings(256, 20, 10), port=0)
    assert [s.getsockname()[0] for s in server.sockets] == ["127.0.0.1"]
    ready = threading.Event()
    t = threading.Thread(target=server.run, args=(ready.set,), daemon=True)
    t.start()
    assert ready.wait(60)

    async def connect(origin):
        req = HTTPRequest(f"ws://127.0.0.1:{server.port}/ws", headers={"Origin": origin})
        try:
            conn = await websocket_connect(req, subprotocols=["bokeh", "x"])
        except HTTPClientError as e:
            return e.code
        conn.close()
        return 101

    try:
        assert asyncio.run(connect("http://evil.example")) == 403
    finally:
        server.stop()
        t.join(30)
    assert not t.is_alive()


def test_planetary_sliders_set_the_stage():
    """A planetary preset gets the main sliders on its stage's fields (mesh damping, backlash, TE of every mesh),
    each over half to twice the preset's value, and a slider's value reaches the stage's record."""
    from herringbone.explore.sources import open_source

    src = open_source("planetary-spur")
    controls = {c.name: c for c in controls_for(src)}
    assert set(controls) == {"speed", "torque", "mesh_damping", "backlash", "te_amplitude"}
    assert controls["backlash"].paths == ("planetary.*.half_backlash_um",)
    assert (controls["backlash"].lo, controls["backlash"].hi) == (2.5, 10.0)  # the preset's 5 um halved, doubled
    run = config_at(src, list(controls.values()), {"backlash": 7.5, "mesh_damping": 0.05})
    st = run.train.planetary[0]
    assert (st.half_backlash_um, st.mesh_damping_ratio) == (7.5, 0.05)
