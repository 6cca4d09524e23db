"""What ``herringbone explore PATH`` opens: a result file or a configuration, its axes and operating points.

:func:`open_source` reads

* a bifurcation diagram (``bifurcation.nc``: dims direction, value, helix, sample; attributes
  ``parameter``, ``paths``, ``config_toml``), one axis, the swept parameter;
* a speed sweep (``speed_sweep.nc``: dims direction, rpm, ...), one axis, the input shaft speed;
* a map store (a ``.zarr`` folder, :func:`herringbone.distributed.map.open_map`), two axes;
* a response (``response.nc``), or a configuration (a TOML file or a built-in name): no axis, one
  operating point;

or a folder holding one of those files (the output folder of a command). Anything else is refused
with a :class:`~herringbone.errors.ConfigError` that says what was expected.

A place of the diagram is snapped to the nearest computed point (:meth:`Source.snap`); a place
outside the diagram (more than half a grid step beyond its first or last value) is refused.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config.run import RunConfig, builtin_names, is_train_data, load_run
from ..errors import ConfigError, HerringboneError

__all__ = ["Axis", "Source", "open_source", "config_from_toml", "RESULT_FILES", "EXPECTED"]

#: Result files looked for in a folder, in this order.
RESULT_FILES = ("bifurcation.nc", "speed_sweep.nc", "response.nc")

#: What PATH may be (for the messages).
EXPECTED = ("a bifurcation diagram or speed sweep (.nc, written by `herringbone bifurcation` or `speed-sweep`), "
            "a map store (.zarr folder, written by `herringbone map`), a response (.nc), a TOML configuration, "
            "or a built-in configuration name")

_NETCDF_MAGIC = (b"\x89HDF\r\n\x1a\n", b"CDF\x01", b"CDF\x02", b"CDF\x05")


@dataclass(frozen=True)
class Axis:
    """An axis of the diagram: a parameter, the configuration paths it sets, its label, unit and grid values."""

    name: str
    paths: tuple[str, ...]
    label: str
    unit: str
    values: np.ndarray

    def snap(self, v: float, option: str = "point") -> int:
        """Index of the grid value nearest to ``v``; ConfigError if ``v`` lies outside the axis."""
        vals = self.values
        half = 0.5 * (float(np.min(np.diff(vals))) if len(vals) > 1 else max(abs(float(vals[0])), 1.0) * 1e-9)
        if not np.isfinite(v) or v < vals[0] - half or v > vals[-1] + half:
            unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
            raise ConfigError([f"{option} {self.name} = {v:g} is outside the diagram: it runs from {vals[0]:g} to "
                               f"{vals[-1]:g}{unit}; pick a point inside it"], "point")
        return int(np.argmin(np.abs(vals - v)))


@dataclass(frozen=True)
class Source:
    """A result or configuration opened for exploring.

    Attributes
    ----------
    kind : {"bifurcation", "speed sweep", "map", "response", "configuration"}
    path : str
    config : RunConfig
        The configuration the result was computed with (every point is this one with the axes' values).
    axes : tuple of Axis
        0 (one operating point), 1 (diagram, sweep) or 2 (map: x, then y).
    dataset : xarray.Dataset or None
        The result, for drawing the diagram.
    steps_per_period, transient_periods, recorded_periods : int
        The result's integration settings (the defaults of the explorer's computation).
    """

    kind: str
    path: str
    config: RunConfig
    axes: tuple[Axis, ...] = ()
    dataset: object = field(default=None, repr=False)
    steps_per_period: int = 256
    transient_periods: int = 200
    recorded_periods: int = 100

    def snap(self, coords, option: str = "point") -> tuple[int, ...]:
        """Grid indices (one per axis) of the computed point nearest to ``coords`` (one number per axis).

        Raises
        ------
        ConfigError
            If a coordinate is not a finite number or lies outside the diagram.
        """
        try:
            coords = [float(c) for c in coords]
        except (TypeError, ValueError):
            raise ConfigError([f"{option}: {str(list(coords))[:80]} are not numbers"], "point") from None
        if len(coords) != len(self.axes):
            raise ConfigError([f"{option}: give {len(self.axes)} number(s) ({', '.join(a.name for a in self.axes)}), "
                               f"not {len(coords)}"], "point")
        return tuple(a.snap(c, option) for a, c in zip(self.axes, coords))

    def values_at(self, index) -> dict[str, float]:
        """{axis name: grid value} of the point at ``index`` (one integer per axis)."""
        return {a.name: float(a.values[int(i)]) for a, i in zip(self.axes, index)}


def config_from_toml(text: str, where: str) -> RunConfig:
    """The RunConfig of a configuration stored as TOML text (either format) in a result's ``where``."""
    from ..config import parse_config
    from ..config.train import parse_train

    try:
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, TypeError) as e:
        raise ConfigError([f"{where}: the stored configuration is not valid TOML ({e})"], "result") from None
    if is_train_data(data):
        return RunConfig(parse_train(data, where))
    return RunConfig.from_flat(parse_config(data))


