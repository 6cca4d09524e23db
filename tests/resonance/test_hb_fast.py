"""Issue 13's fast harmonic balance of a train against the numbers of the code before it.

Sources of the expected values:

* ``tests/reference/hb_fast_reference.npz``, written by ``tests/reference/make_hb_fast_reference.py``
  on commit 43f9995 (before the change): the residual, dR/dx and dR/dw of
  :meth:`HBProblem.residual_jacobian` at three branch states, and the branch of the benchmark's
  configuration (paper train, frozen cage, 0.2 um TE; H = 3, N = 48, omega_e 2.5 -> 1.6) with its
  Floquet multipliers and bifurcations (the tensordot Galerkin, the NumPy family functions,
  Newton's corrector and the kernel batch of 2n+1 packed copies of every point).
* The element families' NumPy force and Jacobian (:meth:`DynamicsSpec.dynamic_force`,
  ``dynamic_jacobian``): the second method for the compiled evaluation of
  :mod:`herringbone.resonance.train_aft`.
* ``train_batch`` of the points themselves: the second method for the repeated batch of the
  Floquet stability.
* Newton's method (``solve_hb``) at each frequency of the chord-corrected branch: the points of a
  branch are HB solutions, whatever corrector found them.
"""

from __future__ import annotations

import os
import sys
from dataclasses import replace

import numpy as np
import pytest

from herringbone.resonance.continuation import continue_branch
from herringbone.resonance.hb import HBProblem, solve_hb
from herringbone.resonance.train import _batch_at_speeds, train_branch_stability, train_second_order
from herringbone.resonance.train_aft import train_aft
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import static_equilibrium

REF_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "reference")
sys.path.insert(0, REF_DIR)
from make_hb_fast_reference import H, MAX_STEP, N, W0, W1, paper_spec  # noqa: E402


@pytest.fixture(scope="module")
def ref():
    return dict(np.load(os.path.join(REF_DIR, "hb_fast_reference.npz")))


@pytest.fixture(scope="module")
def train():
    spec = paper_spec()
    return spec, train_second_order(spec)


def test_compiled_families_match_numpy(train):
    """Force and Jacobian of meshes and ball bearings, compiled against the families' NumPy functions,
    at states that lose mesh contact and unload balls (both branches of every piecewise law)."""
    spec, _ = train
    n_s = 96
    psi = 2 * np.pi * np.arange(n_s) / n_s
    ev = train_aft(spec, psi)
    q0 = static_equilibrium(spec).q
    rng = np.random.default_rng(7)
    for amp in (0.0, 0.5, 3.0):
        q = q0[:, None] + amp * rng.standard_normal((spec.n_dof, n_s))
        v = amp * rng.standard_normal((spec.n_dof, n_s))
        f_ref = spec.dynamic_force(psi, q, v, linear=False, omega=1.3)
        dq_ref, dv_ref = spec.dynamic_jacobian(psi, q, v, linear=False, omega=1.3)
        f = ev.force(q, v, 1.3)
        dq, dv = ev.jacobian(q, v, 1.3)
        assert np.abs(f - f_ref).max() <= 1e-14 * np.abs(f_ref).max()
        assert np.abs(dq - dq_ref).max() <= 1e-14 * np.abs(dq_ref).max()
        assert np.abs(dv - dv_ref).max() <= 1e-14 * np.abs(dv_ref).max()
    # the last states visit both sides of the laws
    mesh = spec.observe_dynamic(psi, q, v, omega=1.3)["helical_mesh"]["mesh_deflection"]
    b = spec.families["helical_mesh"].per_point["b"][:, None]
    assert np.any(np.abs(mesh) <= b) and np.any(np.abs(mesh) > b)
    k_b = dq_ref[:, 8, 8]                                    # bearing A1, x: zero when every ball is unloaded
    assert np.any(k_b == 0.0) and np.any(k_b > 0.0)


def test_residual_jacobian_matches_reference(train, ref):
    """R, dR/dx, dR/dw at the three stored states, to round-off of the reference's magnitudes."""
    _, system = train
    prob = HBProblem(system, H, 1, N)
    for x, w, R0, J0, Jw0 in zip(ref["rj_x"], ref["rj_w"], ref["rj_R"], ref["rj_J"], ref["rj_Jw"]):
        R, J, Jw = prob.residual_jacobian(x, float(w))
        assert np.abs(R - R0).max() <= 1e-13 * prob.residual_scale(float(w))
        assert np.abs(J - J0).max() <= 1e-13 * np.abs(J0).max()
        # dR/dw includes a central difference in w (step 1e-6) of the explicit w dependence
        assert np.abs(Jw - Jw0).max() <= 1e-10 * np.abs(Jw0).max()


def test_newton_branch_and_stability_reproduce_reference(train, ref):
    """Newton's corrector gives the stored branch point for point (same iterations), and the Floquet
    multipliers of the batched kernel the stored ones (forward differences with eps = 1e-6 amplify
    round-off by 1e6)."""
    spec, system = train
    br = train_branch_stability(spec, continue_branch(system, W0, W1, H, N=N, max_step=MAX_STEP,
                                                      corrector="newton"))
    assert len(br.w) == len(ref["br_w"])
    np.testing.assert_array_equal(br.iterations, ref["br_iterations"])
    assert np.abs(br.w - ref["br_w"]).max() <= 1e-11
    assert np.abs(br.coefficients - ref["br_coefficients"]).max() <= 1e-10
    assert np.abs(br.multipliers - ref["br_multipliers"]).max() <= 1e-7
    np.testing.assert_array_equal(br.stability, ref["br_stability"])
    assert [b["kind"] for b in br.bifurcations] == list(ref["br_bif_kind"])
    np.testing.assert_allclose([b["w"] for b in br.bifurcations], ref["br_bif_w"], rtol=0, atol=1e-8)


