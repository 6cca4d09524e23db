"""Study parameters of a gear train: short names for configuration paths, and batch builders.

The paper's parameter studies vary the excitation frequency, torque, mesh damping, backlash,
mean mesh stiffness and bearing damping. Each short name maps to one or more dotted paths of the
configuration, which depend on its format (:class:`~herringbone.config.run.RunConfig`):

=================  =================================  ==============================================
short name         flat configuration (``paper``)     train (``two-stage`` ...): every element
=================  =================================  ==============================================
frequency          excitation.frequency_ratio         excitation.frequency_ratio
torque             load.input_torque_Nm               load.input_torque_Nm
mean_load          load.mean_load                     load.mean_load
mesh_damping       mesh.damping_ratio                 meshes.*.damping_ratio
backlash           mesh.half_backlash_um              meshes.*.half_backlash_um
mesh_stiffness     stiffness.scale                    meshes.*.stiffness_scale
bearing_damping    bearings.A/B.damping_ratio         ball_bearings.*.damping_ratio,
                                                      roller_bearings.*.damping_ratio (those present)
te_amplitude       mesh.te_amplitude_um               meshes.*.te_amplitude_um
=================  =================================  ==============================================

On a planetary stage (``[[planetary]]``) mesh_damping, backlash and te_amplitude set the stage's
``planetary.*.mesh_damping_ratio``, ``half_backlash_um`` and ``te_amplitude_um`` (every sun-planet and
ring-planet mesh), bearing_damping its planet bearings' ``bearing_damping_ratio``.

Any other dotted path of the configuration works too (for a train, an element's name or ``*``
for every element of a table: ``meshes.stage1.damping_ratio``, ``ball_bearings.*.clearance_um``).
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

import numpy as np

from ..config.run import RunConfig, as_run_config
from ..errors import ConfigError

__all__ = ["STUDY_PARAMETERS", "TRAIN_PARAMETERS", "StudyParameter", "resolve_parameter", "configs_for",
           "train_builder", "static_initial", "StaticStarts"]


@dataclass(frozen=True)
class StudyParameter:
    """A parameter of a study: its configuration paths, axis label and unit."""

    name: str
    paths: tuple[str, ...]
    label: str
    unit: str


#: Short names of the flat configuration (the paper's sections).
STUDY_PARAMETERS = {
    "frequency": StudyParameter("frequency", ("excitation.frequency_ratio",), "excitation frequency omega_e", "1"),
    "torque": StudyParameter("torque", ("load.input_torque_Nm",), "input torque T_p", "N m"),
    "mean_load": StudyParameter("mean_load", ("load.mean_load",), "dimensionless mean load f_m", "1"),
    "mesh_damping": StudyParameter("mesh_damping", ("mesh.damping_ratio",), "mesh damping ratio xi_m", "1"),
    "backlash": StudyParameter("backlash", ("mesh.half_backlash_um",), "half backlash b_m", "um"),
    "mesh_stiffness": StudyParameter("mesh_stiffness", ("stiffness.scale",), "mean mesh stiffness / reference", "1"),
    "bearing_damping": StudyParameter(
        "bearing_damping", ("bearings.A.damping_ratio", "bearings.B.damping_ratio"), "bearing damping ratio xi_b", "1"
    ),
    "te_amplitude": StudyParameter("te_amplitude", ("mesh.te_amplitude_um",), "TE amplitude e", "um"),
}

#: The same short names for a train (every mesh, every bearing); bearing_damping keeps the tables present.
TRAIN_PARAMETERS = {
    "frequency": STUDY_PARAMETERS["frequency"],
    "torque": STUDY_PARAMETERS["torque"],
    "mean_load": STUDY_PARAMETERS["mean_load"],
    "mesh_damping": StudyParameter("mesh_damping", ("meshes.*.damping_ratio", "planetary.*.mesh_damping_ratio"),
                                   "mesh damping ratio xi_m", "1"),
    "backlash": StudyParameter("backlash", ("meshes.*.half_backlash_um", "planetary.*.half_backlash_um"),
                               "half backlash b_m", "um"),
    "mesh_stiffness": StudyParameter("mesh_stiffness", ("meshes.*.stiffness_scale",),
                                     "mean mesh stiffness / reference", "1"),
    "bearing_damping": StudyParameter("bearing_damping", ("ball_bearings.*.damping_ratio",
                                                          "roller_bearings.*.damping_ratio",
                                                          "planetary.*.bearing_damping_ratio"),
                                      "bearing damping ratio xi_b", "1"),
    "te_amplitude": StudyParameter("te_amplitude", ("meshes.*.te_amplitude_um", "planetary.*.te_amplitude_um"),
                                   "TE amplitude e", "um"),
}


def _matches(pattern: str, paths: list[str]) -> bool:
    """A path with ``*`` segments (any one element name) matches one of ``paths``."""
    want = pattern.split(".")
    return any(len(p) == len(want) and all(w in ("*", s) for w, s in zip(want, p))
               for p in (q.split(".") for q in paths))


def resolve_parameter(name: str, config=None) -> StudyParameter:
    """A short study name or any dotted path of ``config``, as a :class:`StudyParameter`.

    Parameters
    ----------
    name : str
        A short name (see the module docstring) or a dotted configuration path.
    config : RunConfig, HerringboneConfig or TrainConfig, optional
        The configuration the parameter belongs to (its format decides the paths); default:
        the flat format of the built-in ``paper`` configuration.

    Raises
    ------
    ConfigError
        For an unknown name, with the closest valid names.
    """
    if config is None:
        from ..config import parameter_paths

        table, paths = STUDY_PARAMETERS, parameter_paths()
    else:
        run = as_run_config(config)
        paths = run.paths()
        table = STUDY_PARAMETERS if run.flat is not None else TRAIN_PARAMETERS
    if name in table:
        par = table[name]
        present = tuple(p for p in par.paths if _matches(p, paths))
        if present:
            return par if present == par.paths else StudyParameter(par.name, present, par.label, par.unit)
        raise ConfigError([f"--param '{name}': this configuration has no {', '.join(par.paths)} "
                           "(no element of that kind)"], "parameter")
    if name in paths or ("*" in name and _matches(name, paths)):
        return StudyParameter(name, (name,), name, "")
    close = difflib.get_close_matches(name, list(table) + paths, n=3, cutoff=0.5)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    raise ConfigError([f"--param '{name}' is not a study parameter or configuration path{hint} "
                       f"(short names: {', '.join(table)})"], "parameter")


def configs_for(config, parameter: StudyParameter, values) -> list[RunConfig]:
    """One validated configuration per value (a bad value gives a ConfigError naming the field)."""
    run = as_run_config(config)
    return [run.with_values({p: float(v) for p in parameter.paths}) for v in np.asarray(values, dtype=float)]


def train_builder(config, parameter: StudyParameter):
    """``build(values) -> TrainBatch`` for :func:`herringbone.analysis.bifurcation.sweep`.

    The specs are cached by value; ``build.specs`` is that cache ({value: DynamicsSpec}) and ``build.specs_of(values)``
    the list of the specs of ``values`` (built and cached if new, no batch formed). Every value is validated
    by the configuration (its field's range). Along the excitation frequency alone the specs are the first value's
    :meth:`~herringbone.model.spec.DynamicsSpec.at_excitation` (equal to a spec built from the configuration, to the
    last bit). ``build.initial(system)`` gives the cold starts (:func:`static_initial`) with the static equilibrium
    solved once per distinct static problem of the sweep (:class:`StaticStarts`).
    """
    from ..systems.train_batch import train_batch

    run = as_run_config(config)
    cache: dict[float, object] = {}
    frequency = tuple(parameter.paths) == STUDY_PARAMETERS["frequency"].paths

    def specs_of(values) -> list:
        new = [float(v) for v in values if float(v) not in cache]
        for v, cfg in zip(new, configs_for(run, parameter, new)):
            cache[v] = next(iter(cache.values())).at_excitation(v) if frequency and cache else cfg.spec()
        return [cache[float(v)] for v in values]

    def build(values):
        return train_batch(specs_of(values))

    build.specs, build.specs_of = cache, specs_of
    build.initial = StaticStarts()
    return build


def static_initial(system) -> np.ndarray:
    """Static equilibrium of every point of a TrainBatch, shape (2 n_dof, P): the cold start of a sweep lane."""
    from ..analysis.pipeline import static_start

    return static_start(system.specs)


class StaticStarts:
    """:func:`static_initial` that solves each distinct static problem of a sweep once, over all its calls.

    Specs with the same :func:`~herringbone.systems.train_statics.static_key` (the
    :meth:`~herringbone.model.spec.DynamicsSpec.at_excitation` variants of a frequency sweep whose families have no
    speed-dependent statics, the points of a damping sweep) share one solve, and get the same state as their own
    solve would give, bit for bit.
    """

    def __init__(self):
        self._states: dict[tuple, np.ndarray] = {}

    def __call__(self, system) -> np.ndarray:
        from ..analysis.pipeline import static_start
        from ..systems.train_statics import static_key

        keys = [static_key(s) for s in system.specs]
        todo = {k: s for k, s in zip(keys, system.specs) if k not in self._states}
        if todo:
            solved = static_start(list(todo.values()))
            for j, k in enumerate(todo):
                self._states[k] = solved[:, j].copy()
        return np.ascontiguousarray(np.stack([self._states[k] for k in keys], axis=1))
