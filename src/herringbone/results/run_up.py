"""Run-up through resonance: a gear train integrated at a time-varying input speed, order-tracked.

:func:`run_up` integrates a train along an input-shaft speed profile (a linear ramp
:func:`linear_profile`, or a user's two-column CSV file :func:`read_speed_profile`) with the
generated train kernel, and returns a :class:`RunUpResult` whose dataset holds the dynamic
transmission error and mesh force of every mesh against time, and their amplitude and phase at mesh
orders 1, 2, 3 (:data:`ORDERS`) against the instantaneous speed (order tracking).

Method (docs/run_up.md derives it). The kernel integrates in the reference mesh phase psi with the
step dtau = dpsi / omega_e of the point (:class:`~herringbone.systems.train_batch.TrainBatch`); every
time-dependent term of the model depends on psi alone. The speed is held constant over each chunk of
``chunk_periods`` reference mesh periods (at the profile's speed at the middle of the chunk, found by
one predictor-corrector step) and the run is continued chunk by chunk with the state, the step count
and so the phase carried over: the phase is continuous, the time advances by chunk_periods 2 pi /
omega_m per chunk, and the model is the one of :func:`~herringbone.results.simulation.simulate` (a
constant profile reproduces it bit for bit). The state is relative to the nominal rotation, so an
accelerating nominal rotation adds the inertial load -M a_nom of each rotation DOF, and, on a train
whose rigid rotation is free, the motor's extra torque J_eff alpha on the input stations that
accelerates the whole train (J_eff = sum J_i (Omega_i / Omega_in)^2); on a train whose rotation is
restrained (a grounded torsional element), that element supplies it.

Order tracking: over windows of ``window_periods`` whole reference mesh periods, sampled uniformly
in psi, the complex amplitude of mesh order k of a signal x is C_k = 2 <x exp(-i k phi_m)> with phi_m
= r_m psi the mesh's phase, so x ~ |C_k| cos(k phi_m + arg C_k) (the definition of the speed sweep's
``dte_order_amplitude``); the window's speed is the mean of its samples' speeds (a phase-weighted
mean).
"""

from __future__ import annotations

import csv
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from ..config.run import as_run_config
from ..errors import ConfigError, SimulationDiverged
from ..integrate.fixed_step import ProgressCallback, DeferredInterrupt
from ..model.elements import helical_mesh
from ..systems.stepping import check_steps_per_period
from ..systems.train_batch import train_batch
from ..systems.train_statics import static_equilibrium
from .base import DatasetResult
from .parameters import configs_for
from .simulation import mesh_helices, steps_needed, suggested_steps_advice
from .speed_sweep import ORDERS, SPEED

__all__ = ["SpeedProfile", "linear_profile", "read_speed_profile", "RunUpResult", "run_up",
           "acceleration_load", "order_track", "MAX_PERIODS"]

log = logging.getLogger(__name__)

#: The largest number of reference mesh periods of one run-up (its records are kept in memory).
MAX_PERIODS = 200_000


@dataclass(frozen=True)
class SpeedProfile:
    """An input-shaft speed profile, piecewise linear between its points.

    Attributes
    ----------
    time : ndarray (N,)
        [s], strictly increasing; the run starts at ``time[0]``.
    rpm : ndarray (N,)
        Input shaft speed [rpm] at those times, > 0.
    source : str
        Where it came from (the option or the file), for messages.
    """

    time: np.ndarray
    rpm: np.ndarray
    source: str

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0])

    def rpm_at(self, t: float) -> float:
        """Speed [rpm] at time ``t`` [s] (linear interpolation; constant beyond the ends)."""
        return float(np.interp(t, self.time, self.rpm))

    def acceleration_at(self, t: float) -> float:
        """d Omega_in/dt [rad/s^2] at ``t``: the slope of the segment holding ``t``."""
        if self.time.size < 2:
            return 0.0
        k = int(np.clip(np.searchsorted(self.time, t, side="right") - 1, 0, self.time.size - 2))
        return float((self.rpm[k + 1] - self.rpm[k]) / (self.time[k + 1] - self.time[k])) * math.pi / 30.0


