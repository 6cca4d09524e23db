"""Generate ``planetary_kernel_reference.npz``: states of the ``planetary`` and ``planetary-spur`` presets
through the batched train kernel BEFORE issue 15's planetary kernel speed-up (a dedicated compiled kernel
of the ``planet_bearing`` family).

Run ONCE, on commit 1e7d644 (branch h/pbspeed before its first change), from that worktree::

    PYTHONPATH=src NUMBA_NUM_THREADS=1 /work/main/.venv/bin/python tests/reference/make_planetary_kernel_reference.py

The script refuses to overwrite an existing file unless ``--force`` is given (the point of the file is
that the faster kernel reproduces it). Read by ``tests/kernels/test_planetary_kernel_reference.py``.

What is stored, per preset ``<p>`` (``planetary``, ``planetary_spur``), dimensionless as the kernel
integrates: ``<p>_y0`` (2 n,) the static equilibrium (velocities zero) every point starts from,
``<p>_ratios`` the excitation frequency ratios of the batch's points (:data:`RATIOS`), ``<p>_records``
(PERIODS, 2 n, P) the state at the end of every excitation period of :data:`PERIODS` periods of
:data:`SPP` RK4 steps per period, ``<p>_final`` (2 n, P) the last of them.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from herringbone.config.run import load_run
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import static_equilibrium

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "planetary_kernel_reference.npz")
PRESETS = ("planetary", "planetary-spur")
#: Frequency ratios of the three points: below, near and above the mesh resonances of the sweep.
RATIOS = (0.7, 1.15, 1.9)
PERIODS, SPP = 6, 128


def specs(preset: str, ratios=RATIOS) -> list:
    """The preset at each excitation frequency ratio of ``ratios``."""
    run = load_run(preset)
    return [run.with_values({"excitation.frequency_ratio": float(w)}).spec() for w in ratios]


def equilibrium(preset: str) -> np.ndarray:
    """The static equilibrium (2 n,) of the preset (positions; velocities 0)."""
    eq = static_equilibrium(specs(preset, RATIOS[:1])[0])
    if not eq.success:
        raise RuntimeError(f"{preset}: {eq.message}")
    return np.asarray(eq.state, dtype=float)


def simulate(preset: str, y0: np.ndarray, ratios=RATIOS) -> np.ndarray:
    """The records (PERIODS, 2 n, P) of the batch of ``ratios`` from ``y0``, one per period."""
    batch = train_batch(specs(preset, ratios))
    P = batch.size
    y = np.ascontiguousarray(np.tile(y0[:, None], (1, P)))
    out = np.empty((PERIODS, y.shape[0], P))
    div = np.full(P, -1, dtype=np.int64)
    batch.advance(y, 0, PERIODS * SPP, SPP, out, 0, SPP, div)
    if np.any(div >= 0):
        raise RuntimeError(f"{preset}: a point diverged")
    return out


def key(preset: str) -> str:
    return preset.replace("-", "_")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--force", action="store_true")
    args = ap.parse_args()
    if os.path.exists(OUT) and not args.force:
        raise SystemExit(f"{OUT} exists; it must not be regenerated (use --force only if you know why)")
    data = {}
    for preset in PRESETS:
        y0 = equilibrium(preset)
        rec = simulate(preset, y0)
        k = key(preset)
        data.update({f"{k}_y0": y0, f"{k}_ratios": np.array(RATIOS), f"{k}_records": rec, f"{k}_final": rec[-1]})
    np.savez_compressed(OUT, **data)


if __name__ == "__main__":
    main()
