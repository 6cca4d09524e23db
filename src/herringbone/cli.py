"""The ``herringbone`` command line: thin commands over the library.

Exit codes (:mod:`herringbone.errors`): 0 success; 2 a mistake in the input (the message
names the option or field, its value and the valid range; never a traceback); 3 a
diverging simulation (with the time it diverged and a sound suggestion); 4 an output
that cannot be written (the message names the path); 70 an internal error (one
paragraph; the traceback goes to a log file, see :mod:`herringbone.io.crashlog`);
130 interrupted by Ctrl-C (what was finished is written, marked ``partial``).

Before computing, every command checks its output folder, and the long ones print an
estimate of their time and memory and refuse a run that cannot fit in memory
(:mod:`herringbone.integrate.budget`). Every file is written to a temporary name and
renamed into place (:mod:`herringbone.io.atomic`).

Progress goes to the standard error: a rich bar on a terminal; otherwise (a log file, a
pipe) one plain line at most every 10 s with the count done, the rate and the time left,
and a last line when it finished (:func:`_progress_bar`). Messages are never broken inside
a word (soft wrap); off a terminal the console is ``COLUMNS`` wide if set, else 120
characters, so tables keep their rows. ``herringbone --version`` prints the version.
"""

from __future__ import annotations

import functools
import json
import logging
import math
import sys
import time
from pathlib import Path
from typing import Annotated, Optional

import click
import typer
from rich.table import Table

from . import console
from .config import parse_overrides
from .console import progress_bar as _progress_bar
from .errors import EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_OUTPUT, EXIT_USER, ConfigError, HerringboneError

