"""Time and memory a run will need, estimated from its size before it starts.

The work of a fixed-step run is counted in *point-steps* (parameter points x excitation
periods x RK4 steps per period); its time is that count over a rate in point-steps per
second, which is

1. ``$HERRINGBONE_STEP_RATE`` if set, else
2. the rate measured by the last run of the same kind on this machine (kept in
   :func:`herringbone.io.state.state_dir` ``/step_rate.json``, recorded by
   :func:`record_rate`), else
3. a default measured on a shared 2-core machine (:data:`DEFAULT_RATES`).

The time is therefore an estimate, stated as one. The memory is counted from the
arrays a run allocates (recorded samples x state size x 8 bytes, with the copies made
while building the labelled dataset), and compared with the memory available now.
"""

from __future__ import annotations

import json
import logging
import os
import time
from dataclasses import dataclass

from ..errors import RunTooLarge

__all__ = ["RunSize", "Plan", "DEFAULT_RATES", "step_rate", "record_rate", "RunClock", "available_memory",
           "check_memory", "format_bytes", "format_seconds", "simulation_size", "response_size", "bifurcation_size", "map_size"]

log = logging.getLogger(__name__)

#: Point-steps per second on one core, measured on a shared 2-core machine and rounded down: the
#: compiled 24-DOF kernel (1.06e6 for one point, 2.1e6 for 8 points, 3.5e6 for 64 points in a batch),
#: and a compiled two-state :class:`~herringbone.systems.ode.ODESystem` (the reduced resonance model,
#: 9.9e6 for a single-lane sweep), and scipy's DOP853 with the NumPy right-hand side (about 700
#: RK4-equivalent point-steps per second for one point of the gear model).
DEFAULT_RATES = {"single": 1.0e6, "batch": 2.0e6, "ode": 5.0e6, "dop853": 500.0}

#: Bytes per recorded sample of the 24-DOF model in :func:`herringbone.results.simulation.simulate`:
#: the kernel's record buffer (48 states), the kept copy and SI conversion (2 x 48), and the
#: labelled dataset (q, qdot, 7 mesh quantities x 2 lines, 8 bearing forces, 2 times = 72 values)
#: held twice while it is written and read back, each value 8 bytes.
SIMULATION_BYTES_PER_RECORD = 8 * (3 * 48 + 2 * 72)

#: Memory above which a run is refused: this fraction of the memory available now.
MEMORY_FRACTION = 0.8


@dataclass(frozen=True)
class RunSize:
    """The size of a requested run.

    Attributes
    ----------
    kind : str
        ``"single"`` (one point) or ``"batch"`` (points integrated together): picks the rate.
    point_steps : int
        Points x periods x RK4 steps per period, summed over every phase of the run.
    memory_bytes : int
        Peak memory of the arrays the run allocates [bytes].
    detail : str
        How ``point_steps`` was counted, for the message.
    reduce : str
        What to change to make the run smaller, for the refusal message.
    parallel : int
        Processes sharing the work, each at the rate (a map's local workers, at most the cores).
    scale : float
        Cost of one point-step relative to the paper's 48-state train (n_state/48): the rates are
        kept for that train, so a larger train takes proportionally longer per step.
    """

    kind: str
    point_steps: int
    memory_bytes: int
    detail: str
    reduce: str
    parallel: int = 1
    scale: float = 1.0

    @property
    def work(self) -> float:
        """Point-steps in units of the 48-state train's (what :func:`record_rate` is given)."""
        return self.point_steps * self.scale

    def seconds(self, rate: float | None = None) -> float:
        """Estimated wall time [s] at ``rate`` point-steps/s per process (default: :func:`step_rate`)."""
        return self.work / ((rate or step_rate(self.kind)) * max(1, self.parallel))

    def describe(self) -> str:
        """One line: the work, the estimated time and the memory."""
        rate = step_rate(self.kind)
        on = f" on each of {self.parallel} workers" if self.parallel > 1 else ""
        what = _KIND_LABEL["dop853"] if self.kind == "dop853" else "RK4 point-steps"
        return (f"estimate: {self.point_steps:.3g} {what} ({self.detail}), about "
                f"{format_seconds(self.seconds(rate))} at {rate:.3g} point-steps/s{on} ({_rate_source(self.kind)}); "
                f"memory about {format_bytes(self.memory_bytes)}")

    def check(self) -> None:
        """Refuse the run (:class:`RunTooLarge`) if it cannot fit in the memory available."""
        check_memory(self.memory_bytes, self.detail, self.reduce)


