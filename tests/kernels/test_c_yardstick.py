"""The C yardstick of issue 13 (benchmarks/yardstick) agrees with the compiled train kernel to round-off.

The yardstick is a second, independent implementation of the same right-hand side and RK4 loop
(C99 with AVX-512 intrinsics, compiled here with the system's C compiler) in its own layout (the
24-DOF order of the paper model, yardstick/layout.py), fed by yardstick/pack.py from the same
train specs as the kernel (``TrainBatch``), whose states are permuted into that order and back.
What "round-off" means here, and the tolerances derived from it:

- The numba kernel rounds every operation separately (fast-math without 'contract'); the C build
  fuses multiply-adds (-ffp-contract=fast) and sums the ball forces and the RK4 stages in another
  order: a few units in the last place (~1e-15 relative) per operation.
- In the AVX-512 path delta^1.5 = delta * delta * r with r = 1/sqrt(delta) from the 14-bit estimate
  (|eps| < 2^-14) refined by one third-order Newton step r (1 + e/2 + 3 e^2/8), e = 1 - delta r^2:
  its relative error is about (5/16) |e|^3 <= (5/16) (2^-13)^3 = 5.7e-13. Hence the right-hand
  sides agree to 2e-12 of the largest derivative (the bound with a factor 3.5 for the rounding of
  the products and the sums of the ball forces), on random states deep into contact.
- Roller bearings (exponent 10/9) take pow() in both (numba's with 'afn'): a few ulp as well.
- Over a trajectory the force error enters through the increments: coherent accumulation over n
  steps of s steps per period gives at most 5.7e-13 * 2 pi * (n / s) of the state's size (the
  increment of a step is about 2 pi / s of an oscillating state), 1.7e-11 for 300 steps at 64 per
  period; with a factor 6 for the growth of perturbations through the contacts over 4.7 periods,
  1e-10 of the largest state component.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import importlib.util
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from herringbone.config.run import load_run
from herringbone.systems.train_batch import train_batch

_PACKAGE = Path(__file__).resolve().parents[2] / "benchmarks" / "yardstick"


def _load_yardstick():
    """The benchmarks/yardstick package (not installed: benchmarks/ is not on the path), as
    ``herringbone_yardstick``; returns its build and pack modules."""
    name = "herringbone_yardstick"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, _PACKAGE / "__init__.py",
                                                      submodule_search_locations=[str(_PACKAGE)])
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return importlib.import_module(f"{name}.build"), importlib.import_module(f"{name}.pack")


build_mod, pack_mod = _load_yardstick()

RHS_RTOL = 2e-12  # of the largest derivative (module docstring)
TRAJ_RTOL = 1e-10  # of the largest state component after 300 steps at 64 per period (module docstring)


def spec_of(overrides: dict | None = None):
    """The paper train's spec with flat-format overrides, e.g. {"mesh.damping_ratio": 0.1}."""
    return load_run("paper", overrides or {}).spec()


@pytest.fixture(scope="module", params=["runtime topology, plain C loops", "compiled-in topology, intrinsics"])
def make_yard(request):
    """A function giving the yardstick for packed arrays, in two builds that cover both code paths:
    the topology read at run time with the plain C loops (what a CPU without AVX-512 runs), and the
    benchmarked build (topology compiled in; AVX-512 intrinsics, forces in registers, where the CPU
    has them)."""
    if build_mod.find_compiler() is None:
        pytest.skip("no C compiler ($CC, cc, gcc or clang) on the PATH: the C yardstick cannot be built")
    _compile_all()
    if request.param.startswith("runtime"):
        generic = build_mod.build(intrinsics=False)
        return lambda arrays: generic
    return lambda arrays: build_mod.build(specialize_for=arrays)