app = typer.Typer(
    name="herringbone",
    help="Nonlinear dynamics of herringbone gear transmissions (Mo et al. 2023, corrected).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
config_app = typer.Typer(help="Show or check configurations.", no_args_is_help=True)
app.add_typer(config_app, name="config")

_STDOUT, out, err = console.STDOUT, console.out, console.err
log = logging.getLogger("herringbone")

ConfigArg = Annotated[str, typer.Argument(help="TOML configuration file (flat or train), or a built-in name: paper, "
                                                "floating-pinion, single-helical, two-stage.")]
SetOpt = Annotated[
    Optional[list[str]],
    typer.Option("--set", "-s", help="Override a parameter, e.g. --set mesh.damping_ratio=0.1 (repeatable)."),
]
OutputOpt = Annotated[Path, typer.Option("--output", "-o", help="Output folder.")]


def _period_limit(name: str) -> int:
    """The configuration schema's upper bound of ``integration.<name>`` (the same bound for the options)."""
    from .config.schema import IntegrationConfig

    return next(int(m.le) for m in IntegrationConfig.model_fields[name].metadata if getattr(m, "le", None) is not None)


#: Largest transient and recorded periods of a command-line option, as of the configuration's fields.
MAX_TRANSIENT = _period_limit("transient_periods")
MAX_RECORDED = _period_limit("recorded_periods")

TransientOpt = Annotated[Optional[int], typer.Option(min=0, max=MAX_TRANSIENT,
                                                     help="Transient periods (default: from the configuration).")]


def _write_stdout(text: str) -> None:
    _STDOUT.write(text)
    _STDOUT.flush()


def _config_name(name: str, option: str = "CONFIG") -> str:
    """Refuse an empty configuration name (which would otherwise be read as the current folder)."""
    if not name.strip():
        raise ConfigError([f"{option} {name!r} is empty: give a TOML file or a built-in configuration name "
                           "(see `herringbone config show`)"], "command line")
    return name


def _overrides(items: list[str]) -> dict:
    """``--set`` items as {path: value}; an empty path or a path given twice is refused, naming ``--set``."""
    from .config.io import short_repr

    seen: dict[str, str] = {}
    for item in items:
        key, eq, value = item.partition("=")
        key = key.strip()
        if eq and not key:
            raise ConfigError([f"--set {short_repr(item)}: the parameter path before '=' is empty "
                               "(the form is section.key=value)"], "command line")
        if eq and key in seen:
            raise ConfigError([f"--set {key} is given twice ({short_repr(seen[key])} and {short_repr(value.strip())}):"
                               " give each parameter once"], "command line")
        seen[key] = value.strip()
    return parse_overrides(items, "--set")


def _load(path: str, overrides: list[str] | None):
    """The :class:`~herringbone.config.run.RunConfig` of CONFIG (a built-in name or a file of either format)."""
    from .config.run import load_run

    config = load_run(_config_name(path))
    if overrides:
        values = _overrides(overrides)
        try:
            config = config.with_values(values)
        except ConfigError as e:
            if e.source != "parameter path":
                raise
            raise ConfigError([f"--set: {p} (`herringbone config show` lists every parameter)" for p in e.problems],
                              "command line") from None
    return config


def _model_parameter(name: str, option: str, config=None, *, unknown_ok: bool = False):
    """A parameter to vary (``--param``, ``--x``, ``--y``): a study name or a path of the model, not a setting
    of the integration or of the dimensionless scaling (which change how the model is solved, not the model).

    An unknown name raises the ConfigError of :func:`~herringbone.results.parameters.resolve_parameter`,
    or gives None with ``unknown_ok`` (for a caller that reports it itself).
    """
    from .results.parameters import resolve_parameter

    try:
        par = resolve_parameter(name, config)
    except ConfigError:
        if unknown_ok:
            return None
        raise
    settings = [p for p in par.paths if p.split(".")[0] in ("integration", "scaling")]
    if settings:
        raise ConfigError([f"{option} {name!r}: {', '.join(settings)} is a setting of the numerical method, not a "
                           "parameter of the model; vary a model parameter (short names: frequency, torque, "
                           "mesh_damping, ...), and set the method's settings with --set"], "command line")
    return par


def _error(message: str) -> None:
    err.print("error: ", style="bold red", end="")
    err.print(message, markup=False, highlight=False, soft_wrap=True)


def _internal_error(command: str, exc: BaseException) -> None:
    """One paragraph for the user; the traceback goes to a log file."""
    from .io.crashlog import write_crash_log

    path = write_crash_log(exc)
    where = (f"The full traceback was written to {path}." if path is not None else
             "The traceback could not be written to a log file (set HERRINGBONE_LOG_DIR to a writable folder).")
    detail = str(exc).splitlines()[0][:300] if str(exc) else ""
    err.print("internal error: ", style="bold red", end="")
    err.print(f"herringbone {command} failed with {type(exc).__name__}{': ' + detail if detail else ''}. "
              "This is a bug in herringbone, not a mistake in your input. "
              f"{where} Please report it to the herringbone developers (the project's issue tracker) with that "
              "file and the command line you ran.", markup=False, highlight=False, soft_wrap=True)


#: Exceptions by which typer and click end a command on purpose.
_PASS_THROUGH = (typer.Exit, typer.Abort, click.exceptions.Exit, click.exceptions.ClickException,
                 click.exceptions.Abort)


def _friendly(fn):
    """Turn the library's user-facing errors into a message and an exit code; never show a traceback.

    Only :class:`~herringbone.errors.HerringboneError` (ConfigError included) is a user
    error; any other exception is an internal error (exit code 70, traceback to a log file).
    """

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except _PASS_THROUGH:
            raise
        except HerringboneError as e:
            _error(str(e))
            raise typer.Exit(e.exit_code) from None
        except KeyboardInterrupt:
            err.print("[yellow]interrupted[/]: stopped before a result was finished; nothing unfinished was written",
                      soft_wrap=True)
            raise typer.Exit(EXIT_INTERRUPTED) from None
        except MemoryError:
            _error("out of memory; make the run smaller (fewer periods, points or recorded samples)")
            raise typer.Exit(EXIT_USER) from None
        except OSError as e:
            if e.filename is None:
                _internal_error(fn.__name__.rstrip("_"), e)
                raise typer.Exit(EXIT_INTERNAL) from None
            _error(f"cannot access {e.filename}: {e.strerror or e}")
            raise typer.Exit(EXIT_OUTPUT) from None
        except Exception as e:  # noqa: BLE001 - everything else is a bug, reported as one
            _internal_error(fn.__name__.rstrip("_"), e)
            raise typer.Exit(EXIT_INTERNAL) from None

    return wrapper


def _finite(option: str, value: float, *, positive: bool = True) -> float:
    """A float option must be finite (and > 0 unless ``positive=False``)."""
    if not math.isfinite(value) or (positive and not value > 0):
        raise ConfigError([f"{option} = {value}: must be a finite number{' > 0' if positive else ''}"], "command line")
    return value


def _distinct_values(a: float, b: float, n: int, given: str, fix: str):
    """``n`` values evenly from ``a`` to ``b``, refused if they are not distinct in double precision.

    ``given`` is the command line that asked for them, ``fix`` what to change, both for the message.
    """
    import numpy as np

    values = np.linspace(a, b, n)
    if not np.all(np.diff(values) > 0):
        raise ConfigError([f"{given}: the {n} values from {a!r} to {b!r} are not distinct in double precision; "
                           f"{fix}"], "command line")
    return values


def _output_dir(path: Path, option: str = "--output") -> Path:
    from .io.atomic import prepare_output_dir

    return prepare_output_dir(path, option)


def _announce(size) -> None:
    """Refuse a run that cannot fit in memory, else print its time and memory estimate."""
    size.check()
    err.print(size.describe(), markup=False, highlight=False, soft_wrap=True)


def _check_steps(config, where: str = "") -> None:
    """Refuse too few RK4 steps per period for the train's fastest mode (as ``config check`` does)."""
    from .systems.stepping import check_steps_per_period

    check_steps_per_period(config, source=f"integration.steps_per_period{where}")


def _train_size(config) -> dict:
    """The train's size for the run estimates: states, helices, rolling bearings."""
    spec = config.spec()
    n_brg = sum(len(b) for f, b in spec.families.items() if f != "helical_mesh")
    n_hel = len(spec.families["helical_mesh"]) if "helical_mesh" in spec.families else 0
    return {"n_state": 2 * spec.n_dof, "n_helices": n_hel, "n_bearings": n_brg}


class _StderrHandler(logging.StreamHandler):
    """A handler that writes to whatever ``sys.stderr`` is at the time of the message."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):
        pass


def _show_version(value: bool) -> None:
    """``--version``: print ``herringbone <version>`` (the installed package's) and exit 0."""
    if value:
        from . import __version__

        _write_stdout(f"herringbone {__version__}\n")
        raise typer.Exit(0)


@app.callback()
def _main(verbose: Annotated[bool, typer.Option("--verbose", "-v", help="Log progress details.")] = False,
          version: Annotated[bool, typer.Option("--version", is_eager=True, callback=_show_version,
                                                help="Print the version and exit.")] = False):
    if not any(isinstance(h, _StderrHandler) for h in log.handlers):
        handler = _StderrHandler()
        handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
        log.addHandler(handler)
    log.setLevel(logging.INFO if verbose else logging.WARNING)


def _save(fig, path: Path) -> None:
    import matplotlib.pyplot as plt

    from .io.atomic import save_figure

    try:
        save_figure(fig, path.with_name(path.name + ".png"), dpi=120)  # a name may hold dots (helix main.1)
        save_figure(fig, path.with_name(path.name + ".svg"))
    finally:
        plt.close(fig)


# ------------------------------------------------------------------ config
@config_app.command("show")
@_friendly
def config_show(
    name: Annotated[str, typer.Argument(help="Built-in configuration (paper, floating-pinion, single-helical, "
                                             "two-stage) or a TOML file.")] = "paper",
    plain: Annotated[bool, typer.Option("--plain", help="Without the comments.")] = False,
    as_train: Annotated[bool, typer.Option("--train", help="The flat configuration as the train it describes.")] = False,
):
    """Print a configuration as TOML: the flat format with every key's unit, meaning and source; a train preset as
    its documented file."""
    from .config.run import load_run
    from .config.train import PRESET_DIR, PRESETS

    name = _config_name(name, "NAME")
    if name in PRESETS and name != "paper" and not Path(name).exists() and not plain:
        _write_stdout((PRESET_DIR / f"{name}.toml").read_text(encoding="utf-8"))
        return
    run = load_run(name)
    if as_train and run.flat is not None:
        from .config.run import RunConfig

        run = RunConfig(run.train)
    _write_stdout(run.to_toml(comments=not plain))


@config_app.command("check")
@_friendly
def config_check(path: ConfigArg, overrides: SetOpt = None):
    """Validate a configuration: every field, the physical consistency of the train it builds, and the RK4 step."""
    from .systems.stepping import check_steps_per_period

    config = _load(path, overrides)
    spec = config.spec()
    need = check_steps_per_period(spec, config.integration.steps_per_period)
    s = _summary(spec)
    out.print(
        f"[green]ok[/]: {path} is valid: train '{spec.name}' with {spec.n_dof} DOFs, "
        f"{', '.join(f'{len(b)} {f}' for f, b in spec.families.items())}. omega_n = {s['omega_n']:.6g} rad/s, "
        f"omega_e = {spec.omega:.4g}, input speed {s['input_rpm']:.6g} rpm, input torque {s['input_torque']:.6g} N m; "
        f"{config.integration.steps_per_period} RK4 steps per period (at least {need} needed)"
    )


def _summary(spec) -> dict:
    """omega_n [rad/s], input shaft speed [rpm] and input torque [N m] of a built train."""
    sc = spec.scales
    ref = spec.info["helices"][0] if spec.info.get("helices") else None
    rpm = float("nan")
    if ref is not None:
        shaft = spec.topology.node_by_name[ref.driver].shaft
        rpm = sc.omega_m / (ref.geometry.z1 * spec.info["shaft_speed"][shaft]) * 60.0 / (2.0 * math.pi)
    return {"omega_n": sc.omega_n, "input_rpm": rpm, "input_torque": spec.info.get("input_torque", 0.0)}


# ------------------------------------------------------------------ stiffness
@app.command()
@_friendly
def stiffness(
    config_path: ConfigArg = "paper",
    as_json: Annotated[bool, typer.Option("--json", help="Machine-readable output.")] = False,
    overrides: SetOpt = None,
):
    """Gear geometry, ISO 6336-1 method B stiffness, the rectangular mesh wave and its Fourier series."""
    from .model.stiffness_report import stiffness_report

    config = _load(config_path, overrides)
    report = stiffness_report(config.spec())
    if config.flat is not None:  # settings named as the flat file names them
        from .config.flat import flat_message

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
    from .systems.train_statics import modal_analysis

    spec = _load(config_path, overrides).spec()
    result = modal_analysis(spec)
    rows = result.table()
    omega_n = spec.scales.omega_n
    if as_json:
        _write_stdout(json.dumps({"omega_n_rad_s": omega_n, "equilibrium": result.equilibrium.message,
                                  "helices": list(result.helix_names), "modes": rows}, indent=2) + "\n")
        return
    table = Table(title=f"linearised modes of '{spec.name}' (omega_n = {omega_n:.6g} rad/s; "
                        f"{result.equilibrium.message})", title_justify="left")
    for col in ("mode", "omega/omega_n", "f [Hz]", *(f"energy {h}" for h in result.helix_names), "dominant DOFs"):
        table.add_column(col, justify="left" if col == "dominant DOFs" else "right")
    for r in rows:
        table.add_row(
            str(r["mode"]), f"{r['omega_over_omega_n']:.4f}", f"{r['frequency_hz']:.1f}",
            *(f"{r['mesh_energy'][h]:.3f}" for h in result.helix_names),
            "rigid rotation" if r["rigid"] else ", ".join(r["dominant_dofs"]),
        )
    out.print(table)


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
    from .io.atomic import write_text
    from .results.campbell import campbell as run

    a, b = (_finite("--rpm", v) for v in rpm)
    if not b > a:
        raise ConfigError([f"--rpm {a:g} {b:g}: the last speed must be larger than the first"], "command line")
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
    output: OutputOpt = Path("out/speed_sweep"),
    overrides: SetOpt = None,
):
    """Steady-state response against input speed: dynamic factor K_v (with ISO 6336-1 method B), dynamic
    transmission error, contact, load share and bearing forces; OUTPUT/speed_sweep.nc and the figures.

    After Ctrl-C, OUTPUT/speed_sweep.nc holds the speeds finished (variable 'computed'); exit code 130.
    """
    from .integrate.budget import bifurcation_size, record_rate
    from .results.speed_sweep import SPEED, speed_sweep as run
    from .results.parameters import configs_for

    a, b = (_finite("--rpm", v) for v in rpm)
    if not b > a:
        raise ConfigError([f"--rpm {a:g} {b:g}: the last speed must be larger than the first"], "command line")
    _distinct_values(a, b, points, f"--rpm {a!r} {b!r} with --points {points}", "widen --rpm or use fewer --points")
    if torque is not None:
        _finite("--torque", torque)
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
    spp = config.integration.steps_per_period
    if spp % 32:
        raise ConfigError([f"integration.steps_per_period = {spp}: the speed-sweep command samples 32 times per "
                           "period, so it must be a multiple of 32"], "command line")
    directions = ("up", "down") if down else ("up",)
    n_obs = 6 * _train_size(config)["n_helices"] + 2 * len(config.train.meshes) + _train_size(config)["n_bearings"]
    size = bifurcation_size(points=points, directions=len(directions), steps_per_period=spp,
                            transient_periods=transient, recorded_periods=recorded, lyapunov_periods=0,
                            observables=n_obs, spectrum_bins=0, reduce="use fewer --points or --recorded periods",
                            n_state=_train_size(config)["n_state"])
    size.check()
    _output_dir(output)
    for v, cfg in zip((a, b), ends):
        _check_steps(cfg, f" (at --rpm {v:g})")
    _announce(size)
    t0 = time.perf_counter()
    with _progress_bar("speed sweep") as bar:
        task = bar.add_task("sweep", total=None)
        res = run(config, (a, b), points, directions=directions, transient_periods=transient,
                  recorded_periods=recorded, progress=lambda done, total: bar.update(task, completed=done, total=total))
    attrs = res.dataset.attrs
    if not attrs["interrupted"]:
        record_rate("batch", size.work, time.perf_counter() - t0)
    res.to_netcdf(output / "speed_sweep.nc")
    _save(res.plot_dynamic_factor(), output / "dynamic_factor")
    _save(res.plot_transmission_error(), output / "transmission_error")
    _save(res.plot_contact(), output / "contact")
    _save(res.plot_bearing_forces(), output / "bearing_forces")
    _save(res.plot_order_map(), output / "order_map")
    _save(res.plot_axial(), output / "axial")
    ds = res.dataset
    for m in res.meshes:
        kv = ds.kv_mesh.sel(direction="up", mesh=m)
        out.print(f"mesh {m}: largest K_v {float(kv.max()):.4g} at {res.peak_speed(m):.0f} rpm; ISO 6336-1 n_E1 = "
                  f"{float(ds.iso_n_E1.sel(mesh=m)):.0f} rpm, largest ISO K_v {float(ds.iso_kv.sel(mesh=m).max()):.4g}")
    out.print(f"[green]wrote {output}/speed_sweep.nc and 6 figures (PNG and SVG)[/]")
    if attrs["interrupted"]:
        done = ds.computed.values
        err.print(f"[yellow]interrupted[/]: {int(done.sum())} of {len(directions) * points} speeds finished; "
                  f"{output}/speed_sweep.nc holds them (attrs partial = {attrs['partial']}, variable 'computed')",
                  soft_wrap=True)
        raise typer.Exit(EXIT_INTERRUPTED)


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
):
    """Integrate the model and write OUTPUT/result.nc and the time-history figures.

    After Ctrl-C, OUTPUT/result.nc holds the records finished (attrs partial = 1); exit code 130.
    """
    from .integrate.budget import record_rate, simulation_size
    from .results.simulation import simulate as run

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
    t0 = time.perf_counter()
    with _progress_bar("simulate", "periods") as bar:
        task = bar.add_task("simulate", total=None)
        result = run(config, method=method, transient_periods=transient, recorded_periods=periods,
                     progress=lambda done, total: bar.update(task, completed=done, total=total))
    if not result.interrupted:
        record_rate(size.kind, size.work, time.perf_counter() - t0)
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
        if "mesh_te" in ds and float(ds.time[-1] - ds.time[0]) >= result.order_reference().mesh_period_s:
            figures["order_spectrum"] = result.plot_order_spectrum()  # the TE of every mesh, in input-shaft orders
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


