"""Shared pieces of the command line: the typer app, the options, error handling, output helpers."""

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

from .. import console
from ..config import parse_overrides
from ..config.run import builtin_names
from ..console import progress_bar as _progress_bar
from ..errors import EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_OUTPUT, EXIT_USER, ConfigError, HerringboneError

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

ConfigArg = Annotated[str, typer.Argument(help="TOML configuration file (flat or train), or a built-in name: "
                                                f"{', '.join(builtin_names())}.")]
SetOpt = Annotated[
    Optional[list[str]],
    typer.Option("--set", "-s", help="Override a parameter, e.g. --set mesh.damping_ratio=0.1 (repeatable)."),
]
OutputOpt = Annotated[Path, typer.Option("--output", "-o", help="Output folder.")]


def _period_limit(name: str) -> int:
    """The configuration schema's upper bound of ``integration.<name>`` (the same bound for the options)."""
    from ..config.schema import IntegrationConfig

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
    from ..config.io import short_repr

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
    from ..config.run import load_run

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
    from ..results.parameters import resolve_parameter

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
    from ..io.crashlog import write_crash_log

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
    from ..io.atomic import prepare_output_dir

    return prepare_output_dir(path, option)


def _announce(size) -> None:
    """Refuse a run that cannot fit in memory, else print its time and memory estimate."""
    size.check()
    err.print(size.describe(), markup=False, highlight=False, soft_wrap=True)


def _check_steps(config, where: str = "") -> None:
    """Refuse too few RK4 steps per period for the train's fastest mode (as ``config check`` does)."""
    from ..systems.stepping import check_steps_per_period

    check_steps_per_period(config, source=f"integration.steps_per_period{where}")


def _sampled_steps(config, command: str, samples: int) -> int:
    """``integration.steps_per_period``, refused unless a multiple of the ``samples`` a period ``command`` records."""
    spp = config.integration.steps_per_period
    if spp % samples:
        raise ConfigError([f"integration.steps_per_period = {spp}: the {command} command samples {samples} times per "
                           f"period, so it must be a multiple of {samples}"], "command line")
    return spp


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
        from .. import __version__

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

    from ..io.atomic import save_figure

    try:
        save_figure(fig, path.with_name(path.name + ".png"), dpi=200)  # a name may hold dots (helix main.1)
        save_figure(fig, path.with_name(path.name + ".svg"))
    finally:
        plt.close(fig)