@dataclass(frozen=True)
class Plan:
    """The runs of a study, made one after another: their total work, estimated time and peak memory.

    Attributes
    ----------
    parts : tuple of RunSize
        The fixed-step runs; their times add up, their memory does not (each run's arrays
        are released before the next starts), so the peak is the largest part's.
    capped_seconds : float
        Time of the parts bounded by their own time limits (e.g. continuation with
        ``max_seconds``), counted at that limit: an upper bound [s].
    capped_detail : str
        What ``capped_seconds`` covers, for the message.
    reduce : str
        What to change to make the study smaller, for the refusal message.
    """

    parts: tuple[RunSize, ...]
    capped_seconds: float = 0.0
    capped_detail: str = ""
    reduce: str = ""

    @property
    def point_steps(self) -> int:
        """Total point-steps of the fixed-step parts."""
        return sum(p.point_steps for p in self.parts)

    @property
    def memory_bytes(self) -> int:
        """Peak memory [bytes]: the largest part's."""
        return max((p.memory_bytes for p in self.parts), default=0)

    def seconds(self) -> float:
        """Estimated wall time [s]: each part at its kind's rate, plus the capped parts at their limits."""
        return sum(p.seconds() for p in self.parts) + self.capped_seconds

    def describe(self) -> str:
        """One line: the work by kind, the estimated time and the peak memory."""
        kinds: dict[str, int] = {}
        for p in self.parts:
            kinds[p.kind] = kinds.get(p.kind, 0) + p.point_steps
        sources = {_rate_source(k) for k in kinds}
        work = " and ".join(
            f"{n:.3g} {_KIND_LABEL.get(k, k)} at {step_rate(k):.3g} point-steps/s"
            + ("" if len(sources) == 1 else f" ({_rate_source(k)})") for k, n in kinds.items())
        if len(sources) == 1:
            work += f" ({sources.pop()})"
        integrate = sum(p.seconds() for p in self.parts)
        runs = f"{len(self.parts)} run{'s' if len(self.parts) != 1 else ''}"
        capped = (f", plus at most {format_seconds(self.capped_seconds)} for {self.capped_detail}"
                  if self.capped_seconds else "")
        return (f"estimate: {runs}, {work}: about {format_seconds(integrate)} of integration{capped}; "
                f"memory about {format_bytes(self.memory_bytes)} (the largest run)")

    def check(self) -> None:
        """Refuse the study (:class:`RunTooLarge`) if its largest run cannot fit in the memory available."""
        if self.parts:
            big = max(self.parts, key=lambda p: p.memory_bytes)
            check_memory(big.memory_bytes, big.detail, self.reduce or big.reduce)


#: How the point-steps of each kind are named in :meth:`Plan.describe`.
_KIND_LABEL = {"single": "RK4 point-steps of single points", "batch": "RK4 point-steps in batches",
               "ode": "RK4 point-steps of the reduced 2-state model",
               "dop853": "RK4-equivalent point-steps of DOP853 (it chooses its own steps)"}


