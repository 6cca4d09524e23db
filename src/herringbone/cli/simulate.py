"""Command ``simulate``: one operating point integrated in time."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import (
    app, ConfigArg, ConfigError, err, EXIT_INTERRUPTED, MAX_RECORDED, out, OutputOpt, SetOpt, TransientOpt,
    _announce, _check_steps, _finite, _friendly, _load, _output_dir, _progress_bar, _save, _train_size
)


# ------------------------------------------------------------------ simulate
@app.command()
@_friendly
def simulate(
    config_path: ConfigArg = "paper",
    output: OutputOpt = Path("out/simulate"),
    overrides: SetOpt = None,
    transient: TransientOpt = None,
    periods: Annotated[Optional[int], typer.Option(min=1, max=MAX_RECORDED,
                                                   help="Recorded periods (default: from the configuration).")] = None,
    method: Annotated[Optional[str], typer.Option(help="rk4 or dop853 (default: from the configuration).")] = None,
    show_periods: Annotated[float, typer.Option(help="Excitation periods shown in the figures (> 0).")] = 20.0,
    run_up: Annotated[Optional[tuple[float, float]], typer.Option(
        "--run-up", help="Run-up: input shaft speed from A to B rpm over --duration seconds (B < A: a run-down); "
                         "writes OUTPUT/run_up.nc and the order-tracking figures.")] = None,
    duration: Annotated[Optional[float], typer.Option(help="Run-up time in seconds (with --run-up).")] = None,
    speed_profile: Annotated[Optional[Path], typer.Option(
        help="Run-up along a speed profile: a CSV file of two columns, time in s and input shaft speed in rpm.")] = None,
    sweep: Annotated[Optional[Path], typer.Option(
        help="A speed sweep's speed_sweep.nc whose steady-state TE orders are drawn over the run-up's.")] = None,
    window_periods: Annotated[Optional[int], typer.Option(
        min=1, max=100000, help="Run-up: mesh periods per order-tracking window (default 8).")] = None,
):
    """Integrate the model and write OUTPUT/result.nc and the time-history figures.

    With --run-up A B --duration S (or --speed-profile FILE): integrate through a time-varying speed and
    write OUTPUT/run_up.nc with the mesh orders tracked against speed (see docs/run_up.md).

    After Ctrl-C, OUTPUT/result.nc holds the records finished (attrs partial = 1); exit code 130.
    """
    if run_up is not None or speed_profile is not None or any(x is not None for x in (duration, sweep, window_periods)):
        return _run_up(config_path, output, overrides, transient, periods, method, run_up, duration, speed_profile,
                       sweep, window_periods)
    from ..integrate.budget import RunClock, record_rate, simulation_size
    from ..results.simulation import simulate as run

    if method is not None and method not in ("rk4", "dop853"):
        raise ConfigError([f"--method {method!r}: must be 'rk4' or 'dop853'"], "command line")
    _finite("--show-periods", show_periods)
    config = _load(config_path, overrides)
    ic = config.integration
    n_tr = ic.transient_periods if transient is None else transient
    n_rec = ic.recorded_periods if periods is None else periods
    size = simulation_size(
        points=1, steps_per_period=ic.steps_per_period, transient_periods=n_tr, recorded_periods=n_rec,
        record_every=ic.record_every, method=method or ic.method,
        reduce=(f"record fewer periods (--periods, now {n_rec}) or record less often "
                f"(--set integration.record_every=K, K a divisor of integration.steps_per_period = "
                f"{ic.steps_per_period}; now {ic.record_every})"), **_train_size(config))
    size.check()
    _output_dir(output)
    if (method or ic.method) == "rk4":
        _check_steps(config)
    _announce(size)
    with RunClock() as clock, _progress_bar("simulate", "periods") as bar:
        task = bar.add_task("simulate", total=None)
        result = run(config, method=method, transient_periods=transient, recorded_periods=periods,
                     progress=lambda done, total: bar.update(task, completed=done, total=total))
    if not result.interrupted:
        record_rate(size.kind, size.work, clock.seconds)
    path = result.to_netcdf(output / "result.nc")
    ds = result.dataset
    n = ds.sizes["time"]
    figures = {}
    if n >= 2:
        figures = {
            "mesh_response": result.plot_mesh_response(n_periods=show_periods),
            "mesh_response_si": result.plot_mesh_response(n_periods=show_periods, dimensionless=False),
            "mesh_force": result.plot_mesh_force(n_periods=show_periods),
            "bearing_forces": result.plot_bearing_forces(n_periods=show_periods),
        }
        if "planetary" in ds.attrs.get("config_toml", ""):  # a stage: the orbits of its central members
            figures["orbits"] = result.plot_orbits(n_periods=show_periods)
        if "mesh_te" in ds and float(ds.time[-1] - ds.time[0]) >= result.order_reference().mesh_period_s:
            figures["order_spectrum"] = result.plot_order_spectrum()  # the TE of every mesh, in input-shaft orders
            if "bearing_force" in ds:  # the reaction |F| of every bearing, with its cage and ball-pass lines
                figures["bearing_order_spectrum"] = result.plot_order_spectrum("bearing_force_magnitude")
    for name, fig in figures.items():
        _save(fig, output / name)
    out.print(f"[green]{result.message}[/]")
    out.print(f"wrote {path} and {len(figures)} figures (PNG and SVG) to {output}/")
    for helix in ds.helix.values if n else ():
        x = ds.mesh_deflection.sel(helix=helix)
        f = ds.mesh_force.sel(helix=helix)
        out.print(
            f"  helix {helix}: mesh deflection {float(x.min()) * 1e6:.4g} .. {float(x.max()) * 1e6:.4g} um, "
            f"mesh force mean {float(f.mean()):.4g} N, rms dynamic {float(f.std()):.4g} N"
        )
    if result.interrupted:
        err.print(f"[yellow]interrupted[/] after {ds.attrs['periods_done']} of {n_tr + n_rec} excitation periods: "
                  f"{path} holds the {n} records finished (attrs partial = {ds.attrs['partial']})", soft_wrap=True)
        raise typer.Exit(EXIT_INTERRUPTED)




def _run_up(config_path, output, overrides, transient, periods, method, ramp, duration, speed_profile, sweep,
            window_periods):
    """``simulate --run-up`` / ``--speed-profile``: the run-up, its dataset and figures."""
    from ..results.run_up import _sweep_dataset, linear_profile, read_speed_profile, run_up

    problems = []
    if ramp is None and speed_profile is None:
        given = [o for o, v in (("--duration", duration), ("--sweep", sweep), ("--window-periods", window_periods))
                 if v is not None]
        problems.append(f"{', '.join(given)}: only with a run-up (--run-up A B --duration S, or --speed-profile FILE)")
    if ramp is not None and speed_profile is not None:
        problems.append("--run-up and --speed-profile: give one speed profile, not both")
    if ramp is not None and duration is None:
        problems.append("--run-up A B needs --duration S (the run-up time in seconds)")
    if speed_profile is not None and duration is not None:
        problems.append(f"--duration {duration:g} with --speed-profile: the profile's file gives the times")
    if periods is not None:
        problems.append(f"--periods {periods}: a run-up records its whole profile (set its time with --duration)")
    if method not in (None, "rk4"):
        problems.append(f"--method {method}: a run-up integrates with the compiled RK4 only")
    if problems:
        raise ConfigError(problems, "command line")
    config = _load(config_path, overrides)
    profile = linear_profile(ramp[0], ramp[1], duration) if ramp is not None else read_speed_profile(speed_profile)
    steady = _sweep_dataset(sweep) if sweep is not None else None
    if steady is not None:
        from ..results.simulation import mesh_helices

        missing = [m for m in mesh_helices(config.spec()) if m not in [str(x) for x in steady.mesh.values]]
        if missing:
            raise ConfigError([f"--sweep {sweep}: the speed sweep has no mesh {', '.join(map(repr, missing))} of this "
                               f"train (its meshes: {', '.join(str(x) for x in steady.mesh.values)}); was it "
                               "computed for another train?"], "command line")
    _output_dir(output)
    with _progress_bar("run-up", "ms") as bar:
        task = bar.add_task("run-up", total=None)
        result = run_up(config, profile, transient_periods=transient, window_periods=window_periods or 8,
                        progress=lambda done, total: bar.update(task, completed=done, total=total))
    path = result.to_netcdf(output / "run_up.nc")
    figures = {"run_up": result.plot_run_up()}
    for m in result.meshes:
        figures[f"order_tracking_{m}"] = result.plot_order_tracking(steady, mesh=m)
    for name, fig in figures.items():
        _save(fig, output / name)
    ds = result.dataset
    out.print(f"wrote {path} and {len(figures)} figures (PNG and SVG) to {output}/")
    if ds.sizes["window"]:
        for m in result.meshes:
            rpm, amp = result.peak(m, 1)
            out.print(f"  mesh {m}: largest order-tracked TE at mesh order 1: {amp * 1e6:.4g} um at {rpm:.5g} rpm "
                      f"({ds.sizes['window']} windows of {ds.attrs['window_periods']} mesh periods)")
    else:
        out.print(f"  the profile is shorter than one window of {ds.attrs['window_periods']} mesh periods: no orders "
                  "tracked (lengthen it or lower --window-periods)")
    if result.interrupted:
        err.print(f"[yellow]interrupted[/] at t = {ds.attrs['time_done_s']:.6g} s of the profile's "
                  f"{ds.attrs['profile_time_s'][-1] - ds.attrs['profile_time_s'][0]:.6g} s: {path} holds the "
                  f"{ds.sizes['time']} records finished (attrs partial = 1)", soft_wrap=True)
        raise typer.Exit(EXIT_INTERRUPTED)
