"""Benchmark: the paper study's figure drawing, in the study's process and in its figure worker.

Runs ``run_paper_study`` in this process twice at ``--fidelity`` (default full), with ``--no-cache``
semantics (``cache=False``) into temporary folders: first drawing every figure in this process with
``herringbone.io.atomic.save_figure`` wrapped in a timer (how many calls, how many seconds), then with
``figure_worker=True``. Prints the machine, the inputs, the wall time of each run, the drawing time of the
first, and the peak resident memory of this process and its children (the figure worker) together, sampled
from ``/proc`` every 0.1 s during each run (``bench_study._TreeSampler``; ``getrusage``'s peak of the children
would be wrong here: Linux gives a child started by fork and exec the parent's peak at the exec). Run from
``benchmarks/``: ``../.venv/bin/python bench_study_figures.py [--fidelity full]`` (about 4 minutes).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

from bench_bifurcation import machine
from bench_study import _TreeSampler


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--fidelity", default="full", choices=("full", "quick", "tiny"))
    ap.add_argument("--json")
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    from herringbone.studies import output
    from herringbone.studies.paper import run_paper_study

    info = {"machine": machine(), "inputs": vars(args)}
    print("machine:", json.dumps(info["machine"]))
    print("inputs: ", json.dumps(info["inputs"]))
    run_paper_study(Path(tempfile.mkdtemp()), fidelity="tiny", cache=False)  # compile or load the kernels
    timer = {"calls": 0, "s": 0.0}
    real = output.save_figure

    def timed(*a, **kw):
        t0 = time.perf_counter()
        try:
            return real(*a, **kw)
        finally:
            timer["s"] += time.perf_counter() - t0
            timer["calls"] += 1

    for mode in ("in-process", "worker"):
        tmp = Path(tempfile.mkdtemp())
        output.save_figure = timed if mode == "in-process" else real
        sampler = _TreeSampler(os.getpid())
        sampler.start()
        try:
            t0 = time.perf_counter()
            run_paper_study(tmp, fidelity=args.fidelity, cache=False, figure_worker=mode == "worker")
            wall = time.perf_counter() - t0
        finally:
            sampler.stop.set()
            sampler.join()
            output.save_figure = real
            shutil.rmtree(tmp, ignore_errors=True)
        info[mode] = {"wall_s": wall, "peak_tree_rss_mib": sampler.peak}
        line = f"{mode:10s}: {wall:.1f} s wall; peak RSS {sampler.peak:.0f} MiB (this process and its children, sampled)"
        if mode == "in-process":
            info[mode].update(save_figure_calls=timer["calls"], save_figure_s=timer["s"])
            line += f"; {timer['calls']} save_figure calls took {timer['s']:.1f} s"
        print(line, flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(info, indent=1))


if __name__ == "__main__":
    main()
