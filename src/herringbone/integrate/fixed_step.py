"""Fixed-step RK4 integration of a :class:`~herringbone.systems.base.System`, and the DOP853 cross-check.

The compiled kernel runs the whole step loop; this module only cuts a run into chunks
of excitation periods, so that a progress callback can be called and Ctrl-C honoured
between chunks, and allocates the record buffers.

Ctrl-C: while :func:`run_chunked` runs in the main thread, the first SIGINT only sets a
flag that is checked after each chunk, so the run stops on a chunk boundary with every
finished period kept and the state consistent; a second SIGINT stops at once. A
:class:`KeyboardInterrupt` raised inside the loop (by a progress callback, or outside
the main thread) is handled the same way. The result says how many periods were done.
"""

from __future__ import annotations

import logging
import signal
import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .budget import check_memory
from .side_by_side import request_stop, stop_requested
from ..systems.base import System

__all__ = ["Trajectory", "RunStatus", "run_chunked", "integrate_rk4", "integrate_dop853", "ProgressCallback",
           "DeferredInterrupt"]

log = logging.getLogger(__name__)

#: ``progress(done, total)`` in excitation periods.
ProgressCallback = Callable[[int, int], None]

#: Points x steps per kernel call: about a quarter of a second, so progress and Ctrl-C stay responsive.
_CHUNK_POINT_STEPS = 100_000


@dataclass(frozen=True)
class Trajectory:
    """Recorded states of a batch.

    Attributes
    ----------
    psi : ndarray (n_records,)
        Excitation phase psi = omega_e tau of each record (shared by all points).
    y : ndarray (n_records, n_state, P)
        States (dimensionless for a gear train: the system's own units).
    diverged_at : ndarray (P,) int
        Global step at which each point diverged (-1: never).
    steps_per_period : int
    success : bool
        All points finished without divergence or interruption.
    message : str
    interrupted : bool
        The run was stopped by KeyboardInterrupt; ``y`` holds what was finished
        (records not reached are NaN).
    periods_done : int
        Excitation periods integrated (transient included); -1 when not tracked.
    records_done : int
        Leading records of ``y`` that were reached (all of them unless interrupted).
    final_state : ndarray (n_state, P) or None
        State after ``periods_done`` periods.
    """

    psi: np.ndarray
    y: np.ndarray
    diverged_at: np.ndarray
    steps_per_period: int
    success: bool
    message: str
    interrupted: bool = False
    periods_done: int = -1
    records_done: int = -1
    final_state: np.ndarray | None = None

    def tau(self, omega: np.ndarray | float) -> np.ndarray:
        """Dimensionless times of the records, shape (n_records,) or (n_records, P)."""
        omega = np.asarray(omega, dtype=float)
        return self.psi[:, None] / omega[None, :] if omega.ndim else self.psi / omega


@dataclass(frozen=True)
class RunStatus:
    """Outcome of :func:`run_chunked`."""

    y: np.ndarray
    diverged_at: np.ndarray
    periods_done: int
    interrupted: bool


RecordsCallback = Callable[[np.ndarray, np.ndarray], None]


class DeferredInterrupt:
    """Within the block, a first SIGINT sets ``requested`` instead of raising; a second one raises at once.

    Only installed in the main thread and only over Python's default handler (an
    application's own SIGINT handler is left alone). ``requested`` is also true once the computations
    running :func:`~herringbone.integrate.side_by_side.side_by_side` were asked to stop (the first SIGINT
    asks them), so that every thread's sweep stops.
    """

    def __init__(self):
        self._requested = False
        self._previous = None

    @property
    def requested(self) -> bool:
        return self._requested or stop_requested()

    def _handle(self, signum, frame):
        if self._requested:
            raise KeyboardInterrupt
        self._requested = True
        request_stop()

    def __enter__(self):
        if threading.current_thread() is threading.main_thread() and \
                signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc):
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
        return False


