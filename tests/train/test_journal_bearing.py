"""The journal bearing family (herringbone.model.elements.journal_bearing), the worked example of
docs/architecture.md.

* The closed-form film force equals a numerical integration of the short-bearing pressure written
  here in absolute coordinates from Reynolds' equation without the circumferential flow term
  (Ocvirk 1952; Hamrock, Schmid & Jacobson, Fundamentals of Fluid Film Lubrication, 2nd ed., 2004,
  Ch. 12): h = c - x cos T - y sin T, dh/dt = -x' cos T - y' sin T,
  p = (6 mu / h^3) (L^2/4 - z^2) [-(Omega/2) dh/dT - dh/dt], negative pressures set to zero
  (half-Sommerfeld) where the rotational part decides the sign, the squeeze part integrated over
  the same half.
* Static equilibrium: every journal's eccentricity ratio and attitude angle follow the published
  short-bearing relations S (L/D)^2 = (1 - eps^2)^2 / (pi eps sqrt(pi^2 (1 - eps^2) + 16 eps^2))
  (S = mu N L D / W (R/c)^2, N in rev/s) and tan(phi) = pi sqrt(1 - eps^2) / (4 eps)
  (Hamrock et al., Eqs. 12.25 and 12.27), with the shaft speeds from the gear ratio.
* The generated kernel's journal force equals the NumPy force of the family module.
* The single-helical preset on four journal bearings reaches a periodic steady state (below the
  mesh resonance).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import quad

from herringbone.config.train import load_train, parse_train
from herringbone.errors import ConfigError
from herringbone.model.elements import journal_bearing as jb
from herringbone.model.train import build_train
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import static_equilibrium

JOURNAL = {"diameter_mm": 45.0, "length_mm": 18.0, "radial_clearance_um": 60.0, "viscosity_Pa_s": 0.004}


def _journal_train(frequency_ratio=1.0, **changes):
    data = load_train("single-helical").model_dump()
    data["excitation"] = {"frequency_ratio": frequency_ratio}
    data["journal_bearings"] = [{"name": f"j-{b['station']}", "station": b["station"], **JOURNAL, **changes}
                                for b in data["ball_bearings"]]
    data["ball_bearings"] = []
    return build_train(parse_train(data))


def _reynolds_force(x, y, vx, vy, omega, mu=0.03, R=0.02, L=0.01, c=1e-4, squeeze_half=False):
    """Film force (Fx, Fy) [N] on the journal by quadrature of the short-bearing pressure (module docstring)."""
    zq, wq = np.polynomial.legendre.leggauss(3)  # exact for the quadratic z profile
    z = 0.5 * L * zq

    def parts(T):
        h = c - x * math.cos(T) - y * math.sin(T)
        dh_dT = x * math.sin(T) - y * math.cos(T)
        dh_dt = -vx * math.cos(T) - vy * math.sin(T)
        # rotational (wedge + whirl) and squeeze parts of the bracket; whirl = the velocity across the line of centres
        e2 = x * x + y * y
        vr = (x * vx + y * vy) / e2
        rot = -(omega / 2.0) * dh_dT - (-(vx - vr * x) * math.cos(T) - (vy - vr * y) * math.sin(T))
        sq = -(-vr * x * math.cos(T) - vr * y * math.sin(T))
        prof = 0.5 * L * np.sum(wq * (L * L / 4.0 - z * z))
        k = 6.0 * mu / h**3 * prof
        assert abs((rot + sq) - (-(omega / 2.0) * dh_dT - dh_dt)) < 1e-9 * (abs(omega) * c + abs(vx) + abs(vy))
        return k * rot, k * sq

    def p(T):
        r, s = parts(T)
        if squeeze_half:
            return r + s if r > 0.0 else 0.0
        return max(r + s, 0.0)

    # integrate piecewise between the quarter points of the line of centres (the kinks of the clipped pressure)
    a0 = math.atan2(y, x)
    brk = np.unique(np.r_[0.0, 2 * math.pi, [(a0 + k * math.pi / 2) % (2 * math.pi) for k in range(4)]])

    def integral(f):
        return sum(quad(f, lo, hi, limit=200, epsabs=0.0, epsrel=1e-12)[0] for lo, hi in zip(brk[:-1], brk[1:])
                   if hi - lo > 1e-14)

    fx = -integral(lambda T: p(T) * math.cos(T) * R)
    fy = -integral(lambda T: p(T) * math.sin(T) * R)
    return np.array([fx, fy]), mu * R * L**3 / c**2


@pytest.mark.parametrize("state", [
    (0.3e-4, -0.5e-4, 0.0, 0.0, 300.0),       # static: the half-Sommerfeld boundary is the zero of p
    (-0.7e-4, 0.2e-4, 0.0, 0.0, -450.0),      # static, the shaft turning about -z
    (0.4e-4, 0.3e-4, -0.006, 0.008, 500.0),   # whirl only (velocity across the line of centres)
    (0.4e-4, 0.3e-4, 0.004, 0.003, 500.0),    # squeeze only (velocity along the line of centres)
    (-0.2e-4, 0.6e-4, 0.01, 0.004, 700.0),    # both
])
def test_film_force_equals_reynolds_quadrature(state):
    x, y, vx, vy, w = state
    c = 1e-4
    # the rotational part's sign decides the film's half; with whirl or squeeze its half is the model's pi-film
    squeeze = (x * vx + y * vy) != 0.0
    want, C = _reynolds_force(x, y, vx, vy, w, c=c, squeeze_half=squeeze)
    fx, fy = jb.film_force(x / c, y / c, vx / c, vy / c, w)
    got = C * np.array([float(fx), float(fy)])
    assert np.abs(got - want).max() <= 1e-9 * np.abs(want).max()


def test_static_eccentricity_follows_the_ocvirk_relation():
    spec = _journal_train()
    eq = static_equilibrium(spec)
    assert eq.success
    obs = eq.outputs["journal_bearing"]
    blk = spec.families["journal_bearing"]
    D, Lb, c, mu = (JOURNAL[k] for k in ("diameter_mm", "length_mm", "radial_clearance_um", "viscosity_Pa_s"))
    D, Lb, c = D * 1e-3, Lb * 1e-3, c * 1e-6
    omega_m = spec.scales.omega_m  # mesh frequency = teeth x shaft speed: pinion 22, wheel 41 teeth
    shaft_speed = {"nA1": omega_m / 22, "nA2": omega_m / 22, "nB1": omega_m / 41, "nB2": omega_m / 41}
    for e, name in enumerate(blk.names):
        eps = obs["eccentricity_ratio"][e]
        W = np.linalg.norm(obs["bearing_force"][e]) * spec.scales.force  # [N]
        n_rev = shaft_speed[name[2:]] / (2 * math.pi)
        S = mu * n_rev * Lb * D / W * (D / 2 / c) ** 2
        ocvirk = (1 - eps**2) ** 2 / (math.pi * eps * math.sqrt(math.pi**2 * (1 - eps**2) + 16 * eps**2))
        assert 0.2 < eps < 0.8  # a meaningful check, not the nearly centred journal
        assert S * (Lb / D) ** 2 == pytest.approx(ocvirk, rel=1e-9)
        # attitude angle: between the eccentricity and the load the journal carries
        q = eq.q[blk.dof[e]]
        f = obs["bearing_force"][e]
        cosang = q @ f / (np.linalg.norm(q) * np.linalg.norm(f))
        assert math.acos(cosang) == pytest.approx(math.atan(math.pi * math.sqrt(1 - eps**2) / (4 * eps)), rel=1e-8)


def test_static_tangent_and_jacobian_match_differences():
    spec = _journal_train()
    blk = spec.families["journal_bearing"]
    q = static_equilibrium(spec).q
    J = jb.static_tangent(blk, q, spec.n_dof)
    h = 1e-6 * blk.per_point["clear"][0]
    for i in blk.dof.ravel():
        dq = np.zeros(spec.n_dof)
        dq[i] = h
        col = (jb.static_force(blk, q + dq) - jb.static_force(blk, q - dq)) / (2 * h)
        assert np.abs(J[:, i] - col).max() <= 1e-7 * np.abs(J).max()
    # the dynamic force at rest is the static force, and its q-derivative the static tangent
    v0 = np.zeros((spec.n_dof, 1))
    f = jb.force(blk, np.zeros(1), q[:, None], v0, spec.omega)[:, 0]
    assert np.allclose(f, jb.static_force(blk, q), rtol=0, atol=1e-15 * np.abs(f).max())
    dq_, _ = jb.jacobian(blk, np.zeros(1), q[:, None], v0, spec.omega)
    assert np.abs(dq_[0] - J).max() <= 1e-7 * np.abs(J).max()


def test_kernel_force_equals_numpy_force():
    spec = _journal_train()
    blk = spec.families["journal_bearing"]
    off = replace(spec, families={**spec.families, "journal_bearing": blk.with_per_point(cj=0.0 * blk.per_point["cj"])})
    q0 = static_equilibrium(spec).q
    rng = np.random.default_rng(3)
    n = spec.n_dof
    Y = np.empty((2 * n, 4))
    for k in range(4):
        Y[:n, k] = q0 + 3.0 * rng.standard_normal(n)
        Y[n:, k] = 0.5 * rng.standard_normal(n)
    diff = train_batch([spec] * 4).rhs(0.7, Y) - train_batch([off] * 4).rhs(0.7, Y)
    want = -jb.force(blk, np.full(4, 0.7), Y[:n], Y[n:], spec.omega) / spec.mass[:, None]
    assert np.abs(diff[:n]).max() == 0.0
    assert np.abs(diff[n:] - want).max() <= 1e-12 * np.abs(want).max()
    assert np.abs(want[blk.dof.ravel()]).min() > 0.0


def test_journal_train_reaches_a_periodic_steady_state():
    """Below the mesh resonance (omega_e = 0.5) the response locks onto the excitation period; the slowest
    transient is the wheel's axial mode (damped by the 2 % structural damping alone), so 400 periods."""
    spec = _journal_train(frequency_ratio=0.5)
    batch = train_batch([spec])
    spp, periods = 64, 400
    y = np.ascontiguousarray(static_equilibrium(spec).state[:, None])
    out = np.full((periods, y.shape[0], 1), np.nan)
    div = np.full(1, -1, dtype=np.int64)
    batch.advance(y, 0, periods * spp, spp, out, 0, spp, div)
    assert div[0] < 0
    strobe = out[:, :, 0]
    scale = np.abs(strobe).max()
    change = np.abs(np.diff(strobe, axis=0)).max(axis=1) / scale
    assert change[:5].max() > 1e-4  # the run starts off the periodic orbit ...
    assert change[-10:].max() < 3e-8  # ... and ends on it (one mesh period = one excitation period)
    assert change[-10:].max() < 1e-4 * change[:5].max()
    ecc = batch.specs[0].families["journal_bearing"]
    q = strobe[-1, : spec.n_dof]
    eps = np.hypot(q[ecc.dof[:, 0]], q[ecc.dof[:, 1]]) / ecc.per_point["clear"]
    assert np.all(eps < 1.0)


@pytest.mark.parametrize("changes, field", [({"length_mm": 50.0}, "length_mm"),
                                            ({"radial_clearance_um": 0.0}, "radial_clearance_um"),
                                            ({"viscosity_Pa_s": -1.0}, "viscosity_Pa_s")])
def test_bad_journal_input_names_the_field(changes, field):
    with pytest.raises(ConfigError) as err:
        _journal_train(**changes)
    assert field in str(err.value)


def test_clearance_too_large_for_a_thin_film_is_refused():
    with pytest.raises(ConfigError, match="journal bearing 'j-.*radial_clearance"):
        _journal_train(radial_clearance_um=2000.0)