# ------------------------------------------------------------------ study
study_app = typer.Typer(help="The paper's studies.", no_args_is_help=True)
app.add_typer(study_app, name="study")


@study_app.command("paper")
@_friendly
def study_paper(
    output: OutputOpt = Path("out/paper"),
    fidelity: Annotated[str, typer.Option(help="full (the paper's resolution) or quick.")] = "full",
    config_path: Annotated[str, typer.Option("--config", help="Configuration to study (default: built-in).")] = "paper",
):
    """Run every numerical study of the paper (Figs. 9-21) and write OUTPUT/report.html."""
    from .report import write_report
    from .config.run import load_run
    from .studies.paper import FIDELITY, run_paper_study, study_plan

    if fidelity not in FIDELITY:
        raise ConfigError([f"--fidelity: fidelity = {fidelity!r} must be one of {', '.join(FIDELITY)}"], "command line")
    _config_name(config_path, "--config")
    try:
        run = load_run(config_path)
    except ConfigError as e:
        raise ConfigError([f"--config {config_path}: {p}" for p in e.problems], e.source) from None
    if run.flat is None:
        raise ConfigError([f"--config {config_path}: the paper's studies vary the paper's single herringbone pair "
                           "and need a configuration of the flat format (sections gears, mesh, bearings ...; "
                           "`herringbone config show paper`); for a train use simulate, response, bifurcation, "
                           "map or resonance"], "command line")
    config = run.flat
    plan = study_plan(fidelity)
    plan.check()
    _output_dir(output)
    _announce(plan)
    with _progress_bar("study paper") as bar:
        task = bar.add_task("study", total=None)
        run_paper_study(output, fidelity=fidelity, config=config,
                        progress=lambda done, total: bar.update(task, completed=done, total=total))
    path = write_report(output)
    out.print(f"[green]wrote {path}[/] (figures in {output}/figures, data in {output}/data)")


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
    transient: Annotated[int, typer.Option(min=0, max=MAX_TRANSIENT, help="Transient periods at every value.")] = 500,
    recorded: Annotated[int, typer.Option(min=2, max=MAX_RECORDED, help="Recorded periods at every value.")] = 300,
    lanes: Annotated[int, typer.Option(min=1, help="Continuation lanes integrated in parallel.")] = 64,
    lyapunov: Annotated[bool, typer.Option(help="Largest Lyapunov exponent where not periodic.")] = True,
    down: Annotated[bool, typer.Option(help="Also sweep down (hysteresis).")] = True,
    overrides: SetOpt = None,
):
    """Bifurcation diagram versus any parameter, swept up and down with continuation.

    After Ctrl-C, OUTPUT/bifurcation.nc holds the values finished (variable 'computed'); exit code 130.
    """
    import numpy as np

    from .integrate.budget import bifurcation_size, record_rate
    from .results.bifurcation import bifurcation as run
    from .results.parameters import configs_for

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
    spp = config.integration.steps_per_period
    if spp % 32:
        raise ConfigError([f"integration.steps_per_period = {spp}: the bifurcation command samples 32 times per "
                           "period, so it must be a multiple of 32"], "command line")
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
    t0 = time.perf_counter()
    with _progress_bar(f"bifurcation {param}", "periods") as bar:
        task = bar.add_task("sweep", total=None)
        res = run(config, param, values, directions=directions,
                  transient_periods=transient, recorded_periods=recorded, lanes=lanes, lyapunov=lyapunov, spectra=True,
                  progress=lambda done, total: bar.update(task, completed=done, total=total))
    attrs = res.dataset.attrs
    if not attrs["interrupted"]:
        record_rate("batch", size.work, time.perf_counter() - t0)
    res.to_netcdf(output / "bifurcation.nc")
    for helix in res.helices:
        _save(res.plot_diagram(helix=helix), output / f"bifurcation_{helix}")
        _save(res.plot_waterfall(helix=helix), output / f"waterfall_{helix}")
    if lyapunov and "lyapunov" in res.dataset:
        _save(res.plot_lyapunov(), output / "lyapunov")
    table = res.regime_table()
    from .io.atomic import write_text

    write_text(output / "regimes.txt", table + "\n")
    out.print(table, markup=False)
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
    from .integrate.budget import response_size
    from .results.response import response as run

    config = _load(config_path, overrides)
    spp = config.integration.steps_per_period
    if spp % 64:
        raise ConfigError([f"integration.steps_per_period = {spp}: the response command samples 64 times per "
                           "period, so it must be a multiple of 64"], "command line")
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


