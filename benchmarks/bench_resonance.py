"""Benchmark: frequency-response curves by harmonic balance and pseudo-arclength continuation.

(a) the single-DOF dead-zone model, 9 harmonics, >= 200 points, with Floquet stability;
(b) the paper configuration as a train (24 DOF, frozen cage, 0.2 um transmission error;
``herringbone.resonance.train.train_second_order``), 9 harmonics, from omega_e 2.5 down to 0.5,
then Floquet stability by the compiled train kernel (``train_branch_stability``). Prints the
machine, the inputs and the times.
Run: ``.venv/bin/python benchmarks/bench_resonance.py``.
"""

from __future__ import annotations

import argparse
import json
import time

from bench_bifurcation import machine


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--harmonics", type=int, default=9)
    ap.add_argument("--sdof-samples", type=int, default=512)
    ap.add_argument("--gear-samples", type=int, default=256)
    ap.add_argument("--json")
    args = ap.parse_args()

    from herringbone.config.run import load_run
    from herringbone.resonance.continuation import continue_branch
    from herringbone.resonance.train import train_branch_stability, train_second_order
    from herringbone.resonance.hb import dead_zone_system
    from herringbone.resonance.multiple_scales import projection_factor

    info = {"machine": machine(), "inputs": vars(args)}
    print("machine:", json.dumps(info["machine"]))
    print("inputs: ", json.dumps(info["inputs"]))
    sdof = dead_zone_system(0.05, projection_factor("model"), 0.1, 0.02)
    t0 = time.perf_counter()
    br = continue_branch(sdof, 0.4, 1.4, args.harmonics, N=args.sdof_samples, stability=True, max_step=0.005)
    t_sdof = time.perf_counter() - t0
    print(f"single-DOF dead zone: {len(br.w)} points, H = {args.harmonics}, N = {args.sdof_samples}, with Floquet: "
          f"{t_sdof:.2f} s ({br.status}, {len(br.folds)} folds)")
    spec = load_run("paper", {"bearings.cage": "frozen", "mesh.te_amplitude_um": 0.2,
                              "excitation.frequency_ratio": 2.5}).spec()
    t0 = time.perf_counter()
    gb = continue_branch(train_second_order(spec), 2.5, 0.5, args.harmonics, N=args.gear_samples, max_step=0.02)
    t_cont = time.perf_counter() - t0
    gb = train_branch_stability(spec, gb)
    t_gear = time.perf_counter() - t0
    print(f"paper train, {spec.n_dof} DOF: {len(gb.w)} points, H = {args.harmonics}, N = {args.gear_samples}: "
          f"continuation {t_cont:.1f} s, with Floquet stability {t_gear:.1f} s ({gb.status}); bifurcations: "
          + ", ".join(f"{b['kind']} {b['w']:.3f}" for b in gb.bifurcations))
    info.update({"sdof_points": len(br.w), "sdof_s": t_sdof, "gear_points": len(gb.w), "gear_continuation_s": t_cont,
                 "gear_total_s": t_gear})
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(info, fh, indent=1)


if __name__ == "__main__":
    main()
