"""Wall time of the speed sweep of issue 10 against the bifurcation diagram with the same settings.

The case of the issue: the ``paper`` configuration, 200 input speeds, 300 transient and 100 recorded
mesh periods at 256 RK4 steps per period, swept up and down (continuation). It times
:func:`herringbone.results.speed_sweep.speed_sweep` (the sweep with the engineering observation
:func:`~herringbone.results.speed_sweep.speed_observables` and the ISO 6336 K_v) and
:func:`herringbone.results.bifurcation.bifurcation` over the same speeds (parameter
``excitation.input_speed_rpm``, no Lyapunov exponents, no spectra), in the same process, after one
small warm-up call of each (JIT compilation or numba's on-disk cache, reported separately). The
ratio speed sweep / bifurcation is the cost of the extra observation and post-processing.

Usage::

    .venv/bin/python benchmarks/bench_speed_sweep.py                  # the issue's case
    .venv/bin/python benchmarks/bench_speed_sweep.py --points 40      # quicker
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from bench_rk4 import machine_info, timed  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default="paper")
    p.add_argument("--rpm", type=float, nargs=2, default=(1000.0, 10000.0), metavar=("FIRST", "LAST"))
    p.add_argument("--points", type=int, default=200)
    p.add_argument("--transient", type=int, default=300)
    p.add_argument("--recorded", type=int, default=100)
    p.add_argument("--steps", type=int, default=256)
    p.add_argument("--lanes", type=int, default=1, help="chains per direction (1: the sweeps' default, true continuation)")
    p.add_argument("--json", type=Path, default=None, help="also write the numbers to this file")
    a = p.parse_args(argv)

    import numpy as np

    from herringbone.results.bifurcation import bifurcation
    from herringbone.results.speed_sweep import speed_sweep

    values = np.linspace(a.rpm[0], a.rpm[1], a.points)
    common = dict(steps_per_period=a.steps, transient_periods=a.transient, recorded_periods=a.recorded,
                  lanes=a.lanes, directions=("up", "down"))
    inputs = {"config": a.config, "rpm": list(a.rpm), "points": a.points, "transient_periods": a.transient,
              "recorded_periods": a.recorded, "steps_per_period": a.steps, "lanes": a.lanes,
              "directions": ["up", "down"]}
    machine = machine_info()
    machine["load_average_before"] = list(os.getloadavg())
    print("machine:", json.dumps(machine, indent=1))
    print("inputs :", json.dumps(inputs))

    warm = dict(common, transient_periods=2, recorded_periods=2, directions=("up",))
    _, w_sweep, _ = timed(lambda: speed_sweep(a.config, tuple(a.rpm), 2, **warm))
    _, w_bif, _ = timed(lambda: bifurcation(a.config, "excitation.input_speed_rpm", values[:2], **warm))
    print(f"warm-up (compile / cache load, 2 speeds x 4 periods): speed_sweep {w_sweep:.2f} s, "
          f"bifurcation {w_bif:.2f} s")

    res, t_sweep, c_sweep = timed(lambda: speed_sweep(a.config, tuple(a.rpm), a.points, **common))
    _, t_bif, c_bif = timed(lambda: bifurcation(a.config, "excitation.input_speed_rpm", values, **common))
    steps = 2 * a.points * (a.transient + a.recorded) * a.steps
    out = {"inputs": inputs, "machine": machine, "speed_sweep_s": t_sweep, "speed_sweep_cpu_s": c_sweep,
           "bifurcation_s": t_bif, "bifurcation_cpu_s": c_bif, "ratio": t_sweep / t_bif,
           "point_steps": steps, "load_average_after": list(os.getloadavg()),
           "diverged": int(res.dataset.diverged.values.sum()) if "diverged" in res.dataset else None}
    print(f"speed_sweep : {t_sweep:8.2f} s wall, {c_sweep:8.2f} s cpu  "
          f"({steps / t_sweep / 1e6:.2f} M point-steps/s)")
    print(f"bifurcation : {t_bif:8.2f} s wall, {c_bif:8.2f} s cpu  ({steps / t_bif / 1e6:.2f} M point-steps/s)")
    print(f"ratio speed_sweep / bifurcation: {t_sweep / t_bif:.3f}")
    print("load average after:", " ".join(f"{x:.2f}" for x in os.getloadavg()))
    if a.json is not None:
        a.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