def _check_steps(steps_per_period: int, record_every: int, transient_periods: int, recorded_periods: int) -> None:
    if steps_per_period < 16:
        raise ValueError(f"steps_per_period = {steps_per_period} must be >= 16")
    if record_every < 1 or steps_per_period % record_every:
        raise ValueError(f"record_every = {record_every} must be >= 1 and divide steps_per_period = {steps_per_period}")
    if transient_periods < 0 or recorded_periods < 0:
        raise ValueError(
            f"transient_periods = {transient_periods} and recorded_periods = {recorded_periods} must be >= 0"
        )


def _record_phases(psi0: float, transient_periods: int, steps_per_period: int, record_every: int, n_rec: int):
    """Excitation phases of the records: after every ``record_every``-th step past the transient."""
    steps = transient_periods * steps_per_period + record_every * np.arange(1, n_rec + 1)
    return psi0 + steps * (2.0 * np.pi / steps_per_period)


def run_chunked(
    system: System,
    y: np.ndarray,
    *,
    steps_per_period: int,
    transient_periods: int,
    recorded_periods: int,
    record_every: int,
    on_records: RecordsCallback | None = None,
    psi0: float = 0.0,
    progress: ProgressCallback | None = None,
    limit: float = 1e9,
    chunk_periods: int | None = None,
) -> RunStatus:
    """Integrate ``system`` in chunks of whole excitation periods, streaming the records.

    After the transient, each chunk's records are handed to ``on_records(psi, Y)``
    (psi (n,), Y (n, n_state, P)) and then discarded, so memory stays bounded however
    long the run: callers keep only what they reduce (Poincaré points, statistics).

    Parameters
    ----------
    system : System
    y : ndarray (n_state, P)
        Initial state; advanced in place.
    chunk_periods : int, optional
        Periods per kernel call (default: about 1e5 point-steps per call).
    """
    _check_steps(steps_per_period, record_every, transient_periods, recorded_periods)
    P = system.size
    if y.shape != (system.n_state, P) or not y.flags.c_contiguous or y.dtype != np.float64:
        raise ValueError(f"y must be a C-contiguous float64 array of shape {(system.n_state, P)}; got {y.shape}")
    diverged = np.full(P, -1, dtype=np.int64)
    total = transient_periods + recorded_periods
    per_chunk = chunk_periods or max(1, _CHUNK_POINT_STEPS // (P * steps_per_period))
    per_rec = steps_per_period // record_every
    empty = np.zeros((0, system.n_state, P))
    done = 0
    interrupted = False
    log.info("integrating %d + %d excitation periods of %d point(s), %d steps each", transient_periods,
             recorded_periods, P, steps_per_period)
    try:
        with DeferredInterrupt() as sigint:
            done = _run_loop(system, y, done, total, per_chunk, per_rec, empty, diverged, sigint,
                             steps_per_period=steps_per_period, transient_periods=transient_periods,
                             record_every=record_every, on_records=on_records, psi0=psi0, progress=progress,
                             limit=limit)
            interrupted = sigint.requested
    except _Interrupted as e:
        done, interrupted = e.done, True
    if interrupted:
        log.warning("integration interrupted after %d of %d periods", done, total)
    return RunStatus(y=y, diverged_at=diverged, periods_done=done, interrupted=interrupted)


class _Interrupted(Exception):
    def __init__(self, done: int):
        self.done = done


def _run_loop(system, y, done, total, per_chunk, per_rec, empty, diverged, sigint, *, steps_per_period,
              transient_periods, record_every, on_records, psi0, progress, limit) -> int:
    """The chunk loop of :func:`run_chunked`; returns the periods done (raises _Interrupted on KeyboardInterrupt)."""
    try:
        while done < total and not sigint.requested:
            n = min(per_chunk, total - done)
            if done < transient_periods:
                n = min(n, transient_periods - done)
                system.advance(y, done * steps_per_period, n * steps_per_period, steps_per_period, empty, 0,
                               record_every, diverged, psi0=psi0, limit=limit)
            else:
                buf = np.full((n * per_rec, system.n_state, system.size), np.nan)
                system.advance(y, done * steps_per_period, n * steps_per_period, steps_per_period, buf, 0,
                               record_every, diverged, psi0=psi0, limit=limit)
                if on_records is not None:
                    on_records(_record_phases(psi0, done, steps_per_period, record_every, n * per_rec), buf)
            done += n
            if progress is not None:
                progress(done, total)
            if np.all(diverged >= 0):
                break
    except KeyboardInterrupt:
        raise _Interrupted(done) from None
    return done


def integrate_rk4(
    batch: System,
    y0: np.ndarray,
    *,
    steps_per_period: int,
    transient_periods: int,
    recorded_periods: int,
    record_every: int,
    psi0: float = 0.0,
    progress: ProgressCallback | None = None,
    limit: float = 1e9,
) -> Trajectory:
    """Integrate every point of a system with its compiled fixed-step RK4 and keep all records.

    Parameters
    ----------
    batch : System
        A :class:`~herringbone.systems.train_batch.TrainBatch`, an
        :class:`~herringbone.systems.ode.ODESystem`, or any other System.
    y0 : ndarray (n_state,) or (n_state, P)
        Initial state(s).
    steps_per_period : int
        RK4 steps per excitation period (>= 16).
    transient_periods, recorded_periods : int
        Periods integrated without and with recording.
    record_every : int
        Record every k-th step; must divide ``steps_per_period``.
    psi0 : float
        Excitation phase at the start.
    progress : callable, optional
        ``progress(done_periods, total_periods)``.
    limit : float
        A point diverges when any |state| exceeds this or is not finite.

    Raises
    ------
    RunTooLarge
        If the record buffer cannot fit in the memory available (checked before allocating).
    """
    _check_steps(steps_per_period, record_every, transient_periods, recorded_periods)
    P, n = batch.size, batch.n_state
    y = np.array(np.broadcast_to(np.asarray(y0, dtype=float).reshape(n, -1), (n, P)), order="C")
    per_rec = steps_per_period // record_every
    n_rec = recorded_periods * per_rec
    check_memory(8.0 * n_rec * n * P, f"{n_rec} records x {n} states x {P} point(s) x 8 bytes",
                 "record fewer periods or record less often (a larger record_every)")
    out = np.full((n_rec, n, P), np.nan)
    filled = [0]

    def keep(psi, Y):
        out[filled[0]:filled[0] + len(psi)] = Y
        filled[0] += len(psi)

    status = run_chunked(batch, y, steps_per_period=steps_per_period, transient_periods=transient_periods,
                         recorded_periods=recorded_periods, record_every=record_every, on_records=keep, psi0=psi0,
                         progress=progress, limit=limit)
    psi = _record_phases(psi0, transient_periods, steps_per_period, record_every, out.shape[0])
    diverged = status.diverged_at
    total = transient_periods + recorded_periods
    n_div = int(np.count_nonzero(diverged >= 0))
    if status.interrupted:
        message = f"interrupted after {status.periods_done} of {total} excitation periods"
    elif n_div:
        message = f"{n_div} of {P} points diverged"
    else:
        message = f"integrated {total} excitation periods of {P} point(s) with {steps_per_period} RK4 steps each"
    return Trajectory(
        psi=psi, y=out, diverged_at=diverged, steps_per_period=steps_per_period,
        success=not status.interrupted and n_div == 0, message=message, interrupted=status.interrupted,
        periods_done=status.periods_done, records_done=filled[0], final_state=y,
    )


def integrate_dop853(
    batch: System,
    y0: np.ndarray,
    *,
    steps_per_period: int,
    transient_periods: int,
    recorded_periods: int,
    record_every: int,
    psi0: float = 0.0,
    rtol: float = 1e-9,
    atol: float = 1e-9,
    progress: ProgressCallback | None = None,
) -> Trajectory:
    """Adaptive DOP853 (scipy) on the system's compiled right-hand side, recording at the RK4 record times.

    A cross-check of the fixed-step kernel: same output layout as :func:`integrate_rk4`. Each
    point is integrated alone (``batch.take([p])``) with ``batch.rhs_at`` (for a
    :class:`~herringbone.systems.train_batch.TrainBatch` the compiled dy/dtau, the function the RK4
    kernel steps), in the system's time unit ``t = psi period / (2 pi)``. Slow (one Python call
    per evaluation); meant for single points and short runs. The solver is stepped here as
    :func:`scipy.integrate.solve_ivp` steps it (the same steps, the same dense-output records),
    so that Ctrl-C is honoured between two steps: the run then stops with the records of the
    excitation periods finished (``interrupted``, ``periods_done``, ``records_done`` and
    ``final_state`` at that period's end), as :func:`integrate_rk4` does.

    Parameters
    ----------
    batch : System
    y0 : ndarray (n_state,) or (n_state, P)
    steps_per_period, record_every : int
        Define the record times (those of :func:`integrate_rk4`); not the solver's steps.
    rtol, atol : float
        Tolerances of DOP853.
    """
    _check_steps(steps_per_period, record_every, transient_periods, recorded_periods)
    P, n = batch.size, batch.n_state
    y0 = np.broadcast_to(np.asarray(y0, dtype=float).reshape(n, -1), (n, P))
    per_rec = steps_per_period // record_every
    n_rec = recorded_periods * per_rec
    psi = _record_phases(psi0, transient_periods, steps_per_period, record_every, n_rec)
    out = np.full((n_rec, n, P), np.nan)
    final = np.full((n, P), np.nan)
    diverged = np.full(P, -1, dtype=np.int64)
    messages = []
    total = transient_periods + recorded_periods
    done = total
    interrupted = False
    periods = np.broadcast_to(np.asarray(batch.period, dtype=float), (P,))
    with DeferredInterrupt() as sigint:
        for p in range(P):
            def report(k, p=p):
                if progress is not None:
                    progress(int(total * p / P + k / P), total)

            one = batch.take([p])
            run = _dop853_point(one, float(periods[p]), y0[:, p], psi0, total, psi, out[:, :, p], final[:, p], rtol,
                                atol, sigint, report)
            if run.failed is not None:
                diverged[p] = int(run.failed * steps_per_period)
                messages.append(f"point {p}: {run.message}")
            if run.interrupted:
                interrupted, done = True, run.periods_done
                break
    records = max(0, done - transient_periods) * per_rec
    if interrupted:
        out[records:, :, p] = np.nan  # records past the last finished period of the interrupted point
        log.warning("DOP853 integration interrupted after %d of %d periods", done, total)
    ok = not messages and not interrupted
    message = (f"interrupted after {done} of {total} excitation periods" if interrupted else
               "DOP853 finished" if ok else "; ".join(messages))
    return Trajectory(
        psi=psi, y=out, diverged_at=diverged, steps_per_period=steps_per_period, success=ok, message=message,
        interrupted=interrupted, periods_done=done, records_done=records, final_state=final,
    )


@dataclass(frozen=True)
class _PointRun:
    periods_done: int
    interrupted: bool
    failed: float | None  # excitation periods reached when the solver failed
    message: str


def _dop853_point(one: System, period, y0, psi0, total, psi, out, final, rtol, atol, sigint, report) -> _PointRun:
    """Step DOP853 over ``total`` periods of the one-point system ``one``, filling ``out`` (records at ``psi``)
    and ``final``; time in the system's unit, ``t = psi period / (2 pi)``."""
    from scipy.integrate import DOP853

    per_phase = period / (2.0 * np.pi)
    t0 = psi0 * per_phase
    t_eval = psi * per_phase

    def f(t, y):
        return one.rhs_at(t / per_phase, y.reshape(-1, 1))[:, 0]

    solver = DOP853(f, t0, np.array(y0), t0 + period * total, rtol=rtol, atol=atol)
    i_eval = done = 0
    final[:] = y0
    try:
        while solver.status == "running" and not sigint.requested:
            solver.step()
            if solver.status == "failed":
                return _PointRun(done, False, (solver.t - t0) / period, solver.message)
            sol = None
            i_new = np.searchsorted(t_eval, solver.t, side="right")
            if i_new > i_eval:
                sol = solver.dense_output()
                out[i_eval:i_new] = sol(t_eval[i_eval:i_new]).T
                i_eval = i_new
            reached = total if solver.status == "finished" else min(total, int((solver.t - t0) / period))
            if reached > done:
                done = reached
                sol = sol or solver.dense_output()
                final[:] = solver.y if done == total else sol(t0 + period * done)
                report(done)
    except KeyboardInterrupt:
        pass
    return _PointRun(done, done < total, None, "")
