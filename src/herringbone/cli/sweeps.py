"""Commands ``bifurcation`` and ``response``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import (
    app, ConfigArg, ConfigError, err, EXIT_INTERRUPTED, MAX_RECORDED, MAX_TRANSIENT, out, OutputOpt, SetOpt,
    TransientOpt, _announce, _check_steps, _distinct_values, _finite, _friendly, _load, _model_parameter,
    _output_dir, _progress_bar, _sampled_steps, _save, _train_size
)


# ------------------------------------------------------------------ bifurcation
@app.command()
@_friendly
def bifurcation(
    config_path: ConfigArg = "paper",
    param: Annotated[str, typer.Option(help="Study parameter (frequency, torque, mesh_damping, backlash, "
                                            "mesh_stiffness, bearing_damping, ...) or a dotted configuration path.")] = "frequency",
    range_: Annotated[tuple[float, float], typer.Option("--range", help="First and last value.")] = (0.5, 2.5),
    points: Annotated[int, typer.Option(min=2, max=100000, help="Number of values.")] = 401,
    output: OutputOpt = Path("out/bifurcation"),
    transient: Annotated[int, typer.Option(min=0, max=MAX_TRANSIENT, help="Transient periods of a cold start, and "
                                                                          "the most of any value.")] = 500,
    recorded: Annotated[int, typer.Option(min=2, max=MAX_RECORDED, help="Recorded periods at every value.")] = 300,
    lanes: Annotated[int, typer.Option(min=1, help="Chains per direction, each started cold: a speed option that "
                                                   "loses hysteresis at every chain start (1: continuation over "
                                                   "the whole range).")] = 1,
    early_end: Annotated[str, typer.Option(help="Transients that end once settled: continued (values started from "
                                                "their neighbour), all, or none (fixed transient).")] = "continued",
    lyapunov: Annotated[bool, typer.Option(help="Largest Lyapunov exponent where not periodic.")] = True,
    down: Annotated[bool, typer.Option(help="Also sweep down (hysteresis).")] = True,
    overrides: SetOpt = None,
):
    """Bifurcation diagram versus any parameter, swept up and down with continuation.

    Each direction carries the state from value to value over the whole range (the two directions run
    together); a continued value's transient ends once its Poincaré points have settled. Cold starts are
    marked on the figures and counted on the console.

    After Ctrl-C, OUTPUT/bifurcation.nc holds the values finished (variable 'computed'); exit code 130.
    """
    import numpy as np

    from ..integrate.budget import RunClock, bifurcation_size, record_rate
    from ..results.bifurcation import bifurcation as run
    from ..results.parameters import configs_for

    from ..analysis.bifurcation import EARLY_END

    if early_end not in EARLY_END:
        raise ConfigError([f"--early-end {early_end!r}: must be one of {', '.join(EARLY_END)}"], "command line")
    a, b = (_finite("--range", v, positive=False) for v in range_)
    if not b > a:
        raise ConfigError([f"--range {a} {b}: the last value must be larger than the first"], "command line")
    values = _distinct_values(a, b, points, f"--range {a!r} {b!r} with --points {points}",
                              "widen --range or use fewer --points")
    config = _load(config_path, overrides)
    par = _model_parameter(param, "--param", config)
    try:
        ends = configs_for(config, par, [a, b])
    except ConfigError as e:
        raise ConfigError([f"--range {a} {b} of --param {param}: {p}" for p in e.problems], "command line") from None
    spp = _sampled_steps(config, "bifurcation", 32)
    directions = ("up", "down") if down else ("up",)
    size = bifurcation_size(points=points, directions=len(directions), steps_per_period=spp,
                            transient_periods=transient, recorded_periods=recorded,
                            lyapunov_periods=200 if lyapunov else 0,
                            reduce="use fewer --points or --recorded periods", n_state=_train_size(config)["n_state"])
    size.check()
    _output_dir(output)
    for v, cfg in zip((a, b), ends):
        _check_steps(cfg, f" (at --param {param} = {v:g})")
    _announce(size)
    with RunClock() as clock, _progress_bar(f"bifurcation {param}", "periods") as bar:
        task = bar.add_task("sweep", total=None)
        res = run(config, param, values, directions=directions,
                  transient_periods=transient, recorded_periods=recorded, lanes=lanes, early_end=early_end,
                  lyapunov=lyapunov, spectra=True,
                  progress=lambda done, total: bar.update(task, completed=done, total=total))
    attrs = res.dataset.attrs
    if not attrs["interrupted"]:
        record_rate("batch", size.work, clock.seconds)
    res.to_netcdf(output / "bifurcation.nc")
    for helix in res.helices:
        _save(res.plot_diagram(helix=helix), output / f"bifurcation_{helix}")
        _save(res.plot_waterfall(helix=helix), output / f"waterfall_{helix}")
    if lyapunov and "lyapunov" in res.dataset:
        _save(res.plot_lyapunov(), output / "lyapunov")
    table = res.regime_table()
    from ..io.atomic import write_text

    write_text(output / "regimes.txt", table + "\n")
    out.print(table, markup=False)
    out.print(res.continuation_summary(), markup=False)
    out.print(f"[green]wrote {output}/bifurcation.nc, figures and regimes.txt[/]")
    if attrs["interrupted"]:
        done = res.dataset.computed.values
        err.print(f"[yellow]interrupted[/]: {int(done.sum())} of {len(directions) * points} values finished "
                  f"(directions {', '.join(map(str, res.dataset.direction.values))} of {', '.join(directions)}); "
                  f"{output}/bifurcation.nc holds them (attrs partial = {attrs['partial']}, variable 'computed')",
                  soft_wrap=True)
        raise typer.Exit(EXIT_INTERRUPTED)


# ------------------------------------------------------------------ response
@app.command()
@_friendly
def response(
    config_path: ConfigArg = "paper",
    output: OutputOpt = Path("out/response"),
    transient: TransientOpt = None,
    recorded: Annotated[int, typer.Option(min=4, max=MAX_RECORDED, help="Recorded periods.")] = 200,
    overrides: SetOpt = None,
):
    """Phase portrait, Poincaré section, spectrum, wavelet map and motion regime of one operating point.

    After Ctrl-C, OUTPUT/response.nc holds the analysis of the recorded periods finished (attrs partial = 1;
    at least 4 recorded periods, else nothing is written); exit code 130.
    """
    from ..integrate.budget import response_size
    from ..results.response import response as run

    config = _load(config_path, overrides)
    spp = _sampled_steps(config, "response", 64)
    n_tr = config.integration.transient_periods if transient is None else transient
    size = response_size(points=1, steps_per_period=spp, transient_periods=n_tr, recorded_periods=recorded,
                         samples_per_period=64, lyapunov_periods=300,
                         reduce=f"record fewer periods (--recorded, now {recorded})",
                         n_state=_train_size(config)["n_state"], n_helices=_train_size(config)["n_helices"])
    size.check()
    _output_dir(output)
    _check_steps(config)
    _announce(size)
    with _progress_bar("response", "periods") as bar:
        task = bar.add_task("response", total=None)
        res = run(config, transient_periods=transient, recorded_periods=recorded, keep_partial=True,
                  progress=lambda done, total: bar.update(task, completed=done, total=total))
    res.to_netcdf(output / "response.nc")
    _save(res.plot_overview(), output / "overview")
    _save(res.plot_wavelet(), output / "wavelet")
    a = res.dataset.attrs
    contact = ", ".join(f"{h} {c}" for h, c in res.contact().items())
    out.print(f"omega_e = {a['frequency_ratio']:.4g}: motion {a['regime']} ({a['motion_kind']}); contact: {contact}")
    if a["lyapunov_per_period"] == a["lyapunov_per_period"]:
        out.print(f"largest Lyapunov exponent {a['lyapunov_per_period']:.4g} +- {a['lyapunov_error']:.2g} per period; "
                  f"0-1 test K = {a['zero_one_K']:.3g}")
    first = res.helices[0]
    for f, amp in res.dominant_frequencies(first, 3):
        out.print(f"  {first} peak at {f:.4f} cycles per unit tau ({f / a['excitation_frequency']:.3f} x excitation), "
                  f"amplitude {amp:.3g}")
    out.print(f"[green]wrote {output}/response.nc, overview and wavelet figures[/]")
    if res.interrupted:
        err.print(f"[yellow]interrupted[/] after {a['periods_done']} of {n_tr + recorded} excitation periods"
                  f"{'' if a['periods_done'] < n_tr + recorded else ' (before the Lyapunov exponent)'}: "
                  f"{output}/response.nc holds the analysis of what was finished (attrs partial = {a['partial']})",
                  soft_wrap=True)
        raise typer.Exit(EXIT_INTERRUPTED)


