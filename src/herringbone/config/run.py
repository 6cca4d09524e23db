"""What a command runs: a train and its integration settings, from a flat file or a train file.

Two input formats describe a model (both validated strictly, both with ``--set`` paths):

* the flat single-stage format (:class:`~herringbone.config.schema.HerringboneConfig`, sections
  ``gears``, ``mesh``, ``shafts.pinion`` ...), converted by :func:`~herringbone.config.flat.flat_to_train`;
  the built-in ``paper`` configuration is of this kind;
* a train (:class:`~herringbone.config.train.TrainConfig`, tables ``[[shafts]]``, ``[[meshes]]`` ...),
  whose ``--set`` paths name the element: ``meshes.stage1.helix_angle_deg``,
  ``ball_bearings.A1.clearance_um``, ``ball_bearings.*.clearance_um`` (every ball bearing),
  ``shafts.input.stations.iA.mass_kg``, ``load.input_torque_Nm``, ``integration.steps_per_period``.

:class:`RunConfig` keeps the source format, so a sweep varies the parameter the user named, and the
model is always built from :attr:`RunConfig.train`.
"""

from __future__ import annotations

import copy
import difflib
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

from ..errors import ConfigError
from .io import BUILTIN_CONFIGS, _read_text, config_to_toml, get_value, load_config, parameter_paths, short_repr
from .io import with_values as flat_with_values
from .schema import HerringboneConfig, IntegrationConfig
from .train import PRESETS, TrainConfig, load_train, parse_train

__all__ = ["RunConfig", "load_run", "as_run_config", "builtin_names", "train_paths", "is_train_data"]

#: A path given explicitly replaces its alternative (unless that is given too).
_ALTERNATIVES = {"load.input_torque_Nm": "mean_load", "load.mean_load": "input_torque_Nm",
                 "excitation.input_speed_rpm": "frequency_ratio", "excitation.frequency_ratio": "input_speed_rpm"}


def builtin_names() -> tuple[str, ...]:
    """Built-in configurations: the flat ``paper`` and ``reproduction``, and the train presets."""
    return tuple(dict.fromkeys((*BUILTIN_CONFIGS, *PRESETS)))


@dataclass(frozen=True)
class RunConfig:
    """A train to build and the settings to integrate it with.

    Attributes
    ----------
    train : TrainConfig
        The model (a flat source converted).
    flat : HerringboneConfig or None
        The flat source, when the input was of that format (``--set`` paths and sweeps use it).
    """

    train: TrainConfig
    flat: HerringboneConfig | None = None
    _spec: list = field(default_factory=list, repr=False, compare=False)

    @property
    def name(self) -> str:
        return self.train.name

    @property
    def integration(self) -> IntegrationConfig:
        return self.flat.integration if self.flat is not None else self.train.integration

    def spec(self):
        """The assembled :class:`~herringbone.model.spec.DynamicsSpec` (built once)."""
        if not self._spec:
            from ..model.train import build_train

            try:
                self._spec.append(build_train(self.train))
            except ConfigError as err:
                if self.flat is None:
                    raise
                from .flat import flat_error

                raise flat_error(err) from None
            _warn_specific_load(self._spec[0], self.flat is not None)
        return self._spec[0]

    def with_values(self, values: dict[str, Any]) -> "RunConfig":
        """A copy with parameters replaced (paths of the source format), validated as a file is."""
        if self.flat is not None:
            return RunConfig.from_flat(flat_with_values(self.flat, values))
        return RunConfig(train_with_values(self.train, values))

    def get(self, path: str) -> Any:
        """The value at ``path`` (for a wildcard path, the first element's)."""
        if self.flat is not None:
            return get_value(self.flat, path)
        data = self.train.model_dump()
        return _locate(data, path.split("."), path)[0][0][_leaf(path)]

    def paths(self) -> list[str]:
        """Every scalar parameter path of this configuration."""
        return parameter_paths(self.flat) if self.flat is not None else train_paths(self.train)

    def to_toml(self, comments: bool = True) -> str:
        if self.flat is not None:
            return config_to_toml(self.flat, comments)
        return tomli_w.dumps(self.train.model_dump(exclude_none=True))

    @classmethod
    def from_flat(cls, flat: HerringboneConfig) -> "RunConfig":
        from .flat import flat_to_train

        return cls(flat_to_train(flat), flat)


_WARNED: set[str] = set()


def _warn_specific_load(spec, flat: bool) -> None:
    """Log, once per train and process, where a mesh's specific load lies outside ISO 6336-1 method B's range
    (every command that builds the train shows it; geometry warnings are logged where they arise). A study
    that varies the load builds the train at many loads: the later values go to the debug log, not the console."""
    import logging

    from ..model.stiffness_report import model_warnings

    from .flat import flat_message

    log = logging.getLogger("herringbone.model.iso6336")
    for w in model_warnings(spec):
        if w.quantity != "specific_load":
            continue
        text = flat_message(str(w)) if flat else str(w)
        first = spec.name not in _WARNED
        _WARNED.add(spec.name)
        if first:
            log.warning("train '%s': %s (shown once per train)", spec.name, text)
        else:
            log.debug("train '%s': %s", spec.name, text)


