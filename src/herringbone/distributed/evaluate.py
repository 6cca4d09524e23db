"""Motion-regime indicators of many operating points at once: the unit of work of a parameter map.

:func:`evaluate_points` integrates a batch of points of one gear train from their static
equilibria (:mod:`herringbone.analysis.pipeline`) and returns, per point, the period of the
stroboscopic map, the motion class, the largest Lyapunov exponent, the contact regime of each
helix, and the mean and RMS of the dynamic mesh force of every helix and the RMS of the force of
every rolling bearing (:func:`map_outputs`). Each point's arithmetic does not depend on which
other points share its batch (the compiled kernel rounds every point identically whatever its
place in a batch, every point starts from its own static equilibrium solved from one shared
guess, observables are evaluated point by point, and the Lyapunov separation direction is the
same for all points), so results are bit-identical however the points are chunked.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..analysis.classify import contact_regime
from ..analysis.pipeline import (Collector, PipelineSettings, ROLLING_FAMILIES, bearing_names,
                                 evaluate_batch, helix_names, mesh_observables, static_start)
from ..config.run import as_run_config
from ..errors import ConfigError
from ..model.elements import FAMILIES, helical_mesh
from ..model.spec import DynamicsSpec

__all__ = ["MapSettings", "evaluate_points", "map_outputs", "REGIME_CODES", "CONTACT_CODES", "configs_on_grid",
           "specs_on_grid"]

#: Motion class codes stored in a map.
REGIME_CODES = {"unresolved": 0, "periodic": 1, "quasi-periodic": 2, "chaotic": 3}
#: Contact regime codes stored in a map.
CONTACT_CODES = {"?": -1, "no separation": 0, "single-sided impacts": 1, "back-side impacts": 2}


def map_outputs(n_helix: int, n_bearing: int) -> dict:
    """Output name -> (trailing shape, dtype, long name, units) of a map of a train with ``n_helix`` helices
    and ``n_bearing`` rolling bearings (trailing dimension ``helix`` or ``bearing``)."""
    return {
        "period": ((), "int16", "period of the stroboscopic map (0: not periodic)", "1"),
        "regime": ((), "int8", "motion class: 0 unresolved, 1 periodic, 2 quasi-periodic, 3 chaotic", "1"),
        "lyapunov": ((), "float64", "largest Lyapunov exponent per excitation period", "1/period"),
        "lyapunov_error": ((), "float64", "standard error of the exponent", "1/period"),
        "contact": ((n_helix,), "int8", "contact regime per helix: 0 no separation, 1 single-sided, "
                                        "2 back-side impacts", "1"),
        "rms_mesh_force": ((n_helix,), "float64", "RMS of the dynamic mesh force per helix", "N"),
        "mean_mesh_force": ((n_helix,), "float64", "mean mesh force per helix", "N"),
        "rms_bearing_force": ((n_bearing,), "float64", "RMS of the dynamic bearing force magnitude per bearing", "N"),
        "diverged": ((), "int8", "1 where the integration diverged", "1"),
    }


@dataclass(frozen=True)
class MapSettings:
    """Integration settings of a map (part of the store's fingerprint)."""

    steps_per_period: int = 128
    transient_periods: int = 300
    recorded_periods: int = 100
    lyapunov_periods: int = 100
    samples_per_period: int = 16

    def __post_init__(self):
        problems = []
        for name, option, lo, hi in _SETTING_BOUNDS:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                problems.append(f"{option} = {v!r} must be an integer in [{lo}, {hi}]")
            elif not lo <= v <= hi:
                problems.append(f"{option} = {v} is outside [{lo}, {hi}]")
        if not problems and self.steps_per_period % self.samples_per_period:
            problems.append(f"--samples-per-period {self.samples_per_period} must divide --steps-per-period "
                            f"{self.steps_per_period}")
        if problems:
            raise ConfigError(problems, "map settings")

    def to_dict(self) -> dict:
        return {k: int(v) for k, v in asdict(self).items()}


#: (field, command-line option, lowest, highest) of every map setting.
_SETTING_BOUNDS = (
    ("steps_per_period", "--steps-per-period", 16, 4096),
    ("transient_periods", "--transient", 0, 1_000_000),
    ("recorded_periods", "--recorded", 4, 1_000_000),
    ("lyapunov_periods", "--lyapunov-periods", 10, 1_000_000),
    ("samples_per_period", "--samples-per-period", 2, 4096),
)


class _Forces:
    """Sums and sums of squares of the mesh force of every helix and the bearing force magnitudes, streamed.

    Points that share their family blocks (the points of one value of a map's other axis,
    :func:`specs_on_grid`) are evaluated together: their records side by side as one sample axis, each
    sample with its point's omega_e (the mesh family's law takes omega per sample), the sums taken per point
    over its own samples, so every point's numbers are those of evaluating it alone.
    """

    def __init__(self, batch):
        self.batch = batch
        spec = batch.specs[0]
        P = batch.size
        self.fm = np.zeros((2, len(helix_names(spec)), P))  # (sum, sumsq), helix, point
        self.fb = np.zeros((2, len(bearing_names(spec)), P))
        self.n = 0
        groups: dict[tuple, list[int]] = {}
        for p, sp in enumerate(batch.specs):
            key = tuple(id(sp.families.get(f)) for f in (helical_mesh.FAMILY, *ROLLING_FAMILIES))
            groups.setdefault(key, []).append(p)
        self.groups = [np.array(g) for g in groups.values()]

    def __call__(self, psi, Y):
        psi = np.asarray(psi, dtype=float)
        N = len(psi)
        n = self.batch.specs[0].n_dof
        for idx in self.groups:
            spec = self.batch.specs[idx[0]]
            G = len(idx)
            q = np.ascontiguousarray(np.moveaxis(Y[:, :n, idx], 0, -1).reshape(n, G * N))  # point-major samples
            v = np.ascontiguousarray(np.moveaxis(Y[:, n:, idx], 0, -1).reshape(n, G * N))
            ps = np.tile(psi, G)
            omega = np.repeat([self.batch.specs[p].omega for p in idx], N)
            f = helical_mesh.observe_dynamic(spec.families[helical_mesh.FAMILY], ps, q, v, omega)["mesh_force"]
            f = f.reshape(-1, G, N)
            self.fm[0][:, idx] += f.sum(axis=-1)
            self.fm[1][:, idx] += (f * f).sum(axis=-1)
            brg = [FAMILIES[fam].observe_dynamic(spec.families[fam], ps, q, v, omega)["bearing_force"]
                   for fam in ROLLING_FAMILIES if fam in spec.families]
            if brg:
                b = np.hypot(*np.moveaxis(np.concatenate(brg, axis=0), 1, 0)).reshape(-1, G, N)  # (n_bearing, G, N)
                self.fb[0][:, idx] += b.sum(axis=-1)
                self.fb[1][:, idx] += (b * b).sum(axis=-1)
        self.n += N

    def mean_rms(self, which: np.ndarray, p: int) -> tuple[np.ndarray, np.ndarray]:
        mean = which[0, :, p] / self.n
        return mean, np.sqrt(np.maximum(which[1, :, p] / self.n - mean**2, 0.0))


def evaluate_points(configs: list, settings: MapSettings, guess: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Regime indicators of every configuration (see :func:`map_outputs`), arrays with leading length len(configs).

    Parameters
    ----------
    configs : list of RunConfig (or HerringboneConfig, TrainConfig, or their DynamicsSpec)
        Points of one train (they share the phase structure of the excitation).
    settings : MapSettings
    guess : ndarray (n_dof,), optional
        The static equilibrium of a reference configuration: it starts every point's static
        solve (the same guess for all points keeps results independent of chunking).
    """
    from ..systems.train_batch import train_batch

    specs = [c if isinstance(c, DynamicsSpec) else as_run_config(c).spec() for c in configs]
    k = len(specs)
    batch = train_batch(specs)
    helices = helix_names(specs[0])
    forces = _Forces(batch)
    col = Collector(lambda psi, Y: mesh_observables(batch, psi, Y), settings.samples_per_period, extra=forces)
    pipe = PipelineSettings(settings.steps_per_period, settings.transient_periods, settings.recorded_periods,
                            settings.samples_per_period, settings.lyapunov_periods)
    run = evaluate_batch(batch, static_start(specs, guess), pipe, col, lyapunov="all")
    if run.interrupted:
        raise KeyboardInterrupt
    poincare, stats = col.poincare(), col.stats()
    outputs = map_outputs(len(helices), len(bearing_names(specs[0])))
    out = {name: np.zeros((k,) + shape, dtype=dtype) for name, (shape, dtype, _, _) in outputs.items()}
    for p, spec in enumerate(specs):
        finite = bool(poincare) and all(np.all(np.isfinite(v[p])) for v in poincare.values())
        bad = run.diverged[p] or not run.lyapunov_ok[p] or not finite
        out["diverged"][p] = int(bad)
        if bad:
            out["period"][p] = 0
            out["regime"][p] = REGIME_CODES["unresolved"]
            out["lyapunov"][p] = out["lyapunov_error"][p] = np.nan
            out["contact"][p] = CONTACT_CODES["?"]
            for name in ("rms_mesh_force", "mean_mesh_force", "rms_bearing_force"):
                out[name][p] = np.nan
            continue
        motion = run.motion[p]
        out["period"][p] = motion.period or 0
        out["regime"][p] = REGIME_CODES[motion.kind]
        out["lyapunov"][p], out["lyapunov_error"][p] = run.lyapunov[p], run.lyapunov_error[p]
        b = spec.families["helical_mesh"].per_point["b"]
        for i, h in enumerate(helices):
            label = str(np.asarray(contact_regime(stats[f"delta.{h}"]["min"][p], stats[f"delta.{h}"]["max"][p], b[i])))
            out["contact"][p, i] = CONTACT_CODES[label]
        scale = spec.scales.force
        mean_f, rms_f = forces.mean_rms(forces.fm, p)
        out["mean_mesh_force"][p], out["rms_mesh_force"][p] = mean_f * scale, rms_f * scale
        out["rms_bearing_force"][p] = forces.mean_rms(forces.fb, p)[1] * scale
    return out


FREQUENCY_PATH = "excitation.frequency_ratio"


def specs_on_grid(config, x_paths, y_paths, xy: np.ndarray) -> list:
    """The DynamicsSpec of every (x, y) pair (rows of ``xy``): as ``[c.spec() for c in configs_on_grid(...)]``, to
    the last bit, but with one configuration and spec build per value of the other axis when one axis is the
    excitation frequency alone (``excitation.frequency_ratio``): the points of that value then differ only in
    omega_e (:meth:`~herringbone.model.spec.DynamicsSpec.at_excitation`). The frequencies are validated by the
    configuration for the smallest and the largest of each value (the field's range check)."""
    run = as_run_config(config)
    xy = np.asarray(xy, dtype=float)
    axes = [tuple(x_paths), tuple(y_paths)]
    if (FREQUENCY_PATH,) not in axes or axes[0] == axes[1] or len(xy) == 0:
        return [c.spec() for c in configs_on_grid(run, x_paths, y_paths, xy)]
    f_col = axes.index((FREQUENCY_PATH,))
    other = axes[1 - f_col]
    base: dict[float, object] = {}
    for v in np.unique(xy[:, 1 - f_col]):
        f = xy[xy[:, 1 - f_col] == v, f_col]
        lo, _ = (run.with_values({**{p: float(v) for p in other}, FREQUENCY_PATH: float(x)})  # both validated
                 for x in (f.min(), f.max()))
        base[float(v)] = lo.spec()
    return [base[float(row[1 - f_col])].at_excitation(float(row[f_col])) for row in xy]


def configs_on_grid(config, x_paths, y_paths, xy: np.ndarray) -> list:
    """One configuration (RunConfig) per (x, y) pair (rows of ``xy``), each path set to its value."""
    run = as_run_config(config)
    out = []
    for xv, yv in np.asarray(xy, dtype=float):
        values = {p: float(xv) for p in x_paths}
        values.update({p: float(yv) for p in y_paths})
        out.append(run.with_values(values))
    return out
