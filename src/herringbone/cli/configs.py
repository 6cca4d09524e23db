"""Commands ``config show`` and ``config check``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from ..config.run import builtin_names
from .common import (
    config_app, ConfigArg, out, SetOpt, _config_name, _friendly, _load, _write_stdout
)


# ------------------------------------------------------------------ config
@config_app.command("show")
@_friendly
def config_show(
    name: Annotated[str, typer.Argument(help=f"Built-in configuration ({', '.join(builtin_names())}) or a TOML "
                                             "file.")] = "paper",
    plain: Annotated[bool, typer.Option("--plain", help="Without the comments.")] = False,
    as_train: Annotated[bool, typer.Option("--train", help="The flat configuration as the train it describes.")] = False,
):
    """Print a configuration as TOML: the flat format with every key's unit, meaning and source; a train preset as
    its documented file."""
    from ..config.run import load_run
    from ..config.train import PRESET_DIR, PRESETS

    name = _config_name(name, "NAME")
    if name in PRESETS and name != "paper" and not Path(name).exists() and not plain:
        _write_stdout((PRESET_DIR / f"{name}.toml").read_text(encoding="utf-8"))
        return
    run = load_run(name)
    if as_train and run.flat is not None:
        from ..config.run import RunConfig

        run = RunConfig(run.train)
    _write_stdout(run.to_toml(comments=not plain))


@config_app.command("check")
@_friendly
def config_check(path: ConfigArg, overrides: SetOpt = None):
    """Validate a configuration: every field, the physical consistency of the train it builds, and the RK4 step."""
    from ..systems.stepping import check_steps_per_period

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
    meshed = spec.info.get("helices") or "planetary" in spec.info
    rpm = sc.omega_m / spec.info["ref_teeth_speed"] * 60.0 / (2.0 * math.pi) if meshed else float("nan")
    return {"omega_n": sc.omega_n, "input_rpm": rpm, "input_torque": spec.info.get("input_torque", 0.0)}