# ------------------------------------------------------------------ resonance
@app.command()
@_friendly
def resonance(
    config_path: ConfigArg = "paper",
    output: OutputOpt = Path("out/resonance"),
    fast: Annotated[bool, typer.Option(help="Coarser grids and fewer harmonics.")] = False,
    overrides: SetOpt = None,
):
    """Primary resonance: multiple scales (Figs. 22-24), harmonic balance with continuation and Floquet
    stability, and direct integration, cross-validated; writes OUTPUT/report.html."""
    from .io.atomic import write_text
    from .report import write_report
    from .studies.output import Writer
    from .studies.resonance import resonance_plan, resonance_sections

    config = _load(config_path, overrides)
    plan = resonance_plan(fast=fast)
    plan.check()
    _output_dir(output)
    _announce(plan)
    with _progress_bar("resonance") as bar:
        bar.add_task("resonance", total=None)
        sections = resonance_sections(Writer(output), config, None, fast=fast)
    summary = {"title": "herringbone: primary resonance (Eqs. 37-58, Figs. 22-24)", "fidelity": "fast" if fast else "full",
               "settings": {}, "configurations": {"as printed": config.to_toml(comments=False)},
               "study_frequency": None, "sections": sections}
    write_text(output / "summary.json", json.dumps(summary, indent=1, default=float))
    path = write_report(output)
    for sec in sections:
        out.print(f"[bold]{sec['title']}[/]")
        for t in sec["tables"][:1]:
            for row in t["rows"]:
                out.print("  " + " | ".join(map(str, row)), markup=False)
    out.print(f"[green]wrote {path}[/]")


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
    chunk: Annotated[int, typer.Option(min=1, help="Points per task.")] = 64,
    steps_per_period: Annotated[int, typer.Option(min=16)] = 128,
    transient: Annotated[int, typer.Option(min=0)] = 300,
    recorded: Annotated[int, typer.Option(min=4)] = 100,
    lyapunov_periods: Annotated[int, typer.Option(min=10)] = 100,
    samples_per_period: Annotated[int, typer.Option(min=2, help="Samples per period for the statistics.")] = 16,
    overrides: SetOpt = None,
):
    """A 2-D map of motion regimes over two parameters, on dask.distributed, into a resumable Zarr store."""
    from .distributed.evaluate import MapSettings
    from .distributed.map import MapSpec, TLSFiles, figure_dir, open_map, preflight, run_map
    from .io.atomic import prepare_output_dir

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
    from .plotting.maps import plot_map

    for var in ("regime", "period", "lyapunov", "rms_mesh_force"):
        _save(plot_map(ds, var), figdir / f"map_{var}")
    out.print(f"[green]{res.chunks_computed} chunks computed now, {ds.attrs['chunks_done']} of "
              f"{ds.attrs['chunks_total']} done[/]; store {output}, figures in {figdir}/")


def main() -> None:  # pragma: no cover - console entry point
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
