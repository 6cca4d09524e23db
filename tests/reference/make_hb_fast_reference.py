"""Generate ``hb_fast_reference.npz``: harmonic-balance numbers of the paper train BEFORE issue 13's
speed-up of the HB residual Jacobian, the continuation and the train's Floquet stability.

Run ONCE, on commit 43f9995 (branch h/hbfast before its first change), from that worktree::

    PYTHONPATH=src NUMBA_NUM_THREADS=1 /work/main/.venv/bin/python tests/reference/make_hb_fast_reference.py

The script refuses to overwrite an existing file unless ``--force`` is given (the point of the file
is that the faster code reproduces it).

What is stored (dimensionless, as the model computes them): the ``paper`` run with a frozen cage,
0.2 um transmission error and omega_e = 2.5 (the benchmark's configuration, ``bench_resonance.py``):

* ``rj_x``, ``rj_w``: three states (coefficient vectors, H = 3, N = 48) and frequencies: the branch
  points nearest to w = 2.4, 1.75 and 1.65 of the branch below; ``rj_R``, ``rj_J``, ``rj_Jw``: the
  residual, dR/dx and dR/dw of :meth:`HBProblem.residual_jacobian` there;
* ``br_*``: the branch ``continue_branch(train_second_order(spec), 2.5, 1.6, 3, N=48, max_step=0.02)``
  followed by ``train_branch_stability(spec, branch)``: ``br_w``, ``br_coefficients``,
  ``br_iterations``, ``br_steps``, ``br_multipliers``, ``br_stability``, ``br_evaluations``,
  ``br_bif_w`` (the bifurcation frequencies) and ``br_bif_kind`` (their kinds).
"""

from __future__ import annotations

import argparse
import os
import subprocess

import numpy as np

from herringbone.config.run import load_run
from herringbone.resonance.continuation import continue_branch
from herringbone.resonance.hb import HBProblem
from herringbone.resonance.train import train_branch_stability, train_second_order

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "hb_fast_reference.npz")
H, N, W0, W1, MAX_STEP = 3, 48, 2.5, 1.6, 0.02
RJ_AT = (2.4, 1.75, 1.65)


def paper_spec():
    """The benchmark's configuration (``bench_resonance.py``)."""
    return load_run("paper", {"bearings.cage": "frozen", "mesh.te_amplitude_um": 0.2,
                              "excitation.frequency_ratio": 2.5}).spec()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--force", action="store_true")
    args = ap.parse_args()
    if os.path.exists(OUT) and not args.force:
        raise SystemExit(f"{OUT} exists; it must not be regenerated (use --force only if you know why)")
    spec = paper_spec()
    system = train_second_order(spec)
    br = continue_branch(system, W0, W1, H, N=N, max_step=MAX_STEP)
    br = train_branch_stability(spec, br)
    prob = HBProblem(system, H, 1, N)
    idx = [int(np.argmin(np.abs(br.w - w))) for w in RJ_AT]
    R, J, Jw = zip(*(prob.residual_jacobian(br.coefficients[i], float(br.w[i])) for i in idx))
    head = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=HERE).stdout.strip()
    np.savez_compressed(
        OUT, commit=head, rj_x=br.coefficients[idx], rj_w=br.w[idx], rj_R=np.array(R), rj_J=np.array(J),
        rj_Jw=np.array(Jw), br_w=br.w, br_coefficients=br.coefficients, br_iterations=br.iterations,
        br_steps=br.steps, br_multipliers=br.multipliers, br_stability=br.stability, br_evaluations=br.evaluations,
        br_bif_w=np.array([b["w"] for b in br.bifurcations]),
        br_bif_kind=np.array([b["kind"] for b in br.bifurcations]))
    print(f"{OUT}: {len(br.w)} points, {br.status}, bifurcations",
          [(b["kind"], round(b["w"], 4)) for b in br.bifurcations])


if __name__ == "__main__":
    main()
