"""Bifurcation diagrams of a gear train versus any parameter, as a labelled dataset.

:func:`bifurcation` sweeps one parameter up and down with continuation
(:func:`herringbone.analysis.bifurcation.sweep`), classifies every steady state (period-n,
quasi-periodic, chaotic; and the contact regime of each helix) and returns a
:class:`BifurcationResult` whose dataset (dims direction, value, helix, sample) holds, for every
helix (coordinate ``helix``, the helix names):

* ``poincare_delta``, ``poincare_ddelta`` (direction, value, helix, sample): stroboscopic samples of
  the dimensionless mesh deflection x = delta/L and of its rate dx/dtau;
* ``delta_min`` ``delta_max`` ``delta_mean`` ``delta_rms`` (and the same of ``ddelta``)
  (direction, value, helix): statistics over every sample of the recorded periods;
* ``contact`` (direction, value, helix): the contact regime;
* ``spectrum_delta`` (direction, value, helix, frequency): spectra for waterfalls (``spectra=True``);

and ``period``, ``regime``, ``diverged``, ``computed``, ``lyapunov``, ``lyapunov_error`` (direction,
value) (the paper's Figs. 17 and 21), with the continuation's own record: ``cold_start`` (1 where a
value started from the static equilibrium rather than from its neighbour's state), ``transient_used``
(transient periods integrated) and ``settled_period`` (the period n onto which an early-ended
transient settled, 0 where it ran to the maximum).

Both directions run together, each by default one chain over the whole range
(:func:`sweep_train`, the driver shared with :func:`herringbone.results.speed_sweep.speed_sweep`).
"""

from __future__ import annotations


import numpy as np
import xarray as xr

from ..analysis.bifurcation import EARLY_END, SweepData, sweep_directions
from ..analysis.classify import contact_regime, format_intervals, regime_intervals
from ..analysis.pipeline import helix_names, mesh_observables, pick_element
from ..config.run import as_run_config
from ..errors import ConfigError, SimulationDiverged
from ..integrate.fixed_step import ProgressCallback
from .base import DatasetResult
from .parameters import resolve_parameter, static_initial, train_builder
from .simulation import steps_needed, suggested_steps_advice

__all__ = ["BifurcationResult", "bifurcation", "bifurcations", "sweep_dataset", "sweep_train"]

#: Observables of a sweep per helix (``delta.<helix>``, ``ddelta.<helix>``).
QUANTITIES = ("delta", "ddelta")


def sweep_train(build, values: np.ndarray, first, *, directions: tuple[str, ...], steps_per_period: int,
                **kwargs) -> tuple[list[SweepData], bool]:
    """Both directions of a gear train's sweep (:func:`~herringbone.analysis.bifurcation.sweep_directions`, one
    batch, cold starts from the static equilibrium), for :func:`bifurcation` and the speed sweep.

    ``first`` is the first value's spec: when every value diverges, the error names the step to try.
    Returns the sweeps (one per direction) and whether Ctrl-C stopped them (then they hold what was finished);
    KeyboardInterrupt propagates when nothing was.
    """
    kwargs.setdefault("settle_block", SETTLE_BLOCK)
    try:
        runs = sweep_directions(build, values, directions=directions, initial=getattr(build, "initial", static_initial),
                                steps_per_period=steps_per_period, **kwargs)
    except SimulationDiverged as e:
        _, needed = steps_needed(first)
        raise SimulationDiverged(f"{e} {suggested_steps_advice(steps_per_period, needed)}", e.time, e.period) from None
    return runs, any(r.interrupted for r in runs)