def format_bytes(n: float) -> str:
    """``1536`` -> ``"1.5 KiB"``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1024
    raise AssertionError  # pragma: no cover


def format_seconds(s: float) -> str:
    """``5400`` -> ``"1.5 h"``."""
    if s < 120:
        return f"{s:.2g} s"
    if s < 7200:
        return f"{s / 60:.3g} min"
    if s < 2 * 86400:
        return f"{s / 3600:.3g} h"
    return f"{s / 86400:.3g} days"


def _rate_file():
    from ..io.state import state_dir

    return state_dir() / "step_rate.json"


#: A remembered rate below this fraction of the default is taken as a mismeasurement (a run whose time
#: was mostly compilation or other set-up, recorded before :class:`RunClock` left compilation out) and ignored.
PLAUSIBLE_FRACTION = 0.05


def _plausible(kind: str, rate: float) -> bool:
    return rate >= PLAUSIBLE_FRACTION * DEFAULT_RATES.get(kind, DEFAULT_RATES["single"])


def _measured_rates() -> dict:
    try:
        data = json.loads(_rate_file().read_text())
        return {k: float(v) for k, v in data.items() if float(v) > 0 and _plausible(k, float(v))}
    except (OSError, ValueError, TypeError, AttributeError):
        return {}


def step_rate(kind: str = "single") -> float:
    """Point-steps per second assumed for a run of ``kind`` (see the module docstring for the order)."""
    env = os.environ.get("HERRINGBONE_STEP_RATE")
    if env:
        try:
            value = float(env)
            if value > 0 and value != float("inf"):
                return value
        except ValueError:
            pass
        log.warning("HERRINGBONE_STEP_RATE = %r is not a positive number; ignored", env)
    return _measured_rates().get(kind, DEFAULT_RATES.get(kind, DEFAULT_RATES["single"]))


def _rate_source(kind: str) -> str:
    if os.environ.get("HERRINGBONE_STEP_RATE"):
        return "from HERRINGBONE_STEP_RATE"
    if kind in _measured_rates():
        return "measured by the last run on this machine"
    return "default rate; set HERRINGBONE_STEP_RATE to change"


#: The least work [RK4 point-steps] of a run whose rate is remembered (:func:`record_rate`).
MIN_RECORDED_WORK = 5_000_000


class RunClock:
    """Wall time of a ``with`` block less the time numba spent compiling in it [s] (``seconds``).

    The first run of a kernel (or of a new family set) compiles it for up to a minute or two; counted
    in, it would make the remembered rate, and every later estimate on the machine, wrong by orders
    of magnitude. Compilation is timed by numba's ``numba:compile`` events (the outermost of nested
    compilations).
    """

    def __enter__(self) -> RunClock:
        from numba.core import event

        self._listener = event.TimingListener()
        event.register("numba:compile", self._listener)
        self._t0 = time.perf_counter()
        self.wall = self.compile = 0.0
        return self

    def __exit__(self, *exc) -> bool:
        from numba.core import event

        self.wall = time.perf_counter() - self._t0
        event.unregister("numba:compile", self._listener)
        self.compile = self._listener.duration if self._listener.done else 0.0
        return False

    @property
    def seconds(self) -> float:
        """Wall time without compilation [s]."""
        return max(self.wall - self.compile, 0.0)


def record_rate(kind: str, point_steps: int, seconds: float) -> None:
    """Remember the rate a finished run achieved, for the next estimate. Runs shorter than 2 s, or of fewer
    than :data:`MIN_RECORDED_WORK` point-steps (about a second of integration), are ignored: their time is mostly set-up (compiling, the static
    equilibrium), and one such run would make every later estimate wrong by orders of magnitude; so is a rate
    below :data:`PLAUSIBLE_FRACTION` of the default. Give ``seconds`` without compilation (:class:`RunClock`)."""
    if seconds < 2.0 or point_steps < MIN_RECORDED_WORK or not _plausible(kind, point_steps / seconds):
        return
    rates = _measured_rates()
    rates[kind] = point_steps / seconds
    try:
        from ..io.atomic import write_text

        _rate_file().parent.mkdir(parents=True, exist_ok=True)
        write_text(_rate_file(), json.dumps(rates))
    except Exception as e:  # noqa: BLE001 - a rate that cannot be saved must not fail the run
        log.info("could not save the measured step rate: %s", e)


def available_memory() -> int:
    """Memory available to a new allocation now [bytes] (psutil, else /proc/meminfo, else physical pages)."""
    try:
        import psutil

        return int(psutil.virtual_memory().available)
    except Exception:  # noqa: BLE001 - fall through to the OS
        pass
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def check_memory(needed_bytes: float, what: str, reduce: str) -> None:
    """Raise :class:`RunTooLarge` if ``needed_bytes`` exceeds :data:`MEMORY_FRACTION` of the available memory.

    Parameters
    ----------
    needed_bytes : float
    what : str
        What is being allocated, e.g. ``"6.4e10 records x 48 states"``.
    reduce : str
        How to make the request smaller (option or field names).
    """
    avail = available_memory()
    if needed_bytes > MEMORY_FRACTION * avail:
        raise RunTooLarge(
            f"this run needs about {format_bytes(needed_bytes)} of memory ({what}), and "
            f"{format_bytes(avail)} are available; {reduce}.", int(needed_bytes), avail)


def _record_bytes(n_state: int, n_helices: int, n_bearings: int) -> int:
    """Bytes per recorded sample of a train (see :data:`SIMULATION_BYTES_PER_RECORD` for the paper's 48 states)."""
    values = n_state + 7 * n_helices + 2 * n_bearings + 2
    return 8 * (3 * n_state + 2 * values)


def simulation_size(*, points: int, steps_per_period: int, transient_periods: int, recorded_periods: int,
                    record_every: int, reduce: str | None = None, method: str = "rk4", n_state: int = 48,
                    n_helices: int = 2, n_bearings: int = 4) -> RunSize:
    """Size of :func:`herringbone.results.simulation.simulate` (or :func:`integrate_rk4` of a train).

    ``method = "dop853"`` counts the same point-steps at the (much lower) rate of the adaptive solver;
    ``n_state``, ``n_helices``, ``n_bearings`` describe the train (default: the paper's).
    """
    records = recorded_periods * (steps_per_period // record_every)
    periods = transient_periods + recorded_periods
    return RunSize(
        kind="dop853" if method == "dop853" else "single" if points == 1 else "batch",
        point_steps=points * periods * steps_per_period,
        memory_bytes=records * points * _record_bytes(n_state, n_helices, n_bearings),
        scale=n_state / 48.0,
        detail=(f"{points} point(s) x {periods} periods x {steps_per_period} steps; "
                f"{records} recorded samples of {n_state} states"),
        reduce=reduce or ("record fewer periods (recorded_periods) or record less often (a larger record_every, "
                          "which must divide steps_per_period)"),
    )


def response_size(*, points: int, steps_per_period: int, transient_periods: int, recorded_periods: int,
                  samples_per_period: int, lyapunov_periods: int, reduce: str, n_state: int = 48,
                  n_helices: int = 2) -> RunSize:
    """Size of :func:`herringbone.results.response.response_batch` (Lyapunov counted for every point)."""
    records = recorded_periods * samples_per_period
    periods = transient_periods + recorded_periods
    # trajectory buffer (n_state states) and two observables per helix (each twice while the dataset is built)
    memory = points * records * 8 * (n_state + 4 * n_helices) + points * 2 * 160 * 60 * samples_per_period * 8
    return RunSize(
        kind="single" if points == 1 else "batch", scale=n_state / 48.0,
        point_steps=points * (periods + 2 * lyapunov_periods) * steps_per_period,
        memory_bytes=memory,
        detail=(f"{points} point(s) x ({periods} periods + 2 x {lyapunov_periods} Lyapunov periods) x "
                f"{steps_per_period} steps; {records} recorded samples"),
        reduce=reduce,
    )


def bifurcation_size(*, points: int, directions: int, steps_per_period: int, transient_periods: int,
                     recorded_periods: int, lyapunov_periods: int, observables: int = 4, spectrum_bins: int = 512,
                     reduce: str, n_state: int = 48) -> RunSize:
    """Size of :func:`herringbone.results.bifurcation.bifurcation` (Lyapunov counted for every point)."""
    per_value = directions * (transient_periods + recorded_periods + 2 * lyapunov_periods)
    # Poincaré samples and statistics of each observable, the spectra, each held twice while stacked
    memory = 2 * 8 * points * directions * (observables * (recorded_periods + 4) + 2 * spectrum_bins + 4)
    return RunSize(
        kind="batch", scale=n_state / 48.0,
        point_steps=points * per_value * steps_per_period,
        memory_bytes=memory,
        detail=(f"{points} values x {directions} direction(s) x ({transient_periods} + {recorded_periods} periods"
                f"{f' + 2 x {lyapunov_periods} Lyapunov periods' if lyapunov_periods else ''}) x "
                f"{steps_per_period} steps"),
        reduce=reduce,
    )


#: Bytes per point of a map kept in memory by the client and in the store: the results of
#: :func:`herringbone.distributed.evaluate.evaluate_points` (period, regime, Lyapunov exponent and its
#: error, 2 contact codes, 2 + 2 mesh-force and 4 bearing-force statistics, diverged: 15 values, counted as
#: 16 float64), twice while a chunk is written or the map is read back for its figures.
MAP_BYTES_PER_POINT = 2 * 16 * 8


def map_size(*, points: int, chunk: int, steps_per_period: int, transient_periods: int, recorded_periods: int,
             lyapunov_periods: int, samples_per_period: int, reduce: str, n_state: int = 48) -> RunSize:
    """Size of a regime map (:func:`herringbone.distributed.map.run_map`), Lyapunov counted for every point.

    The work is points x (transient + recorded + 2 x Lyapunov periods: the two-trajectory
    method integrates a second copy of every point) x steps per period. The memory is the
    larger of a worker's chunk and the client's copy of the whole map. A worker streams its
    records (:func:`herringbone.integrate.fixed_step.run_chunked`) and keeps, per point, the
    stroboscopic samples (4 values per recorded period, held twice when concatenated), one
    kernel call's record buffer (at least one period of ``samples_per_period`` records of 48
    states) and the state with its Lyapunov copy (3 x 48 values), each 8 bytes. Compared
    with this machine's memory: on a remote cluster the workers' memory is their own.
    """
    periods = transient_periods + recorded_periods + 2 * lyapunov_periods
    n = min(chunk, points)
    worker = n * 8 * (2 * 4 * recorded_periods + n_state * samples_per_period + 3 * n_state)
    return RunSize(
        kind="batch", scale=n_state / 48.0,
        point_steps=points * periods * steps_per_period,
        memory_bytes=max(worker, points * MAP_BYTES_PER_POINT),
        detail=(f"{points} points x ({transient_periods} + {recorded_periods} periods + 2 x {lyapunov_periods} "
                f"Lyapunov periods) x {steps_per_period} steps, in chunks of {n} points"),
        reduce=reduce,
    )
