"""Command ``map``: a 2-D map of motion regimes on dask.distributed."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import (
    app, ConfigArg, ConfigError, err, out, SetOpt, _announce, _distinct_values, _friendly, _load, _model_parameter,
    _progress_bar, _save
)


# ------------------------------------------------------------------ map
@app.command("map")
@_friendly
def map_(
    config_path: ConfigArg = "paper",
    x: Annotated[tuple[str, float, float, int], typer.Option(help="PARAM A B NX: the x parameter, range and count.")] = (
        "frequency", 0.5, 2.5, 100),
    y: Annotated[tuple[str, float, float, int], typer.Option(help="PARAM C D NY: the y parameter, range and count.")] = (
        "mesh_damping", 0.02, 0.3, 100),
    output: Annotated[Path, typer.Option("--output", "-o", help="Zarr store (resumed if it holds this map).")] = Path(
        "out/map.zarr"),
    scheduler: Annotated[Optional[str], typer.Option(help="Address of an existing Dask scheduler (tls://HOST:PORT "
                                                          "with --tls-*, or tcp://HOST:PORT); 'serial' for no "
                                                          "cluster; default: a local TLS cluster on loopback.")] = None,
    tls_ca_file: Annotated[Optional[Path], typer.Option(help="CA certificate (PEM) of a tls:// --scheduler.")] = None,
    tls_cert: Annotated[Optional[Path], typer.Option(help="Client certificate (PEM) for a tls:// --scheduler.")] = None,
    tls_key: Annotated[Optional[Path], typer.Option(help="Client private key (PEM), unless --tls-cert holds it.")] = None,
    workers: Annotated[int, typer.Option(min=1, help="Workers of the local cluster.")] = 2,
    chunk: Annotated[int, typer.Option(min=1, help="Points per task, at most.")] = 256,
    steps_per_period: Annotated[int, typer.Option(min=16)] = 128,
    transient: Annotated[int, typer.Option(min=0)] = 300,
    recorded: Annotated[int, typer.Option(min=4)] = 100,
    lyapunov_periods: Annotated[int, typer.Option(min=10)] = 100,
    samples_per_period: Annotated[int, typer.Option(min=2, help="Samples per period for the statistics.")] = 16,
    overrides: SetOpt = None,
):
    """A 2-D map of motion regimes over two parameters, on dask.distributed, into a resumable Zarr store."""
    from ..distributed.evaluate import MapSettings
    from ..distributed.map import MapSpec, TLSFiles, figure_dir, open_map, preflight, run_map
    from ..io.atomic import prepare_output_dir

    config = _load(config_path, overrides)
    for option, name in (("--x", x[0]), ("--y", y[0])):
        _model_parameter(name, option, config, unknown_ok=True)  # an unknown name: MapSpec reports it, naming the option
    settings = MapSettings(steps_per_period, transient, recorded, lyapunov_periods, samples_per_period)
    spec = MapSpec(config, x[0], (x[1], x[2]), x[3], y[0], (y[1], y[2]), y[3], settings, chunk)
    for option, (name, a, b, n) in (("--x", x), ("--y", y)):
        _distinct_values(a, b, n, f"{option} {name} {a!r} {b!r} {n}", f"widen the range of {option} or use fewer points")
    if tls_ca_file is None and tls_cert is None and tls_key is None:
        tls = None
    elif tls_ca_file is None or tls_cert is None:
        raise ConfigError(["--tls-ca-file and --tls-cert are both needed for a tls:// --scheduler"], "command line")
    else:
        tls = TLSFiles(tls_ca_file, tls_cert, tls_key)
    size = preflight(spec, output, scheduler=scheduler, tls=tls)  # everything that can be refused, before any work
    figdir = prepare_output_dir(figure_dir(output), "--output")
    if scheduler is None:  # a local cluster: its workers share this machine's cores
        import dataclasses
        import os

        size = dataclasses.replace(size, parallel=max(1, min(workers, os.cpu_count() or 1)))
    _announce(size)
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn

    with _progress_bar("map", "points", (TextColumn("[bold]map[/]"), BarColumn(), MofNCompleteColumn(),
                                         TextColumn("points"), TextColumn("{task.fields[rate]}"),
                                         TimeRemainingColumn())) as bar:
        task = bar.add_task("map", total=spec.nx * spec.ny, rate="")
        shown = {"dash": False}

        def progress(done, total, info):
            if info.get("dashboard") and not shown["dash"]:
                err.print(f"Dask dashboard: {info['dashboard']}")
                shown["dash"] = True
            bar.update(task, completed=done, total=total, rate=f"{info['rate']:.1f} points/s" if info["rate"] else "")

        try:
            res = run_map(spec, output, scheduler=scheduler, n_workers=workers, tls=tls, progress=progress)
        except KeyboardInterrupt:
            err.print(f"map: every finished chunk is kept in {output}; the same command resumes from there")
            raise
    ds = open_map(output)
    from ..plotting.maps import plot_map

    for var in ("regime", "period", "lyapunov", "rms_mesh_force"):
        _save(plot_map(ds, var), figdir / f"map_{var}")
    out.print(f"[green]{res.chunks_computed} chunks computed now, {ds.attrs['chunks_done']} of "
              f"{ds.attrs['chunks_total']} done[/]; store {output}, figures in {figdir}/")

