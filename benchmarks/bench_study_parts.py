"""Benchmark: where the time of ``herringbone study paper`` goes, part by part, in one run.

Runs :func:`herringbone.studies.paper.run_paper_study` once in this process (``cache=False``, into a temporary
folder; the kernels are loaded by a first run at ``--fidelity tiny`` that is not timed) with wall-clock timers
around its parts: every figure (``Writer.figure``: drawing, PNG and SVG), the data files (``Writer.data``), the
sweeps' block loops (``_Engine.run``) and their kernel calls (``TrainBatch.advance``), the classification and
Lyapunov pass of the sweeps (``_results``, ``_lyapunov``), the responses (``response_batch``) and the three
primary-resonance sections. Parts nest (``_Engine.run`` contains ``TrainBatch.advance``), and parts that run
side by side (the two frequency diagrams) add the times of their threads, so the rows do not add up to the
total. Prints the machine, the inputs, the total, each part's seconds and calls, and the ten
slowest figures.

Run: ``.venv/bin/python benchmarks/bench_study_parts.py [--fidelity full] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import collections
import functools
import importlib
import json
import tempfile
import time
from pathlib import Path

from bench_bifurcation import machine

PARTS = [
    ("herringbone.studies.output", "Writer.data"),
    ("herringbone.analysis.bifurcation", "_Engine.run"),
    ("herringbone.analysis.bifurcation", "_results"),
    ("herringbone.analysis.bifurcation", "_lyapunov"),
    ("herringbone.systems.train_batch", "TrainBatch.advance"),
]
#: Functions the study imported by name: timed where the study looks them up.
BY_NAME = [
    ("herringbone.studies.paper", "response_batch"),
    ("herringbone.studies.paper", "bifurcation"),
    ("herringbone.studies.paper", "bifurcations"),
    ("herringbone.studies.resonance", "sdof_cross_validation"),
    ("herringbone.studies.resonance", "sdof_locus_section"),
    ("herringbone.studies.resonance", "gear_hb_section"),
    ("herringbone.studies.resonance", "mms_sections"),
]


def _timed(f, name, seconds, calls):
    @functools.wraps(f)
    def g(*a, **k):
        t = time.perf_counter()
        try:
            return f(*a, **k)
        finally:
            seconds[name] += time.perf_counter() - t
            calls[name] += 1
    return g


def install(seconds, calls, figures) -> None:
    """Wrap every part in place (for this process)."""
    for mod_name, qual in PARTS + BY_NAME:
        obj = importlib.import_module(mod_name)
        *path, attr = qual.split(".")
        for p in path:
            obj = getattr(obj, p)
        setattr(obj, attr, _timed(getattr(obj, attr), qual, seconds, calls))
    from herringbone.studies.output import Writer

    draw = Writer.figure

    def figure(self, fig, name):
        t = time.perf_counter()
        try:
            return draw(self, fig, name)
        finally:
            figures.append((time.perf_counter() - t, name))

    Writer.figure = figure


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--fidelity", default="full", choices=("full", "quick", "tiny"))
    ap.add_argument("--json")
    args = ap.parse_args()
    from herringbone.studies.paper import run_paper_study

    print("machine:", json.dumps(machine()))
    print("inputs: ", json.dumps(vars(args)))
    with tempfile.TemporaryDirectory(prefix="bench-parts-") as tmp:
        t = time.perf_counter()
        run_paper_study(Path(tmp) / "warm", fidelity="tiny", cache=False)
        print(f"warm-up (fidelity tiny, not timed below): {time.perf_counter() - t:.1f} s")
        seconds, calls, figures = collections.defaultdict(float), collections.Counter(), []
        install(seconds, calls, figures)
        t = time.perf_counter()
        run_paper_study(Path(tmp) / "study", fidelity=args.fidelity, cache=False)
        total = time.perf_counter() - t
    seconds["figures (Writer.figure)"] = sum(s for s, _ in figures)
    calls["figures (Writer.figure)"] = len(figures)
    print(f"total {total:.1f} s")
    for name, s in sorted(seconds.items(), key=lambda kv: -kv[1]):
        print(f"{s:8.2f} s {calls[name]:6d} calls  {name}")
    print("slowest figures:")
    for s, name in sorted(figures, reverse=True)[:10]:
        print(f"{s:8.2f} s  {name}")
    if args.json:
        Path(args.json).write_text(json.dumps({"machine": machine(), "inputs": vars(args), "total_s": total,
                                               "parts_s": dict(seconds), "calls": dict(calls),
                                               "figures_s": dict((n, s) for s, n in figures)}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
