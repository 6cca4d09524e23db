"""Benchmark: frequency-response curves by harmonic balance and pseudo-arclength continuation.

(a) the single-DOF dead-zone model, 9 harmonics, >= 200 points, with Floquet stability;
(b) the paper configuration as a train (24 DOF, frozen cage, 0.2 um transmission error;
``herringbone.resonance.train.train_second_order``), 9 harmonics, from omega_e 2.5 down to 0.5,
then Floquet stability by the compiled train kernel (``train_branch_stability``). Prints the
machine, the inputs and the times.

For (b) also, measured in the same run:

* per call at one branch state (on one BLAS thread, as in ``continue_branch``:
  ``herringbone.resonance.blas_threads``): the residual and the residual with its Jacobian, with the element
  families compiled (``herringbone.resonance.train_aft``, the default) and by their NumPy functions
  (``DynamicsSpec.dynamic_force`` / ``dynamic_jacobian``, the path before issue 13), and the LU of
  the bordered continuation matrix;
* the branch by the default path (compiled families, chord corrector) against the baseline
  (``--baseline``, default on): the NumPy families with Newton's corrector (a Jacobian and an LU per
  iteration, as before issue 13; the Galerkin assembly is the new one in both).

Run: ``.venv/bin/python benchmarks/bench_resonance.py`` (``--no-baseline`` skips the slow baseline).
"""

from __future__ import annotations

import argparse
import json
import os
import time

from bench_bifurcation import machine


def _per_call(system, numpy_system, H, N, w, x):
    """Milliseconds per call of residual, residual_jacobian (compiled and NumPy families) and the LU."""
    import numpy as np

    from herringbone.resonance.blas_threads import single_blas_thread
    from herringbone.resonance.chord import BorderedLU
    from herringbone.resonance.hb import HBProblem

    def ms(f, k):
        with single_blas_thread():   # as inside continue_branch
            f()
            t0 = time.perf_counter()
            for _ in range(k):
                f()
            return 1e3 * (time.perf_counter() - t0) / k

    prob, prob_np = HBProblem(system, H, 1, N), HBProblem(numpy_system, H, 1, N)
    _, J, Jw = prob.residual_jacobian(x, w)
    row = np.ones(prob.m + 1) / np.sqrt(prob.m + 1)
    return {"residual_ms": ms(lambda: prob.residual(x, w), 50),
            "residual_numpy_ms": ms(lambda: prob_np.residual(x, w), 20),
            "jacobian_ms": ms(lambda: prob.residual_jacobian(x, w), 20),
            "jacobian_numpy_ms": ms(lambda: prob_np.residual_jacobian(x, w), 10),
            "lu_ms": ms(lambda: BorderedLU(J, Jw, row, prob.m, prob.k_gauge), 10)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--harmonics", type=int, default=9)
    ap.add_argument("--sdof-samples", type=int, default=512)
    ap.add_argument("--gear-samples", type=int, default=256)
    ap.add_argument("--baseline", action=argparse.BooleanOptionalAction, default=True,
                    help="also the branch by the NumPy families and Newton's corrector (slow)")
    ap.add_argument("--json")
    args = ap.parse_args()

    from dataclasses import replace

    from herringbone.config.run import load_run
    from herringbone.resonance.continuation import continue_branch
    from herringbone.resonance.hb import dead_zone_system
    from herringbone.resonance.multiple_scales import projection_factor
    from herringbone.resonance.train import train_branch_stability, train_second_order

    info = {"machine": machine(), "inputs": vars(args)}
    info["machine"].update(load_average=os.getloadavg(),
                           blas_threads=os.environ.get("OPENBLAS_NUM_THREADS", "OpenBLAS default"))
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
    H, N = args.harmonics, args.gear_samples

    def run(system, corrector):
        t0 = time.perf_counter()
        gb = continue_branch(system, 2.5, 0.5, H, N=N, max_step=0.02, corrector=corrector)
        t_cont = time.perf_counter() - t0
        gb = train_branch_stability(spec, gb)
        return gb, t_cont, time.perf_counter() - t0

    system = train_second_order(spec)
    gb, t_cont, t_gear = run(system, "auto")
    print(f"paper train, {spec.n_dof} DOF: {len(gb.w)} points, H = {H}, N = {N}: continuation {t_cont:.1f} s, "
          f"with Floquet stability {t_gear:.1f} s ({gb.status}; {gb.evaluations} Jacobians, "
          f"{gb.residual_evaluations} chord residuals); bifurcations: "
          + ", ".join(f"{b['kind']} {b['w']:.3f}" for b in gb.bifurcations))
    info.update({"sdof_points": len(br.w), "sdof_s": t_sdof, "gear_points": len(gb.w), "gear_continuation_s": t_cont,
                 "gear_total_s": t_gear, "gear_jacobians": gb.evaluations,
                 "gear_chord_residuals": gb.residual_evaluations})
    numpy_system = replace(system, nonlinear=lambda psi, q, v, w: spec.dynamic_force(psi, q, v, linear=False, omega=w),
                           jacobian=lambda psi, q, v, w: spec.dynamic_jacobian(psi, q, v, linear=False, omega=w))
    i = len(gb.w) // 2
    calls = _per_call(system, numpy_system, H, N, float(gb.w[i]), gb.coefficients[i])
    info["per_call"] = calls
    print(f"per call at w = {gb.w[i]:.3f}: residual {calls['residual_ms']:.2f} ms (NumPy families "
          f"{calls['residual_numpy_ms']:.2f} ms), residual and Jacobian {calls['jacobian_ms']:.2f} ms (NumPy families "
          f"{calls['jacobian_numpy_ms']:.2f} ms), LU of the bordered matrix {calls['lu_ms']:.2f} ms")
    if args.baseline:
        bb, b_cont, b_gear = run(numpy_system, "newton")
        print(f"baseline (NumPy families, Newton corrector): {len(bb.w)} points, continuation {b_cont:.1f} s, with "
              f"Floquet stability {b_gear:.1f} s ({bb.status}; {bb.evaluations} Jacobians); bifurcations: "
              + ", ".join(f"{b['kind']} {b['w']:.3f}" for b in bb.bifurcations))
        print(f"speed-up: continuation {b_cont / t_cont:.1f}x, with Floquet stability {b_gear / t_gear:.1f}x")
        info.update({"baseline_points": len(bb.w), "baseline_continuation_s": b_cont, "baseline_total_s": b_gear,
                     "baseline_jacobians": bb.evaluations})
    info["load_average_end"] = os.getloadavg()
    print("load average at the end:", " ".join(f"{x:.2f}" for x in info["load_average_end"]))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(info, fh, indent=1)


if __name__ == "__main__":
    main()