def _speed_problem(option: str, value: float) -> str | None:
    if not (math.isfinite(value) and value > 0.0):
        return (f"{option} = {value:g} rpm: the input shaft speed must be finite and > 0 (a range that reaches or "
                "crosses zero reverses the rotation, which the model does not describe)")
    return None


def linear_profile(a: float, b: float, duration: float) -> SpeedProfile:
    """The ramp from ``a`` to ``b`` rpm over ``duration`` s (``a == b``: a constant speed).

    Raises
    ------
    ConfigError
        A speed <= 0 or not finite (naming ``--run-up``), a duration <= 0 (naming ``--duration``).
    """
    problems = [p for p in (_speed_problem("--run-up A", a), _speed_problem("--run-up B", b)) if p]
    if not (math.isfinite(duration) and duration > 0.0):
        problems.append(f"--duration = {duration:g} s: must be a finite number > 0 (the time of the run-up)")
    if problems:
        raise ConfigError(problems, "run-up")
    return SpeedProfile(np.array([0.0, float(duration)]), np.array([float(a), float(b)]),
                        f"--run-up {a:g} {b:g} --duration {duration:g}")


def _number(text: str) -> float | None:
    try:
        x = float(text)
    except ValueError:
        return None
    return x


def read_speed_profile(path: str | Path) -> SpeedProfile:
    """A speed profile from a CSV file of two columns, time [s] and input shaft speed [rpm].

    Blank lines and lines starting with ``#`` are skipped; the first other line may be a header (two
    names). Times must increase strictly, speeds be > 0, at least two rows.

    Raises
    ------
    ConfigError
        Naming the file and the line: a missing or extra column, a value that is not a number, a time
        not after the one before, a speed <= 0; or a file with fewer than two rows.
    """
    path = Path(path)
    src = f"speed profile {path}"
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise ConfigError([f"--speed-profile {path}: no such file"], "run-up") from None
    except UnicodeDecodeError:
        raise ConfigError([f"--speed-profile {path}: not a text (UTF-8) CSV file"], "run-up") from None
    rows: list[tuple[int, float, float]] = []
    problems: list[str] = []
    header_seen = False
    for lineno, fields in enumerate(csv.reader(text.splitlines()), start=1):
        cells = [c.strip() for c in fields]
        if not cells or all(c == "" for c in cells) or cells[0].startswith("#"):
            continue
        values = [_number(c) for c in cells]
        if not rows and not header_seen and len(cells) == 2 and all(v is None for v in values):
            header_seen = True
            continue
        if len(cells) != 2 or any(c == "" for c in cells):
            problems.append(f"{path} line {lineno}: {len([c for c in cells if c])} value(s) {','.join(cells)!r}; "
                            "each row needs exactly two columns: time [s], input shaft speed [rpm]")
        elif any(v is None or not math.isfinite(v) for v in values):
            bad = next(c for c, v in zip(cells, values) if v is None or not math.isfinite(v))
            problems.append(f"{path} line {lineno}: {bad!r} is not a finite number (columns: time [s], speed [rpm])")
        else:
            t, n = values
            if rows and not t > rows[-1][1]:
                problems.append(f"{path} line {lineno}: time {t:g} s is not after {rows[-1][1]:g} s of line "
                                f"{rows[-1][0]}; times must increase strictly")
            elif not n > 0.0:
                problems.append(f"{path} line {lineno}: speed {n:g} rpm must be > 0 (a profile that reaches or "
                                "crosses zero reverses the rotation, which the model does not describe)")
            else:
                rows.append((lineno, t, n))
        if len(problems) >= 5:
            break
    if not problems and len(rows) < 2:
        problems.append(f"{path}: {len(rows)} data row(s); a speed profile needs at least two (time [s], rpm)")
    if problems:
        raise ConfigError(problems, src)
    return SpeedProfile(np.array([r[1] for r in rows]), np.array([r[2] for r in rows]), f"--speed-profile {path}")


