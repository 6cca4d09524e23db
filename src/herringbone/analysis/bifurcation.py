"""Bifurcation (orbit) diagrams: Poincaré points and statistics versus any parameter, for any System.

A sweep integrates many parameter points at once through the system's compiled kernel and keeps
only what it needs: the stroboscopic (Poincaré) samples of chosen observables and their running
statistics (min, max, mean, rms over finely spaced samples), never whole trajectories.

Continuation. Each direction (``"up"``: increasing values, ``"down"``: decreasing) is by default
one chain over the whole range: every value starts from the state its neighbour reached, so
hysteresis and coexisting attractors show as differences between the two directions, and only the
first value of a chain starts cold (from ``initial``). All chains of all directions are integrated
together, as one batch of the kernel. ``lanes=k`` splits each direction into k contiguous
segments started independently (a speed option: more points per kernel call, but the state is not
carried across a segment start, so a hysteresis loop that crosses one is lost); a point that
diverges also restarts its chain cold at the next value. Every cold start is flagged
(:attr:`SweepData.cold_start`).

Early-ending transients. A continued point starts close to its attractor, so its transient ends as
soon as its stroboscopic points have settled onto a period-n orbit
(:func:`herringbone.analysis.settle.settled_period`, tested every ``settle_block`` periods);
``transient_periods`` is the maximum, and the whole transient of a point that does not settle
(quasi-periodic, chaotic). ``early_end="continued"`` (default) tests continued points only, so a
cold start is integrated exactly as a single simulation of ``transient_periods`` would be;
``"all"`` tests cold starts too; ``"none"`` is the fixed transient. The periods used are kept
(:attr:`SweepData.transient_used`).

Schedule. Time is one global clock of excitation periods shared by every point of the batch (the
kernel evaluates the excitation once for all points), advanced in blocks of ``settle_block``
periods. When a point's transient ends, it records its ``recorded_periods`` while the next value of
its chain starts, at the next block boundary, from its state there (on its attractor): so the
recording of one value overlaps the transient of the next, and the batch holds several values of a
chain at once. A point's arithmetic depends only on its own chain (its value, its starting state and
time), never on the other points of the batch, so the results of a chain are bit-identical however
many chains, directions or lanes run beside it.

The motion classes and Lyapunov exponents of all values are computed once at the end, by the
per-point pipeline's :func:`~herringbone.analysis.pipeline.classify_points` and
:func:`~herringbone.analysis.pipeline.lyapunov_points`; the records of each value are reduced by a
:class:`~herringbone.analysis.pipeline.Collector`.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import SimulationDiverged
from ..integrate.fixed_step import ProgressCallback, DeferredInterrupt
from ..systems.base import System
from .classify import MotionClass
from .pipeline import Collector, PipelineSettings, classify_points, forcing_frequencies, lyapunov_points
from .multifrequency import modulation_frequencies
from .settle import MODULATED_MAX_PERIOD, modulated_window, settled_modulated, settled_period
from .spectra import spectrum_waterfall

__all__ = ["SweepData", "sweep", "sweep_directions", "lane_segments", "EARLY_END"]

log = logging.getLogger(__name__)

#: Periods of a Lyapunov exponent estimate, by default.
LYAPUNOV_PERIODS = 200

#: Which points' transients may end early.
EARLY_END = ("continued", "all", "none")


@dataclass(frozen=True)
class SweepData:
    """Raw result of one direction of a sweep, in the order of ``values``.

    Attributes
    ----------
    values : ndarray (N,)
    poincare : dict name -> ndarray (N, n_recorded)
        Stroboscopic samples of each observable (at psi = 2 pi k).
    stats : dict name -> dict of ndarray (N,)
        ``min``, ``max``, ``mean``, ``rms`` over all samples of the recorded periods.
    final_state : ndarray (n_state, N)
        State at the end of each value's recorded periods.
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
    cold_start : ndarray (N,) bool or None
        The value started from ``initial`` (a chain's first value, or after a divergence), not from
        its neighbour's state.
    transient_used : ndarray (N,) int or None
        Transient periods integrated (-1: not reached).
    settled : ndarray (N,) int or None
        Period n onto which the transient was found settled (0: it ran to the maximum).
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
    cold_start: np.ndarray | None = None
    transient_used: np.ndarray | None = None
    settled: np.ndarray | None = None

    def take(self, part: slice, values: np.ndarray) -> "SweepData":
        """The values ``part`` (a slice of the value axis) of this sweep, labelled ``values`` (the points of one
        of several sweeps integrated as one, :func:`herringbone.results.bifurcation.bifurcations`)."""
        def cut(a):
            return None if a is None else a[part]

        return replace(self, values=np.asarray(values, dtype=float), poincare={k: v[part] for k, v in self.poincare.items()},
                       stats={k: {s: a[part] for s, a in d.items()} for k, d in self.stats.items()},
                       final_state=self.final_state[:, part], diverged=self.diverged[part], motion=self.motion[part],
                       lyapunov=cut(self.lyapunov), lyapunov_error=cut(self.lyapunov_error),
                       spectra=None if self.spectra is None else {k: v[part] for k, v in self.spectra.items()},
                       completed=cut(self.completed), cold_start=cut(self.cold_start),
                       transient_used=cut(self.transient_used), settled=cut(self.settled))

    @property
    def labels(self) -> list[str]:
        return [m.label for m in self.motion]


def lane_segments(n: int, lanes: int, direction: str) -> list[np.ndarray]:
    """The value indices of each chain of one direction: ``lanes`` contiguous segments of range(n), in
    sweep order (increasing for ``"up"``, decreasing for ``"down"``)."""
    if direction not in ("up", "down"):
        raise ValueError(f"direction = {direction!r} must be 'up' or 'down'")
    if lanes < 1:
        raise ValueError(f"lanes = {lanes} must be >= 1")
    segments = np.array_split(np.arange(n), min(lanes, n))
    return [s[::-1] if direction == "down" else s for s in segments]


@dataclass(frozen=True)
class _Plan:
    """What every point of a sweep shares."""

    settings: PipelineSettings
    early_end: str
    rtol: float
    rtol_modulated: float
    block: int
    names: tuple | None
    classify_on: str | None
    spectrum_of: tuple
    spectrum_periods: int
    spectrum_bins: int


class _Run:
    """The arrays of one direction, filled as its values finish."""

    def __init__(self, direction: str, n: int):
        self.direction = direction
        self.poincare: dict[str, np.ndarray] = {}
        self.stats: dict[str, dict] = {}
        self.spectra: dict[str, np.ndarray] = {}
        self.final: np.ndarray | None = None
        self.diverged = np.zeros(n, dtype=bool)
        self.completed = np.zeros(n, dtype=bool)
        self.cold = np.zeros(n, dtype=bool)
        self.transient = np.full(n, -1, dtype=np.int64)
        self.settled = np.zeros(n, dtype=np.int64)


@dataclass(eq=False)
class _Job:
    """One value of one chain while it is integrated."""

    run: int
    chain: np.ndarray
    pos: int
    start: int  # global period at which its transient began
    y: np.ndarray  # (n_state,)
    cold: bool
    test: bool  # its transient may end early
    rec_start: int | None = None  # global period at which its recording began
    history: list = field(default_factory=list)
    collector: Collector | None = None
    nus: np.ndarray | None = None  # its modulating frequencies (cycles per excitation period), once known

    @property
    def index(self) -> int:
        return int(self.chain[self.pos])


class _Engine:
    """The block loop of :func:`sweep_directions` (see the module docstring)."""

    def __init__(self, build, vals, plan: _Plan, runs: list[_Run], chains, initial, observe, progress, total, f_max):
        self.build, self.vals, self.plan, self.runs, self.chains = build, vals, plan, runs, chains
        self.initial, self.observe, self.progress, self.total = initial, observe, progress, total
        self.keys: list[str] | None = None
        self.done = 0
        self.first_divergence: int | None = None
        self.f_max = f_max

    # ------------------------------------------------------------------ jobs
    def start(self, run: int, chain: np.ndarray, pos: int, period: int, y: np.ndarray | None) -> _Job:
        i = int(chain[pos])
        cold = y is None
        if cold:
            y = np.asarray(self.initial(self.build(self.vals[[i]])), dtype=float)[:, 0]
        self.runs[run].cold[i] = cold
        test = self.plan.early_end == "all" or (self.plan.early_end == "continued" and not cold)
        return _Job(run=run, chain=chain, pos=pos, start=period, y=np.array(y, dtype=float), cold=cold, test=test)

    def successor(self, job: _Job, period: int, y: np.ndarray | None) -> list[_Job]:
        if job.pos + 1 >= len(job.chain):
            return []
        return [self.start(job.run, job.chain, job.pos + 1, period, y)]

    # ------------------------------------------------------------------ the loop
    def run(self) -> bool:
        """Integrate every chain to its end; True if interrupted (Ctrl-C)."""
        st = self.plan.settings
        jobs = [self.start(r, c, 0, 0, None) for r, c in self.chains]
        period, cached = 0, (None, None)
        try:
            with DeferredInterrupt() as sigint:
                while jobs and not sigint.requested:
                    ids = tuple(j.index for j in jobs)
                    if cached[0] != ids:
                        cached = (ids, self.build(self.vals[list(ids)]))
                    jobs = self.block(cached[1], jobs, period)
                    period += self.plan.block
                    if self.progress is not None:
                        self.progress(min(self.done, self.total), self.total)
                interrupted = sigint.requested
        except KeyboardInterrupt:
            interrupted = True
        if interrupted:
            log.warning("sweep interrupted at excitation period %d of the global clock (%d steps each)", period,
                        st.steps_per_period)
        return interrupted

    def block(self, system: System, jobs: list[_Job], period: int) -> list[_Job]:
        """Advance every job by one block from global ``period``; returns the jobs that go on."""
        st, B = self.plan.settings, self.plan.block
        spp, per, every = st.steps_per_period, st.samples_per_period, st.record_every
        P = len(jobs)
        y = np.ascontiguousarray(np.stack([j.y for j in jobs], axis=1))
        n_rec = B * per
        out = np.full((n_rec, system.n_state, P), np.nan)
        diverged = np.full(P, -1, dtype=np.int64)
        system.advance(y, period * spp, B * spp, spp, out, 0, every, diverged)
        psi = (period * spp + every * np.arange(1, n_rec + 1)) * (2.0 * np.pi / spp)
        recording = np.array([self.records_in(j, period + B) for j in jobs])
        if any(j.test and j.nus is None for j in jobs):
            forcing = forcing_frequencies(system)
            for p, j in enumerate(jobs):
                if j.nus is None:
                    j.nus = modulation_frequencies(forcing[p])
        obs = system.observe(psi, out) if self.observe is None else self.observe(system, psi, out, full=recording)
        if self.keys is None:
            self.keys = [self.plan.classify_on] if self.plan.classify_on else list(self.plan.names or obs)
        names = list(self.plan.names or obs)
        stacked = np.stack([obs[k] for k in names], axis=1) if recording.any() else None  # (N, K, P)
        going = []
        for p, job in enumerate(jobs):
            job.y = np.ascontiguousarray(y[:, p])
            going.extend(self.job_block(job, p, period, psi, obs, (names, stacked), out, int(diverged[p]), system))
        return going

    def records_in(self, job: _Job, end: int) -> bool:
        """Whether ``job`` records in the block ending at global period ``end`` (its observables beyond the
        settling test's are needed)."""
        if job.rec_start is not None:
            return job.rec_start < end
        return job.start + self.plan.settings.transient_periods < end

    def job_block(self, job: _Job, p: int, period: int, psi, obs, stacked, out, diverged_at: int,
                  system) -> list[_Job]:
        st, plan = self.plan.settings, self.plan
        B, per, T, R = plan.block, st.samples_per_period, st.transient_periods, st.recorded_periods
        end = period + B
        run, i = self.runs[job.run], job.index
        if diverged_at >= 0:
            run.diverged[i] = run.completed[i] = True
            if run.transient[i] < 0:
                run.transient[i] = min(end, job.start + T) - job.start
            if self.first_divergence is None or diverged_at < self.first_divergence:
                self.first_divergence = diverged_at
            self.done += job.start + T + R - period
            return self.successor(job, end, None) if job.rec_start is None else []
        new: list[_Job] = []
        if job.rec_start is None:  # in its transient
            t_end = job.start + T
            if job.test:
                stop = min(end, t_end)
                strobe = np.stack([obs[k][per - 1:(stop - period) * per:per, p] for k in self.keys], axis=1)
                job.history.append(strobe)
                keep = 2 * B + st.max_period
                if job.nus is not None and job.nus.size:
                    keep = max(keep, 3 * modulated_window(job.nus, min(st.max_period, MODULATED_MAX_PERIOD)))
                hist = np.concatenate(job.history)[-keep:]
                job.history = [hist]
            if t_end <= end:
                job.rec_start = t_end
            elif job.test:
                span = max(float(np.ptp(obs[k][:, p])) for k in self.keys)
                n = settled_period(job.history[0], span, rtol=plan.rtol, block=B, max_period=st.max_period)
                if not n and job.nus is not None and job.nus.size:
                    n = settled_modulated(job.history[0], span, job.nus, rtol=plan.rtol_modulated,
                                          max_period=st.max_period)
                if n:
                    job.rec_start = end
                    run.settled[i] = n
                    self.done += t_end - end
            if job.rec_start is not None:
                run.transient[i] = job.rec_start - job.start
                job.history = []
                job.collector = Collector(lambda _psi, Y: Y, per, plan.names, spectrum_of=plan.spectrum_of,
                                          spectrum_periods=plan.spectrum_periods)
                new = self.successor(job, end, job.y)
        if job.rec_start is None:
            self.done += B
            return [job]
        a, b = max(period, job.rec_start), min(end, job.rec_start + R)
        self.done += (end - period) if job.rec_start <= period else (b - period)
        if b > a:
            sl = slice((a - period) * per, (b - period) * per)
            names, values = stacked
            job.collector.feed(psi[sl], names, values[sl, :, p:p + 1],
                               {k: obs[k][sl, p:p + 1] for k in job.collector.spectrum_of})
        if job.rec_start + R > end:
            return [job, *new]
        self.finish(job, out[(b - period) * per - 1, :, p], system.period[p] if np.ndim(system.period) else
                    system.period)
        return new

    def finish(self, job: _Job, final: np.ndarray, period_length: float) -> None:
        """Store a value whose recording is complete."""
        run, i, plan = self.runs[job.run], job.index, self.plan
        N = len(self.vals)
        col = job.collector
        pc, stt = col.poincare(), col.stats()
        if run.final is None:
            run.final = np.full((len(final), N), np.nan)
        run.final[:, i] = final
        for name, v in pc.items():
            if name not in run.poincare:
                run.poincare[name] = np.full((N, v.shape[1]), np.nan)
                run.stats[name] = {k: np.full(N, np.nan) for k in stt[name]}
            run.poincare[name][i] = v[0]
            for k, a in stt[name].items():
                run.stats[name][k][i] = a[0]
        for name in col.spectrum_of:
            amp = run.spectra.setdefault(name, np.full((N, plan.spectrum_bins), np.nan))
            sig = col.tail.get(name)
            if sig is not None and np.all(np.isfinite(sig)):
                dt = np.array([period_length / plan.settings.samples_per_period])
                wf = spectrum_waterfall(self.vals[[i]], sig.T, dt, self.f_max, n_freq=plan.spectrum_bins)
                amp[i] = wf.amplitude[0]
        run.completed[i] = True
        job.collector = None


def sweep_directions(
    build: Callable[[np.ndarray], System],
    values: Sequence[float],
    *,
    initial: Callable[[System], np.ndarray],
    steps_per_period: int,
    transient_periods: int,
    recorded_periods: int,
    directions: Sequence[str] = ("up", "down"),
    samples_per_period: int = 32,
    observables: Sequence[str] | None = None,
    classify_on: str | None = None,
    lanes: int = 1,
    early_end: str = "continued",
    settle_rtol: float = 1e-6,
    settle_rtol_modulated: float = 1e-3,
    settle_block: int = 8,
    lyapunov: bool = False,
    lyapunov_periods: int = LYAPUNOV_PERIODS,
    max_period: int = 16,
    rtol: float = 1e-4,
    spectrum_of: Sequence[str] = (),
    spectrum_periods: int = 64,
    spectrum_max_frequency: float | None = None,
    spectrum_bins: int = 512,
    progress: ProgressCallback | None = None,
    observe: Callable[..., dict] | None = None,
) -> list[SweepData]:
    """Sweep a parameter up and/or down with continuation; Poincaré points, statistics and motion classes.

    Parameters
    ----------
    build : callable
        ``build(values_subset) -> System`` with one point per value.
    values : sequence of float
        Parameter values, in increasing order.
    initial : callable
        ``initial(system) -> y0 (n_state, P)``: the cold start of a chain.
    steps_per_period : int
        RK4 steps per excitation period.
    transient_periods : int
        Transient periods of a cold start, and the most any value's transient may take.
    recorded_periods : int
        Periods recorded at every value (>= 1).
    directions : sequence of {"up", "down"}
        Integrated together, one batch.
    samples_per_period : int
        Samples per period for the statistics (must divide ``steps_per_period``); the
        Poincaré sample is the last of each period.
    observables : sequence of str, optional
        Names from ``system.observe`` (or ``observe``); all when None.
    classify_on : str, optional
        Observable whose Poincaré samples decide the motion class and when a transient has settled
        (default: all requested observables together).
    lanes : int
        Chains per direction (contiguous segments, each started cold); 1: one chain over the whole
        range. A speed option: hysteresis is lost at every segment start.
    early_end : {"continued", "all", "none"}
        Points whose transient ends once settled (:mod:`herringbone.analysis.settle`): continued
        points only, every point, or none (fixed transient).
    settle_rtol : float
        Tolerance of the settling test, relative to the attractor's size (> 0).
    settle_rtol_modulated : float
        The same for a point forced at frequencies incommensurate with the excitation (a train's ball-pass
        frequencies), whose motion is at best locked with a modulation
        (:func:`~herringbone.analysis.settle.settled_modulated`; its fit's truncation is about 1e-4 of the
        size, so the default is the classifier's curve tolerance, 1e-3).
    settle_block : int
        Periods per block of the global clock: the settling test runs at the end of every block.
    lyapunov : bool
        Also compute the largest Lyapunov exponent, for the values whose Poincaré samples
        are not periodic (to tell chaos from quasi-periodicity), from their final states.
    spectrum_of : sequence of str
        Observables whose amplitude spectra (over the last ``spectrum_periods`` recorded
        periods) are kept for a waterfall plot, resampled onto ``spectrum_bins`` frequencies in
        [0, ``spectrum_max_frequency``] (cycles per unit time; default: twice the largest
        excitation frequency).
    progress : callable, optional
        ``progress(done, total)`` in point-periods (the total counts full transients).
    observe : callable, optional
        ``observe(system, psi, Y, full=mask) -> {name: (N, P)}`` instead of ``system.observe`` (for a gear
        train: :func:`herringbone.analysis.pipeline.mesh_observables`). ``mask`` (P,) bool marks the points
        that record in the block; the others are in their transient, and of them only the observables of
        the settling test (``classify_on``, or all of ``observables``) are used, so an observer may leave
        the rest NaN there (:func:`herringbone.results.speed_sweep.speed_observables` does).

    Returns
    -------
    list of SweepData
        One per direction, in the order of ``directions``.

    Raises
    ------
    ValueError
        Values not increasing, an unknown direction or ``early_end``, a setting out of range.
    SimulationDiverged
        If every value of a direction diverged (nothing to show). Values that diverge while others
        do not are kept, flagged in ``diverged`` and classified ``"?"``.
    KeyboardInterrupt
        If interrupted before any value finished. Interrupted later, every direction holds the values
        finished so far, with ``interrupted=True`` (and no Lyapunov exponents).
    """
    vals = np.asarray(values, dtype=float)
    if vals.ndim != 1 or len(vals) == 0:
        raise ValueError("values must be a non-empty 1-D sequence")
    if np.any(np.diff(vals) < 0):
        raise ValueError("values must be in increasing order")
    if early_end not in EARLY_END:
        raise ValueError(f"early_end = {early_end!r} must be one of {', '.join(EARLY_END)}")
    if (not settle_rtol > 0 or not settle_rtol_modulated > 0 or settle_block < 1 or recorded_periods < 1
            or transient_periods < 0):
        raise ValueError(f"settle_rtol = {settle_rtol} and settle_rtol_modulated = {settle_rtol_modulated} must be "
                         f"> 0, settle_block = {settle_block} >= 1, "
                         f"recorded_periods = {recorded_periods} >= 1, transient_periods = {transient_periods} >= 0")
    if not directions:
        raise ValueError("directions must name at least one of 'up', 'down'")
    settings = PipelineSettings(steps_per_period, transient_periods, recorded_periods, samples_per_period,
                                lyapunov_periods, max_period, rtol)
    N = len(vals)
    chains = [(r, seg) for r, d in enumerate(directions) for seg in lane_segments(N, lanes, d)]
    f_max = None
    if spectrum_of:
        spectrum_periods = min(spectrum_periods, recorded_periods)
        f_max = spectrum_max_frequency or 2.0 / float(np.min(build(vals[[0, -1]]).period))  # twice the highest f_exc
    plan = _Plan(settings, early_end, settle_rtol, settle_rtol_modulated, settle_block,
                 tuple(observables) if observables else None, classify_on, tuple(spectrum_of), spectrum_periods if spectrum_of else 0, spectrum_bins)
    runs = [_Run(d, N) for d in directions]
    engine = _Engine(build, vals, plan, runs, chains, initial, observe, progress,
                     len(directions) * N * (transient_periods + recorded_periods), f_max)
    interrupted = engine.run()
    if interrupted:
        finished = sum(int(r.completed.sum()) for r in runs)
        log.warning("sweep interrupted: %d of %d values finished", finished, len(runs) * N)
        if not finished:
            raise KeyboardInterrupt
    elif progress is not None:
        progress(engine.total, engine.total)
    for r in runs:
        if not interrupted and not np.any(r.completed & ~r.diverged):
            first = engine.first_divergence
            period = first // steps_per_period + 1 if first is not None else -1
            raise SimulationDiverged(
                f"every one of the {int(r.completed.sum())} parameter values from {vals[0]:.6g} to {vals[-1]:.6g} "
                f"diverged (the first in excitation period {period}) with {steps_per_period} RK4 steps per period: "
                "the step is too large for the system, or the parameter range is unphysical; nothing to show.",
                float("nan"), period)
    return _results(build, vals, runs, settings, plan, lyapunov and not interrupted, interrupted, f_max,
                    engine.keys)


def _results(build, vals, runs: list[_Run], settings, plan: _Plan, lyapunov: bool, interrupted: bool, f_max,
             keys) -> list[SweepData]:
    """Classify every finished value (and compute the Lyapunov exponents of the unsettled ones, all directions
    in one batch) and pack each direction as SweepData."""
    N = len(vals)
    names = list(next((r.poincare for r in runs if r.poincare), {}))
    n_state = next((r.final.shape[0] for r in runs if r.final is not None), 0)
    motions, finals = [], []
    forcing = forcing_frequencies(build(vals))  # (N, k): bearing, other-mesh and load frequencies of every value
    for r in runs:  # a direction with nothing finished still gets every array, all NaN
        for name in names:
            if name not in r.poincare:
                r.poincare[name] = np.full((N, settings.recorded_periods), np.nan)
                r.stats[name] = {k: np.full(N, np.nan) for k in ("min", "max", "mean", "rms")}
        for name in plan.spectrum_of:
            r.spectra.setdefault(name, np.full((N, plan.spectrum_bins), np.nan))
        final = r.final if r.final is not None else np.full((n_state, N), np.nan)
        valid = r.completed & ~r.diverged
        motion = classify_points(r.poincare, r.stats, settings, keys=keys, valid=valid, forcing=forcing)
        for i in np.flatnonzero(~valid):
            motion[i] = MotionClass(kind="unresolved", period=None,
                                    evidence={"diverged": bool(r.diverged[i]), "computed": bool(r.completed[i])})
        motions.append(motion)
        finals.append(final)
    lyap = [(None, None)] * len(runs)
    if lyapunov:
        lyap, interrupted = _lyapunov(build, vals, runs, motions, finals, settings, keys, interrupted, forcing)
    return [SweepData(values=vals, poincare=r.poincare, stats=r.stats, final_state=f, diverged=r.diverged, motion=m,
                      lyapunov=lam, lyapunov_error=err, direction=r.direction,
                      samples_per_period=settings.samples_per_period, spectra=r.spectra or None,
                      spectrum_frequency=None if f_max is None else np.linspace(0.0, f_max, plan.spectrum_bins),
                      completed=r.completed, interrupted=interrupted, cold_start=r.cold, transient_used=r.transient,
                      settled=r.settled)
            for r, m, f, (lam, err) in zip(runs, motions, finals, lyap)]


def _lyapunov(build, vals, runs, motions, finals, settings, keys, interrupted, forcing):
    """Largest exponents of every valid, not periodic value of every direction, as one batch; the motion
    classes of those values are classified again with them (in place; ``forcing`` (N, k) as for the first
    classification)."""
    N = len(vals)
    out = [(np.full(N, np.nan), np.full(N, np.nan)) for _ in runs]
    todo = [(k, i) for k, (r, m) in enumerate(zip(runs, motions)) for i in range(N)
            if r.completed[i] and not r.diverged[i] and m[i].kind != "periodic"]
    if not todo:
        return out, interrupted
    system = build(vals[[i for _, i in todo]])
    y = np.ascontiguousarray(np.stack([finals[k][:, i] for k, i in todo], axis=1))
    try:
        lam, err, _ = lyapunov_points(system, y, np.arange(len(todo)), settings)
    except KeyboardInterrupt:  # keep the finished sweep, without exponents
        log.warning("sweep interrupted while computing Lyapunov exponents: every value is kept, without exponents")
        return out, True
    for k, r in enumerate(runs):
        rows = [j for j, (kk, _) in enumerate(todo) if kk == k]
        if not rows:
            continue
        idx = np.array([todo[j][1] for j in rows])
        out[k][0][idx], out[k][1][idx] = lam[rows], err[rows]
        again = classify_points({n: v[idx] for n, v in r.poincare.items()},
                                {n: {s: a[idx] for s, a in d.items()} for n, d in r.stats.items()}, settings,
                                keys=keys, lyapunov=lam[rows], lyapunov_error=err[rows], forcing=forcing[idx])
        for i, m in zip(idx, again):
            motions[k][i] = m
    return out, interrupted


def sweep(build: Callable[[np.ndarray], System], values: Sequence[float], *, direction: str = "up",
          lyapunov_periods: int = LYAPUNOV_PERIODS, **kwargs) -> SweepData:
    """One direction of :func:`sweep_directions` (same keywords, ``direction`` instead of ``directions``)."""
    return sweep_directions(build, values, directions=(direction,), lyapunov_periods=lyapunov_periods, **kwargs)[0]
