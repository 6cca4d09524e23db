"""Report-writing commands: ``study paper`` and ``resonance``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.table import Table

from .common import (
    app, ConfigArg, ConfigError, out, OutputOpt, SetOpt, _announce, _config_name, _friendly, _load, _output_dir,
    _progress_bar
)


FidelityOpt = Annotated[str, typer.Option(help="full (the paper's resolution), quick (coarser grids, fewer "
                                               "harmonics) or, for study paper, tiny (a smoke test).")]


def _fidelity(value: str, allowed: tuple[str, ...]) -> str:
    """``--fidelity``, one of ``allowed`` (the one name of the quick mode in every report command)."""
    if value not in allowed:
        raise ConfigError([f"--fidelity: fidelity = {value!r} must be one of {', '.join(allowed)}"], "command line")
    return value


# ------------------------------------------------------------------ study
study_app = typer.Typer(help="The paper's studies.", no_args_is_help=True)
app.add_typer(study_app, name="study")


@study_app.command("paper")
@_friendly
def study_paper(
    config_arg: Annotated[Optional[str], typer.Argument(
        metavar="CONFIG", help="Configuration to study: a flat TOML file or a built-in flat name (paper, "
                                 "reproduction); default paper.", show_default=False)] = None,
    output: OutputOpt = Path("out/paper"),
    fidelity: FidelityOpt = "full",
    cache: Annotated[bool, typer.Option(help="Reuse the unchanged computations of an earlier run in OUTPUT/.cache "
                                             "(content-addressed: inputs and the package's source).")] = True,
    config_opt: Annotated[Optional[str], typer.Option("--config", hidden=True,
                                                      help="The same as CONFIG (older spelling).")] = None,
):
    """Run every numerical study of the paper (Figs. 9-21) and write OUTPUT/report.html."""
    from ..report import write_report
    from ..config.run import load_run
    from ..studies.paper import run_paper_study, study_plan

    fidelity = _fidelity(fidelity, ("full", "quick", "tiny"))
    if config_arg is not None and config_opt is not None:
        raise ConfigError([f"CONFIG {config_arg!r} and --config {config_opt!r}: give the configuration once, as "
                           "the first argument"], "command line")
    option = "--config" if config_opt is not None else "CONFIG"
    config_path = _config_name(config_opt if config_opt is not None else (config_arg or "paper"), option)
    try:
        run = load_run(config_path)
    except ConfigError as e:
        raise ConfigError([f"{option} {config_path}: {p}" for p in e.problems], e.source) from None
    if run.flat is None:
        raise ConfigError([f"{option} {config_path}: the paper's studies vary the paper's single herringbone pair "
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
        run_paper_study(output, fidelity=fidelity, config=config, cache=cache,
                        progress=lambda done, total: bar.update(task, completed=done, total=total))
    path = write_report(output)
    out.print(f"[green]wrote {path}[/] (figures in {output}/figures, data in {output}/data)")


# ------------------------------------------------------------------ resonance
@app.command()
@_friendly
def resonance(
    config_path: ConfigArg = "paper",
    output: OutputOpt = Path("out/resonance"),
    fidelity: FidelityOpt = "full",
    overrides: SetOpt = None,
    fast: Annotated[bool, typer.Option("--fast", hidden=True, help="The same as --fidelity quick.")] = False,
):
    """Primary resonance: multiple scales (Figs. 22-24), harmonic balance with continuation and Floquet
    stability, and direct integration, cross-validated; writes OUTPUT/report.html."""
    from ..io.atomic import write_text
    from ..report import write_report
    from ..studies.output import Writer
    from ..studies.resonance import resonance_plan, resonance_sections

    fidelity = _fidelity(fidelity, ("full", "quick"))
    fast = fast or fidelity == "quick"
    config = _load(config_path, overrides)
    plan = resonance_plan(fast=fast)
    plan.check()
    _output_dir(output)
    _announce(plan)
    with _progress_bar("resonance") as bar:
        bar.add_task("resonance", total=None)
        sections = resonance_sections(Writer(output), config, None, fast=fast)
    summary = {"title": "herringbone: primary resonance (Eqs. 37-58, Figs. 22-24)", "fidelity": "quick" if fast else "full",
               "settings": {}, "configurations": {"as printed": config.to_toml(comments=False)},
               "study_frequency": None, "sections": sections}
    write_text(output / "summary.json", json.dumps(summary, indent=1, default=float))
    path = write_report(output)
    for sec in sections:
        out.print(f"[bold]{sec['title']}[/]")
        for t in sec["tables"][:1]:
            table = Table(title=t["title"], title_justify="left", header_style="bold")
            for col in t.get("columns") or [""] * len(t["rows"][0]):
                table.add_column(str(col))
            for row in t["rows"]:
                table.add_row(*map(str, row))
            out.print(table)
    out.print(f"[green]wrote {path}[/]")