def acceleration_load(spec, input_stations=None) -> np.ndarray:
    """The dimensionless load per unit input-shaft angular acceleration [per rad/s^2], (n_dof,).

    The rotation DOFs are relative to the nominal rotation Omega_i(t) = (Omega_i/Omega_in) Omega_in(t)
    of their shaft (``spec.info["shaft_speed"]``), so its acceleration adds -J_i alpha_i to every
    rotation DOF i. If the train's rigid rotation is free (``spec.rigid_modes``), the motor supplies
    J_eff alpha_in, J_eff = sum_i J_i (Omega_i/Omega_in)^2, shared equally by the ``input_stations``
    (default the rotation DOFs of the input shaft), so that the load does no work on the rigid
    rotation. In the scaled coordinates q = r_s theta / L, time tau = omega_n t:
    -M_bar_i r_s,i (Omega_i/Omega_in) / (L omega_n^2) and J_eff / (r_s k_ref L) per input DOF.
    """
    topo, sc = spec.topology, spec.scales
    speed = spec.info["shaft_speed"]
    ratio = {i: w for shaft, w in speed.items() for i in topo.shaft_dofs(shaft, "theta")}  # Omega_i / Omega_in
    f = np.zeros(spec.n_dof)
    for i, w in ratio.items():  # q_i = theta_i / (L scale_i): a_nom = w alpha / (L scale_i omega_n^2)
        f[i] = -spec.mass[i] * w / (sc.length * topo.scale[i] * sc.omega_n**2)
    if spec.rigid_modes.shape[1]:
        j_eff = sum(topo.masses[i] * w**2 for i, w in ratio.items())  # [kg m^2] per unit input speed
        if input_stations:
            dofs = [topo.index(s, "theta") for s in input_stations]
        else:
            dofs = [i for i, w in ratio.items() if w == 1.0][:1]
        w_in = ratio[dofs[0]]
        for i in dofs:  # the torque j_eff alpha / w_in shared by the input DOFs, per k_ref L / scale_i
            f[i] += j_eff / w_in / len(dofs) * topo.scale[i] / (sc.k_ref * sc.length)
    return f


def order_track(signal: np.ndarray, phase: np.ndarray, samples_per_window: int) -> np.ndarray:
    """Complex amplitudes C_k = 2 <x exp(-i k phase)> over consecutive windows, (n_window, len(ORDERS)).

    ``signal`` and ``phase`` (N,): samples uniform in the reference phase; the windows are the
    consecutive runs of ``samples_per_window`` samples (an incomplete last window is dropped).
    """
    nw = signal.shape[0] // samples_per_window
    x = signal[:nw * samples_per_window].reshape(nw, samples_per_window)
    ph = phase[:nw * samples_per_window].reshape(nw, samples_per_window)
    return np.stack([2.0 * np.mean(x * np.exp(-1j * k * ph), axis=1) for k in ORDERS], axis=-1)


class RunUpResult(DatasetResult):
    """Result of :func:`run_up`.

    Dataset: coordinates ``time`` [s] (records), ``window`` (order-tracking windows) with ``window_rpm``
    [rpm] and ``window_time`` [s], ``mesh``, ``order``; variables ``rpm`` (time), ``mesh_te`` [m] and
    ``mesh_total_force`` [N] (time, mesh), ``te_order_amplitude`` [m], ``te_order_phase`` [rad],
    ``force_order_amplitude`` [N], ``force_order_phase`` [rad] (window, mesh, order).
    """

    @property
    def meshes(self) -> list[str]:
        return [str(m) for m in self.dataset.mesh.values]

    @property
    def interrupted(self) -> bool:
        """True if Ctrl-C stopped the run-up: the dataset holds the chunks finished before it."""
        return bool(self.dataset.attrs.get("interrupted", 0))

    def peak(self, mesh=None, order: int = 1) -> tuple[float, float]:
        """Speed [rpm] and amplitude [m] of the largest order-tracked TE of ``mesh`` at ``order``."""
        a = self.dataset.te_order_amplitude.sel(mesh=mesh or self.meshes[0], order=order)
        k = int(np.nanargmax(a.values))
        return float(a.window_rpm[k]), float(a.values[k])

    def plot_order_tracking(self, sweep=None, **kwargs):
        """Order-tracked TE amplitude [um] against speed, with a speed sweep's steady-state curve
        (a :class:`~herringbone.results.speed_sweep.SpeedSweepResult`, its dataset or a path to its file)."""
        from ..plotting.run_up import plot_order_tracking

        return plot_order_tracking(self.dataset, _sweep_dataset(sweep), **kwargs)

    def plot_run_up(self, **kwargs):
        """Speed, dynamic TE and mesh force of every mesh against time."""
        from ..plotting.run_up import plot_run_up

        return plot_run_up(self.dataset, **kwargs)


