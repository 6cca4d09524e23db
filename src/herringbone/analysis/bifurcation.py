"""Bifurcation (orbit) diagrams: Poincaré points and statistics versus any parameter, for any System.

A sweep integrates many parameter points at once through the system's compiled
kernel and keeps only what it needs: the stroboscopic (Poincaré) samples of chosen
observables and their running statistics (min, max, mean, rms over finely spaced
samples), never whole trajectories.

Continuation: the sorted parameter values are split into ``lanes`` contiguous
segments. All lanes are integrated together, one value of each segment per stage, and
each lane carries its state from one value to the next (up the segment for
``direction="up"``, down for ``"down"``), so hysteresis and coexisting attractors show
as differences between the two sweeps. Each lane starts cold (from ``initial``) at its
segment's first value; more lanes run faster, fewer lanes continue further.

Each stage is one pass of the per-point pipeline of :mod:`herringbone.analysis.pipeline`
(integration streamed into a :class:`~herringbone.analysis.pipeline.Collector`); the motion classes
and Lyapunov exponents of all values are computed once at the end, by the pipeline's
:func:`~herringbone.analysis.pipeline.classify_points` and
:func:`~herringbone.analysis.pipeline.lyapunov_points`.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import SimulationDiverged
from ..integrate.fixed_step import ProgressCallback
from ..systems.base import System
from .classify import MotionClass
from .pipeline import Collector, PipelineSettings, classify_points, integrate_points, lyapunov_points
from .spectra import spectrum_waterfall

__all__ = ["SweepData", "sweep", "lane_schedule"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SweepData:
    """Raw result of :func:`sweep` (one direction), in the order of ``values``.

    Attributes
    ----------
    values : ndarray (N,)
    poincare : dict name -> ndarray (N, n_recorded)
        Stroboscopic samples of each observable (at psi = psi0 + 2 pi k).
    stats : dict name -> dict of ndarray (N,)
        ``min``, ``max``, ``mean``, ``rms`` over all samples of the recorded periods.
    final_state : ndarray (n_state, N)
    diverged : ndarray (N,) bool
    motion : list of MotionClass
    lyapunov : ndarray (N,) or None
        Largest exponent per excitation period (NaN where not computed).
    lyapunov_error : ndarray (N,) or None
    direction : str
    samples_per_period : int
    completed : ndarray (N,) bool or None
        Values whose integration finished (all of them unless interrupted); the others are
        NaN and classified ``"?"``.
    interrupted : bool
        The sweep was stopped by KeyboardInterrupt (Ctrl-C) and holds what was finished.
    """

    values: np.ndarray
    poincare: dict
    stats: dict
    final_state: np.ndarray
    diverged: np.ndarray
    motion: list
    lyapunov: np.ndarray | None
    lyapunov_error: np.ndarray | None
    direction: str
    samples_per_period: int
    spectra: dict | None = None
    spectrum_frequency: np.ndarray | None = None
    completed: np.ndarray | None = None
    interrupted: bool = False

    @property
    def labels(self) -> list[str]:
        return [m.label for m in self.motion]


def lane_schedule(n: int, lanes: int, direction: str) -> list[np.ndarray]:
    """Index of the value each lane integrates at each stage; -1 where a lane is done.

    Returns a list of stages, each an int array of length ``lanes``.
    """
    if direction not in ("up", "down"):
        raise ValueError(f"direction = {direction!r} must be 'up' or 'down'")
    lanes = max(1, min(lanes, n))
    depth = -(-n // lanes)  # stages needed
    lanes = -(-n // depth)  # as few lanes as that many stages need: every stage (nearly) full
    segments = np.array_split(np.arange(n), lanes)
    if direction == "down":
        segments = [s[::-1] for s in segments]
    depth = max(len(s) for s in segments)
    return [np.array([s[k] if k < len(s) else -1 for s in segments]) for k in range(depth)]


def sweep(
    build: Callable[[np.ndarray], System],
    values: Sequence[float],
    *,
    initial: Callable[[System], np.ndarray],
    steps_per_period: int,
    transient_periods: int,
    recorded_periods: int,
    samples_per_period: int = 32,
    observables: Sequence[str] | None = None,
    classify_on: str | None = None,
    direction: str = "up",
    lanes: int = 64,
    lyapunov: bool = False,
    lyapunov_periods: int = 200,
    max_period: int = 16,
    rtol: float = 1e-4,
    spectrum_of: Sequence[str] = (),
    spectrum_periods: int = 64,
    spectrum_max_frequency: float | None = None,
    spectrum_bins: int = 512,
    progress: ProgressCallback | None = None,
    observe: Callable[[System, np.ndarray, np.ndarray], dict] | None = None,
) -> SweepData:
    """Sweep a parameter with continuation and return Poincaré points, statistics and motion classes.

    Parameters
    ----------
    build : callable
        ``build(values_subset) -> System`` with one point per value.
    values : sequence of float
        Parameter values, in increasing order.
    initial : callable
        ``initial(system) -> y0 (n_state, P)`` for the cold start of each lane.
    steps_per_period, transient_periods, recorded_periods : int
        RK4 steps per excitation period and the periods discarded and recorded at every value.
    samples_per_period : int
        Samples per period for the statistics (must divide ``steps_per_period``); the
        Poincaré sample is the last of each period.
    observables : sequence of str, optional
        Names from ``system.observe`` (or ``observe``); all when None.
    classify_on : str, optional
        Observables whose Poincaré samples decide the motion class: this one (default: all
        requested observables together).
    lanes : int
        Contiguous segments integrated in parallel.
    lyapunov : bool
        Also compute the largest Lyapunov exponent, for the values whose Poincaré samples
        are not periodic (to tell chaos from quasi-periodicity), from their final states.
    spectrum_of : sequence of str
        Observables whose amplitude spectra (over the last ``spectrum_periods`` recorded
        periods, an integer number of periods) are kept for a waterfall plot, resampled
        onto ``spectrum_bins`` frequencies in [0, ``spectrum_max_frequency``] (cycles per
        unit time; default: twice the largest excitation frequency).
    observe : callable, optional
        ``observe(system, psi, Y) -> {name: (N, P)}`` instead of ``system.observe`` (for a gear
        train: :func:`herringbone.analysis.pipeline.mesh_observables`).

    Raises
    ------
    SimulationDiverged
        If every value diverged (nothing to show). Values that diverge while others do
        not are kept, flagged in ``diverged`` and classified ``"?"``.
    KeyboardInterrupt
        If interrupted before any stage finished. Interrupted later, the sweep returns
        the stages finished so far with ``interrupted=True`` (and no Lyapunov exponents).
    """
    vals = np.asarray(values, dtype=float)
    if vals.ndim != 1 or len(vals) == 0:
        raise ValueError("values must be a non-empty 1-D sequence")
    if np.any(np.diff(vals) < 0):
        raise ValueError("values must be in increasing order")
    settings = PipelineSettings(steps_per_period, transient_periods, recorded_periods, samples_per_period,
                                lyapunov_periods, max_period, rtol)
    N = len(vals)
    stages = lane_schedule(N, lanes, direction)
    state = None
    poincare: dict[str, np.ndarray] = {}
    stats: dict[str, dict] = {}
    final = None
    diverged = np.zeros(N, dtype=bool)
    spectra: dict[str, np.ndarray] = {}
    f_grid = None
    if spectrum_of:
        spectrum_periods = min(spectrum_periods, recorded_periods)
        if spectrum_max_frequency is None:
            spectrum_max_frequency = 2.0 / float(build(vals[[0, -1]]).period.min())  # twice the highest f_exc
        f_grid = np.linspace(0.0, spectrum_max_frequency, spectrum_bins)
    per_stage = transient_periods + recorded_periods
    total = per_stage * len(stages)
    completed = np.zeros(N, dtype=bool)
    first_divergence = None
    interrupted = False
    try:
        for s, idx in enumerate(stages):
            active = idx >= 0
            ids = idx[active]
            system = build(vals[ids])
            if state is None:
                y = np.ascontiguousarray(initial(system), dtype=float)
                state = np.zeros((system.n_state, len(idx)))
                final = np.zeros((system.n_state, N))
            else:
                y = np.ascontiguousarray(state[:, active])
            view = system.observe if observe is None else (lambda psi, Y, system=system: observe(system, psi, Y))
            col = Collector(view, samples_per_period, observables, spectrum_of=spectrum_of,
                            spectrum_periods=spectrum_periods if spectrum_of else 0)

            def prog(done, _total, s=s):
                if progress is not None:
                    progress(s * per_stage + done, total)

            st = integrate_points(system, y, settings, col, progress=prog)
            if st.interrupted:
                interrupted = True
                break
            pc, stt = col.poincare(), col.stats()
            for name, v in pc.items():
                if name not in poincare:
                    poincare[name] = np.full((N, v.shape[1]), np.nan)
                    stats[name] = {k: np.full(N, np.nan) for k in stt[name]}
                poincare[name][ids] = v
                for k, a in stt[name].items():
                    stats[name][k][ids] = a
            bad = st.diverged_at >= 0
            for name in col.spectrum_of:  # of the points that did not diverge (a spectrum needs finite samples)
                amp = spectra.setdefault(name, np.full((N, spectrum_bins), np.nan))
                if name not in col.tail:  # every lane diverged before recording
                    continue
                sig = col.tail[name].T  # (P, window)
                ok = ~bad & np.all(np.isfinite(sig), axis=1)
                if ok.any():
                    dt = np.broadcast_to(system.period / samples_per_period, ok.shape)[ok]
                    wf = spectrum_waterfall(vals[ids][ok], sig[ok], dt, spectrum_max_frequency, n_freq=spectrum_bins)
                    amp[ids[ok]] = wf.amplitude
            if bad.any() and first_divergence is None:
                first_divergence = int(st.diverged_at[bad].min())
            diverged[ids] = bad
            # a diverged lane restarts cold at its next value
            if bad.any():
                y[:, bad] = initial(system.take(np.flatnonzero(bad)))
            state[:, active] = y
            final[:, ids] = y
            completed[ids] = True
    except KeyboardInterrupt:
        interrupted = True
    if interrupted:
        log.warning("sweep interrupted: %d of %d values finished", int(completed.sum()), N)
        if not completed.any():
            raise KeyboardInterrupt
    if not np.any(completed & ~diverged):
        period = first_divergence // steps_per_period + 1 if first_divergence is not None else -1
        raise SimulationDiverged(
            f"every one of the {int(completed.sum())} parameter values from {vals[0]:.6g} to {vals[-1]:.6g} "
            f"diverged (the first in excitation period {period}) with {steps_per_period} RK4 steps per period: "
            "the step is too large for the system, or the parameter range is unphysical; nothing to show.",
            float("nan"), period)
    for name in poincare:  # values whose stage did not finish keep nothing
        poincare[name][~completed] = np.nan
        for a in stats[name].values():
            a[~completed] = np.nan
    for amp in spectra.values():
        amp[~completed] = np.nan
    lyapunov = lyapunov and not interrupted
    keys = [classify_on] if classify_on else list(poincare)
    valid = completed & ~diverged
    motion: list[MotionClass] = classify_points(poincare, stats, settings, keys=keys, valid=valid)
    for i in np.flatnonzero(~valid):
        motion[i] = MotionClass(kind="unresolved", period=None,
                                evidence={"diverged": bool(diverged[i]), "computed": bool(completed[i])})
    lyap = lerr = None
    if lyapunov:
        lyap, lerr = np.full(N, np.nan), np.full(N, np.nan)
        todo = np.array([i for i, m in enumerate(motion) if m.kind != "periodic" and valid[i]], dtype=int)
        if len(todo):
            system = build(vals[todo])
            try:
                lam, err, _ = lyapunov_points(system, final[:, todo], np.arange(len(todo)), settings)
            except KeyboardInterrupt:  # keep the finished sweep, without exponents
                interrupted = True
                log.warning("sweep interrupted while computing Lyapunov exponents: all %d values are kept, "
                            "without exponents", N)
            else:
                lyap[todo], lerr[todo] = lam, err
                again = classify_points({k: v[todo] for k, v in poincare.items()},
                                        {k: {n: a[todo] for n, a in d.items()} for k, d in stats.items()}, settings,
                                        keys=keys, lyapunov=lam, lyapunov_error=err)
                for i, m in zip(todo, again):
                    motion[i] = m
    return SweepData(values=vals, poincare=poincare, stats=stats, final_state=final, diverged=diverged, motion=motion,
                     lyapunov=lyap, lyapunov_error=lerr, direction=direction, samples_per_period=samples_per_period,
                     spectra=spectra or None, spectrum_frequency=f_grid, completed=completed,
                     interrupted=interrupted)
