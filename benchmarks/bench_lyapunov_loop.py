"""Benchmark: the largest Lyapunov exponent of the gear model with the compiled renormalisation, against the
NumPy loop it replaced, in one run (issue 13).

The paper configuration (``--config``; by default with a frozen cage and TE amplitude 0.2 um, as in
the reproduction study) at ``--frequency``, ``--points`` P identical points from the state reached
after ``--transient`` periods from the static equilibrium, ``largest_lyapunov`` over ``--periods``
periods of ``--steps-per-period`` steps (transient_periods = 0, so only the measurement loop is
timed). Two paths, interleaved ``--repeats`` times (best of each), both one kernel call per period:

(a) the loop as it was before issue 13, the renormalisation in NumPy (the second method of
    tests/analysis/test_lyapunov_renormalisation.py, imported from there);
(b) ``largest_lyapunov``: the renormalisation compiled.

Baseline (i): the kernel calls alone (the two trajectories of every point advanced period by period,
nothing else). Printed: machine, load, inputs, the wall and process CPU times of each (best of the
repeats; the CPU time is the steadier on a shared machine with one numba thread), the ratios (a)/(b)
and (b)/(i), whether (a) and (b) give the same bits, and the exponent per period. Run from the
repository root: ``NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/bench_lyapunov_loop.py``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.dirname(HERE))
from bench_bifurcation import machine  # noqa: E402
from bench_rk4 import timed  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--config", default="paper")
    ap.add_argument("--frequency", type=float, default=1.4)
    ap.add_argument("--points", type=int, nargs="+", default=[1, 2, 64])
    ap.add_argument("--periods", type=int, default=200, help="measured periods (the pipeline's default 200)")
    ap.add_argument("--transient", type=int, default=200)
    ap.add_argument("--steps-per-period", type=int, default=128)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--rotating-cage", action="store_true", help="keep the configuration's cage (default: frozen)")
    ap.add_argument("--json", help="write the numbers to this file")
    args = ap.parse_args()

    from herringbone.analysis.lyapunov import largest_lyapunov
    from herringbone.config.run import load_run
    from herringbone.integrate.fixed_step import run_chunked
    from herringbone.systems.train_batch import train_batch
    from herringbone.systems.train_statics import static_equilibrium
    from tests.analysis.test_lyapunov_renormalisation import reference_largest

    info = {"machine": machine(), "load_before": os.getloadavg(), "inputs": vars(args), "cases": []}
    print("machine:", json.dumps(info["machine"]))
    print("load average:", info["load_before"])
    print("inputs: ", json.dumps(info["inputs"]))
    over = {"excitation.frequency_ratio": args.frequency}
    if not args.rotating_cage:
        over.update({"bearings.cage": "frozen", "mesh.te_amplitude_um": 0.2})
    spec = load_run(args.config, over).spec()
    spp, N = args.steps_per_period, args.periods
    y = np.ascontiguousarray(static_equilibrium(spec).state[:, None])
    run_chunked(train_batch([spec]), y, steps_per_period=spp, transient_periods=args.transient, recorded_periods=0,
                record_every=spp)
    print(f"{'P':>4} {'(a) NumPy loop':>16} {'(b) library':>16} {'(i) kernel alone':>17} {'(a)/(b)':>11} "
          f"{'(b)/(i)':>11}  same bits  per period")
    unit = "wall / CPU"
    print(f"{'':>4} {unit + ' s':>16} {unit + ' s':>16} {unit + ' s':>17} {unit:>11} {unit:>11}")
    for P in args.points:
        batch = train_batch([spec] * P)
        ens = batch.tiled(2)
        y0 = np.ascontiguousarray(np.repeat(y, P, axis=1))
        empty = np.zeros((0, batch.n_state, 2 * P))

        def kernel_alone():
            Y = np.ascontiguousarray(np.repeat(y, 2 * P, axis=1))
            div = np.full(2 * P, -1, dtype=np.int64)
            for m in range(N):
                ens.advance(Y, m * spp, spp, spp, empty, 0, spp, div)

        paths = {"a": lambda: reference_largest(batch, y0, spp, N, 0),
                 "b": lambda: largest_lyapunov(batch, y0, steps_per_period=spp, periods=N).history,
                 "i": kernel_alone}
        for f in paths.values():  # warm-up: kernel load, first compilation of the renormalisation
            f()
        wall, cpu, hist = {}, {}, {}
        for _ in range(args.repeats):
            for name, f in paths.items():
                hist[name], w, c = timed(f)
                wall[name] = min(wall.get(name, np.inf), w)
                cpu[name] = min(cpu.get(name, np.inf), c)
        same = bool(np.array_equal(hist["a"], hist["b"]))
        per = float(hist["b"][:, 0].mean())
        case = {"points": P, "wall_s": wall, "cpu_s": cpu, "same_bits": same, "per_period": per,
                "a_over_b_wall": wall["a"] / wall["b"], "b_over_i_wall": wall["b"] / wall["i"],
                "a_over_b_cpu": cpu["a"] / cpu["b"], "b_over_i_cpu": cpu["b"] / cpu["i"]}
        info["cases"].append(case)
        cells = " ".join(f"{wall[n]:>7.3f} / {cpu[n]:<6.3f}" for n in "ab") + f" {wall['i']:>8.3f} / {cpu['i']:<6.3f}"
        print(f"{P:>4} {cells} {case['a_over_b_wall']:>5.2f} / {case['a_over_b_cpu']:<4.2f} "
              f"{case['b_over_i_wall']:>5.2f} / {case['b_over_i_cpu']:<4.2f}  {str(same):>9}  {per:.5f}")
    info["load_after"] = os.getloadavg()
    print("load average after:", info["load_after"])
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(info, fh, indent=1, default=str)


if __name__ == "__main__":
    main()