def _sweep_dataset(sweep) -> xr.Dataset | None:
    """A speed sweep's dataset from a result, a dataset or a file, checked for the order map."""
    if sweep is None or isinstance(sweep, xr.Dataset):
        ds = sweep
    elif hasattr(sweep, "dataset"):
        ds = sweep.dataset
    else:
        path = Path(sweep)
        try:
            with xr.open_dataset(path) as f:
                ds = f.load()
        except FileNotFoundError:
            raise ConfigError([f"--sweep {path}: no such file"], "run-up") from None
        except (OSError, ValueError) as e:
            raise ConfigError([f"--sweep {path}: not a netCDF file ({str(e).splitlines()[0][:120]})"],
                              "run-up") from None
    if ds is not None and "dte_order_amplitude" not in ds:
        raise ConfigError([f"--sweep {sweep}: not a speed-sweep result (no variable dte_order_amplitude; write one "
                           "with `herringbone speed-sweep`)"], "run-up")
    return ds


def _spec_at(run, rpm: float, source: str):
    try:
        return configs_for(run, SPEED, [rpm])[0].spec()
    except ConfigError as e:
        raise ConfigError([f"{source}: at {rpm:g} rpm: {p}" for p in e.problems], "run-up") from None


def _check_model(run, profile: SpeedProfile, spp: int, steps_source: str):
    """The specs at the lowest and highest speed; refuse speeds the model or the step cannot take, and a
    model whose arrays (other than omega_e) depend on the speed."""
    lo, hi = float(profile.rpm.min()), float(profile.rpm.max())
    spec_lo = _spec_at(run, lo, profile.source)
    spec_hi = _spec_at(run, hi, profile.source) if hi != lo else spec_lo
    for spec, n in ((spec_lo, lo), (spec_hi, hi)):
        try:
            check_steps_per_period(spec, spp, source=steps_source)
        except ConfigError as e:
            raise ConfigError([f"{profile.source}: at {n:g} rpm (the profile's {'lowest' if n == lo else 'highest'} "
                               f"speed; the step in time is largest at the lowest): {p}" for p in e.problems],
                              "run-up") from None
    if spec_hi is not spec_lo:
        a, b = train_batch([spec_lo]), train_batch([spec_hi])
        parts = [("mass", a.glob[0], b.glob[0]), ("mean load", a.glob[1], b.glob[1]),
                 ("load fluctuation", a.glob[2], b.glob[2]), ("linear elements", a.lin, b.lin)]
        parts += [(f"element family {f}", x, y) for f, x, y in zip(a.kernel.FAMILIES, a.fams, b.fams)]
        for what, x, y in parts:
            if not all(np.array_equal(np.asarray(u), np.asarray(v)) for u, v in zip(_leaves(x), _leaves(y))):
                raise ConfigError([f"{profile.source}: the {what} of this train depends on the speed (it differs "
                                   f"between {lo:g} and {hi:g} rpm); a run-up holds every parameter but the speed "
                                   "fixed, so it cannot integrate this train"], "run-up")
    return spec_lo, spec_hi


def _leaves(x):
    if isinstance(x, (tuple, list)):
        for item in x:
            yield from _leaves(item)
    else:
        yield x