def as_run_config(config) -> RunConfig:
    """A :class:`RunConfig` from a RunConfig, a flat configuration, a train, or a built-in name or file path."""
    if isinstance(config, RunConfig):
        return config
    if isinstance(config, (str, Path)):
        return load_run(config)
    if isinstance(config, HerringboneConfig):
        return RunConfig.from_flat(config)
    if isinstance(config, TrainConfig):
        return RunConfig(config)
    raise TypeError(f"config must be a RunConfig, HerringboneConfig, TrainConfig, a built-in name or a file path, "
                    f"got {type(config).__name__}")


def is_train_data(data: dict) -> bool:
    """A train file has an array of ``[[shafts]]`` tables (the flat format has ``[shafts.pinion]``) and ``[[meshes]]``
    or bearing tables, or an array of ``[[planetary]]`` stages."""
    if isinstance(data.get("planetary"), list):
        return True
    return isinstance(data.get("shafts"), list) and all(isinstance(x, dict) for x in data["shafts"])


def load_run(path_or_name: str | Path, overrides: dict[str, Any] | None = None) -> RunConfig:
    """Read a built-in name or a TOML file of either format, then apply ``overrides`` ({path: value})."""
    name = str(path_or_name)
    if name in BUILTIN_CONFIGS and not Path(name).exists():
        run = RunConfig.from_flat(load_config(name))
    elif name in PRESETS and not Path(name).exists():
        run = RunConfig(load_train(name))
    else:
        path = Path(path_or_name)
        if not path.exists() and not path.is_symlink():
            raise ConfigError([f"'{short_repr(name)[1:-1]}' does not exist (give a TOML file or a built-in name: "
                               f"{', '.join(builtin_names())})"], name)
        text = _read_text(path)
        try:
            data = tomllib.loads(text)
        except (tomllib.TOMLDecodeError, RecursionError):
            data = {}  # load_config reports it in its words
        if is_train_data(data):
            data.setdefault("name", path.stem)
            run = RunConfig(parse_train(data, str(path)))
        else:
            run = RunConfig.from_flat(load_config(path))
    return run.with_values(overrides) if overrides else run


# --------------------------------------------------------------------------- train paths
def _leaf(path: str) -> str:
    return path.rsplit(".", 1)[-1]


def _locate(data: dict, keys: list[str], path: str) -> list[tuple[dict, str]]:
    """The dicts holding the leaf of ``path`` (several for a ``*`` wildcard), as (parent, leaf key)."""
    nodes = [data]
    for k, key in enumerate(keys[:-1]):
        nxt = []
        for node in nodes:
            if isinstance(node, list):
                hits = node if key == "*" else [e for e in node if isinstance(e, dict) and e.get("name") == key]
                if not hits:
                    names = [e.get("name") for e in node if isinstance(e, dict)]
                    raise ConfigError([f"'{short_repr(path)[1:-1]}': no element named '{key}' in "
                                       f"{'.'.join(keys[:k]) or 'the train'} (names: {', '.join(map(str, names))})"],
                                      "parameter path")
                nxt.extend(hits)
            elif isinstance(node, dict) and key in node and isinstance(node[key], (dict, list)):
                nxt.append(node[key])
            else:
                raise ConfigError([_unknown(path)], "parameter path")
        nodes = nxt
    leaf = keys[-1]
    out = []
    for node in nodes:
        if not isinstance(node, dict) or leaf not in node:
            raise ConfigError([_unknown(path)], "parameter path")
        out.append((node, leaf))
    return out


def train_paths(train: TrainConfig) -> list[str]:
    """Every scalar parameter path of a train, elements by name."""
    out: list[str] = []

    def walk(node, prefix: str) -> None:
        if isinstance(node, dict):
            for k, v in node.items():
                if k == "name" and prefix:
                    continue
                walk(v, f"{prefix}{k}.")
        elif isinstance(node, list) and node and all(isinstance(e, dict) and "name" in e for e in node):
            for e in node:
                walk(e, f"{prefix}{e['name']}.")
        else:
            out.append(prefix[:-1])

    walk(train.model_dump(), "")
    return out


def _unknown(path: str, train: TrainConfig | None = None) -> str:
    close = difflib.get_close_matches(path, train_paths(train), n=3, cutoff=0.5) if train is not None else []
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    return f"'{short_repr(path)[1:-1]}' is not a parameter of this train{hint}"


def train_with_values(train: TrainConfig, values: dict[str, Any]) -> TrainConfig:
    """A copy of ``train`` with the parameters at ``values``' paths replaced, validated as a file is.

    A path names the element: ``meshes.main.damping_ratio``; ``*`` stands for every element of a
    table (``ball_bearings.*.clearance_um``). A table given for a section is merged into it.
    """
    data = copy.deepcopy(train.model_dump())
    for path, value in values.items():
        path = str(path)
        try:
            spots = _locate(data, path.split("."), path)
        except ConfigError:
            raise ConfigError([_unknown(path, train)], "parameter path") from None
        for node, leaf in spots:
            if isinstance(node[leaf], dict) and isinstance(value, dict):
                node[leaf] = {**node[leaf], **value}
            else:
                node[leaf] = value
            if path in _ALTERNATIVES and value is not None and not any(
                    p.endswith(_ALTERNATIVES[path]) for p in values):
                node[_ALTERNATIVES[path]] = None
    return parse_train(data, "configuration")
