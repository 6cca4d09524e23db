"""The Lyapunov measurement loop with the compiled renormalisation against the NumPy loop it replaced.

Source of truth: a second implementation written in this test, in NumPy, of the two-trajectory method
(Benettin et al. 1980) and of the QR method with modified Gram-Schmidt applied twice, exactly as
``herringbone.analysis.lyapunov`` did them before the renormalisation was compiled (one ``advance``
call per renormalisation interval, NumPy sums over the state in index order, the neutral rigid
rotation projected out of every separation). No fast-math and the same operations in the same order,
so the tolerance is zero: the library must give the same bits. The published-value checks of
the method (Lorenz, 0.9056; Sprott 2003) are in tests/analysis/test_lyapunov.py and
test_lyapunov_spectrum.py; the gear model's Floquet check in test_lyapunov_floquet.py.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from herringbone.analysis.lyapunov import largest_lyapunov, lyapunov_spectrum
from herringbone.systems.ode import ODESystem

from .flows import lorenz

D0 = 1e-8


def _dots(a, b):
    acc = a[0] * b[0]
    for i in range(1, a.shape[0]):
        acc = acc + a[i] * b[i]
    return acc


def _project(v, neutral):
    if neutral is None:
        return v
    out = v.copy()
    for j in range(neutral.shape[1]):
        col = np.broadcast_to(neutral[:, j:j + 1], v.shape)
        out -= col * _dots(col, v)
    return out


def _gram_schmidt(columns):
    q, r_diag = [], np.empty((len(columns), columns[0].shape[1]))
    for j, c in enumerate(columns):
        v = c.copy()
        for _ in range(2):
            for u in q:
                v -= u * _dots(u, v)
        r = np.sqrt(_dots(v, v))
        r_diag[j] = r
        q.append(v / np.where(r > 0, r, 1.0))
    return q, r_diag


def _start(system, y0, transient, spp):
    """The states after the transient (one advance call) and the separation scale of every point."""
    n, P = system.n_state, system.size
    y = np.array(np.broadcast_to(np.asarray(y0, dtype=float).reshape(n, -1), (n, P)), order="C")
    div = np.full(P, -1, dtype=np.int64)
    system.advance(y, 0, transient * spp, spp, np.zeros((0, n, P)), 0, spp, div)
    return y, D0 * np.maximum(1.0, np.sqrt(_dots(y, y)))


def reference_largest(system, y0, spp, periods, transient, seed=0):
    """ln(d_k / d0) of every period (periods, P): the two-trajectory loop in NumPy."""
    neutral, P, n = system.neutral_directions(), system.size, system.n_state
    y, scale = _start(system, y0, transient, spp)
    u = _project(np.random.default_rng(seed).normal(size=(n, 1)), neutral)
    u = np.repeat(u / np.sqrt(_dots(u, u)), P, axis=1)
    Y = np.ascontiguousarray(np.concatenate([y, y + scale * u], axis=1))
    ens, div = system.tiled(2), np.full(2 * P, -1, dtype=np.int64)
    hist = np.zeros((periods, P))
    for k in range(periods):
        ens.advance(Y, (transient + k) * spp, spp, spp, np.zeros((0, n, 2 * P)), 0, spp, div)
        diff = _project(Y[:, P:] - Y[:, :P], neutral)
        d = np.sqrt(_dots(diff, diff))
        ok = np.isfinite(d) & (d > 0)
        hist[k] = np.where(ok, np.log(np.where(ok, d, 1.0) / scale), np.nan)
        Y[:, P:] = Y[:, :P] + diff * np.where(ok, scale / np.where(ok, d, 1.0), 0.0)
    return hist


def reference_spectrum(system, y0, k, spp, every, periods, transient, seed=0):
    """ln(|R_jj| / d0) summed over each period (periods, k, P): the QR loop in NumPy."""
    neutral, P, n = system.neutral_directions(), system.size, system.n_state
    y, scale = _start(system, y0, transient, spp)
    q0, _ = _gram_schmidt([_project(c[:, None], neutral) for c in np.random.default_rng(seed).normal(size=(k, n))])
    q0 = [np.repeat(c, P, axis=1) for c in q0]
    Y = np.ascontiguousarray(np.concatenate([y] + [y + scale * c for c in q0], axis=1))
    ens, div = system.tiled(k + 1), np.full((k + 1) * P, -1, dtype=np.int64)
    hist = np.zeros((periods, k, P))
    for m in range(periods):
        for s in range(spp // every):
            ens.advance(Y, (transient + m) * spp + s * every, every, spp, np.zeros((0, n, (k + 1) * P)), 0, spp, div)
            base = Y[:, :P]
            q_new, r = _gram_schmidt([_project(Y[:, (j + 1) * P:(j + 2) * P] - base, neutral) for j in range(k)])
            ok = np.all(np.isfinite(r) & (r > 0), axis=0)
            hist[m] += np.where(ok, np.log(np.where(ok, r, scale) / scale), np.nan)
            for j in range(k):
                Y[:, (j + 1) * P:(j + 2) * P] = base + scale * np.where(ok, q_new[j], q0[j])
    return hist


@functools.lru_cache(maxsize=None)
def _paper():
    from herringbone.config.run import load_run
    from herringbone.systems.train_statics import static_equilibrium

    spec = load_run("paper", {"bearings.cage": "frozen", "mesh.te_amplitude_um": 0.2,
                              "excitation.frequency_ratio": 1.4}).spec()
    return spec, static_equilibrium(spec).state


def test_train_loop_gives_the_numpy_loops_bits():
    """Paper train (frozen cage, TE 0.2 um, omega_e = 1.4; rigid rotation projected out): two points (the
    second displaced from the equilibrium), 20 transient and 20 measured periods of 128 steps. The
    largest exponent and the spectrum (k = 3, renormalised every 32 steps) equal the NumPy loops bit for
    bit; a point alone gives its bits in the batch; progress comes every 10 periods."""
    from herringbone.systems.train_batch import train_batch

    spec, eq = _paper()
    batch = train_batch([spec, spec])
    assert batch.neutral_directions() is not None
    y0 = np.repeat(eq[:, None], 2, axis=1)
    y0[spec.n_dof + 3, 1] += 1e-3  # a velocity kick of the second point
    spp, N, T = 128, 20, 20
    calls = []
    one = largest_lyapunov(batch, y0, steps_per_period=spp, periods=N, transient_periods=T, n_blocks=4,
                           progress=lambda done, total: calls.append((done, total)))
    ref = reference_largest(batch, y0, spp, N, T)
    assert np.all(np.isfinite(ref)) and one.success.all()
    np.testing.assert_array_equal(one.history, ref)
    np.testing.assert_allclose(one.per_period, ref.mean(axis=0), rtol=1e-13, atol=0)
    assert calls == [(T, T + N), (T + 10, T + N), (T + N, T + N)]
    alone = largest_lyapunov(train_batch([spec]), y0[:, 1], steps_per_period=spp, periods=N, transient_periods=T,
                             n_blocks=4)
    np.testing.assert_array_equal(alone.history[:, 0], ref[:, 1])

    sp = lyapunov_spectrum(batch, y0, k=3, steps_per_period=spp, renorm_every=32, periods=N, transient_periods=T,
                           n_blocks=4)
    ref3 = reference_spectrum(batch, y0, 3, spp, 32, N, T)
    assert np.all(np.isfinite(ref3)) and sp.success.all()
    np.testing.assert_array_equal(sp.history, ref3)


def test_train_loop_flags_a_diverging_point():
    """A point started with a speed of 1e10 leaves |y| <= 1e9 (the kernel's limit) in its first period:
    it alone is marked unsuccessful, the other point's history stays finite."""
    from herringbone.systems.train_batch import train_batch

    spec, eq = _paper()
    y0 = np.repeat(eq[:, None], 2, axis=1)
    y0[spec.n_dof, 1] = 1e10
    r = largest_lyapunov(train_batch([spec, spec]), y0, steps_per_period=128, periods=10, n_blocks=2)
    assert r.success.tolist() == [True, False], r.success
    assert r.message == "1 of 2 points diverged"
    assert np.all(np.isfinite(r.history[:, 0]))


@pytest.mark.parametrize("every", [50, 10])
def test_ode_system_loop_gives_the_numpy_loops_bits(every):
    """Lorenz (sigma 10, rho 28, beta 8/3; an ODESystem, no neutral directions): three points, 10 + 40
    periods of 50 steps, the largest exponent and the 3-exponent spectrum renormalised every ``every``
    steps equal the NumPy loops bit for bit."""
    s = ODESystem(lorenz, params=np.tile([[10.0], [28.0], [8.0 / 3.0]], (1, 3)), period=0.5,
                  state_names=("x", "y", "z"))
    y0 = np.array([[1.0, -3.0, 0.5], [1.0, 2.0, 0.1], [20.0, 25.0, 30.0]])
    r = largest_lyapunov(s, y0, steps_per_period=50, transient_periods=10, periods=40, n_blocks=4)
    np.testing.assert_array_equal(r.history, reference_largest(s, y0, 50, 40, 10))
    sp = lyapunov_spectrum(s, y0, k=3, steps_per_period=50, renorm_every=every, transient_periods=10, periods=40,
                           n_blocks=4)
    np.testing.assert_array_equal(sp.history, reference_spectrum(s, y0, 3, 50, every, 40, 10))
