#!/usr/bin/env python
"""The compiled numba train kernel against the C yardstick (issue 13), measured side by side.

Both integrate the same batch: a frequency sweep of the paper train (``--points`` values of
excitation.frequency_ratio spread over ``--sweep``), started from the static equilibrium, for
``--periods`` excitation periods of ``--steps-per-period`` RK4 steps, on ``--threads`` threads
(numba's threads for the kernel, OpenMP's for the yardstick). The kernel runs through
``TrainBatch.advance`` (``herringbone.systems.train_batch``); the yardstick
(``benchmarks/yardstick/paper_rk4.c``) gets the same specs packed into its own 24-DOF layout
(``yardstick/pack.py``, states permuted into its DOF order and back) and is compiled here with
the system's C compiler (``yardstick/build.py``; AVX-512 path when the CPU has it); without a
compiler its rows are skipped, and the script says so.

Reported: point-steps per second (one RK4 step of one point) of each, the best of ``--repeats``
timings taken alternately (so both see the same machine load), by the wall clock and per second of
process CPU time (all threads, spin-waiting included; on a machine shared with other work it is
the steadier of the two), and the ratio numba / C of both, which is less sensitive to the load of
the machine than the rates. Nothing is asserted. Run from the
repository root or from ``benchmarks/``::

    .venv/bin/python benchmarks/bench_yardstick.py [--points 256] [--steps-per-period 256]
        [--periods 20] [--repeats 5] [--threads 2] [--portable] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import bench_rk4  # noqa: F401  (sets single-threaded BLAS before NumPy is imported)
import numpy as np
from bench_rk4 import _fmt_rate, machine_info
from yardstick import build as yb
from yardstick.pack import pack


def sweep_batch(points: int, lo: float, hi: float):
    """The paper train at ``points`` frequency ratios in [lo, hi] (a TrainBatch), and its static
    equilibrium state (48,) in the train's DOF order."""
    from herringbone.config.run import load_run
    from herringbone.systems.train_batch import train_batch
    from herringbone.systems.train_statics import static_equilibrium

    specs = [load_run("paper", {"excitation.frequency_ratio": float(w)}).spec() for w in np.linspace(lo, hi, points)]
    eq = static_equilibrium(specs[0])
    if not eq.success:
        raise RuntimeError(f"the static equilibrium of the paper train failed: {eq.message}")
    return train_batch(specs), eq.state


def make_runner(batch, y0: np.ndarray, n_steps: int, spp: int, yard=None, arrays=None, threads: int = 0):
    """A function running ``n_steps`` from ``y0`` (48,) for every point; returns (final state in the
    train's order, diverged_at). With ``yard``, the C yardstick on the packed ``arrays`` (its state
    permuted into its DOF order once, outside the timing, and back after)."""
    P = batch.size
    Y0 = np.ascontiguousarray(np.repeat(y0.reshape(48, 1), P, axis=1))
    out = np.zeros((0, 48, P))
    if yard is not None:
        Y0 = arrays.to_paper_order(Y0)

    def run():
        y = Y0.copy()
        d = np.full(P, -1, dtype=np.int64)
        if yard is None:
            batch.advance(y, 0, n_steps, spp, out, 0, spp, d)
            return y, d
        yard.advance(arrays, y, 0, n_steps, spp, out, 0, spp, d, n_threads=threads)
        return arrays.to_train_order(y), d

    return run


