"""Benchmark: the first call of the one-DOF oscillators' compiled RK4 in a new process, cached or not.

Each measurement is a new Python process with its own empty (or kept) ``XDG_CACHE_HOME``: the time of
the first ``variational_flow`` call (8 points, one period of 64 steps) through the generic loop
(``rk4_run_generic``, ``f`` as an argument: compiled in every process), through
``herringbone.kernels.specialise`` with an empty cache (compiled, written) and again with that cache
(loaded). numba's own cache of the package's other functions is warm in all three (a warm-up process
runs first). Prints the machine, the inputs, the best of ``--repeats`` of each and the ratios.
Run: ``.venv/bin/python benchmarks/bench_specialise.py [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap

from bench_bifurcation import machine

_CHILD = textwrap.dedent("""
    import sys, time, numpy as np
    from herringbone.kernels import specialise
    from herringbone.kernels.generic_rk4 import rk4_run_generic
    from herringbone.resonance import scalar_oscillator as so
    if sys.argv[1] == "generic":
        so.rk4_run = lambda f, *args: rk4_run_generic(f, *args)  # the loop with f as an argument
    law = so.ScalarLaw(c=0.1, k=1.0, a3=0.5, f=0.3)
    t0 = time.perf_counter()
    so.variational_flow(law, np.linspace(0.5, 1.5, 8), np.zeros((2, 8)), 1, 64)
    print(time.perf_counter() - t0)
""")


def _first_call(kind: str, cache: str) -> float:
    env = {**os.environ, "XDG_CACHE_HOME": cache}
    out = subprocess.run([sys.executable, "-c", _CHILD, kind], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json")
    args = ap.parse_args()
    info = {"machine": machine(), "inputs": vars(args)}
    print("machine:", json.dumps(info["machine"]))
    print("inputs: ", json.dumps(info["inputs"]))
    with tempfile.TemporaryDirectory() as warm:
        _first_call("generic", warm)  # numba's cache of the package's functions (scalar_oscillator, ...)
    times = {"generic": [], "cold": [], "cached": []}
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory() as cache:
            times["generic"].append(_first_call("generic", cache))
            times["cold"].append(_first_call("specialised", cache))
            times["cached"].append(_first_call("specialised", cache))
    best = {k: min(v) for k, v in times.items()}
    info.update({"times_s": times, "best_s": best, "generic_over_cached": best["generic"] / best["cached"]})
    print(f"first call, generic loop (compiled in every process): {best['generic']:.2f} s")
    print(f"first call, specialised, empty cache (compiled, written): {best['cold']:.2f} s")
    print(f"first call, specialised, cached (loaded):               {best['cached']:.2f} s")
    print(f"ratio generic / cached: {best['generic'] / best['cached']:.1f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(info, fh, indent=1)


if __name__ == "__main__":
    main()