def _mesh_outputs(spec, groups, psi, Y, omega):
    """mesh TE [m] and total force [N] per mesh, (N, n_mesh), of records Y (N, 2 n) at phases psi and omega_e (N,)."""
    n = spec.n_dof
    q, v = np.ascontiguousarray(Y[:, :n].T), np.ascontiguousarray(Y[:, n:].T)
    obs = helical_mesh.observe_dynamic(spec.families[helical_mesh.FAMILY], psi, q, v, omega)  # omega (N,)
    te = np.stack([obs["dynamic_te"][idx].mean(axis=0) for idx in groups.values()], axis=1)
    force = np.stack([obs["mesh_force"][idx].sum(axis=0) for idx in groups.values()], axis=1)
    return te * spec.scales.length, force * spec.scales.force


def run_up(
    config,
    profile: SpeedProfile,
    *,
    steps_per_period: int | None = None,
    samples_per_period: int = 32,
    window_periods: int = 8,
    chunk_periods: int = 1,
    transient_periods: int | None = None,
    inertial_load: bool = True,
    progress: ProgressCallback | None = None,
) -> RunUpResult:
    """Integrate ``config`` along the input-speed ``profile`` and order-track its mesh TE and force.

    Parameters
    ----------
    config : RunConfig, HerringboneConfig or TrainConfig
        The train; its speed setting is replaced by the profile's (``excitation.input_speed_rpm``).
    profile : SpeedProfile
        :func:`linear_profile` or :func:`read_speed_profile`.
    steps_per_period : int, optional
        RK4 steps per reference mesh period (default the configuration's); checked at the profile's
        lowest and highest speed; a multiple of ``samples_per_period``.
    samples_per_period : int
        Records per mesh period (uniform in phase), >= 8 (orders 1 to 3 and their aliases).
    window_periods : int
        Mesh periods per order-tracking window (non-overlapping; the speed resolution is the speed
        change over a window, the order resolution 1 / window_periods).
    chunk_periods : int
        Mesh periods over which the speed is held constant (one kernel call each).
    transient_periods : int, optional
        Periods integrated at the profile's first speed, from the static equilibrium, before the
        profile starts (not recorded; default the configuration's ``integration.transient_periods``).
    inertial_load : bool
        Include the load of the accelerating nominal rotation (:func:`acceleration_load`).
    progress : callable, optional
        ``progress(done_seconds, total_seconds)`` of the profile's time, in milliseconds as integers.

    Returns
    -------
    RunUpResult
        After Ctrl-C once a chunk of the profile is finished: the chunks finished, with
        ``attrs["interrupted"] = attrs["partial"] = 1`` and ``attrs["time_done_s"]`` the profile time reached
        (the order tracking covers the whole windows finished).

    Raises
    ------
    ConfigError
        A speed outside the model's range or beyond what the step setting can integrate (naming the
        profile's option or file), a train without a mesh, speed-dependent model arrays, bad settings.
    SimulationDiverged
        With the time and speed of the divergence and a suggested step.
    KeyboardInterrupt
        Ctrl-C before the first chunk of the profile was finished (nothing to keep).
    """
    run = as_run_config(config)
    spp, n_tr, steps_source = _settings(run, steps_per_period, samples_per_period, window_periods, chunk_periods,
                                        transient_periods)
    spec_lo, _ = _check_model(run, profile, spp, steps_source)
    if helical_mesh.FAMILY not in spec_lo.families:
        raise ConfigError([f"{run.name}: the train has no mesh; a run-up tracks mesh orders"], "run-up")
    rpm_first = float(profile.rpm[0])
    spec = _spec_at(run, rpm_first, profile.source) if rpm_first != profile.rpm.min() else spec_lo
    periods = _count_periods(profile, spec.scales.omega_m / rpm_first)
    if periods > MAX_PERIODS:
        raise ConfigError([f"{profile.source}: {periods:.4g} mesh periods; at most {MAX_PERIODS} per run-up "
                           "(their records are kept in memory): shorten the duration or lower the speeds"], "run-up")
    eq = static_equilibrium(spec)
    batch = train_batch([spec])
    y = np.ascontiguousarray(eq.state.reshape(-1, 1).copy())
    if n_tr:
        diverged = np.full(1, -1, dtype=np.int64)
        batch.advance(y, 0, n_tr * spp, spp, np.empty((0, y.shape[0], 1)), 0, spp, diverged)
        if diverged[0] >= 0:
            raise SimulationDiverged(f"the run-up diverged in its transient at {rpm_first:g} rpm (period "
                                     f"{diverged[0] // spp + 1}). " + _advice(spec, spp, eq), 0.0, 0)
    load = acceleration_load(spec, run.train.load.input_stations if run.train.load else None) if inertial_load \
        else None
    march = _March(run, spec, batch, profile, spp, samples_per_period, chunk_periods, load)
    data = march.run(y, n_tr * spp, progress)
    return RunUpResult(_dataset(run, spec, profile, data, spp, samples_per_period, window_periods, chunk_periods,
                                n_tr, inertial_load, eq))


