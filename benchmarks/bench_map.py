"""Benchmark: a 100 x 100 regime map on 2 local dask workers against the same points in one process.

The paper configuration as a train (frozen cage, 0.2 um transmission error), frequency x mesh
damping. Both runs evaluate the same points with the same settings
(`herringbone.distributed.evaluate.specs_on_grid` and `evaluate_points`, the train kernel):
the distributed run through `run_map` (a LocalCluster of 2 single-threaded worker processes on
loopback, chunks written to a Zarr store), the in-process run as one batched evaluation per
chunk of 512 points with numba's threads on both cores. Prints the machine, the inputs, both
throughputs in points per second and their ratio (issue 13's target: >= 0.9).
Run: ``.venv/bin/python benchmarks/bench_map.py [--n 100]``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from bench_bifurcation import machine


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=100, help="grid points per axis")
    ap.add_argument("--chunk", type=int, default=256)
    ap.add_argument("--steps-per-period", type=int, default=64)
    ap.add_argument("--transient", type=int, default=100)
    ap.add_argument("--recorded", type=int, default=40)
    ap.add_argument("--lyapunov-periods", type=int, default=40)
    ap.add_argument("--json")
    args = ap.parse_args()

    from herringbone.config.run import load_run
    from herringbone.distributed.evaluate import MapSettings, evaluate_points, specs_on_grid
    from herringbone.distributed.map import MapSpec, run_map
    from herringbone.systems.train_statics import static_equilibrium

    info = {"machine": machine(), "inputs": vars(args)}
    print("machine:", json.dumps(info["machine"]))
    print("inputs: ", json.dumps(info["inputs"]))
    cfg = load_run("paper", {"bearings.cage": "frozen", "mesh.te_amplitude_um": 0.2})
    settings = MapSettings(args.steps_per_period, args.transient, args.recorded, args.lyapunov_periods, 16)
    spec = MapSpec(cfg, "frequency", (0.5, 2.5), args.n, "mesh_damping", (0.02, 0.3), args.n, settings, args.chunk)
    n_points = args.n * args.n
    xp, yp = (par.paths for par in spec.parameters())  # the configuration paths run_map varies

    # warm-up of this process (compile or cache load)
    small = specs_on_grid(cfg, xp, yp, spec.grid()[:8])
    evaluate_points(small, MapSettings(args.steps_per_period, 2, 4, 10, 16))

    tmp = Path(tempfile.mkdtemp())
    try:
        t0 = time.perf_counter()
        res = run_map(spec, tmp / "map.zarr", n_workers=2)
        t_dist = time.perf_counter() - t0
        grid = spec.grid()
        guess = static_equilibrium(cfg.spec()).q  # as compute_chunk: the base point's, for every point
        t0 = time.perf_counter()
        for start in range(0, n_points, 512):
            specs = specs_on_grid(cfg, xp, yp, grid[start:start + 512])  # as compute_chunk
            evaluate_points(specs, settings, guess=guess)
        t_in = time.perf_counter() - t0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    info.update({"distributed_s": t_dist, "in_process_s": t_in, "distributed_points_per_s": n_points / t_dist,
                 "in_process_points_per_s": n_points / t_in, "ratio": t_in / t_dist,
                 "chunks": res.chunks_total})
    print(f"distributed (2 local workers, includes cluster start-up): {t_dist:.1f} s, "
          f"{n_points / t_dist:.1f} points/s")
    print(f"in-process batched sweep:                                  {t_in:.1f} s, {n_points / t_in:.1f} points/s")
    print(f"ratio distributed / in-process throughput: {t_in / t_dist:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(info, indent=1))


if __name__ == "__main__":
    main()
