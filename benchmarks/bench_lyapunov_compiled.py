"""Benchmark: the largest Lyapunov exponent of the gear model with the measurement loop compiled, against the
per-period loop from Python, in one run (issue 13).

The paper configuration (``--config``; by default with a frozen cage and TE amplitude 0.2 um, as in
the reproduction study) at ``--frequency``, ``--points`` P identical points from the state reached
after ``--transient`` periods from the static equilibrium, ``largest_lyapunov`` over ``--periods``
periods of ``--steps-per-period`` steps (transient_periods = 0, so only the measurement loop is
timed). Three paths, interleaved ``--repeats`` times (best of each):

(a) the loop as it was before issue 13: one kernel call per period from Python, the renormalisation
    in NumPy (the second method of tests/analysis/test_lyapunov_compiled.py, imported from there);
(b) the library's loop for a System without a compiled loop (``largest_lyapunov`` on the batch with
    ``advance_renormalised`` hidden): one kernel call per period, the compiled renormalisation;
(c) ``largest_lyapunov`` on the TrainBatch: the whole loop in compiled calls (``rk4_lyapunov``).

Printed: machine, load, inputs, the wall and process CPU times of each path (best of the repeats; the
CPU time is the steadier on a shared machine with one numba thread), the ratios (a)/(c), (b)/(c) of
both, whether the three give the same bits, and the exponent per period. Run from the repository root:
``NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/bench_lyapunov_compiled.py``.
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
    from tests.analysis.test_lyapunov_compiled import WithoutCompiledLoop, reference_largest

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
    print(f"{'P':>4} {'(a) NumPy loop':>16} {'(b) Python loop':>16} {'(c) compiled':>16} {'(a)/(c)':>11} "
          f"{'(b)/(c)':>11}  same bits  per period")
    print(f"{'':>4} {'wall / CPU s':>16} {'wall / CPU s':>16} {'wall / CPU s':>16} {'wall / CPU':>11} {'wall / CPU':>11}")
    for P in args.points:
        batch = train_batch([spec] * P)
        y0 = np.ascontiguousarray(np.repeat(y, P, axis=1))
        kw = dict(steps_per_period=spp, periods=N)
        paths = {"a": lambda: reference_largest(batch, y0, spp, N, 0),
                 "b": lambda: largest_lyapunov(WithoutCompiledLoop(batch), y0, **kw).history,
                 "c": lambda: largest_lyapunov(batch, y0, **kw).history}
        for f in paths.values():  # warm-up: kernel load, first compilation of the renormalisation
            f()
        wall, cpu, hist = {}, {}, {}
        for _ in range(args.repeats):
            for name, f in paths.items():
                hist[name], w, c = timed(f)
                wall[name] = min(wall.get(name, np.inf), w)
                cpu[name] = min(cpu.get(name, np.inf), c)
        same = all(np.array_equal(hist[name], hist["c"]) for name in "ab")
        per = float(hist["c"][:, 0].mean())
        case = {"points": P, "wall_s": wall, "cpu_s": cpu, "same_bits": same, "per_period": per,
                "a_over_c_wall": wall["a"] / wall["c"], "b_over_c_wall": wall["b"] / wall["c"],
                "a_over_c_cpu": cpu["a"] / cpu["c"], "b_over_c_cpu": cpu["b"] / cpu["c"]}
        info["cases"].append(case)
        cells = " ".join(f"{wall[n]:>7.3f} / {cpu[n]:<6.3f}" for n in "abc")
        print(f"{P:>4} {cells} {case['a_over_c_wall']:>5.2f} / {case['a_over_c_cpu']:<4.2f} "
              f"{case['b_over_c_wall']:>5.2f} / {case['b_over_c_cpu']:<4.2f}  {str(same):>9}  {per:.5f}")
    info["load_after"] = os.getloadavg()
    print("load average after:", info["load_after"])
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(info, fh, indent=1, default=str)


if __name__ == "__main__":
    main()