def sweep_dataset(runs: list[SweepData], helices, half_backlash: np.ndarray) -> xr.Dataset:
    """Stack sweeps (one per direction) of the observables ``delta.<helix>``, ``ddelta.<helix>`` into a dataset
    with dims (direction, value, helix, sample); ``half_backlash`` (value, helix) b/L for the contact regimes."""
    helices = list(helices)
    values = runs[0].values
    n_rec = min(next(iter(r.poincare.values())).shape[1] for r in runs)
    data = {}

    def per_helix(get):  # (direction, value, helix, ...)
        return np.stack([np.stack([get(r, h) for h in helices], axis=1) for r in runs])

    for q in QUANTITIES:
        data[f"poincare_{q}"] = (("direction", "value", "helix", "sample"),
                                 per_helix(lambda r, h: r.poincare[f"{q}.{h}"][:, :n_rec]),
                                 {"long_name": f"stroboscopic samples of {q} (x = delta/L, dx/dtau)", "units": "1"})
        for k in ("min", "max", "mean", "rms"):
            data[f"{q}_{k}"] = (("direction", "value", "helix"), per_helix(lambda r, h: r.stats[f"{q}.{h}"][k]),
                                {"long_name": f"{k} of {q} over the recorded periods", "units": "1"})
    data["period"] = (("direction", "value"), np.stack([[m.period or 0 for m in r.motion] for r in runs]),
                      {"long_name": "period of the stroboscopic map (0: not periodic)"})
    data["regime"] = (("direction", "value"), np.array([r.labels for r in runs], dtype=object).astype(str),
                      {"long_name": "motion class: Pn, QP, chaos or ?"})
    data["modulation"] = (("direction", "value"),
                          np.array([[np.nan if m.modulation is None else m.modulation for m in r.motion] for r in runs],
                                   dtype=float),
                          {"long_name": "amplitude of the bearing (or other incommensurate) modulation of a motion "
                                        "locked to the excitation (Pn+mod; NaN where none)", "units": "1"})
    data["motion_rule"] = (("direction", "value"),
                           np.array([[m.reason if m.kind == "unresolved" else str(m.evidence.get("rule", ""))
                                      for m in r.motion] for r in runs], dtype=object).astype(str),
                           {"long_name": "the rule that decided the motion class (for ?: its reason)"})
    data["diverged"] = (("direction", "value"), np.stack([r.diverged for r in runs]).astype(np.int8))
    data["computed"] = (("direction", "value"),
                        np.stack([np.ones(len(values), bool) if r.completed is None else r.completed
                                  for r in runs]).astype(np.int8),
                        {"long_name": "1 where the value was integrated (0: not reached before an interrupt)"})
    def flags(attr, default, dtype):
        return np.stack([np.full(len(values), default) if getattr(r, attr) is None else getattr(r, attr)
                         for r in runs]).astype(dtype)

    data["cold_start"] = (("direction", "value"), flags("cold_start", 0, np.int8),
                          {"long_name": "1 where the value started cold (from the static equilibrium), not from its "
                                        "neighbour's state: a chain's first value, or after a divergence"})
    data["transient_used"] = (("direction", "value"), flags("transient_used", -1, np.int64),
                              {"long_name": "transient periods integrated (-1: not reached)", "units": "periods"})
    data["settled_period"] = (("direction", "value"), flags("settled", 0, np.int64),
                              {"long_name": "period n onto which the transient settled and ended early "
                                            "(0: it ran to the maximum)"})
    dmin, dmax = data["delta_min"][1], data["delta_max"][1]
    b = np.asarray(half_backlash, dtype=float)[None, :, :]
    data["contact"] = (("direction", "value", "helix"), np.asarray(contact_regime(dmin, dmax, b)).astype(str),
                       {"long_name": "contact regime of each helix"})
    if runs[0].spectra is not None:
        data["spectrum_delta"] = (("direction", "value", "helix", "frequency"),
                                  per_helix(lambda r, h: r.spectra[f"delta.{h}"]),
                                  {"long_name": "amplitude spectrum of delta (waterfall)", "units": "1"})
    if runs[0].lyapunov is not None:
        data["lyapunov"] = (("direction", "value"), np.stack([r.lyapunov for r in runs]),
                            {"long_name": "largest Lyapunov exponent per excitation period", "units": "1/period"})
        data["lyapunov_error"] = (("direction", "value"), np.stack([r.lyapunov_error for r in runs]),
                                  {"units": "1/period"})
    coords = {"direction": [r.direction for r in runs], "value": values, "sample": np.arange(n_rec),
              "helix": ("helix", helices, {"long_name": "helix (element name)"})}
    if runs[0].spectrum_frequency is not None:
        coords["frequency"] = ("frequency", runs[0].spectrum_frequency, {"units": "cycles per unit tau"})
    ds = xr.Dataset(data, coords=coords)
    ds["half_backlash"] = (("value", "helix"), np.asarray(half_backlash, dtype=float),
                           {"long_name": "half backlash b/L", "units": "1"})
    return ds


