"""Benchmark: the paper's bifurcation diagram with true continuation against fixed-transient lanes (issue 11).

Runs the frequency diagram of ``--config`` (default the paper configuration as printed; ``--reproduction``
applies the study's reproduction overrides, frozen cage and TE 0.2 um) twice, both directions each time:

* **lanes**: ``--lanes`` (64) chains per direction, each started cold, every transient fixed at
  ``--transient`` periods (``early_end="none"``): the schedule sweeps had before continuation;
* **continuation**: one chain per direction over the whole range (``lanes=1``), the up and down chains
  in one batch, a continued value's transient ending once its Poincaré points have settled
  (``early_end="continued"``, ``settle_rtol``), ``--transient`` the maximum.

Prints the machine, the inputs, the wall time of each (after a warm-up that loads the kernel), the
transient periods continuation used, and how the diagrams compare: values whose regime label differs, and
values whose Poincaré points, sorted (so that the same orbit entered at another phase of its cycle compares
equal), differ by more than ``--tol`` of the value's attractor size (the range of delta over its recorded
periods), per direction. Run:
``.venv/bin/python benchmarks/bench_continuation.py`` (add ``--points 40`` for a quick look).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_bifurcation import machine  # noqa: E402


def compare(a, b, tol: float) -> dict:
    """Per direction: values whose regime differs, whose Poincaré points differ by > tol of their size."""
    out = {}
    for d in a.direction.values:
        x, y = a.sel(direction=d), b.sel(direction=d)
        label = x.regime.values != y.regime.values
        span = np.maximum((x.delta_max - x.delta_min).max("helix").values, 1e-300)
        # sorted samples: the same orbit sampled from another phase of its cycle (or of a bearing modulation)
        # compares equal
        sx, sy = np.sort(x.poincare_delta.values, axis=-1), np.sort(y.poincare_delta.values, axis=-1)
        diff = np.nanmax(np.abs(sx - sy), axis=(1, 2)) / span
        points = diff > tol
        out[str(d)] = {"regime_differs": int(label.sum()), "poincare_differs": int(points.sum()),
                       "either": int((label | points).sum()),
                       "regime_differs_at": [round(float(v), 4) for v in x.value.values[label]][:20],
                       "median_relative_difference": float(np.median(diff))}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--config", default="paper", help="built-in configuration or TOML file (default paper)")
    ap.add_argument("--reproduction", action="store_true", help="the study's reproduction overrides (flat paper)")
    ap.add_argument("--points", type=int, default=400)
    ap.add_argument("--transient", type=int, default=500)
    ap.add_argument("--recorded", type=int, default=300)
    ap.add_argument("--steps-per-period", type=int, default=256)
    ap.add_argument("--lanes", type=int, default=64, help="chains per direction of the fixed-transient run")
    ap.add_argument("--settle-rtol", type=float, default=1e-6)
    ap.add_argument("--tol", type=float, default=1e-3, help="Poincaré difference counted, relative to the size")
    ap.add_argument("--skip-lanes", action="store_true", help="only the continuation run")
    ap.add_argument("--fixed-continuation", action="store_true",
                    help="also one chain per direction with the fixed transient (early_end='none'), compared with "
                         "the early-ending continuation")
    ap.add_argument("--json", help="write the numbers to this file")
    args = ap.parse_args()

    from herringbone.config import load_config, with_values
    from herringbone.config.run import load_run
    from herringbone.results.bifurcation import bifurcation
    from herringbone.studies.paper import REPRODUCTION

    info = {"machine": machine(), "inputs": vars(args)}
    print("machine:", json.dumps(info["machine"]))
    print("inputs: ", json.dumps(info["inputs"]))
    print("load average before:", os.getloadavg())
    cfg = with_values(load_config(args.config), REPRODUCTION) if args.reproduction else load_run(args.config)
    values = np.linspace(0.5, 2.5, args.points)
    common = dict(transient_periods=args.transient, recorded_periods=args.recorded,
                  steps_per_period=args.steps_per_period)
    t0 = time.perf_counter()
    bifurcation(cfg, "frequency", values[:2], transient_periods=1, recorded_periods=2,
                steps_per_period=args.steps_per_period, lanes=2)
    info["warmup_s"] = time.perf_counter() - t0
    print(f"warm-up (compile/cache load) {info['warmup_s']:.1f} s")
    runs = {}
    cases = [("continuation", dict(lanes=1, early_end="continued", settle_rtol=args.settle_rtol))]
    if args.fixed_continuation:
        cases.insert(0, ("fixed continuation", dict(lanes=1, early_end="none")))
    if not args.skip_lanes:
        cases.insert(0, ("lanes", dict(lanes=args.lanes, early_end="none")))
    for name, kw in cases:
        t0 = time.perf_counter()
        res = bifurcation(cfg, "frequency", values, **common, **kw)
        wall = time.perf_counter() - t0
        ds = res.dataset
        used = ds.transient_used.values
        work = int((used + args.recorded).sum()) * args.steps_per_period
        runs[name] = ds
        info[name] = {"wall_s": wall, "point_steps": work, "point_steps_per_s": work / wall,
                      "cold_starts": {str(d): int(ds.cold_start.sel(direction=d).sum()) for d in ds.direction.values},
                      "transient_median": float(np.median(used)), "transient_mean": float(used.mean()),
                      "settled": int((ds.settled_period.values > 0).sum())}
        print(f"{name}: wall time {wall:.1f} s, {work:.3g} point-steps ({work / wall / 1e6:.2f} M/s); "
              f"cold starts {info[name]['cold_starts']}; transient periods mean {used.mean():.0f}, median "
              f"{np.median(used):.0f}; {info[name]['settled']} of {used.size} settled early")
        print(res.continuation_summary())
        for d in ds.direction.values:
            print(f"  regimes {d}: " + res.regime_table(str(d)).replace("\n", "; "))
        print(f"  up and down differ at {len(res.hysteresis())} values")
    if "fixed continuation" in runs:
        info["comparison_fixed"] = compare(runs["fixed continuation"], runs["continuation"], args.tol)
        for d, c in info["comparison_fixed"].items():
            print(f"continuation, early end against fixed transient, sweep {d}: regime differs at "
                  f"{c['regime_differs']} of {len(values)} values {c['regime_differs_at']}; Poincaré points differ "
                  f"by > {args.tol:g} of the size at {c['poincare_differs']}; median relative difference "
                  f"{c['median_relative_difference']:.2g}")
    if "lanes" in runs:
        info["comparison"] = compare(runs["lanes"], runs["continuation"], args.tol)
        info["speed_ratio"] = info["lanes"]["wall_s"] / info["continuation"]["wall_s"]
        print(f"lanes / continuation wall time: {info['speed_ratio']:.2f}")
        for d, c in info["comparison"].items():
            print(f"sweep {d}: regime differs at {c['regime_differs']} of {len(values)} values "
                  f"{c['regime_differs_at']}; Poincaré points differ by > {args.tol:g} of the size at "
                  f"{c['poincare_differs']}; either at {c['either']}; median relative difference "
                  f"{c['median_relative_difference']:.2g}")
    print("load average after:", os.getloadavg())
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(info, fh, indent=1)


if __name__ == "__main__":
    main()
