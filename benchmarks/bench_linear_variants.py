"""Benchmark: two rewrites of the train kernel's linear-element forces, measured against the kernel (issue 13).

The linear elements (shaft and bearing springs and dampers) take about 38 % of the paper kernel's time
(benchmarks/README.md). Both variants are generated here, for the paper train's own linear table, as a copy
of the generated kernel module in a temporary folder (not in the package): ``fused``, every element in one
point loop with the accumulated force rows held in locals and the DOF indices, branch kinds and gear ratios
as literals (as the C yardstick forms its forces); ``literal``, one point loop per element as in
``linear_kernel.accumulate`` but with the indices and kinds as literals. Both do the same IEEE operations in
the same order per point, so the final states are checked to be bit-identical to the kernel's. Prints the
machine, the inputs, the best of ``--repeats`` alternating timings (wall and CPU) and the speed-up of each
variant over the kernel. Run: ``cd benchmarks && NUMBA_NUM_THREADS=1 ../.venv/bin/python
bench_linear_variants.py [--points 256] [--periods 10]`` (the first run compiles each variant, about a minute).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import tempfile
import time
from pathlib import Path

import bench_rk4  # noqa: F401  (sets single-threaded BLAS before NumPy is imported)
import numpy as np
from bench_rk4 import machine_info
from bench_yardstick import sweep_batch

_HEADER = '@njit(inline="always", cache=True, fastmath=_FASTMATH, error_model="numpy")\ndef _forces'
_CALL = "    _lin_acc(nb, Y, si, n, acc, lin)\n"


def _element_lines(e: int, kind: str, i: int, j: int, a: str, b: str, n: int, target) -> list[str]:
    """The force of element e on its rows (``target(r)``: where row r is accumulated)."""
    if kind == "ground":
        return [f"{target(i)} -= lk[{e}, p] * Y[si, {i}, p] + lc[{e}, p] * Y[si, {n + i}, p]"]
    if kind == "same":
        return [f"f = lk[{e}, p] * (Y[si, {i}, p] - Y[si, {j}, p]) + lc[{e}, p] * (Y[si, {n + i}, p] - Y[si, {n + j}, p])",
                f"{target(i)} -= f", f"{target(j)} += f"]
    return [f"u = {a} * Y[si, {i}, p] + {b} * Y[si, {j}, p]", f"ud = {a} * Y[si, {n + i}, p] + {b} * Y[si, {n + j}, p]",
            f"f = lk[{e}, p] * u + lc[{e}, p] * ud", f"{target(i)} -= {a} * f", f"{target(j)} -= {b} * f"]


def linear_source(lin, n: int, variant: str) -> str:
    """``_lin_variant(nb, Y, si, acc, lin)`` for the linear table ``lin`` (linear_kernel.FIELDS)."""
    li, lj, gi, gj = (np.asarray(x) for x in lin[:4])
    elems = [(e, "ground" if lj[e] < 0 else ("same" if gj[e] == -gi[e] else "coupling"), int(li[e]), int(lj[e]),
              repr(float(gi[e])), repr(float(gj[e]))) for e in range(len(li))]
    out = ["@njit(inline='always', cache=True, fastmath=_FASTMATH)", "def _lin_variant(nb, Y, si, acc, lin):",
           "    lk = lin[4]", "    lc = lin[5]"]
    if variant == "fused":
        rows = sorted({i for _, _, i, _, _, _ in elems} | {j for _, _, _, j, _, _ in elems if j >= 0})
        out += ["    for p in range(nb):"] + [f"        a{r} = acc[{r}, p]" for r in rows]
        for el in elems:
            out += ["        " + s for s in _element_lines(*el, n, lambda r: f"a{r}")]
        out += [f"        acc[{r}, p] = a{r}" for r in rows]
    else:
        for el in elems:
            out += ["    for p in range(nb):"] + ["        " + s for s in _element_lines(*el, n, lambda r: f"acc[{r}, p]")]
    return "\n".join(out) + "\n\n\n"


def variant_module(batch, variant: str, folder: Path):
    from herringbone.kernels import codegen

    src = codegen.kernel_path(batch.kernel.FAMILIES).read_text()
    if src.count(_CALL) != 1 or src.count(_HEADER) != 1:
        raise RuntimeError("the generated kernel no longer has the expected _forces; update this benchmark")
    text = src.replace(_CALL, "    _lin_variant(nb, Y, si, acc, lin)\n").replace(
        _HEADER, linear_source(batch.lin, batch.specs[0].n_dof, variant) + _HEADER)
    path = folder / f"linear_{variant}.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location(f"linear_{variant}", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--points", type=int, default=256)
    ap.add_argument("--periods", type=int, default=10)
    ap.add_argument("--steps-per-period", type=int, default=256)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json")
    args = ap.parse_args()
    info = {"machine": machine_info(), "inputs": vars(args)}
    print("machine:", json.dumps(info["machine"]))
    print("inputs: ", json.dumps(info["inputs"]))
    batch, y0 = sweep_batch(args.points, 0.5, 2.0)
    P, spp = batch.size, args.steps_per_period
    Y0 = np.ascontiguousarray(np.repeat(y0.reshape(-1, 1), P, axis=1))
    rec = np.zeros((0, Y0.shape[0], P))

    def run(kernel, steps):
        y, d = Y0.copy(), np.full(P, -1, dtype=np.int64)
        kernel.rk4_run(y, 0, steps, spp, 0.0, spp, rec, 0, d, 1e9, batch.glob, batch.lin, batch.fams)
        return y

    with tempfile.TemporaryDirectory() as tmp:
        kernels = {"kernel": batch.kernel}
        for v in ("fused", "literal"):
            t0 = time.perf_counter()
            kernels[v] = variant_module(batch, v, Path(tmp))
            run(kernels[v], 2)
            info[f"{v}_compile_s"] = time.perf_counter() - t0
        ref = run(batch.kernel, 2 * spp)
        info["bit_identical"] = {v: bool(np.array_equal(run(kernels[v], 2 * spp), ref)) for v in ("fused", "literal")}
        steps = spp * args.periods
        wall, cpu = {k: [] for k in kernels}, {k: [] for k in kernels}
        for _ in range(args.repeats):
            for k, kern in kernels.items():
                t0, c0 = time.perf_counter(), time.process_time()
                run(kern, steps)
                wall[k].append(time.perf_counter() - t0)
                cpu[k].append(time.process_time() - c0)
    for k in kernels:
        rate, crate = P * steps / min(wall[k]) / 1e6, P * steps / min(cpu[k]) / 1e6
        info[k] = {"M_point_steps_per_s": rate, "per_cpu_s": crate}
        extra = "" if k == "kernel" else (f", speed-up {min(wall['kernel']) / min(wall[k]):.2f} (wall) "
                                          f"{min(cpu['kernel']) / min(cpu[k]):.2f} (CPU), bit-identical: "
                                          f"{info['bit_identical'][k]}, compiled in {info[f'{k}_compile_s']:.0f} s")
        print(f"{k:8s}: {rate:.2f} M point-steps/s wall, {crate:.2f} per CPU s{extra}")
    if args.json:
        Path(args.json).write_text(json.dumps(info, indent=1))


if __name__ == "__main__":
    main()