def measure(runners: dict, repeats: int) -> dict:
    """Best wall time and best process CPU time of each runner over ``repeats`` rounds, the runners
    taking turns within a round."""
    times = {k: [] for k in runners}
    cpu = {k: [] for k in runners}
    finals = {}
    for _ in range(repeats):
        for k, run in runners.items():
            c0, t0 = time.process_time(), time.perf_counter()
            finals[k] = run()
            times[k].append(time.perf_counter() - t0)
            cpu[k].append(time.process_time() - c0)
    return {k: {"best": min(v), "all": v, "cpu": min(cpu[k]), "final": finals[k]} for k, v in times.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=256, help="points of the frequency sweep (default 256)")
    ap.add_argument("--steps-per-period", type=int, default=256, help="RK4 steps per excitation period (default 256)")
    ap.add_argument("--periods", type=int, default=20, help="excitation periods per timing (default 20)")
    ap.add_argument("--repeats", type=int, default=5, help="timings of each; the best is reported (default 5)")
    ap.add_argument("--sweep", type=float, nargs=2, default=[0.5, 2.0], metavar=("LO", "HI"),
                    help="frequency_ratio range (default 0.5 2.0)")
    ap.add_argument("--threads", type=int, default=0, help="threads for both (default: numba's thread count)")
    ap.add_argument("--variants", action="store_true",
                    help="also time the yardstick with its topology read at run time, and plain C (no intrinsics)")
    ap.add_argument("--block", type=int, default=0,
                    help="points per kernel block at most (default: herringbone.kernels.codegen.BLOCK; another "
                         "value generates and compiles another kernel)")
    ap.add_argument("--json", metavar="PATH", help="also write the numbers to this JSON file")
    args = ap.parse_args(argv)
    for name in ("points", "steps_per_period", "periods", "repeats"):
        if getattr(args, name) < 1:
            ap.error(f"--{name.replace('_', '-')} = {getattr(args, name)} is out of range; valid: an integer >= 1")

    import numba

    threads = args.threads or numba.get_num_threads()
    if threads > numba.config.NUMBA_NUM_THREADS:
        ap.error(f"--threads = {threads} is out of range; valid: 1..{numba.config.NUMBA_NUM_THREADS} "
                 "(NUMBA_NUM_THREADS)")
    numba.set_num_threads(threads)
    spp = args.steps_per_period
    n_steps = args.periods * spp

    from herringbone.kernels import codegen

    if args.block < 0:
        ap.error(f"--block = {args.block} is out of range; valid: an integer >= 1 (0: the package's default)")
    if args.block:
        codegen.BLOCK = args.block  # read when the kernel source is generated (its file name hashes the text)
    batch, y0 = sweep_batch(args.points, *args.sweep)
    arrays = pack(batch)
    runners = {"numba": make_runner(batch, y0, n_steps, spp)}
    builds = {}
    skipped = None
    try:
        builds["C yardstick"] = yb.build(specialize_for=arrays)
        if args.variants:
            builds["C runtime topo"] = yb.build()
            builds["C plain"] = yb.build(specialize_for=arrays, intrinsics=False)
    except yb.YardstickUnavailable as exc:
        skipped = str(exc)
    for label, yard in builds.items():
        runners[label] = make_runner(batch, y0, n_steps, spp, yard=yard, arrays=arrays, threads=threads)

    # warm-up (numba's cache or JIT, first C call), excluded
    make_runner(batch, y0, 1, spp)()
    for yard in builds.values():
        make_runner(batch, y0, 1, spp, yard=yard, arrays=arrays, threads=threads)()

    mach = machine_info()
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    print("numba train kernel (TrainBatch.advance) vs C yardstick: the paper train (24 DOF)")
    print(f"  machine : {mach['cpu']} ({', '.join(mach['simd'])}); {mach['physical_cores']} physical cores, "
          f"{mach['usable_cpus']} usable CPUs; load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
          if load else f"  machine : {mach['cpu']}")
    print(f"  software: Python {mach['python']}, NumPy {mach['numpy']}, numba {mach['numba']}")
    print(f"  numba kernel  : blocks of up to {codegen.BLOCK} points, families {', '.join(batch.kernel.FAMILIES)}; "
          f"{numba.config.NUMBA_NUM_THREADS} numba threads available")
    for label, yard in builds.items():
        i = yard.info
        print(f"  {label:14s}: {i.compiler_version} ({i.compiler}); AVX-512 path {'used' if i.avx512 else 'not used'}; "
              f"OpenMP {'on' if i.openmp else 'off'}; block {i.block_width} points; topology "
              f"{'compiled in' if i.specialized else 'read at run time'}")
        flags = " ".join("<topology header>" if f.endswith(".h") else f for f in i.flags)
        print(f"                  flags {flags}")
    if skipped:
        print(f"  C yardstick: skipped ({skipped.splitlines()[0]})")
    print(f"  inputs  : {batch.size} points (frequency_ratio {args.sweep[0]:g}..{args.sweep[1]:g}), "
          f"{spp} steps per period, {args.periods} periods ({n_steps} steps) per timing, "
          f"{threads} threads each, best of {args.repeats} alternating timings; start: static equilibrium")
    print()

    res = measure(runners, args.repeats)
    work = batch.size * n_steps
    ref = res["numba"]["final"][0]
    hdr = (f"{'implementation':14s} {'point-steps/s':>14s} {'per CPU s':>11s} {'best s':>7s} {'all s':>30s} "
           f"{'diverged':>8s} {'max|dy|/max|y| vs numba':>24s}")
    print(hdr)
    print("-" * len(hdr))
    rows = {}
    for label, r in res.items():
        y, d = r["final"]
        dev = float(np.abs(y - ref).max() / np.abs(ref).max())
        rate = work / r["best"]
        rows[label] = {"point_steps_per_s": rate, "point_steps_per_cpu_s": work / r["cpu"], "best_s": r["best"],
                       "all_s": r["all"], "best_cpu_s": r["cpu"], "diverged": int((d >= 0).sum()),
                       "max_rel_dev_vs_numba": dev}
        all_s = " ".join(f"{t:.3f}" for t in r["all"])
        print(f"{label:14s} {_fmt_rate(rate):>14s} {_fmt_rate(work / r['cpu']):>11s} {r['best']:7.3f} {all_s:>30s} "
              f"{rows[label]['diverged']:8d} {dev:24.1e}")
    print()
    ratios = {}
    for label in builds:
        ratios[f"numba/{label}"] = rows["numba"]["point_steps_per_s"] / rows[label]["point_steps_per_s"]
        ratios[f"numba/{label} (CPU time)"] = (rows["numba"]["point_steps_per_cpu_s"]
                                               / rows[label]["point_steps_per_cpu_s"])
        target = "   (issue 13 target: >= 0.8)" if label == "C yardstick" else ""
        print(f"  ratio numba / {label}: {ratios[f'numba/{label}']:.3f} wall clock, "
              f"{ratios[f'numba/{label} (CPU time)']:.3f} CPU time{target}")
    if not builds:
        print("  no ratio: the C yardstick was not built")

    if args.json:
        payload = {
            "machine": mach, "load_average": load, "inputs": {k: v for k, v in vars(args).items() if k != "json"},
            "threads": threads, "results": rows, "ratios": ratios,
            "builds": {k: {f: getattr(y.info, f) for f in ("compiler", "compiler_version", "flags", "avx512",
                                                            "openmp", "block_width", "specialized")}
                       for k, y in builds.items()},
            "skipped": skipped,
        }
        with open(args.json, "w") as f:
            json.dump(payload, f, indent=2)
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