def _settings(run, steps_per_period, samples_per_period, window_periods, chunk_periods, transient_periods):
    """Checked step count, transient periods and the name of the step setting for messages."""
    spp = int(steps_per_period or run.integration.steps_per_period)
    n_tr = run.integration.transient_periods if transient_periods is None else transient_periods
    source = "--steps-per-period" if steps_per_period else "integration.steps_per_period"
    problems = []
    for name, v, lo in (("samples_per_period", samples_per_period, 8), ("window_periods", window_periods, 1),
                        ("chunk_periods", chunk_periods, 1), ("transient_periods", n_tr, 0)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            problems.append(f"{name} = {v!r}: must be an integer >= {lo}")
    if not problems and spp % samples_per_period:
        problems.append(f"{source} = {spp}: must be a multiple of samples_per_period = {samples_per_period}")
    if problems:
        raise ConfigError(problems, "run-up")
    return spp, int(n_tr), source


@dataclass
class _March:
    """The chunked integration along a profile: one kernel call per chunk, records processed per block."""

    config: object  # the RunConfig
    spec: object
    batch: object
    profile: SpeedProfile
    spp: int
    samples: int
    chunk: int
    load: np.ndarray | None  # acceleration_load, or None without the inertial load

    def run(self, y: np.ndarray, step: int, progress) -> dict:
        """Integrate from state ``y`` (2 n, 1) at kernel step ``step`` to the profile's end; the records.

        Ctrl-C ends the run after the chunk under way (a second one abandons that chunk); the records of the
        chunks finished are kept, ``interrupted`` says so. KeyboardInterrupt if none was finished."""
        prof = self.profile
        m = self.samples * self.chunk  # records per chunk
        per_block = int(max(1, min(4096, 2**22 // (m * y.shape[0]))))  # a buffer of at most 32 MB
        recs = {k: [] for k in ("psi", "time", "rpm", "te", "force")}
        t, t_end = float(prof.time[0]), float(prof.time[-1])
        interrupted = False
        with DeferredInterrupt() as sigint:
            while t < t_end and not interrupted:
                buf = np.full((per_block * m, y.shape[0], 1), np.nan)
                chunks, step, t, interrupted = self._block(y, step, t, t_end, buf, per_block, sigint)
                if chunks:
                    for k, v in self._records(chunks, buf[:len(chunks) * m, :, 0]).items():
                        recs[k].append(v)
                if progress is not None:
                    progress(int(round(1000 * (min(t, t_end) - prof.time[0]))), int(round(1000 * prof.duration)))
        if not recs["psi"]:
            raise KeyboardInterrupt  # interrupted before a chunk was finished: nothing to keep
        if interrupted:
            log.warning("run-up interrupted at t = %.6g s of %.6g s: the finished chunks are kept", t, t_end)
        data = {k: np.concatenate(v) for k, v in recs.items()}
        data["state_final"] = y[:, 0].copy()
        data["state_names"] = self.batch.state_names
        data["interrupted"] = interrupted
        data["time_done"] = t - float(prof.time[0])
        return data

    def _block(self, y, step: int, t: float, t_end: float, buf, per_block: int, sigint):
        """Up to ``per_block`` chunks from time ``t`` into ``buf``: (chunks, step, t, interrupted); ``y`` advanced
        in place over the chunks finished only."""
        m = self.samples * self.chunk
        diverged = np.full(1, -1, dtype=np.int64)
        chunks = []  # (first step, start time, omega_m [rad/s], omega_e, rpm) of each chunk of the block
        while t < t_end and len(chunks) < per_block:
            if sigint.requested:
                return chunks, step, t, True
            c = self._chunk(t, step)
            y_before = y.copy()
            try:
                self.batch.at_speed(c[3], self._mean_load(t, c[2])).advance(
                    y, step, self.chunk * self.spp, self.spp, buf, len(chunks) * m, self.spp // self.samples, diverged)
            except KeyboardInterrupt:  # a second Ctrl-C: the chunk under way is not finished
                y[:] = y_before
                return chunks, step, t, True
            chunks.append(c)
            if diverged[0] >= 0:
                self._diverged(c, int(diverged[0]))
            step += self.chunk * self.spp
            t += 2.0 * math.pi * self.chunk / c[2]
        return chunks, step, t, False

    def _chunk(self, t: float, step: int) -> tuple:
        """The chunk starting at time ``t``: its speed is the profile's at its middle (predictor-corrector)."""
        prof, sc = self.profile, self.spec.scales
        rpm0 = prof.rpm_at(t)
        ratio0 = rpm0 / float(prof.rpm[0])
        rpm = prof.rpm_at(t + math.pi * self.chunk / (sc.omega_m * ratio0))
        ratio = rpm / float(prof.rpm[0])  # exactly 1 at the first speed: the spec's omega_e and omega_m
        return step, t, sc.omega_m * ratio, self.spec.omega * ratio, rpm

    def _mean_load(self, t: float, omega_m: float):
        """f_const with the load of the nominal rotation's acceleration at the chunk's middle (None: unchanged)."""
        if self.load is None:
            return None
        alpha = self.profile.acceleration_at(t + math.pi * self.chunk / omega_m)
        return None if alpha == 0.0 else self.batch.glob[1] + (alpha * self.load)[:, None]

    def _records(self, chunks: list, Y: np.ndarray) -> dict:
        """Phase, time, speed and the mesh outputs of the records ``Y`` (N, 2 n) of ``chunks``."""
        m, every = self.samples * self.chunk, self.spp // self.samples
        first, t0, w_m, w_e, rpm = (np.asarray(x) for x in zip(*chunks))
        k = np.arange(1, m + 1) * every  # steps of the records after their chunk's first step
        psi = ((first[:, None] + k[None, :]) * (2.0 * np.pi / self.spp)).ravel()  # as the kernel counts it
        t = (t0[:, None] + (k * (2.0 * np.pi / self.spp))[None, :] / w_m[:, None]).ravel()
        te, force = _mesh_outputs(self.spec, mesh_helices(self.spec), psi, Y, np.repeat(w_e, m))
        return {"psi": psi, "time": t, "rpm": np.repeat(rpm, m), "te": te, "force": force}

    def _diverged(self, chunk: tuple, at_step: int):
        first, t0, w_m, _, rpm = chunk
        t = t0 + (at_step + 1 - first) / self.spp * 2.0 * math.pi / w_m
        raise SimulationDiverged(
            f"the run-up diverged at t = {t:.6g} s, {rpm:.6g} rpm (the state became non-finite or grew without "
            "bound). " + _advice(_spec_at(self.config, rpm, self.profile.source), self.spp, None),
            t, at_step // self.spp + 1)


def _count_periods(profile: SpeedProfile, omega_per_rpm: float) -> float:
    """Reference mesh periods of the profile: the integral of the mesh frequency (trapezoids: exact, linear)."""
    return float(np.trapezoid(profile.rpm, profile.time) * omega_per_rpm / (2.0 * math.pi))


def _advice(spec, spp: int, eq) -> str:
    _, needed = steps_needed(spec, eq)
    return suggested_steps_advice(spp, needed)


def _dataset(run, spec, profile, data, spp, samples_per_period, window_periods, chunk_periods, n_tr, inertial,
             eq) -> xr.Dataset:
    groups = mesh_helices(spec)
    blk = spec.families[helical_mesh.FAMILY]
    nwin = samples_per_period * window_periods
    te_c, f_c = [], []
    for j, idx in enumerate(groups.values()):
        phase = blk.shared["freq_ratio"][idx[0]] * data["psi"]
        te_c.append(order_track(data["te"][:, j], phase, nwin))
        f_c.append(order_track(data["force"][:, j], phase, nwin))
    te_c, f_c = np.stack(te_c, axis=1), np.stack(f_c, axis=1)  # (window, mesh, order)
    nw = te_c.shape[0]
    rpm_w = data["rpm"][:nw * nwin].reshape(nw, nwin).mean(axis=1)
    t_w = data["time"][:nw * nwin].reshape(nw, nwin)
    wdims = ("window", "mesh", "order")
    ds = xr.Dataset(
        data_vars={
            "rpm": (("time",), data["rpm"], {"long_name": "input shaft speed (held over each chunk)", "units": "rpm"}),
            "mesh_te": (("time", "mesh"), data["te"], {"long_name": "dynamic transmission error of each mesh: the "
                                                                    "mean of its helices' G q", "units": "m"}),
            "mesh_total_force": (("time", "mesh"), data["force"],
                                 {"long_name": "normal force of each mesh: the sum over its helices", "units": "N"}),
            "te_order_amplitude": (wdims, np.abs(te_c), {"long_name": "order-tracked amplitude of the dynamic TE at "
                                                                      "mesh order k", "units": "m"}),
            "te_order_phase": (wdims, np.angle(te_c), {"long_name": "phase of the dynamic TE at mesh order k: "
                                                                    "te ~ A cos(k phi_m + phase)", "units": "rad"}),
            "force_order_amplitude": (wdims, np.abs(f_c), {"long_name": "order-tracked amplitude of the mesh force "
                                                                        "at mesh order k", "units": "N"}),
            "force_order_phase": (wdims, np.angle(f_c), {"long_name": "phase of the mesh force at mesh order k",
                                                         "units": "rad"}),
            "window_start": (("window",), t_w[:, 0] if nw else np.zeros(0), {"long_name": "time of a window's first "
                                                                                          "record", "units": "s"}),
            "window_end": (("window",), t_w[:, -1] if nw else np.zeros(0), {"long_name": "time of a window's last "
                                                                                         "record", "units": "s"}),
        },
        coords={
            "time": ("time", data["time"], {"units": "s", "long_name": "time from the profile's start"}),
            "window": ("window", np.arange(nw), {"long_name": "order-tracking window"}),
            "window_rpm": ("window", rpm_w, {"long_name": "input shaft speed of the window (mean of its samples)",
                                             "units": "rpm"}),
            "window_time": ("window", t_w.mean(axis=1) if nw else np.zeros(0), {"units": "s",
                                                                                "long_name": "window centre time"}),
            "mesh": ("mesh", list(groups), {"long_name": "mesh (a herringbone mesh: both helices)"}),
            "order": ("order", list(ORDERS), {"long_name": "mesh order", "units": "1"}),
        },
    )
    ds = ds.assign_coords(state=("state", list(data["state_names"])))
    ds["state_final"] = (("state",), data["state_final"], {"long_name": "dimensionless state (q, dq/dtau) at the "
                                                                      "end of the run-up", "units": "1"})
    ds.attrs.update({
        "title": "herringbone run-up", "train": run.name, "profile": profile.source,
        "profile_time_s": profile.time.tolist(), "profile_rpm": profile.rpm.tolist(),
        "steps_per_period": spp, "samples_per_period": samples_per_period, "window_periods": window_periods,
        "chunk_periods": chunk_periods, "transient_periods": n_tr, "inertial_load": int(inertial),
        "mesh_frequency_per_rpm_hz": float(spec.scales.omega_m / (2 * math.pi) / profile.rpm[0]),
        "omega_n_rad_s": spec.scales.omega_n, "length_scale_m": spec.scales.length,
        "input_torque_Nm": float(spec.info.get("input_torque") or 0.0), "static_equilibrium": eq.message,
        "config_toml": run.to_toml(comments=False),
        "interrupted": int(data["interrupted"]), "partial": int(data["interrupted"]),
        "time_done_s": float(data["time_done"]),
    })
    return ds