def test_chord_branch_lies_on_reference_branch(train, ref):
    """The chord-corrected branch (the default) ends on the stored end points, every stored point is the
    HB solution next to a point of it, and its points are HB solutions (Newton at their frequencies).
    (With 3 harmonics the train has 168 unknowns: "auto" would choose Newton; the chord is asked for.)"""
    spec, system = train
    br = train_branch_stability(spec, continue_branch(system, W0, W1, H, N=N, max_step=MAX_STEP, corrector="chord"))
    assert br.status == "completed"
    prob = HBProblem(system, H, 1, N)
    scale = np.abs(ref["br_coefficients"]).max()
    for i in (0, -1):
        assert br.w[i] == ref["br_w"][i]
        assert np.abs(br.coefficients[i] - ref["br_coefficients"][i]).max() <= 1e-10 * scale
    for wi, xi in zip(ref["br_w"][::4], ref["br_coefficients"][::4]):
        k = int(np.argmin(np.abs(br.w - wi)))
        sol = solve_hb(system, wi, H, x0=br.coefficients[k], N=N, problem=prob)
        assert sol.success and np.abs(sol.coeffs - xi).max() <= 1e-9 * scale
    for wk, xk in zip(br.w[::4], br.coefficients[::4]):
        sol = solve_hb(system, wk, H, x0=xk, N=N, problem=prob)
        assert sol.success and np.abs(sol.coeffs - xk).max() <= 1e-9 * scale
    # the same bifurcation, located by interpolation between points (steps <= 0.02 in w)
    assert [b["kind"] for b in br.bifurcations] == list(ref["br_bif_kind"])
    np.testing.assert_allclose([b["w"] for b in br.bifurcations], ref["br_bif_w"], rtol=0, atol=2e-3)
    assert br.evaluations < ref["br_evaluations"]


def test_batch_at_speeds_equals_packed_points(train):
    """The repeated batch of the Floquet stability holds the arrays of train_batch of the points."""
    spec, _ = train
    w = np.array([2.5, 1.7, 0.9])
    packed = train_batch([replace(spec, omega=float(x)) for x in np.tile(w, 3)])
    fast = _batch_at_speeds(spec, np.tile(w, 3))

    def leaves(a):
        if isinstance(a, tuple):
            for x in a:
                yield from leaves(x)
        else:
            yield a

    a_ref, a_new = list(leaves((packed.glob, packed.lin, packed.fams))), list(leaves((fast.glob, fast.lin, fast.fams)))
    assert len(a_ref) == len(a_new) and fast.size == 9 and fast.kernel is packed.kernel
    for x, y in zip(a_ref, a_new):
        assert np.shape(x) == np.shape(y) and np.asarray(x).dtype == np.asarray(y).dtype
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("H, n_s", [(9, 256), (4, 17), (1, 5)])
def test_galerkin_weights_are_the_products_of_the_bases(H, n_s):
    """The product-to-sum weights of the Galerkin Jacobian against their definition P[g, j] E[j, h]
    (P = (2/N) E^T with its first row halved, the projector of the module docstring)."""
    from herringbone.resonance.galerkin import galerkin_weights
    from herringbone.resonance.hb import fourier_basis

    theta = 2 * np.pi * np.arange(n_s) / n_s
    E = fourier_basis(theta, H)
    P = (2.0 / n_s) * E.T
    P[0] *= 0.5
    F, W = galerkin_weights(theta, H, n_s)
    G = 2 * H + 1
    assert np.abs(W @ F - (P[:, None, :] * E.T[None, :, :]).reshape(G * G, n_s)).max() <= 1e-15


def test_single_blas_thread_sets_and_restores_every_openblas():
    """Inside the context every loaded OpenBLAS reports one thread; afterwards the counts from before
    (read back through OpenBLAS's own getters), also after an exception."""
    from herringbone.resonance.blas_threads import openblas_controls, single_blas_thread

    controls = openblas_controls()
    if not controls:
        pytest.skip("no OpenBLAS loaded in this process")
    before = [get() for get, _ in controls]
    with single_blas_thread():
        assert [get() for get, _ in controls] == [1] * len(controls)
    assert [get() for get, _ in controls] == before
    with pytest.raises(RuntimeError), single_blas_thread():
        raise RuntimeError("inside")
    assert [get() for get, _ in controls] == before


def test_unknown_corrector_is_refused_with_its_name_and_choices():
    """Bad input: a clear ConfigError naming the option, its value and the valid values."""
    from herringbone.errors import ConfigError
    from herringbone.resonance.hb import duffing_system

    with pytest.raises(ConfigError) as err:
        continue_branch(duffing_system(0.1, 1.0, 0.1, 0.2), 0.5, 2.0, 3, corrector="broyden")
    msg = str(err.value)
    assert "corrector" in msg and "'broyden'" in msg and "'auto'" in msg and "'chord'" in msg and "'newton'" in msg
