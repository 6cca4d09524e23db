"""herringbone: nonlinear dynamics of herringbone gear transmissions (Mo et al. 2023, corrected).

Importing the package loads nothing heavy; the names below are imported on first use::

    import herringbone as hb
    run = hb.load_run("two-stage", {"meshes.*.damping_ratio": 0.1})   # or "paper", or a TOML file
    spec = hb.build_train(run.train)        # the assembled train: DOFs, elements by family, scales
    modes = hb.modal_analysis(spec)
    result = hb.simulate(run)
    result.plot_mesh_response()
"""

from __future__ import annotations

import importlib

__version__ = "0.7.3"

_LAZY = {
    "load_config": "herringbone.config",
    "parse_config": "herringbone.config",
    "with_values": "herringbone.config",
    "config_to_toml": "herringbone.config",
    "HerringboneConfig": "herringbone.config",
    "load_run": "herringbone.config.run",
    "RunConfig": "herringbone.config.run",
    "TrainConfig": "herringbone.config.train",
    "load_train": "herringbone.config.train",
    "parse_train": "herringbone.config.train",
    "flat_to_train": "herringbone.config.flat",
    "build_train": "herringbone.model.train",
    "static_equilibrium": "herringbone.systems.train_statics",
    "modal_analysis": "herringbone.systems.train_statics",
    "train_batch": "herringbone.systems.train_batch",
    "simulate": "herringbone.results.simulation",
    "SimulationResult": "herringbone.results.simulation",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'herringbone' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