class BifurcationResult(DatasetResult):
    """A bifurcation sweep: dataset, regime tables and plots."""

    @property
    def parameter(self) -> str:
        return str(self.dataset.attrs["parameter"])

    @property
    def helices(self) -> list[str]:
        return [str(h) for h in self.dataset.helix.values]

    def regimes(self, direction: str = "up", helix=None) -> list:
        """Intervals of equal motion class along the parameter (``helix``, a name or 1-based position:
        also its contact regime)."""
        ds = self.dataset.sel(direction=direction)
        labels = list(ds.regime.values)
        if helix is not None:
            h = pick_element(self.helices, helix)
            labels = [f"{a}, {b}" for a, b in zip(labels, ds.contact.sel(helix=h).values)]
        return regime_intervals(ds.value.values, labels)

    def regime_table(self, direction: str = "up") -> str:
        """The regime intervals as text, like the paper's "omega_e < 0.63 period-1; ..."."""
        return format_intervals(self.regimes(direction), name=self.dataset.attrs.get("symbol", self.parameter), digits=4)

    #: Columns of :meth:`regime_rows`.
    REGIME_COLUMNS = ("from", "to", "regime", "values", "cold starts", "largest Lyapunov exponent per period")

    def regime_rows(self, direction: str = "up") -> list[list]:
        """The regime intervals as table rows (:attr:`REGIME_COLUMNS`): ends (as :meth:`regimes`), label, the
        number of values, the cold starts among them and the largest Lyapunov exponent measured in the interval
        ("" where none was computed)."""
        ds = self.dataset.sel(direction=direction)
        v = ds.value.values
        cold = ds.cold_start.values.astype(bool) if "cold_start" in ds else np.zeros(len(v), bool)
        lam = ds.lyapunov.values if "lyapunov" in ds else np.full(len(v), np.nan)
        rows, i = [], 0
        for iv in self.regimes(direction):
            sel = slice(i, i + iv.n_samples)
            i += iv.n_samples
            finite = lam[sel][np.isfinite(lam[sel])]
            rows.append([f"{iv.start:.4g}", f"{iv.end:.4g}", iv.label, iv.n_samples, int(cold[sel].sum()),
                         f"{finite.max():.3g}" if finite.size else ""])
        return rows

    def cold_starts(self, direction: str = "up") -> np.ndarray:
        """Values of ``direction`` that started cold (from the static equilibrium): hysteresis is not carried
        into them."""
        ds = self.dataset.sel(direction=direction)
        return ds.value.values[ds.cold_start.values.astype(bool)]

    def continuation_summary(self) -> str:
        """One line per direction: cold starts, and the transient periods used (how many ended early)."""
        ds = self.dataset
        lines = []
        for d in ds.direction.values:
            s = ds.sel(direction=d)
            used = s.transient_used.values[s.computed.values.astype(bool)]
            cold = self.cold_starts(str(d))
            where = ", ".join(f"{v:.4g}" for v in cold[:6]) + (", ..." if len(cold) > 6 else "")
            early = int((s.settled_period.values > 0).sum())
            span = f"{used.min()}-{used.max()} (median {int(np.median(used))})" if len(used) else "none"
            lines.append(f"sweep {d}: {len(cold)} cold start{'s' if len(cold) != 1 else ''} (at {where}); "
                         f"transient periods {span}, {early} of {s.sizes['value']} ended early (settled)")
        return "\n".join(lines)

    def hysteresis(self) -> np.ndarray:
        """Values where the up and down sweeps reach different motion classes (coexisting attractors)."""
        ds = self.dataset
        if ds.sizes["direction"] < 2:
            return np.array([])
        up, down = ds.regime.sel(direction="up").values, ds.regime.sel(direction="down").values
        return ds.value.values[up != down]

    def plot_diagram(self, **kwargs):
        """Poincaré samples versus the parameter (the paper's Figs. 17 and 21)."""
        from ..plotting.bifurcation import plot_bifurcation

        return plot_bifurcation(self.dataset, **kwargs)

    def plot_waterfall(self, **kwargs):
        """Spectrum amplitude versus frequency and the parameter (Figs. 16a, 20a)."""
        from ..plotting.bifurcation import plot_waterfall

        return plot_waterfall(self.dataset, **kwargs)

    def plot_spatial(self, **kwargs):
        """Poincaré points in (parameter, x, dx/dtau) space (Figs. 16b, 20b)."""
        from ..plotting.bifurcation import plot_spatial_poincare

        return plot_spatial_poincare(self.dataset, **kwargs)

    def plot_lyapunov(self, **kwargs):
        from ..plotting.bifurcation import plot_lyapunov

        return plot_lyapunov(self.dataset, **kwargs)