#: Configurations of the random points: the paper's, a frozen cage, and roller bearings (exponent
#: 10/9 on A and B, the general power path) with mesh damping in contact only.
KINDS = {
    "rotating cage": {},
    "frozen cage": {"bearings.cage": "frozen"},
    "rollers, contact-only damping": {
        "bearings.A.rolling_element": "roller", "bearings.A.contact_constant_N_per_m1p5": 3e9,
        "bearings.B.rolling_element": "roller", "bearings.B.contact_constant_N_per_m1p5": 4e9,
        "mesh.damping_in_contact_only": True,
    },
}


@functools.cache
def _compile_all() -> None:
    """Compile every build the tests use at once, on two cores (a cold start compiles three)."""
    kinds = ("rotating cage", "rollers, contact-only damping")
    topologies = [pack_mod.pack([spec_of(KINDS[k])]) for k in kinds]
    jobs = [lambda: build_mod.build(intrinsics=False)]
    jobs += [lambda t=t: build_mod.build(specialize_for=t) for t in topologies]
    with ThreadPoolExecutor(max_workers=2) as pool:
        for f in [pool.submit(job) for job in jobs]:
            f.result()


def random_batch(rng, n, kind):
    """A TrainBatch of n random parameter points (per-point parameters only) of ``KINDS[kind]``, and
    its yardstick arrays."""
    specs = [
        spec_of({
            **KINDS[kind],
            "excitation.frequency_ratio": float(rng.uniform(0.5, 2.0)),
            "mesh.damping_ratio": float(rng.uniform(0.03, 0.15)),
            "mesh.half_backlash_um": float(rng.uniform(0.5, 2.0)),
            "mesh.te_amplitude_um": float(rng.uniform(0.2, 2.0)),
            "load.mean_load": float(rng.uniform(0.05, 0.2)),
            "stiffness.scale": float(rng.uniform(0.8, 1.2)),
            "bearings.A.clearance_um": float(rng.uniform(10.0, 40.0)),
            "bearings.B.clearance_um": float(rng.uniform(10.0, 40.0)),
        })
        for _ in range(n)
    ]
    batch = train_batch(specs)
    return batch, pack_mod.pack(batch)


@pytest.mark.parametrize("kind", list(KINDS))
def test_rhs_agrees_with_kernel_on_random_states(make_yard, kind):
    # 19 points: full blocks and a padded partial one, whatever the block width (8..32)
    rng = np.random.default_rng(13)
    batch, arrays = random_batch(rng, 19, kind)
    yard = make_yard(arrays)
    for _ in range(4):
        y = rng.normal(scale=40.0, size=(48, batch.size))  # deep into contact and clearance, both flanks
        psi = float(rng.uniform(-50.0, 500.0))
        want = batch.rhs(psi, y)
        got = arrays.to_train_order(yard.rhs(arrays, psi, arrays.to_paper_order(y)))
        np.testing.assert_allclose(got, want, rtol=0, atol=RHS_RTOL * np.abs(want).max())


