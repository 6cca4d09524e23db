"""Two-parameter maps of motion regimes on dask.distributed, with a resumable, verified Zarr store.

``run_map`` cuts the grid into blocks of points, sends each block as one task (the
compiled batched kernel integrates the block's points together on a worker), and writes
every finished block to the Zarr store as soon as it arrives. Running it again after an
interruption (Ctrl-C, a killed client, a killed worker, a reboot) or after damage to the
store computes only the missing or damaged blocks; the result equals that of an
uninterrupted run bit for bit, and is the same serially, on a local cluster and with
another chunking.

Everything a run can refuse is checked before any work starts (:func:`preflight`): the
parameters, ranges and counts, the output path, an existing store's specification, and
the scheduler address. Without a scheduler address a local cluster of worker processes
is started on loopback, with TLS and temporary credentials (only this process holds the
key, so other users of the machine cannot submit work to it); with one, the map runs on
that existing cluster (a ``tls://`` address with the user's certificates, see
:class:`TLSFiles`). ``scheduler="serial"`` runs the blocks in this process.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import math
import signal
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np

from .. import __version__
from ..config.run import RunConfig, as_run_config
from ..errors import ConfigError, HerringboneError, OutputError
from ..results.parameters import StudyParameter, resolve_parameter
from .evaluate import MapSettings, evaluate_points, specs_on_grid
from .store import MapStore, MapStoreError, block_points

__all__ = ["MapSpec", "MapResult", "TLSFiles", "run_map", "preflight", "map_run_size", "compute_chunk", "open_map",
           "figure_dir", "MapStoreError", "MAX_POINTS_PER_AXIS", "MAX_POINTS", "config_of"]

log = logging.getLogger(__name__)

#: ``progress(points_done, points_total, info)`` with info = {"rate": points/s, "dashboard": url or None}
MapProgress = Callable[[int, int, dict], None]

#: Largest count per axis, and largest number of points of a map (a 3000 x 3000 map takes days on a laptop).
MAX_POINTS_PER_AXIS = 10_000
MAX_POINTS = 10_000_000
#: Largest number of points per task.
MAX_CHUNK = 100_000
#: Seconds to wait for a scheduler to accept a TCP connection, and for the Dask handshake.
CONNECT_TIMEOUT = 5.0
HANDSHAKE_TIMEOUT = 15.0


@dataclass(frozen=True)
class MapSpec:
    """A map: the configuration, two parameters with their ranges and counts, settings, chunking.

    ``config`` is a RunConfig, or anything :func:`~herringbone.config.run.as_run_config` accepts
    (a HerringboneConfig, a TrainConfig), stored as a RunConfig. Parameters are short names or
    paths of that configuration (:func:`~herringbone.results.parameters.resolve_parameter`).

    Raises
    ------
    ConfigError
        For an unknown parameter, the same parameter on both axes, a range that is not
        finite or not increasing, a count outside [2, :data:`MAX_POINTS_PER_AXIS`], or a
        chunk outside [1, :data:`MAX_CHUNK`]; each problem names the command-line option.
    """

    config: RunConfig
    x_param: str
    x_range: tuple[float, float]
    nx: int
    y_param: str
    y_range: tuple[float, float]
    ny: int
    settings: MapSettings = MapSettings()
    chunk: int = 256  # the command's --chunk default too (cli/map.py); benchmarks/README.md, bench_map.py

    def __post_init__(self):
        object.__setattr__(self, "config", as_run_config(self.config))
        problems = []
        params = {}
        for axis in ("x", "y"):
            option, name = f"--{axis}", getattr(self, f"{axis}_param")
            try:
                params[axis] = resolve_parameter(name, self.config)
            except ConfigError as e:
                problems += [p.replace("--param", option, 1) for p in e.problems]
            problems += _axis_problems(option, name, getattr(self, f"{axis}_range"), getattr(self, f"n{axis}"))
        if len(params) == 2:
            both = sorted(set(params["x"].paths) & set(params["y"].paths))
            if both:
                problems.append(f"--x '{self.x_param}' and --y '{self.y_param}' both vary {', '.join(both)}: "
                                "a map needs two different parameters")
        if not problems and self.nx * self.ny > MAX_POINTS:
            problems.append(f"--x/--y: {self.nx} x {self.ny} = {self.nx * self.ny} points is more than the "
                            f"{MAX_POINTS} a map may have; use fewer points")
        if isinstance(self.chunk, bool) or not isinstance(self.chunk, (int, np.integer)) or not (
                1 <= self.chunk <= MAX_CHUNK):
            problems.append(f"--chunk = {self.chunk!r} must be an integer in [1, {MAX_CHUNK}]")
        if not isinstance(self.settings, MapSettings):
            problems.append(f"settings must be a MapSettings, not {type(self.settings).__name__}")
        if problems:
            raise ConfigError(problems, "map")

    def parameters(self) -> tuple[StudyParameter, StudyParameter]:
        return resolve_parameter(self.x_param, self.config), resolve_parameter(self.y_param, self.config)

    def check_values(self) -> None:
        """Validate the configuration at the four corners of the grid (every parameter is checked on its range).

        Raises
        ------
        ConfigError
            Naming the option (--x or --y), the value and the configuration field's own message.
        """
        xp, yp = self.parameters()
        problems = []
        for xv in self.x_range:
            for yv in self.y_range:
                values = {p: float(xv) for p in xp.paths} | {p: float(yv) for p in yp.paths}
                try:
                    self.config.with_values(values)
                except ConfigError as e:
                    at = f"--x {self.x_param}={xv:g}, --y {self.y_param}={yv:g}"
                    problems += [f"{at}: {p}" for p in e.problems if f"{at}: {p}" not in problems]
        if problems:
            raise ConfigError(problems, "map range")

    def to_dict(self) -> dict:
        """Plain data: what the store's fingerprint is made of (and what a worker needs).

        Besides the configuration (``config_toml``, ``config_format`` "flat" or "train"), grid,
        settings and chunking: the axes' configuration paths, labels and units (``axes``), and the
        element names of the outputs' trailing dimensions (``helices``, ``bearings``).
        """
        from ..analysis.pipeline import bearing_names, helix_names

        xp, yp = self.parameters()
        spec = self.config.spec()
        return {
            "herringbone": __version__, "config_toml": self.config.to_toml(comments=False),
            "config_format": "flat" if self.config.flat is not None else "train",
            "x_param": self.x_param, "x_range": [float(v) for v in self.x_range], "nx": int(self.nx),
            "y_param": self.y_param, "y_range": [float(v) for v in self.y_range], "ny": int(self.ny),
            "axes": {axis: {"parameter": par.name, "paths": list(par.paths), "label": par.label, "unit": par.unit}
                     for axis, par in (("x", xp), ("y", yp))},
            "helices": list(helix_names(spec)), "bearings": list(bearing_names(spec)),
            "settings": self.settings.to_dict(), "chunk": int(self.chunk),
        }

    def grid(self) -> np.ndarray:
        """(x, y) of every flat point index iy * nx + ix, shape (nx ny, 2)."""
        xs = np.linspace(*self.x_range, self.nx)
        ys = np.linspace(*self.y_range, self.ny)
        X, Y = np.meshgrid(xs, ys)
        return np.stack([X.ravel(), Y.ravel()], axis=1)


def _axis_problems(option: str, name: str, rng, n) -> list[str]:
    problems = []
    try:
        a, b = (float(v) for v in rng)
    except (TypeError, ValueError):
        return [f"{option} {name}: the range {rng!r} must be two numbers A B"]
    if not (math.isfinite(a) and math.isfinite(b)):
        problems.append(f"{option} {name}: the range {a:g} {b:g} must be finite")
    elif a == b:
        problems.append(f"{option} {name}: the range {a:g} {b:g} is empty; need A < B")
    elif a > b:
        problems.append(f"{option} {name}: the range {a:g} {b:g} is reversed; need A < B (write {b:g} {a:g})")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        problems.append(f"{option} {name}: the count {n!r} must be an integer in [2, {MAX_POINTS_PER_AXIS}]")
    elif not 2 <= n <= MAX_POINTS_PER_AXIS:
        problems.append(f"{option} {name}: the count {n} is outside [2, {MAX_POINTS_PER_AXIS}]")
    return problems


@dataclass(frozen=True)
class TLSFiles:
    """The user's TLS files for a ``tls://`` scheduler (PEM): the CA certificate, the client certificate and key.

    ``key`` may be None when ``cert`` holds the key too.
    """

    ca_file: str | Path
    cert: str | Path
    key: str | Path | None = None

    def check(self) -> None:
        """Raises ConfigError naming the option of a file that is missing or unreadable."""
        problems = []
        for option, f in (("--tls-ca-file", self.ca_file), ("--tls-cert", self.cert), ("--tls-key", self.key)):
            if f is None:
                continue
            p = Path(f)
            if not p.is_file():
                problems.append(f"{option} '{p}': no such file")
            else:
                try:
                    with open(p, "rb") as fh:
                        head = fh.read(4096)
                except OSError as e:
                    problems.append(f"{option} '{p}': cannot be read ({e.strerror})")
                    continue
                if b"-----BEGIN" not in head:
                    problems.append(f"{option} '{p}': not a PEM file (no '-----BEGIN' line)")
        if problems:
            raise ConfigError(problems, "TLS options")

    def security(self):
        """A ``distributed.Security`` for a client that requires encryption."""
        from distributed import Security

        return Security(tls_ca_file=str(self.ca_file), tls_client_cert=str(self.cert),
                        tls_client_key=None if self.key is None else str(self.key), require_encryption=True)


def figure_dir(output: str | Path) -> Path:
    """Folder of a map's figures: the store's name without its suffix (``map.zarr`` -> ``map``), else ``NAME_figures``."""
    output = Path(output)
    return output.with_suffix("") if output.suffix else output.with_name(output.name + "_figures")


def compute_chunk(spec: dict, chunk_id: int, threads: int | None = None) -> tuple[int, dict]:
    """Evaluate one block of a map (runs on a worker; everything it needs is in ``spec``)."""
    if threads:
        import numba

        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    config, guess = _base_point(spec["config_toml"], spec["config_format"])
    xs = np.linspace(*spec["x_range"], spec["nx"])
    ys = np.linspace(*spec["y_range"], spec["ny"])
    idx = block_points(spec["nx"], spec["ny"], spec["chunk"], chunk_id)
    xy = np.stack([xs[idx % spec["nx"]], ys[idx // spec["nx"]]], axis=1)
    specs = specs_on_grid(config, spec["axes"]["x"]["paths"], spec["axes"]["y"]["paths"], xy)
    return chunk_id, evaluate_points(specs, MapSettings(**spec["settings"]), guess=guess)


@functools.lru_cache(maxsize=4)
def _base_point(config_toml: str, config_format: str):
    """The map's configuration and the static equilibrium of its base point (the guess of every point's static
    solve), once per worker process and map (both depend on the configuration's text alone)."""
    from ..systems.train_statics import static_equilibrium

    config = config_of({"config_toml": config_toml, "config_format": config_format})
    guess = static_equilibrium(config.spec()).q
    guess.setflags(write=False)
    return config, guess


def config_of(spec: dict) -> RunConfig:
    """The RunConfig of a map specification (its TOML text, in its format)."""
    import tomllib

    data = tomllib.loads(spec["config_toml"])
    if spec["config_format"] == "train":
        from ..config.train import parse_train

        return RunConfig(parse_train(data, "map specification"))
    from ..config import parse_config

    return RunConfig.from_flat(parse_config(data))


@dataclass(frozen=True)
class MapResult:
    """Outcome of :func:`run_map`: the store and its dataset.

    ``repaired`` lists the finished blocks that were found damaged and recomputed;
    ``scheduler`` is the address the map ran on (``tls://127.0.0.1:...`` for the local cluster).
    """

    path: Path
    chunks_computed: int
    chunks_total: int
    dashboard: str | None
    seconds: float
    repaired: tuple[int, ...] = ()
    scheduler: str | None = None

    def dataset(self):
        """The map as an xarray Dataset (dims y, x), verified."""
        return open_map(self.path)


def open_map(path: str | Path):
    """Read a map store as a verified xarray Dataset (dims y, x); points of unfinished blocks are NaN or -1.

    Raises
    ------
    MapStoreError
        If ``path`` is not a map store, or a finished block fails its checksum (the message
        names the blocks; running the map again recomputes them).
    """
    path = Path(path)
    if not path.exists():
        raise MapStoreError(f"'{path}': no such map store")
    return MapStore.read(path, mode="r").to_dataset()


def _check_scheduler(scheduler: str | None, tls: TLSFiles | None) -> None:
    """Refuse an address that is malformed, needs certificates that are not given, or does not answer."""
    if scheduler is None or scheduler == "serial":
        if tls is not None:
            raise ConfigError(["--tls-ca-file/--tls-cert/--tls-key are for a tls:// --scheduler address; the local "
                               "cluster makes its own temporary credentials"], "command line")
        return
    parts = urlsplit(scheduler if "://" in scheduler else f"tcp://{scheduler}")
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme not in ("tcp", "tls") or not parts.hostname or port is None or parts.path not in ("", "/"):
        raise ConfigError([f"--scheduler '{scheduler}' is not an address of the form tls://HOST:PORT or "
                           "tcp://HOST:PORT (or 'serial' for no cluster)"], "command line")
    if parts.scheme == "tls":
        if tls is None:
            import dask

            if not dask.config.get("distributed.comm.tls.ca-file", None):
                raise ConfigError([f"--scheduler '{scheduler}' uses TLS: give --tls-ca-file, --tls-cert and "
                                   "--tls-key (or set distributed.comm.tls.* in the Dask configuration)"],
                                  "command line")
        else:
            tls.check()
    elif tls is not None:
        raise ConfigError([f"--scheduler '{scheduler}' is a plain tcp:// address: the TLS files need tls://"],
                          "command line")
    try:
        with socket.create_connection((parts.hostname, port), timeout=CONNECT_TIMEOUT):
            pass
    except OSError as e:
        reason = "timed out" if isinstance(e, TimeoutError) else (e.strerror or type(e).__name__)
        raise HerringboneError(f"--scheduler '{scheduler}': no Dask scheduler answers at {parts.hostname}:{port} "
                               f"({reason}); start one (dask scheduler), check the address, or leave "
                               "--scheduler out for a local cluster") from None


def preflight(spec: MapSpec, path: str | Path, *, scheduler: str | None = None,
              tls: TLSFiles | None = None):
    """Everything :func:`run_map` can refuse, checked before any work (and without writing anything but the
    output's parent folder).

    Returns
    -------
    herringbone.integrate.budget.RunSize
        The estimated size of the work still to do (:func:`map_run_size`).

    Raises
    ------
    RunTooLarge
        The map, or one worker's chunk, cannot fit in the memory available; the message names
        ``--chunk``, ``--recorded`` and the point counts.
    ConfigError
        A parameter value outside its field's range at a corner of the grid, or bad scheduler / TLS options.
    OutputError
        ``path`` is an existing file, or its folder cannot be created or written.
    MapStoreError
        ``path`` holds something other than this map's store.
    HerringboneError
        No scheduler answers at the address.
    """
    from ..io.atomic import prepare_output_dir

    path = Path(path)
    spec.check_values()
    size = map_run_size(spec)
    size.check()
    done = 0.0
    if path.exists() or path.is_symlink():
        if not path.is_dir():
            raise OutputError(path, "--output must be a Zarr store (a folder), and this is an existing file; "
                                    "choose another path or remove the file")
        flags = MapStore.read(path, spec.to_dict(), mode="r").done_flags()
        done = float(flags.mean()) if flags.size else 0.0
    else:
        prepare_output_dir(path.parent, "--output")
    _check_scheduler(scheduler, tls)
    return map_run_size(spec, done_fraction=done) if done else size


def map_run_size(spec: MapSpec, done_fraction: float = 0.0):
    """Estimated work, time and memory of computing ``spec`` (:func:`herringbone.integrate.budget.map_size`).

    ``done_fraction`` of the blocks already finished in the store (resumed) are not counted
    in the work; the memory is that of the whole map.
    """
    from ..integrate.budget import map_size

    s = spec.settings
    points = spec.nx * spec.ny
    todo = points if not done_fraction else int(round(points * (1.0 - done_fraction)))
    size = map_size(points=points, chunk=spec.chunk, steps_per_period=s.steps_per_period,
                    transient_periods=s.transient_periods, recorded_periods=s.recorded_periods,
                    lyapunov_periods=s.lyapunov_periods, samples_per_period=s.samples_per_period,
                    reduce=(f"use a smaller --chunk (now {spec.chunk}) or fewer --recorded periods (now "
                            f"{s.recorded_periods}), or fewer points (the counts of --x and --y, now {spec.nx} x "
                            f"{spec.ny})"))
    if todo == points:
        return size
    return replace(size, point_steps=size.point_steps * todo // points,
                   detail=f"{todo} of the {size.detail} still to compute (resumed)")


def run_map(spec: MapSpec, path: str | Path, *, scheduler: str | None = None, n_workers: int = 2,
            tls: TLSFiles | None = None, progress: MapProgress | None = None) -> MapResult:
    """Compute the missing or damaged blocks of a map and write each to the Zarr store at ``path`` as it finishes.

    Parameters
    ----------
    spec : MapSpec
    path : str or Path
        Zarr store (created if absent; resumed if it holds this map; refused otherwise).
    scheduler : str, optional
        Address of an existing Dask scheduler (``tls://HOST:PORT`` with ``tls``, or
        ``tcp://HOST:PORT``); None starts a local cluster of ``n_workers`` processes on
        loopback with TLS and temporary credentials; ``"serial"`` computes in this process.
    tls : TLSFiles, optional
        The user's certificates for a ``tls://`` scheduler (else the Dask configuration's).
    progress : callable, optional
        ``progress(points_done, points_total, info)``.

    Raises
    ------
    ConfigError, OutputError, MapStoreError, HerringboneError
        See :func:`preflight`; all before any work starts.
    KeyboardInterrupt
        On Ctrl-C; the finished blocks are in the store and the next run resumes.
    """
    t0 = time.perf_counter()
    preflight(spec, path, scheduler=scheduler, tls=tls)
    data = spec.to_dict()
    store = MapStore.open(path, data)
    todo = store.pending()
    repaired = tuple(store.repaired)
    total_pts = store.n_points
    done_pts = total_pts - sum(len(store.chunk_indices(c)) for c in todo)
    info = {"rate": 0.0, "dashboard": None, "repaired": repaired}
    counter = {"chunks": 0, "points": 0}

    def finished(cid: int, res: dict, t_start: float) -> None:
        store.write(cid, res)
        counter["chunks"] += 1
        counter["points"] += len(store.chunk_indices(cid))
        if progress is not None:
            info["rate"] = counter["points"] / (time.perf_counter() - t_start)
            progress(done_pts + counter["points"], total_pts, info)

    if progress is not None:
        progress(done_pts, total_pts, info)
    if not todo:
        return MapResult(Path(path), 0, store.n_chunks, None, time.perf_counter() - t0, repaired, None)
    if scheduler == "serial":
        t_start = time.perf_counter()
        for cid in todo:
            finished(*compute_chunk(data, cid), t_start)
        return MapResult(Path(path), counter["chunks"], store.n_chunks, None, time.perf_counter() - t0, repaired,
                         "serial")
    with _dask_client(scheduler, n_workers, tls) as (client, threads):
        info["dashboard"] = client.dashboard_link
        address = client.scheduler.address
        log.info("dask scheduler %s, dashboard %s", address, info["dashboard"])
        if progress is not None:
            progress(done_pts, total_pts, info)
        from dask.distributed import as_completed

        fp = store.group.attrs["fingerprint"][:12]
        futures = [client.submit(compute_chunk, data, cid, threads, key=f"herringbone-map-{fp}-{cid}", pure=False,
                                 retries=3)
                   for cid in todo]
        t_start = time.perf_counter()
        for fut in as_completed(futures, loop=client.loop):
            finished(*fut.result(), t_start)
    return MapResult(Path(path), counter["chunks"], store.n_chunks, info["dashboard"], time.perf_counter() - t0,
                     repaired, address)


@contextlib.contextmanager
def _sigint_ignored():
    """Ignore SIGINT in the main thread for the duration (worker processes started meanwhile inherit it)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


#: Dask configuration of the local cluster's worker processes: without Dask's default ``MALLOC_TRIM_THRESHOLD_``
#: (65536). Setting glibc's trim threshold turns off its dynamic mmap threshold (mallopt(3)), so every NumPy
#: temporary above 128 KiB is a fresh mmap whose pages are faulted in and zeroed again at each use: a map's
#: chunks then took 1.37-1.41x the time on this package's 2-core machine (benchmarks/README.md, bench_map.py).
#: The workers keep Dask's OMP/MKL/OpenBLAS_NUM_THREADS = 1; a value set in the user's environment still wins.
LOCAL_WORKER_ENVIRON = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}


@contextlib.contextmanager
def _dask_client(scheduler: str | None, n_workers: int, tls: TLSFiles | None):
    """A ``distributed.Client`` that is never the global default (no dask configuration is left behind),
    on a new local TLS cluster or the given scheduler; closed, with its cluster, on exit.

    Worker processes of a local cluster ignore SIGINT, so Ctrl-C reaches only this process,
    which closes the cluster (no worker tracebacks).
    """
    from dask.distributed import Client, LocalCluster, Security

    logging.getLogger("distributed").setLevel(logging.ERROR)
    cluster = None
    try:
        if scheduler is None:
            import dask

            with _sigint_ignored(), dask.config.set(LOCAL_WORKER_ENVIRON):
                cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address="127.0.0.1:0", security=Security.temporary(),
                                       silence_logs=logging.CRITICAL)
            client = Client(cluster, security=cluster.security, set_as_default=False)
            from .plugins import IgnoreSigint

            client.register_plugin(IgnoreSigint(), name=IgnoreSigint.name)
            threads = 1
        else:
            security = tls.security() if tls is not None else None
            try:
                client = Client(scheduler, security=security, timeout=HANDSHAKE_TIMEOUT, set_as_default=False)
            except (OSError, TimeoutError) as e:
                raise HerringboneError(f"--scheduler '{scheduler}': the connection was not accepted within "
                                       f"{HANDSHAKE_TIMEOUT:g} s ({type(e).__name__}: {e}); check that it is a Dask "
                                       "scheduler and, for tls://, that the certificates are the cluster's") from None
            threads = None
    except BaseException:
        if cluster is not None:
            with _sigint_ignored():
                cluster.close()
        raise
    try:
        yield client, threads
    finally:
        with _sigint_ignored():  # a second Ctrl-C does not interrupt the clean-up
            client.close()
            if cluster is not None:
                cluster.close()
