"""The per-point pipeline of every nonlinear analysis: static start, integrate, strobe, classify, Lyapunov.

A response (:mod:`herringbone.results.response`), a bifurcation sweep
(:mod:`herringbone.analysis.bifurcation`) and a parameter map (:mod:`herringbone.distributed.evaluate`)
all treat a batch of parameter points the same way, and this module is the one place that does it:

1. :func:`static_start` - every point starts from its own static equilibrium (solved from one
   shared guess when one is given, so that a point's start does not depend on its batch);
2. :func:`integrate_points` - the compiled RK4 integration in chunks of whole excitation periods,
   each chunk's records reduced at once by a :class:`Collector` (stroboscopic samples, running
   min / max / mean / rms, optionally every record and a window for spectra), then discarded;
3. :func:`classify_points` - the motion class of every point from its stroboscopic samples, with a
   tolerance relative to the size of the whole attractor (the range of every sample, not of the
   Poincaré cloud, so that a period-1 point with a decaying remnant of the transient is still P1);
4. :func:`lyapunov_points` - the largest Lyapunov exponent of chosen points from their final states,
   after which the classification is repeated with the exponent.

:func:`evaluate_batch` composes the four for a batch integrated once (a response, a map block); a
sweep with continuation integrates stage after stage and runs steps 3 and 4 once at the end.

Every point's arithmetic is independent of the other points of its batch (the compiled kernel
rounds each point identically whatever its place, observables are evaluated point by point, the
Lyapunov separation direction is the same for all points), so results are bit-identical however
points are batched or chunked.

For a gear train (:class:`~herringbone.systems.train_batch.TrainBatch`) the observables are those
of :func:`mesh_observables`: ``delta.<helix>`` and ``ddelta.<helix>`` of every helix.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..integrate.fixed_step import ProgressCallback, run_chunked
from ..model.elements import helical_mesh
from .classify import MotionClass
from .lyapunov import largest_lyapunov
from .multifrequency import classify_multifrequency

__all__ = ["PipelineSettings", "Collector", "PointsRun", "static_start", "mesh_observables", "helix_names",
           "bearing_names", "forcing_frequencies", "dynamic_outputs", "integrate_points", "classify_points",
           "lyapunov_points",
           "evaluate_batch", "pick_element", "ROLLING_FAMILIES"]

log = logging.getLogger(__name__)

#: Families of rolling bearings, in the order their bearings are listed (balls first).
ROLLING_FAMILIES = ("ball_bearing", "roller_bearing")

#: ``observe(psi, Y) -> {name: (N, P)}`` of records Y (N, n_state, P) at phases psi (N,).
Observe = Callable[[np.ndarray, np.ndarray], dict]


@dataclass(frozen=True)
class PipelineSettings:
    """Integration and classification settings of one pass of the pipeline.

    Attributes
    ----------
    steps_per_period : int
        RK4 steps per excitation period.
    transient_periods, recorded_periods : int
        Periods discarded, then recorded.
    samples_per_period : int
        Records kept per period (divides ``steps_per_period``); the stroboscopic sample is the
        last of each period (psi = 2 pi k).
    lyapunov_periods : int
        Periods of the largest-exponent estimate.
    max_period : int
        Largest period called periodic.
    rtol : float
        Relative tolerance of the period detection (times the attractor's size).
    """

    steps_per_period: int
    transient_periods: int
    recorded_periods: int
    samples_per_period: int
    lyapunov_periods: int = 200
    max_period: int = 16
    rtol: float = 1e-4

    def __post_init__(self):
        if self.steps_per_period % self.samples_per_period:
            raise ValueError(f"samples_per_period = {self.samples_per_period} must divide steps_per_period = "
                             f"{self.steps_per_period}")

    @property
    def record_every(self) -> int:
        return self.steps_per_period // self.samples_per_period


# --------------------------------------------------------------------------- the train's observables
def helix_names(spec) -> tuple[str, ...]:
    """Names of the helices of a :class:`~herringbone.model.spec.DynamicsSpec`, in block order."""
    blk = spec.families.get(helical_mesh.FAMILY)
    return tuple(blk.names) if blk is not None else ()


def bearing_names(spec) -> tuple[str, ...]:
    """Names of the rolling bearings of a spec (ball bearings, then roller bearings)."""
    return tuple(n for f in ROLLING_FAMILIES if f in spec.families for n in spec.families[f].names)


def forcing_frequencies(system) -> np.ndarray:
    """Forcing frequencies of every point besides the excitation frequency, cycles per excitation period.

    For a gear train (a system with ``specs``): the ball-pass frequency ``Z |rho|`` of every rolling
    bearing (station and planet bearings) with a rotating cage (``rho`` its cage angle per unit reference-mesh phase, ``Z`` its
    number of rolling elements; with equal elements the bearing force repeats every 1/Z of a cage
    turn, so the cage frequency itself forces only through this harmonic), the frequency ratio of every
    other mesh, and the load fluctuation's frequency ratio when the load fluctuates. Other systems
    (an :class:`~herringbone.systems.ode.ODESystem`): its ``forcing`` attribute if it has one, else none.

    Returns
    -------
    ndarray (P, k)
        k may be 0 (forced at the excitation frequency only).
    """
    specs = getattr(system, "specs", None)
    if specs is None:
        return _rows(getattr(system, "forcing", ()), system.size)
    rows = []
    for spec in specs:
        row = []
        for fam in ROLLING_FAMILIES + ("planet_rolling_bearing",):  # station bearings, then planet bearings
            blk = spec.families.get(fam)
            if blk is not None:
                row += [float(z * abs(r)) for z, r in zip(blk.shared["n_balls"], blk.shared["cage_ratio"]) if r != 0.0]
        blk = spec.families.get(helical_mesh.FAMILY)
        if blk is not None:
            row += [float(r) for r in blk.shared["freq_ratio"] if r != 1.0]
        if np.any(np.asarray(spec.f_fluct) != 0.0):
            row.append(float(spec.fluct_ratio))
        rows.append(row)
    k = max((len(r) for r in rows), default=0)
    return np.array([r + [0.0] * (k - len(r)) for r in rows], dtype=float).reshape(len(rows), k)


def mesh_observables(system, psi: np.ndarray, Y: np.ndarray, full=None) -> dict[str, np.ndarray]:
    """Dynamic deflection ``delta.<helix>`` and its rate ``ddelta.<helix>`` of every helix, each (N, P).

    Dimensionless (per the length scale L, rates per unit tau), from
    :func:`herringbone.model.elements.helical_mesh.dynamic_deflections`, each point with its own omega_e. Points
    that share their mesh block (a frequency sweep's :meth:`~herringbone.model.spec.DynamicsSpec.at_excitation`
    specs) are evaluated in one call, their records side by side on the sample axis: the law is elementwise in the
    samples, so every point gets the numbers of evaluating it alone, to the last bit.
    ``Y`` (N, n_state, P) records at reference-mesh phases ``psi`` (N,).
    ``full`` (the recording mask of :func:`~herringbone.analysis.bifurcation.sweep_directions`'s observers)
    is accepted and ignored: every point gets every observable.
    """
    psi = np.asarray(psi, dtype=float)
    N = len(psi)
    names = helix_names(system.specs[0])
    out = {f"{k}.{h}": np.empty((N, system.size)) for k in ("delta", "ddelta") for h in names}
    groups: dict[int, list[int]] = {}
    for p, spec in enumerate(system.specs):
        groups.setdefault(id(spec.families[helical_mesh.FAMILY]), []).append(p)
    for idx in groups.values():
        spec = system.specs[idx[0]]
        n = spec.n_dof
        rec = Y if len(idx) == system.size else Y[:, :, idx]  # (N, 2 n, G); dynamic_deflections takes the mesh DOFs
        omega = np.array([system.specs[p].omega for p in idx])
        delta, rate = helical_mesh.dynamic_deflections(spec.families[helical_mesh.FAMILY], psi[:, None],
                                                       rec[:, :n].transpose(1, 0, 2), rec[:, n:].transpose(1, 0, 2),
                                                       omega)
        for e, h in enumerate(names):
            out[f"delta.{h}"][:, idx] = delta[e]
            out[f"ddelta.{h}"][:, idx] = rate[e]
    return out


def dynamic_outputs(spec, psi: np.ndarray, q: np.ndarray, v: np.ndarray) -> dict:
    """``{family: {name: array}}`` of one point's records (``q``, ``v`` (n_dof, N)): the spec's
    :meth:`~herringbone.model.spec.DynamicsSpec.observe_dynamic` (``mesh_force`` (n_helix, N),
    ``bearing_force`` (n_bearing, 2, N), dimensionless)."""
    return spec.observe_dynamic(psi, q, v)


def static_start(specs: Sequence, guess: np.ndarray | None = None) -> np.ndarray:
    """Static equilibrium states (q, q' = 0) of every spec, shape (2 n_dof, P).

    ``guess`` (n_dof,) starts every solve (the same guess for all points keeps results
    independent of batching). Specs with the same :func:`~herringbone.systems.train_statics.static_key` (the
    points of a frequency sweep, or of a damping sweep) share one solve (the same state, bit for bit, as their
    own solves). A point whose solve does not converge starts from its best iterate, with a warning.
    """
    from ..systems.train_statics import static_equilibrium, static_key

    states, solved = [], {}
    for k, s in enumerate(specs):
        key = static_key(s)  # one guess for the call: it needs no place in the key
        if key not in solved:
            eq = static_equilibrium(s, q0=guess)
            if not eq.success:
                log.warning("static equilibrium of point %d: %s; it starts from the last iterate", k, eq.message)
            solved[key] = eq.state
        states.append(solved[key])
    return np.ascontiguousarray(np.stack(states, axis=1))


# --------------------------------------------------------------------------- streaming reduction
class Collector:
    """Streams records into stroboscopic samples and running statistics (and optionally keeps them).

    Parameters
    ----------
    observe : callable
        ``observe(psi, Y) -> {name: (N, P)}``.
    samples_per_period : int
    names : sequence of str, optional
        Observables reduced (default: all that ``observe`` returns).
    keep : bool
        Keep every record of every observable (a response's time series).
    spectrum_of : sequence of str
        Observables of which the last ``spectrum_periods`` periods are kept (for spectra).
    extra : callable, optional
        ``extra(psi, Y)``, called with every chunk of records as well (more reductions).
    """

    def __init__(self, observe: Observe, samples_per_period: int, names: Sequence[str] | None = None, *,
                 keep: bool = False, spectrum_of: Sequence[str] = (), spectrum_periods: int = 0,
                 extra: Callable | None = None):
        self.observe, self.spp, self.names, self.keep, self.extra = observe, samples_per_period, names, keep, extra
        self.window = spectrum_periods * samples_per_period
        self.spectrum_of = tuple(spectrum_of) if spectrum_periods else ()
        self.names_fed: list[str] | None = None  # the observables reduced, set by the first chunk
        self.acc_k: dict[str, np.ndarray] | None = None  # running min, max, sum, sum of squares (K, P)
        self.strobe_k: list[np.ndarray] = []
        self.kept_k: list[np.ndarray] = []
        self.psi: list = []
        self.tail: dict[str, np.ndarray] = {}
        self.n = 0

    def __call__(self, psi, Y):
        obs = self.observe(psi, Y)
        names = list(self.names or obs)
        self.feed(psi, names, np.stack([obs[k] for k in names], axis=1), obs)
        if self.extra is not None:
            self.extra(psi, Y)

    def feed(self, psi, names: Sequence[str], values: np.ndarray, obs: dict | None = None) -> None:
        """Reduce the records ``values`` (N, K, P) of the observables ``names`` (K) at phases ``psi`` (N,).

        ``obs`` {name: (N, P)} supplies the observables kept for spectra (default: taken from ``values``)."""
        names = list(names)
        if self.names_fed is None:
            self.names_fed = names
            K, P = values.shape[1], values.shape[2]
            self.acc_k = {"min": np.full((K, P), np.inf), "max": np.full((K, P), -np.inf),
                          "sum": np.zeros((K, P)), "sq": np.zeros((K, P))}
        elif names != self.names_fed:
            raise ValueError(f"observables {names} differ from the first chunk's {self.names_fed}")
        # what is kept is copied: a view would hold the caller's whole array (a sweep feeds every point one
        # column of a block's records, and its recording spans dozens of blocks)
        for name in self.spectrum_of:  # keep only the last `window` samples
            v = obs[name] if obs is not None else values[:, names.index(name)]
            prev = self.tail.get(name)
            joined = v if prev is None else np.concatenate([prev, v], axis=0)
            self.tail[name] = np.array(joined[-self.window:])
        a = self.acc_k
        self.strobe_k.append(np.array(values[self.spp - 1::self.spp]))
        a["min"] = np.minimum(a["min"], values.min(axis=0))
        a["max"] = np.maximum(a["max"], values.max(axis=0))
        a["sum"] += values.sum(axis=0)
        a["sq"] += (values * values).sum(axis=0)
        if self.keep:
            self.kept_k.append(values)
            self.psi.append(np.asarray(psi, dtype=float))
        self.n += len(psi)

    def poincare(self) -> dict[str, np.ndarray]:
        """Name -> stroboscopic samples (P, n_strobe)."""
        if self.names_fed is None:
            return {}
        s = np.concatenate(self.strobe_k, axis=0)
        return {k: s[:, j].T for j, k in enumerate(self.names_fed)}

    def stats(self) -> dict[str, dict]:
        """Name -> {"min", "max", "mean", "rms"} (P,) over every record (rms about the mean)."""
        if self.names_fed is None:
            return {}
        n = max(self.n, 1)
        a = self.acc_k
        mean = a["sum"] / n
        rms = np.sqrt(np.maximum(a["sq"] / n - mean ** 2, 0.0))
        return {k: {"min": a["min"][j], "max": a["max"][j], "mean": mean[j], "rms": rms[j]}
                for j, k in enumerate(self.names_fed)}

    def records(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The kept records: phases (N,) and name -> (N, P) (with ``keep``)."""
        psi = np.concatenate(self.psi) if self.psi else np.zeros(0)
        if not self.kept_k:
            return psi, {}
        kept = np.concatenate(self.kept_k, axis=0)
        return psi, {k: kept[:, j] for j, k in enumerate(self.names_fed)}


def integrate_points(system, y: np.ndarray, settings: PipelineSettings, collector: Collector, *,
                     progress: ProgressCallback | None = None):
    """Integrate ``y`` (n_state, P), advanced in place, feeding the recorded periods to ``collector``.

    Returns the :class:`~herringbone.integrate.fixed_step.RunStatus` (``interrupted`` after Ctrl-C:
    the collector holds the whole periods finished).
    """
    return run_chunked(system, y, steps_per_period=settings.steps_per_period,
                       transient_periods=settings.transient_periods, recorded_periods=settings.recorded_periods,
                       record_every=settings.record_every, on_records=collector, progress=progress)


# --------------------------------------------------------------------------- classification and Lyapunov
def _points(poincare: dict, keys: Sequence[str], p: int) -> np.ndarray:
    return np.stack([poincare[k][p] for k in keys], axis=1)


def classify_points(poincare: dict, stats: dict, settings: PipelineSettings, *, keys: Sequence[str] | None = None,
                    valid: np.ndarray | None = None, lyapunov: np.ndarray | None = None,
                    lyapunov_error: np.ndarray | None = None, evidence: dict | None = None,
                    forcing: np.ndarray | None = None, records: dict | None = None) -> list[MotionClass]:
    """Motion class of every point from its stroboscopic samples of ``keys`` (default: all).

    The period tolerance is ``settings.rtol`` times the attractor's size (the largest range of the
    classified observables over every record) plus 1e-12. Points not ``valid`` (diverged, not
    computed) or with non-finite samples are ``unresolved``, with ``evidence``. ``lyapunov`` and
    ``lyapunov_error`` (P,), per excitation period, where known (NaN elsewhere).

    ``forcing`` (P, k) or (k,): the other forcing frequencies in cycles per excitation period
    (:func:`forcing_frequencies`); where one is not a harmonic of the excitation frequency the point
    is classified by :func:`~herringbone.analysis.multifrequency.classify_multifrequency` (mesh-locked
    period-n with its modulation, quasi-periodic, chaotic), else by
    :func:`~herringbone.analysis.classify.classify_motion` (the single-frequency rules). ``records``
    {name: (M, P)}, ``settings.samples_per_period`` per period over whole periods: finely sampled
    observables; the first of ``keys`` present is used for the spectral-line test.
    """
    keys = list(keys or poincare)
    P = poincare[keys[0]].shape[0]
    span = np.stack([stats[k]["max"] - stats[k]["min"] for k in keys], axis=1)  # (P, n_keys)
    nus = None if forcing is None else _rows(forcing, P)
    rec_key = next((k for k in keys if records and k in records), None)
    out = []
    for p in range(P):
        pts = _points(poincare, keys, p)
        if (valid is not None and not valid[p]) or not np.all(np.isfinite(pts)):
            why = "the point diverged or was not computed" if valid is not None and not valid[p] else \
                "non-finite stroboscopic samples"
            out.append(MotionClass(kind="unresolved", period=None, evidence={"reason": why, **(evidence or {})}))
            continue
        lam = None if lyapunov is None or not np.isfinite(lyapunov[p]) else float(lyapunov[p])
        err = None if lam is None or lyapunov_error is None else float(lyapunov_error[p])
        size = float(span[p].max())
        record = None
        if rec_key is not None:
            r = np.asarray(records[rec_key][:, p], dtype=float)
            whole = r.size - r.size % settings.samples_per_period
            record = r[r.size - whole:] if whole and np.all(np.isfinite(r)) else None
        out.append(classify_multifrequency(pts, () if nus is None else nus[p], lyapunov=lam, lyapunov_error=err,
                                           max_period=settings.max_period, rtol=settings.rtol,
                                           atol=settings.rtol * size + 1e-12, scale=size, record=record,
                                           samples_per_period=settings.samples_per_period))
    return out


def lyapunov_points(system, y: np.ndarray, indices, settings: PipelineSettings):
    """Largest Lyapunov exponents of the points ``indices`` from their states ``y`` (n_state, P).

    Returns
    -------
    lam, err : ndarray (P,)
        Exponent and standard error per excitation period (NaN for the other points).
    ok : ndarray (P,) bool
        False where the separated trajectories diverged (and for the other points).

    KeyboardInterrupt propagates (the caller decides what is kept).
    """
    P = system.size
    lam, err, ok = np.full(P, np.nan), np.full(P, np.nan), np.zeros(P, dtype=bool)
    idx = np.asarray(indices, dtype=int)
    if len(idx) == 0:
        return lam, err, ok
    sub = system if len(idx) == P and np.array_equal(idx, np.arange(P)) else system.take(idx)
    r = largest_lyapunov(sub, np.ascontiguousarray(y[:, idx]), steps_per_period=settings.steps_per_period,
                         periods=settings.lyapunov_periods)
    lam[idx] = r.per_period
    err[idx] = r.error * np.asarray(sub.period)
    ok[idx] = r.success
    return lam, err, ok


@dataclass
class PointsRun:
    """Outcome of :func:`evaluate_batch` for P points.

    Attributes
    ----------
    collector : Collector
        Stroboscopic samples, statistics (and records) of the recorded periods finished.
    status : RunStatus
        Of the integration (``y`` the final states, ``diverged_at``, ``periods_done``, ``interrupted``).
    motion : list of MotionClass
    lyapunov, lyapunov_error : ndarray (P,)
        Per excitation period; NaN where not computed.
    lyapunov_ok : ndarray (P,) bool
        The exponent was computed and its trajectories did not diverge.
    interrupted : bool
        Ctrl-C during the integration or the exponents (then no exponent is kept).
    """

    collector: Collector
    status: object
    motion: list
    lyapunov: np.ndarray
    lyapunov_error: np.ndarray
    lyapunov_ok: np.ndarray
    interrupted: bool

    @property
    def diverged(self) -> np.ndarray:
        return np.asarray(self.status.diverged_at) >= 0


def evaluate_batch(system, y0: np.ndarray, settings: PipelineSettings, collector: Collector, *,
                   keys: Sequence[str] | None = None, lyapunov: str = "unsettled",
                   progress: ProgressCallback | None = None, forcing: np.ndarray | None = None) -> PointsRun:
    """Integrate a batch once, classify every point and compute its largest Lyapunov exponent.

    Parameters
    ----------
    system : System
    y0 : ndarray (n_state, P)
        Initial states (e.g. :func:`static_start`); copied.
    settings : PipelineSettings
    collector : Collector
    keys : sequence of str, optional
        Observables whose stroboscopic samples decide the motion class (default: all collected).
    lyapunov : {"unsettled", "all", "none"}
        The points whose exponent is computed: those not found periodic, every point, or none.
        Integration interrupted (Ctrl-C): none.
    forcing : array_like (P, k) or (k,), optional
        Forcing frequencies besides the excitation, cycles per excitation period (see
        :func:`classify_points`); default :func:`forcing_frequencies` of ``system``.
    """
    if lyapunov not in ("unsettled", "all", "none"):
        raise ValueError(f"lyapunov = {lyapunov!r} must be 'unsettled', 'all' or 'none'")
    y = np.array(y0, dtype=float, order="C")
    st = integrate_points(system, y, settings, collector, progress=progress)
    P = system.size
    nan = np.full(P, np.nan)
    if collector.names_fed is None:  # interrupted, or every point diverged, before any record
        return PointsRun(collector, st, [MotionClass("unresolved", None, {"diverged": True}) for _ in range(P)], nan,
                         nan.copy(), np.zeros(P, bool), st.interrupted)
    poincare, stats = collector.poincare(), collector.stats()
    valid = st.diverged_at < 0
    forcing = forcing_frequencies(system) if forcing is None else forcing
    records = collector.records()[1] if collector.keep else (dict(collector.tail) or None)
    motion = classify_points(poincare, stats, settings, keys=keys, valid=valid, evidence={"diverged": True},
                             forcing=forcing, records=records)
    lam, err, ok = nan, nan.copy(), np.zeros(P, bool)
    interrupted = st.interrupted
    if lyapunov != "none" and not interrupted:
        which = [p for p in range(P) if valid[p] and (lyapunov == "all" or motion[p].kind != "periodic")]
        try:
            lam, err, ok = lyapunov_points(system, y, which, settings)
        except KeyboardInterrupt:
            interrupted = True
            log.warning("interrupted while computing Lyapunov exponents: the points are kept without them")
        else:
            redo = [p for p in which if ok[p] and np.isfinite(lam[p])]
            if redo:
                sub = classify_points({k: v[redo] for k, v in poincare.items()},
                                      {k: {s: a[redo] for s, a in d.items()} for k, d in stats.items()}, settings,
                                      keys=keys, lyapunov=lam[redo], lyapunov_error=err[redo],
                                      forcing=_rows(forcing, P)[redo],
                                      records=None if records is None else {k: v[:, redo] for k, v in records.items()})
                for p, m in zip(redo, sub):
                    motion[p] = m
    return PointsRun(collector, st, motion, lam, err, ok, interrupted)


def _rows(forcing, P: int) -> np.ndarray:
    """``forcing`` (P, k) or (k,) as (P, k)."""
    f = np.asarray(forcing, dtype=float)
    f = f if f.ndim == 2 else f.reshape(1, -1)
    return np.broadcast_to(f, (P, f.shape[1]))


def pick_element(names: Sequence[str], which=None, kind: str = "helix") -> str:
    """The element ``which`` of ``names``: a name, a 1-based position (helix 1, 2 ... as the paper's
    lines 1 and 2), or None for the first.

    Raises
    ------
    ValueError
        Naming the valid names.
    """
    names = [str(n) for n in names]
    if which is None:
        return names[0]
    if isinstance(which, (int, np.integer)) and not isinstance(which, bool) and 1 <= which <= len(names):
        return names[int(which) - 1]
    if str(which) in names:
        return str(which)
    raise ValueError(f"{kind} {which!r} is not one of {', '.join(names)} (or a position 1..{len(names)})")