def bifurcation(
    config,
    parameter: str,
    values,
    *,
    directions: tuple[str, ...] = ("up", "down"),
    steps_per_period: int | None = None,
    transient_periods: int = 500,
    recorded_periods: int = 300,
    samples_per_period: int = 32,
    lanes: int = 1,
    early_end: str = "continued",
    settle_rtol: float = 1e-6,
    lyapunov: bool = False,
    spectra: bool = False,
    progress: ProgressCallback | None = None,
) -> BifurcationResult:
    """Bifurcation diagram of a gear train versus ``parameter``.

    Parameters
    ----------
    config : RunConfig, HerringboneConfig or TrainConfig
    parameter : str
        A short study name (``frequency``, ``torque``, ``mesh_damping``, ``backlash``,
        ``mesh_stiffness``, ``bearing_damping``, ...) or any dotted path of the configuration
        (see :mod:`herringbone.results.parameters`).
    values : array_like
        Parameter values, increasing.
    directions : tuple of {"up", "down"}
        Integrated together as one batch; each is one chain of continuation over the whole range.
    steps_per_period : int, optional
        Default: the configuration's.
    transient_periods : int
        Discarded excitation periods of a cold start, and the most any value's transient may take.
    recorded_periods : int
        Recorded excitation periods at every value.
    lanes : int
        Chains per direction, started cold independently (a speed option: the state is not carried
        across a chain's start, so hysteresis is lost there; every cold start is flagged in
        ``cold_start``). Default 1: true continuation over the whole range.
    early_end : {"continued", "all", "none"}
        Transients that end once their stroboscopic points have settled onto a period-n orbit:
        continued values only (default; a cold start keeps the full transient), every value, or none
        (fixed transient). See :mod:`herringbone.analysis.settle`.
    settle_rtol : float
        Tolerance of that test, relative to the attractor's size.
    lyapunov : bool
        Compute the largest Lyapunov exponent where the motion is not periodic.
    spectra : bool
        Keep the amplitude spectra of the mesh deflection of every helix (last 64 recorded
        periods) for waterfall plots (the paper's Figs. 16a and 20a).

    Returns
    -------
    BifurcationResult
        After Ctrl-C (KeyboardInterrupt) once some values are finished: what was finished,
        with ``attrs["interrupted"] = 1``, ``attrs["partial"]`` and the variable ``computed``.

    Raises
    ------
    ConfigError
        An unknown parameter, or a value outside its field's range.
    SimulationDiverged
        If every value diverged.
    """
    _check_options(lanes, early_end, settle_rtol, recorded_periods, transient_periods)
    run = as_run_config(config)
    par = resolve_parameter(parameter, run)
    values = np.asarray(values, dtype=float)
    spp = steps_per_period or run.integration.steps_per_period
    opts = dict(directions=directions, transient_periods=transient_periods, recorded_periods=recorded_periods,
                samples_per_period=samples_per_period, lanes=lanes, early_end=early_end, settle_rtol=settle_rtol)
    build = train_builder(run, par)
    first = build(values[:1]).specs[0]  # validates the first value; every later value is validated as it is built
    helices = helix_names(first)
    runs, interrupted = sweep_train(build, values, first, steps_per_period=spp, lyapunov=lyapunov,
                                    observables=[f"{q}.{h}" for q in QUANTITIES for h in helices],
                                    spectrum_of=[f"delta.{h}" for h in helices] if spectra else (),
                                    progress=progress, observe=mesh_observables, **opts)
    return _diagram(run, par, values, build.specs, runs, interrupted, spp, opts)


