"""Engineering commands: ``stiffness``, ``modes``, ``campbell``, ``speed-sweep``."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.table import Table

from .common import (
    app, ConfigArg, ConfigError, err, EXIT_INTERRUPTED, MAX_RECORDED, MAX_TRANSIENT, out, OutputOpt, SetOpt,
    _announce, _distinct_values, _finite, _friendly, _load, _output_dir, _progress_bar, _sampled_steps, _save,
    _train_size, _write_stdout
)


# ------------------------------------------------------------------ stiffness
@app.command()
@_friendly
def stiffness(
    config_path: ConfigArg = "paper",
    as_json: Annotated[bool, typer.Option("--json", help="Machine-readable output.")] = False,
    output: Annotated[Optional[Path], typer.Option("--output", "-o", help="Also write the figures of the mesh "
                                                   "stiffness wave and of the bearing load distribution here.")] = None,
    overrides: SetOpt = None,
):
    """Gear geometry, ISO 6336-1 method B stiffness, the rectangular mesh wave and its Fourier series (with -o:
    the figures of the wave, the paper's Fig. 3, and of the rolling-element loads at the static equilibrium)."""
    from ..model.stiffness_report import stiffness_report

    config = _load(config_path, overrides)
    if output is not None:
        _output_dir(output)
    spec = config.spec()
    report = stiffness_report(spec)
    if output is not None:
        from ..plotting.stiffness import plot_bearing_loads, plot_mesh_stiffness
        from ..systems.train_statics import static_equilibrium

        _save(plot_mesh_stiffness(spec), output / "mesh_stiffness")
        _save(plot_bearing_loads(spec, static_equilibrium(spec)), output / "bearing_loads")
    if config.flat is not None:  # settings named as the flat file names them
        from ..config.flat import flat_message

        report = {sec: [(k, v, u, flat_message(d)) for k, v, u, d in rows] for sec, rows in report.items()}
    if as_json:
        data = {sec: {k: {"value": v, "unit": u, "description": d} for k, v, u, d in rows} for sec, rows in report.items()}
        _write_stdout(json.dumps(data, indent=2) + "\n")
        return
    for section, rows in report.items():
        table = Table(title=section, title_justify="left", show_header=True, header_style="bold")
        for col in ("quantity", "value", "unit", "meaning"):
            table.add_column(col, justify="right" if col == "value" else "left")
        for key, value, unit, desc in rows:
            table.add_row(key, f"{value:.6g}", unit, desc)
        out.print(table)


# ------------------------------------------------------------------ modes
@app.command()
@_friendly
def modes(
    config_path: ConfigArg = "paper",
    as_json: Annotated[bool, typer.Option("--json", help="Machine-readable output.")] = False,
    overrides: SetOpt = None,
):
    """Natural frequencies and modes linearised at the static equilibrium, with each mode's mesh strain-energy share."""
    from ..systems.train_statics import modal_analysis

    run = _load(config_path, overrides)
    spec = run.spec()
    result = modal_analysis(spec)
    rows = result.table()
    omega_n = spec.scales.omega_n
    if "planetary" in spec.info:  # Lin and Parker's class of each mode (rotational, translational, planet)
        from ..model.planetary.train_stage import classify_modes

        for r, c in zip(rows, classify_modes(spec, run.train.planetary[0], result.frequency_hz, result.shapes)):
            r["class"] = c
    if as_json:
        _write_stdout(json.dumps({"omega_n_rad_s": omega_n, "equilibrium": result.equilibrium.message,
                                  "helices": list(result.helix_names), "modes": rows}, indent=2) + "\n")
        return
    table = Table(title=f"linearised modes of '{spec.name}' (omega_n = {omega_n:.6g} rad/s; "
                        f"{result.equilibrium.message})", title_justify="left")
    classes = ("class",) if rows and "class" in rows[0] else ()
    groups = _energy_columns(spec, result.helix_names)
    for col in ("mode", "omega/omega_n", "f [Hz]", *classes, *(f"energy {g}" for g in groups), "dominant DOFs"):
        table.add_column(col, justify="left" if col in ("dominant DOFs", "class") else "right")
    for r in rows:
        table.add_row(
            str(r["mode"]), f"{r['omega_over_omega_n']:.4f}", f"{r['frequency_hz']:.1f}",
            *((r["class"],) if classes else ()),
            *(f"{sum(r['mesh_energy'][h] for h in hs):.3f}" for hs in groups.values()),
            "rigid rotation" if r["rigid"] else ", ".join(r["dominant_dofs"]),
        )
    out.print(table)


def _energy_columns(spec, helices) -> dict[str, list[str]]:
    """The table's mesh-energy columns: one per helix, or for a planetary stage one per mesh path (its sun-planet
    and ring-planet helices summed; the JSON output keeps every helix)."""
    if "planetary" not in spec.info:
        return {h: [h] for h in helices}
    stage = spec.info["planetary"]["stage"]
    out = {h: [h] for h in helices if not h.startswith(f"{stage}.")}  # the shafts' helices beside a stage
    out.update({f"{stage} {path}-planet": [h for h in helices if h.startswith(f"{stage}.{path}-")]
                for path in ("sun", "ring")})
    return out


def _speed_range(rpm) -> tuple[float, float]:
    """``--rpm A B``: finite, 0 < A < B; a range touching or crossing zero is refused as such."""
    a, b = (_finite("--rpm", v, positive=False) for v in rpm)
    if a <= 0.0 or b <= 0.0:
        raise ConfigError([f"--rpm {a:g} {b:g}: the range {'crosses' if a * b < 0 else 'touches'} zero; the model "
                           "describes one sense of rotation at a speed > 0: give 0 < first < last (to drive the "
                           "train the other way round, swap load.input_stations and load.output_stations)"],
                          "command line")
    if not b > a:
        raise ConfigError([f"--rpm {a:g} {b:g}: the last speed must be larger than the first"], "command line")
    return a, b


# ------------------------------------------------------------------ campbell
@app.command()
@_friendly
def campbell(
    config_path: ConfigArg = "paper",
    rpm: Annotated[tuple[float, float], typer.Option(help="First and last input shaft speed [rpm].")] = (100.0, 20000.0),
    output: OutputOpt = Path("out/campbell"),
    harmonics: Annotated[int, typer.Option(min=1, max=20, help="Mesh orders per mesh.")] = 3,
    critical_share: Annotated[float, typer.Option(help="Mesh strain-energy share (0, 1] that makes a mesh "
                                                        "crossing critical.")] = 0.1,
    overrides: SetOpt = None,
):
    """Interference (Campbell) diagram: natural frequencies against input speed with the mesh, shaft, cage and
    ball-pass orders; OUTPUT/campbell.nc, OUTPUT/crossings.csv and the figure."""
    from ..io.atomic import write_text
    from ..results.campbell import campbell as run

    a, b = _speed_range(rpm)
    _finite("--critical-share", critical_share)
    if not critical_share <= 1.0:
        raise ConfigError([f"--critical-share {critical_share:g}: must lie in (0, 1]"], "command line")
    config = _load(config_path, overrides)
    _output_dir(output)
    res = run(config, (a, b), mesh_harmonics=harmonics, critical_share=critical_share)
    res.to_netcdf(output / "campbell.nc")
    _save(res.plot_campbell(), output / "campbell")
    rows = res.crossings()
    lines = ["line,kind,order,mode,frequency_hz,rpm,mesh_energy,critical"]
    lines += [f"{r['line']},{r['kind']},{r['order']:.6g},{r['mode']},{r['frequency_hz']:.6g},{r['rpm']:.6g},"
              f"{r['mesh_energy']:.4f},{int(r['critical'])}" for r in rows]
    write_text(output / "crossings.csv", "\n".join(lines) + "\n")
    table = Table(title=f"critical crossings of '{res.dataset.attrs['train']}' between {a:g} and {b:g} rpm "
                        f"(mesh orders on modes with mesh energy share >= {critical_share:g})", title_justify="left")
    for col in ("speed [rpm]", "line", "order", "mode", "f [Hz]", "mesh energy"):
        table.add_column(col, justify="left" if col == "line" else "right")
    for r in (r for r in rows if r["critical"]):
        table.add_row(f"{r['rpm']:.0f}", r["line"], f"{r['order']:.4g}", str(r["mode"]), f"{r['frequency_hz']:.1f}",
                      f"{r['mesh_energy']:.3f}")
    out.print(table)
    out.print(f"[green]wrote {output}/campbell.nc, crossings.csv ({len(rows)} crossings) and the figure[/]")


# ------------------------------------------------------------------ speed-sweep
#: The ISO rating options of speed-sweep, by the key of :data:`herringbone.model.dynamic_factor.ACCURACY_FIELDS`.
_RATING_OPTIONS = {"accuracy_grade": "--accuracy-grade", "f_pb_um": "--f-pb", "f_falpha_um": "--f-falpha",
                   "material": "--material", "sigma_h_lim_mpa": "--sigma-hlim", "tip_relief_um": "--tip-relief",
                   "running_in": "--running-in", "application_factor": "--application-factor"}


def _rating(path: Optional[Path], given: dict):
    """The GearAccuracy and K_A of the ISO curve: the ``[rating]`` table of ``path`` (keys of ACCURACY_FIELDS),
    overridden by the options given on the command line; refused naming the option or the file's key."""
    import tomllib

    from ..model.dynamic_factor import gear_accuracy

    values, names = {}, {}
    if path is not None:
        try:
            data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
        except OSError as e:
            raise ConfigError([f"--rating {path}: cannot read the file ({e.strerror})"], "command line") from None
        except tomllib.TOMLDecodeError as e:
            raise ConfigError([f"--rating {path}: not valid TOML ({e})"], "command line") from None
        table = data.get("rating")
        if not isinstance(table, dict):
            raise ConfigError([f"--rating {path}: needs a [rating] table with any of the keys accuracy_grade, "
                               "f_pb_um, f_falpha_um, material, sigma_h_lim_mpa, tip_relief_um, running_in, "
                               "application_factor"], "command line")
        values.update(table)
        names.update({k: f"{path}: rating.{k}" for k in table})
    for k, v in given.items():
        if v is not None:
            values[k], names[k] = v, _RATING_OPTIONS[k]
    return gear_accuracy(values, names=names, source="ISO 6336 rating (speed-sweep)")


def _check_sweep_steps(ends, speeds, spp: int, rpm_text: str) -> None:
    """Refuse, before any work, an ``integration.steps_per_period`` below what RK4 needs at either end of the range
    (the lowest speed has the longest mesh period, so it needs the most steps per period)."""
    import math

    from ..systems.stepping import steps_needed, train_max_rate

    for v, cfg in zip(speeds, ends):
        spec = cfg.spec()
        need = steps_needed(train_max_rate(spec), 2.0 * math.pi / spec.omega)
        if spp < need:
            fix = -(-need // 32) * 32
            raise ConfigError([f"--rpm {rpm_text}: at {v:g} rpm the train's fastest linearised mode needs {need} RK4 "
                               f"steps per mesh period and integration.steps_per_period is {spp}; raise it with "
                               f"--set integration.steps_per_period={fix} (a multiple of 32), or start --rpm at "
                               f"{v * need / spp:.6g} rpm or above"], "command line")


@app.command("speed-sweep")
@_friendly
def speed_sweep(
    config_path: ConfigArg = "paper",
    rpm: Annotated[tuple[float, float], typer.Option(help="First and last input shaft speed [rpm].")] = (1000.0, 15000.0),
    points: Annotated[int, typer.Option(min=2, max=100000, help="Number of speeds.")] = 200,
    torque: Annotated[Optional[float], typer.Option(help="Input torque [N m] (default: the configuration's).")] = None,
    down: Annotated[bool, typer.Option(help="Also sweep down (hysteresis).")] = True,
    transient: Annotated[int, typer.Option(min=0, max=MAX_TRANSIENT, help="Transient mesh periods per speed.")] = 300,
    recorded: Annotated[int, typer.Option(min=2, max=MAX_RECORDED, help="Recorded mesh periods per speed.")] = 100,
    lanes: Annotated[int, typer.Option(min=1, help="Chains per direction, each started cold: a speed option that "
                                                   "loses hysteresis at every chain start (1: continuation over "
                                                   "the whole range).")] = 1,
    accuracy_grade: Annotated[Optional[int], typer.Option(help="ISO 1328-1:2013 flank tolerance class 1..11 of the "
                                                               "ISO K_v curve (default 6).")] = None,
    f_pb: Annotated[Optional[float], typer.Option("--f-pb", help="Base pitch deviation f_pb [um] (default: the "
                                                                  "class's single pitch tolerance).")] = None,
    f_falpha: Annotated[Optional[float], typer.Option("--f-falpha", help="Profile form deviation f_falpha [um] "
                                                                          "(default: the class's tolerance).")] = None,
    material: Annotated[Optional[str], typer.Option(help="Running-in class (ISO 6336-1:2019 8.3.6): St, GG or Eh "
                                                         "(default Eh, case-hardened).")] = None,
    sigma_hlim: Annotated[Optional[float], typer.Option("--sigma-hlim", help="sigma_Hlim [N/mm^2] (default "
                                                                              "1500).")] = None,
    tip_relief: Annotated[Optional[float], typer.Option(help="Tip relief C_a [um] (default: C_ay of "
                                                             "running-in).")] = None,
    running_in: Annotated[Optional[bool], typer.Option("--running-in/--no-running-in",
                                                       help="Deduct the running-in allowances y_p, y_f "
                                                            "(default yes).")] = None,
    application_factor: Annotated[Optional[float], typer.Option(help="Application factor K_A >= 1 of the ISO line "
                                                                     "load (default 1).")] = None,
    rating: Annotated[Optional[Path], typer.Option(help="TOML file with a [rating] table of these settings "
                                                        "(accuracy_grade, f_pb_um, f_falpha_um, material, "
                                                        "sigma_h_lim_mpa, tip_relief_um, running_in, "
                                                        "application_factor); options given override it.")] = None,
    output: OutputOpt = Path("out/speed_sweep"),
    overrides: SetOpt = None,
):
    """Steady-state response against input speed: dynamic factor K_v (with ISO 6336-1 method B), dynamic
    transmission error, contact, load share, bearing forces and their order maps; OUTPUT/speed_sweep.nc and the
    figures.

    After Ctrl-C, OUTPUT/speed_sweep.nc holds the speeds finished (variable 'computed'); exit code 130.
    """
    from ..integrate.budget import RunClock, bifurcation_size, record_rate
    from ..results.speed_sweep import SPEED, speed_sweep as run
    from ..results.parameters import configs_for

    a, b = _speed_range(rpm)
    _distinct_values(a, b, points, f"--rpm {a!r} {b!r} with --points {points}", "widen --rpm or use fewer --points")
    if torque is not None:
        _finite("--torque", torque, positive=False)
        if not torque > 0.0:
            what = "a zero torque unloads" if torque == 0 else "a negative torque reverses"
            raise ConfigError([f"--torque {torque:g}: {what} the mesh (the teeth then separate or run on their back "
                               "flanks, which the ISO rating and K_v = peak/static force do not describe); give "
                               "--torque > 0, and to "
                               "drive the train the other way round swap load.input_stations and "
                               "load.output_stations in the configuration"], "command line")
    accuracy, k_a = _rating(rating, {"accuracy_grade": accuracy_grade, "f_pb_um": f_pb, "f_falpha_um": f_falpha,
                                     "material": material, "sigma_h_lim_mpa": sigma_hlim, "tip_relief_um": tip_relief,
                                     "running_in": running_in, "application_factor": application_factor})
    config = _load(config_path, overrides)
    if torque is not None:
        try:
            config = config.with_values({"load.input_torque_Nm": torque})
        except ConfigError as e:
            raise ConfigError([f"--torque {torque:g}: {p}" for p in e.problems], "command line") from None
    try:
        ends = configs_for(config, SPEED, [a, b])
        for cfg in ends:
            cfg.spec()  # the speed's omega_e is checked when the train is built
    except ConfigError as e:
        raise ConfigError([f"--rpm {a:g} {b:g}: {p}" for p in e.problems], "command line") from None
    spp = _sampled_steps(config, "speed-sweep", 32)
    _check_sweep_steps(ends, (a, b), spp, f"{a:g} {b:g}")
    directions = ("up", "down") if down else ("up",)
    sizes = _train_size(config)
    n_lines = 3 * len(config.train.meshes) + len(config.train.shafts) + 3 * sizes["n_bearings"] + 1
    n_obs = (6 * sizes["n_helices"] + 2 * len(config.train.meshes) + sizes["n_bearings"]
             + 2 * n_lines * (sizes["n_bearings"] + 1))
    size = bifurcation_size(points=points, directions=len(directions), steps_per_period=spp,
                            transient_periods=transient, recorded_periods=recorded, lyapunov_periods=0,
                            observables=n_obs, spectrum_bins=0, reduce="use fewer --points or --recorded periods",
                            n_state=sizes["n_state"])
    size.check()
    _output_dir(output)
    _announce(size)
    with RunClock() as clock, _progress_bar("speed sweep") as bar:
        task = bar.add_task("sweep", total=None)
        res = run(config, (a, b), points, directions=directions, transient_periods=transient,
                  recorded_periods=recorded, lanes=lanes, accuracy=accuracy, application_factor=k_a,
                  progress=lambda done, total: bar.update(task, completed=done, total=total))
    attrs = res.dataset.attrs
    if not attrs["interrupted"]:
        record_rate("batch", size.work, clock.seconds)
    res.to_netcdf(output / "speed_sweep.nc")
    _save(res.plot_dynamic_factor(), output / "dynamic_factor")
    _save(res.plot_transmission_error(), output / "transmission_error")
    _save(res.plot_contact(), output / "contact")
    _save(res.plot_bearing_forces(), output / "bearing_forces")
    _save(res.plot_order_map(), output / "order_map")
    _save(res.plot_axial(), output / "axial")
    ds = res.dataset
    bearings = [str(x) for x in ds.bearing.values] if "bearing_order_amplitude" in ds else []
    for name in bearings:
        _save(res.plot_bearing_order_map(name), output / f"bearing_order_map_{_file_part(name)}")
    for m in res.meshes:
        kv = ds.kv_mesh.sel(direction="up", mesh=m)
        if "iso_kv" not in ds or math.isnan(float(ds.iso_n_E1.sel(mesh=m))):  # no ISO K_v (a stage mesh: NaN)
            out.print(f"mesh {m}: largest K_v {float(kv.max()):.4g} at {res.peak_speed(m):.0f} rpm", soft_wrap=True)
            continue
        iso = ds.iso_kv.sel(mesh=m)
        line = float(ds.iso_line_load.sel(mesh=m))
        low = bool(ds.iso_low_load.sel(mesh=m))
        note = (f" (low loaded: (F_t K_A)/b = {line:.3g} N/mm < 100 N/mm, ISO 6336-1:2019 6.2.6 limits K_v to 2 "
                "outside the main resonance and requires Method A inside it)" if low else "")
        out.print(f"mesh {m}: largest K_v {float(kv.max()):.4g} at {res.peak_speed(m):.0f} rpm; ISO 6336-1 n_E1 = "
                  f"{float(ds.iso_n_E1.sel(mesh=m)):.0f} rpm, largest ISO K_v {float(iso.max()):.4g}{note}",
                  soft_wrap=True)
    if "iso_kv" not in ds:
        out.print(f"no ISO 6336 K_v: {ds.attrs.get('iso_not_computed', '')}", soft_wrap=True)
    out.print(f"[green]wrote {output}/speed_sweep.nc and {6 + len(bearings)} figures (PNG and SVG)[/]")
    if attrs["interrupted"]:
        done = ds.computed.values
        err.print(f"[yellow]interrupted[/]: {int(done.sum())} of {len(directions) * points} speeds finished; "
                  f"{output}/speed_sweep.nc holds them (attrs partial = {attrs['partial']}, variable 'computed')",
                  soft_wrap=True)
        raise typer.Exit(EXIT_INTERRUPTED)


def _file_part(name: str) -> str:
    """A bearing name as part of a file name (letters, digits, '-', '_', '.')."""
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)
