"""The compiled RK4 on a linear case with an exact solution; DOP853 on a user ODE with one.

Fourth-order convergence against the matrix-exponential solution of the linear, time-invariant,
harmonically forced paper train (zero backlash, constant mesh stiffness, ball bearings switched
off, frozen cage): y' = A y + b0 + b1 cos psi + b2 sin psi, with A and b assembled here from the
equation of motion of docs/model.md §4-6 (M q'' + C q' + K q + sum_h G_h^T F_h = f_const +
f_fluct cos psi, F_h = kappa_h delta_h + c_h delta_h', delta_h = G_h q - e0_h - e_h sin(psi +
phi_h)), augmented with the exact oscillator (cos psi, sin psi) and solved by expm.

The energy of the undamped, unforced linear train under RK4 is checked mode by mode against the
method's stability polynomial in tests/train/test_train_kernel.py.
"""

from __future__ import annotations

from dataclasses import replace

import numba
import numpy as np
import scipy.linalg

from herringbone.config.run import load_run
from herringbone.integrate.fixed_step import integrate_dop853
from herringbone.systems.ode import ODESystem
from herringbone.systems.train_batch import train_batch

LINEAR = {"mesh.half_backlash_um": 0.0, "stiffness.fourier_order": 0, "bearings.cage": "frozen",
          "excitation.frequency_ratio": 0.8}


def _linear_spec():
    spec = load_run("paper", LINEAR).spec()
    balls = spec.families["ball_bearing"]
    off = balls.with_per_point(kn=np.zeros(len(balls)))  # bearings off: the train is exactly linear
    return replace(spec, families={**spec.families, "ball_bearing": off})


def _operator(spec):
    """A (2n, 2n) and the forcing b0, b1, b2 (2n,) of the linear train, from the equation of motion."""
    n, w = spec.n_dof, spec.omega
    mesh = spec.families["helical_mesh"]
    p, sh = mesh.per_point, mesh.shared
    assert np.all(sh["freq_ratio"] == 1.0) and spec.fluct_ratio == 1.0
    K, C = spec.K.copy(), spec.C.copy()
    f0, fc, fs = spec.f_const.copy(), spec.f_fluct.copy(), np.zeros(n)
    for h in range(len(mesh)):
        G = np.zeros(n)
        G[mesh.dof[h]] = p["g"][h]
        K += p["kap0"][h] * np.outer(G, G)
        C += p["c"][h] * np.outer(G, G)
        e, phi = p["te_amp"][h], sh["te_phase"][h]
        # -G^T (kappa (-e0 - e sin(psi + phi)) + c (-e w cos(psi + phi))) moved to the right-hand side
        f0 += G * p["kap0"][h] * p["e0"][h]
        fc += G * (p["kap0"][h] * e * np.sin(phi) + p["c"][h] * e * w * np.cos(phi))
        fs += G * (p["kap0"][h] * e * np.cos(phi) - p["c"][h] * e * w * np.sin(phi))
    minv = 1.0 / spec.mass
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -minv[:, None] * K
    A[n:, n:] = -minv[:, None] * C
    pad = np.zeros(n)
    return A, np.concatenate([pad, minv * f0]), np.concatenate([pad, minv * fc]), np.concatenate([pad, minv * fs])


def _run(batch, y0, spp, periods):
    n = y0.shape[0]
    y = y0.reshape(n, 1).copy()
    d = np.full(1, -1, dtype=np.int64)
    batch.advance(y, 0, spp * periods, spp, np.zeros((0, n, 1)), 0, 1, d)
    return y[:, 0]


def test_rk4_fourth_order_against_matrix_exponential():
    spec = _linear_spec()
    A, b0, b1, b2 = _operator(spec)
    batch = train_batch([spec])
    n2, w = A.shape[0], spec.omega
    # the assembly is the kernel's right-hand side (a linear function of the state and of cos psi, sin psi)
    rng = np.random.default_rng(3)
    for psi in (0.0, 0.37, 2.0):
        y = rng.normal(size=n2)
        want = A @ y + b0 + b1 * np.cos(psi) + b2 * np.sin(psi)
        np.testing.assert_allclose(batch.rhs(psi, y[:, None])[:, 0], want, rtol=0, atol=1e-12 * np.abs(want).max())
    Z = np.zeros((n2 + 3, n2 + 3))
    Z[:n2, :n2] = A
    Z[:n2, n2], Z[:n2, n2 + 1], Z[:n2, n2 + 2] = b0, b1, b2
    Z[n2 + 1, n2 + 2], Z[n2 + 2, n2 + 1] = -w, w  # d/dtau (cos, sin) = (-w sin, w cos)
    y0 = rng.normal(size=n2)
    periods = 3
    T = periods * 2 * np.pi / w
    exact = (scipy.linalg.expm(Z * T) @ np.concatenate([y0, [1.0, 1.0, 0.0]]))[:n2]
    errors = [np.abs(_run(batch, y0, spp, periods) - exact).max() for spp in (128, 256, 512)]
    order = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((order > 3.7) & (order < 4.4)), (errors, order)
    assert errors[-1] < 1e-6 * np.abs(exact).max()


@numba.njit
def _forced_oscillator(t, y, p, dy):
    dy[0] = y[1]
    dy[1] = -p[0] * p[0] * y[0] + np.cos(t)


def test_dop853_on_a_user_ode_against_the_exact_solution():
    """integrate_dop853 works on any System through its right-hand side: x'' + w^2 x = cos t, x(0) = 1,
    x'(0) = 0, period 2 pi, has the exact solution x = (1 - 1/(w^2 - 1)) cos(w t) + cos(t)/(w^2 - 1).
    Two points (w = 2.5, 3.5), records at the RK4 record times after one transient period; tolerance
    1e-9 of the amplitude for rtol = atol = 1e-11."""
    w = np.array([2.5, 3.5])
    system = ODESystem(_forced_oscillator, w[None, :], 2 * np.pi, ["x", "v"])
    traj = integrate_dop853(system, np.array([1.0, 0.0]), steps_per_period=64, transient_periods=1,
                            recorded_periods=2, record_every=8, rtol=1e-11, atol=1e-11)
    assert traj.success and traj.y.shape == (16, 2, 2)
    t = traj.psi  # period 2 pi: t = psi
    a = 1.0 / (w**2 - 1.0)
    exact = (1 - a)[None, :] * np.cos(w[None, :] * t[:, None]) + a[None, :] * np.cos(t)[:, None]
    np.testing.assert_allclose(traj.y[:, 0, :], exact, rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.final_state[0], exact[-1], rtol=0, atol=1e-9)