def open_source(path: str) -> Source:
    """Open a result file, a map store, a folder holding one, a TOML configuration or a built-in name.

    Raises
    ------
    ConfigError
        If PATH is none of these (the message says what it is and what was expected).
    MapStoreError
        If a map store is damaged.
    """
    name = str(path)
    p = Path(name)
    if not p.exists():
        if name in builtin_names():
            return _configuration(name)
        raise ConfigError([f"PATH '{name}': no such file or folder, and not a built-in configuration "
                           f"({', '.join(builtin_names())}); expected {EXPECTED}"], "explore")
    if p.is_dir():
        if (p / "zarr.json").is_file():
            return _map(p)
        for f in RESULT_FILES:
            if (p / f).is_file():
                return _netcdf(p / f)
        raise ConfigError([f"PATH '{name}' is a folder without a herringbone result (no zarr.json of a map store, no "
                           f"{', '.join(RESULT_FILES)}); expected {EXPECTED}"], "explore")
    try:
        with open(p, "rb") as fh:
            head = fh.read(8)
    except OSError as e:
        raise ConfigError([f"PATH '{name}' cannot be read ({e.strerror or e})"], "explore") from None
    if head.startswith(_NETCDF_MAGIC):
        return _netcdf(p)
    if p.suffix.lower() == ".toml":
        return _configuration(name)
    raise ConfigError([f"PATH '{name}' is not a herringbone result or configuration (neither netCDF nor a .toml "
                       f"file); expected {EXPECTED}"], "explore")


def _configuration(name: str) -> Source:
    run = load_run(name)
    integ = run.integration
    return Source("configuration", name, run, steps_per_period=int(integ.steps_per_period),
                  transient_periods=int(integ.transient_periods), recorded_periods=int(integ.recorded_periods))


def _settings(attrs: dict, run: RunConfig) -> dict:
    integ = run.integration
    return {"steps_per_period": int(attrs.get("steps_per_period", integ.steps_per_period)),
            "transient_periods": int(attrs.get("transient_periods", integ.transient_periods)),
            "recorded_periods": int(attrs.get("recorded_periods", integ.recorded_periods))}


def _netcdf(p: Path) -> Source:
    import xarray as xr

    from ..results.parameters import resolve_parameter
    from ..results.speed_sweep import SPEED

    try:
        with xr.open_dataset(p) as f:
            ds = f.load()
    except Exception as e:  # noqa: BLE001 - any failure to read means: not a result
        raise ConfigError([f"PATH '{p}' cannot be read as netCDF ({type(e).__name__}: {str(e)[:200]}); "
                           f"expected {EXPECTED}"], "explore") from None
    attrs = dict(ds.attrs)
    if "config_toml" not in attrs:
        raise ConfigError([f"PATH '{p}' is a netCDF file but not a herringbone result (it has no 'config_toml' "
                           f"attribute); expected {EXPECTED}"], "explore")
    run = config_from_toml(str(attrs["config_toml"]), f"'{p}' attribute config_toml")
    settings = _settings(attrs, run)
    if "rpm" in ds.dims and "poincare_delta" in ds:
        axis = Axis("speed", SPEED.paths, SPEED.label, SPEED.unit, np.asarray(ds.rpm.values, dtype=float))
        return Source("speed sweep", str(p), run, (axis,), ds, **settings)
    if "value" in ds.dims and "poincare_delta" in ds and "paths" in attrs:
        paths = tuple(s for s in str(attrs["paths"]).split(",") if s)
        try:
            par = resolve_parameter(str(attrs.get("parameter", paths[0])), run)
            label, unit = par.label, par.unit
        except HerringboneError:
            label, unit = str(attrs.get("parameter", paths[0])), ""
        axis = Axis(str(attrs.get("parameter", paths[0])), paths, label, unit, np.asarray(ds.value.values, dtype=float))
        return Source("bifurcation", str(p), run, (axis,), ds, **settings)
    if "tau" in ds.dims and "regime" in attrs:
        return Source("response", str(p), run, (), ds, **settings)
    raise ConfigError([f"PATH '{p}' holds a herringbone dataset the explorer does not show (dims "
                       f"{', '.join(map(str, ds.dims))}); expected {EXPECTED}"], "explore")


def _map(p: Path) -> Source:
    from ..distributed.map import config_of, open_map

    ds = open_map(p)
    spec = json.loads(ds.attrs["spec"])
    run = config_of(spec)
    axes = tuple(Axis(spec["axes"][a]["parameter"], tuple(spec["axes"][a]["paths"]), spec["axes"][a]["label"],
                      spec["axes"][a]["unit"], np.asarray(ds[a].values, dtype=float)) for a in ("x", "y"))
    s = spec["settings"]
    return Source("map", str(p), run, axes, ds, steps_per_period=int(s["steps_per_period"]),
                  transient_periods=int(s["transient_periods"]), recorded_periods=int(s["recorded_periods"]))