def bifurcations(config, studies, *, directions: tuple[str, ...] = ("up",), steps_per_period: int | None = None,
                 transient_periods: int = 500, recorded_periods: int = 300, samples_per_period: int = 32,
                 lanes: int = 1, early_end: str = "continued", settle_rtol: float = 1e-6, lyapunov: bool = False,
                 progress: ProgressCallback | None = None) -> list[BifurcationResult]:
    """Several bifurcation diagrams of one configuration, one per ``(parameter, values)`` of ``studies``, with the
    options of :func:`bifurcation` (no spectra); each result equals :func:`bifurcation`'s to the last bit.

    When every value starts cold (``lanes`` at least the number of values of every study, so no state is
    carried from value to value), the values of all studies are integrated as one batch: the kernel's blocks
    of points fill up (a block of 20 points costs about twice as much per point as one of 128,
    benchmarks/README.md). Otherwise the studies run one after the other.
    """
    if not all(lanes >= len(np.atleast_1d(v)) for _, v in studies) or len(studies) < 2:
        return [bifurcation(config, p, v, directions=directions, steps_per_period=steps_per_period,
                            transient_periods=transient_periods, recorded_periods=recorded_periods,
                            samples_per_period=samples_per_period, lanes=lanes, early_end=early_end,
                            settle_rtol=settle_rtol, lyapunov=lyapunov, progress=progress) for p, v in studies]
    from ..systems.train_batch import train_batch
    from .parameters import StaticStarts

    _check_options(lanes, early_end, settle_rtol, recorded_periods, transient_periods)
    run = as_run_config(config)
    pars = [resolve_parameter(p, run) for p, _ in studies]
    vals = [np.asarray(v, dtype=float) for _, v in studies]
    spp = steps_per_period or run.integration.steps_per_period
    builds = [train_builder(run, par) for par in pars]
    firsts = [b.specs_of(v[:1])[0] for b, v in zip(builds, vals)]  # validates each study's first value
    starts = np.cumsum([0] + [len(v) for v in vals])

    def build(index):  # index: positions in the studies' values laid end to end
        index = np.asarray(index, dtype=float).astype(np.int64)
        study = np.searchsorted(starts, index, side="right") - 1
        specs = {}
        for s in np.unique(study):
            at = index[study == s]
            specs.update(zip(at.tolist(), builds[s].specs_of(vals[s][at - starts[s]])))
        return train_batch([specs[i] for i in index.tolist()])

    build.initial = StaticStarts()
    total = int(starts[-1])
    helices = helix_names(firsts[0])
    opts = dict(directions=directions, transient_periods=transient_periods, recorded_periods=recorded_periods,
                samples_per_period=samples_per_period, lanes=total, early_end=early_end, settle_rtol=settle_rtol)
    runs, interrupted = sweep_train(build, np.arange(total, dtype=float), firsts[0], steps_per_period=spp,
                                    lyapunov=lyapunov, observables=[f"{q}.{h}" for q in QUANTITIES for h in helices],
                                    progress=progress, observe=mesh_observables, **opts)
    out = []
    for s, (par, v, b) in enumerate(zip(pars, vals, builds)):
        part = [r.take(slice(starts[s], starts[s + 1]), v) for r in runs]
        for r in part:
            if not interrupted and not np.any(r.completed & ~r.diverged):
                _, needed = steps_needed(firsts[s])
                raise SimulationDiverged(
                    f"every one of the {len(v)} values of {par.name} from {v[0]:.6g} to {v[-1]:.6g} diverged with "
                    f"{spp} RK4 steps per period: nothing to show. {suggested_steps_advice(spp, needed)}",
                    float("nan"), -1)
        out.append(_diagram(run, par, v, b.specs, part, interrupted, spp, {**opts, "lanes": lanes}))
    return out