@pytest.mark.parametrize("kind", list(KINDS))
def test_trajectory_agrees_with_kernel(make_yard, kind):
    """300 steps (in two calls, so step0 is exercised), with records, against one numba call."""
    rng = np.random.default_rng(7 + list(KINDS).index(kind))
    batch, arrays = random_batch(rng, 19, kind)
    yard = make_yard(arrays)
    P, spp, n = batch.size, 64, 300
    y0 = rng.normal(scale=5.0, size=(48, P))
    y_nb = y0.copy()
    out_nb = np.zeros((n // 25, 48, P))
    d_nb = np.full(P, -1, dtype=np.int64)
    batch.advance(y_nb, 0, n, spp, out_nb, 0, 25, d_nb)

    y_c = arrays.to_paper_order(y0)
    out_c = np.zeros_like(out_nb)
    d_c = np.full(P, -1, dtype=np.int64)
    yard.advance(arrays, y_c, 0, 140, spp, out_c, 0, 25, d_c)
    yard.advance(arrays, y_c, 140, n - 140, spp, out_c, 140 // 25, 25, d_c)

    assert (d_nb == -1).all() and (d_c == -1).all()
    scale = np.abs(y_nb).max()
    np.testing.assert_allclose(arrays.to_train_order(y_c), y_nb, rtol=0, atol=TRAJ_RTOL * scale)
    np.testing.assert_allclose(arrays.to_train_order(out_c), out_nb, rtol=0, atol=TRAJ_RTOL * scale)
    # the states moved far from the start, so agreement is not that of two idle runs
    assert np.abs(y_nb - y0).max() > 0.1 * scale


def test_divergence_is_flagged_at_the_same_step(make_yard):
    """A point far beyond RK4's stability limit diverges at the same step as in the kernel; its neighbours do not."""
    ok = spec_of()
    bad = spec_of({"stiffness.scale": 100.0, "mesh.half_backlash_um": 0.0})  # linear mesh, unstable step
    batch = train_batch([ok, bad, ok])
    arrays = pack_mod.pack(batch)
    yard = make_yard(arrays)
    want = np.full(3, -1, dtype=np.int64)
    y = np.zeros((48, 3))
    batch.advance(y, 0, 16 * 50, 16, np.zeros((0, 48, 3)), 0, 1, want)
    got = np.full(3, -1, dtype=np.int64)
    y = np.zeros((48, 3))
    yard.advance(arrays, y, 0, 16 * 50, 16, np.zeros((0, 48, 3)), 0, 1, got)
    assert want[1] >= 0
    np.testing.assert_array_equal(got, want)


def test_compiled_in_topology_refuses_another(make_yard):
    yard = make_yard(pack_mod.pack([spec_of()]))
    batch = train_batch([spec_of({"mesh.damping_in_contact_only": True})])
    arrays = pack_mod.pack(batch)
    y = np.zeros((48, 1))
    if not yard.info.specialized:
        want = batch.rhs(0.3, y)
        np.testing.assert_allclose(arrays.to_train_order(yard.rhs(arrays, 0.3, y)), want, rtol=0,
                                   atol=RHS_RTOL * np.abs(want).max())
        return
    with pytest.raises(ValueError, match="contact_only = True differs from the topology"):
        yard.rhs(arrays, 0.3, y)


def test_bad_arrays_are_refused_with_the_name(make_yard):
    arrays = pack_mod.pack([spec_of()])
    yard = make_yard(arrays)
    bad = dict(arrays.arrays, minv=arrays.arrays["minv"][:20])  # minv of the wrong shape
    with pytest.raises(ValueError, match="minv has shape"):
        yard.rhs(bad, 0.0, np.zeros((48, 1)))
    missing = {k: v for k, v in arrays.arrays.items() if k != "brg_kn"}
    with pytest.raises(ValueError, match="the packed arrays lack brg_kn"):
        yard.rhs(missing, 0.0, np.zeros((48, 1)))
    with pytest.raises(ValueError, match="y must be a writable C-contiguous float64"):
        yard.advance(arrays, np.zeros((48, 1), dtype=np.float32), 0, 1, 16, np.zeros((0, 48, 1)), 0, 1,
                     np.full(1, -1, dtype=np.int64))


def test_packer_refuses_a_train_not_of_the_paper_topology():
    """The two-stage preset has 50 DOFs; a paper train whose linear element joins DOFs of different
    scales (a coupling the C code's q_i - q_j elements cannot express) is refused naming the element."""
    with pytest.raises(pack_mod.NotPaperTopology, match=r"'two-stage' is not of the paper topology.*50 DOFs"):
        pack_mod.pack(load_run("two-stage").spec())
    spec = spec_of()
    lin = spec.linear
    e = int(np.flatnonzero(lin.j >= 0)[0])
    gj = lin.gj.copy()
    gj[e] = 2.0 * gj[e]
    odd = dataclasses.replace(spec, linear=dataclasses.replace(lin, gj=gj))
    with pytest.raises(pack_mod.NotPaperTopology, match=f"linear element '{lin.names[e]}' joins DOFs of different"):
        pack_mod.pack(odd)