def _diagram(run, par, values: np.ndarray, specs: dict, runs: list[SweepData], interrupted: bool, spp: int,
             opts: dict) -> BifurcationResult:
    """The BifurcationResult of the sweeps ``runs`` (one per direction) of ``par`` over ``values``; ``specs``
    {value: DynamicsSpec} of the values built, ``opts`` the sweep's options."""
    first = specs[float(values[0])]
    b_first = first.families["helical_mesh"].per_point["b"]
    b = np.stack([specs[float(v)].families["helical_mesh"].per_point["b"] if float(v) in specs
                  else b_first for v in values])  # (value, helix): the backlash may be the swept parameter
    ds = sweep_dataset(runs, helix_names(first), b)
    ds.value.attrs.update({"long_name": par.label, "units": par.unit})
    ds.attrs.update({
        "train": first.name, "parameter": par.name, "paths": ",".join(par.paths),
        "symbol": "omega_e" if par.name == "frequency" else par.name,
        "steps_per_period": spp, "transient_periods": opts["transient_periods"],
        "recorded_periods": opts["recorded_periods"], "samples_per_period": opts["samples_per_period"],
        "lanes": opts["lanes"], "early_end": opts["early_end"], "settle_rtol": opts["settle_rtol"],
        "settle_block": SETTLE_BLOCK, "config_toml": run.to_toml(comments=False),
        "interrupted": int(interrupted), "partial": int(interrupted), "directions_requested": ",".join(opts["directions"]),
    })
    return BifurcationResult(ds)


#: Periods per settling test (the block of the sweep's global clock).
SETTLE_BLOCK = 8


def _check_options(lanes, early_end, settle_rtol, recorded_periods, transient_periods, where="bifurcation") -> None:
    """ConfigError naming every sweep option out of its range."""
    bad = []
    if isinstance(lanes, bool) or not isinstance(lanes, (int, np.integer)) or lanes < 1:
        bad.append(f"lanes = {lanes!r}: must be an integer >= 1 (1: one chain of continuation per direction)")
    if early_end not in EARLY_END:
        bad.append(f"early_end = {early_end!r}: must be one of {', '.join(EARLY_END)}")
    if not (isinstance(settle_rtol, (int, float)) and 0 < settle_rtol < 1):
        bad.append(f"settle_rtol = {settle_rtol!r}: must be in (0, 1)")
    if recorded_periods < 1:
        bad.append(f"recorded_periods = {recorded_periods!r}: must be >= 1")
    if transient_periods < 0:
        bad.append(f"transient_periods = {transient_periods!r}: must be >= 0")
    if bad:
        raise ConfigError(bad, where)
