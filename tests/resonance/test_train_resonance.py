"""Harmonic balance and Floquet stability of a gear train (herringbone.resonance.train).

Sources of the expected values:

* The ``paper`` preset with a frozen cage against the 24-DOF model of the same configuration
  (``bearings.cage = "frozen"``, every other value the default): the numbers stored below are
  "from the 24-DOF path at commit 58ebd0d" (herringbone.resonance.gear.gear_second_order and
  gear_branch_stability on herringbone.model.nondim, computed with the same HB orders, sample
  counts and continuation settings as here; that path is deleted by issue 9). The two models are
  the same equations to round-off (tests/train/test_paper_preset.py), so their HB solutions agree
  to the Newton tolerance and their branches point by point; measured differences: amplitudes
  5e-15, period-doubling frequencies 1e-13, finite-difference multipliers 2e-10 (forward
  differences with eps = 1e-6 amplify round-off by 1/eps).
* ``two-stage`` (a variant whose stage-1 mesh frequency is 3 times the stage-2 one): HB against the
  steady state of the compiled RK4 kernel started from the static equilibrium (a second method:
  time integration, no Fourier truncation).
* The linear limit (tiny TE, time-invariant stiffness): the closed-form harmonic response of the
  linearised train, derived in the test's docstring (paper and the two-stage variant).
* Floquet multipliers by the compiled kernel (forward differences) against the variational
  equations in NumPy with the families' analytic Jacobian (a second method).
"""

from __future__ import annotations

import numpy as np
import pytest

from herringbone.config.train import TrainConfig, load_train, parse_train
from herringbone.model.train import build_train
from herringbone.resonance.continuation import continue_branch
from herringbone.resonance.hb import solve_hb
from herringbone.resonance.train import train_branch_stability, train_second_order
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import static_equilibrium


@pytest.fixture(scope="module")
def paper():
    spec = build_train(TrainConfig.model_validate({**load_train("paper").model_dump(), "cage": "frozen"}))
    return spec, train_second_order(spec)


def _first_harmonic(spec, sol, n=64):
    """|first harmonic| of every helix's mesh deflection (observe_dynamic on n samples of the HB orbit)."""
    psi, Q = sol.time_series(n)
    V = sol.state(psi)[1]
    d = spec.observe_dynamic(psi, Q, V)["helical_mesh"]["mesh_deflection"]
    c = np.fft.rfft(d, axis=1)
    return np.abs(c[:, 1]) * 2.0 / n, c[:, 0].real / n


#: from the 24-DOF path at commit 58ebd0d: solve_hb(H=7, N=128), mesh 1 and 2: |first harmonic|, mean of delta.
HB_24DOF = {
    0.9: ([1.2342267069144326, 1.2342267069144324], 0.41840504920786614),
    1.8: ([1.0835582364661567, 1.0835582364661565], 0.5609274827836028),
    2.5: ([1.0411426790592357, 1.0411426790592355], 0.5950353425289876),
}


@pytest.mark.parametrize("w", sorted(HB_24DOF))
def test_paper_hb_matches_the_24dof_path(paper, w):
    spec, system = paper
    sol = solve_hb(system, w, 7, N=128)
    assert sol.success, sol.message
    amp, mean = _first_harmonic(spec, sol)
    np.testing.assert_allclose(amp, HB_24DOF[w][0], rtol=1e-10)
    np.testing.assert_allclose(mean, HB_24DOF[w][1], rtol=1e-10)


#: from the 24-DOF path at commit 58ebd0d: continue_branch(0.80 -> 0.74, H=5, N=96, max_step=0.01, 25 points),
#: gear_branch_stability: the period doublings, and |multipliers| (six largest) of the first point (w = 0.80).
PD_24DOF = [0.7773703843525421, 0.7728099080503577]
MULT0_24DOF = [2.3068020252000325, 1.0947024154031786, 0.9812155076901451, 0.9812155076901451,
               0.9704488496713812, 0.9704488496713812]


def test_paper_branch_stability_matches_the_24dof_path(paper):
    spec, system = paper
    br = continue_branch(system, 0.80, 0.74, 5, N=96, max_step=0.01, max_points=25)
    br = train_branch_stability(spec, br)
    pds = [b["w"] for b in br.bifurcations if b["kind"] == "period_doubling"]
    np.testing.assert_allclose(pds, PD_24DOF, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.abs(br.multipliers[0][:6]), MULT0_24DOF, rtol=0, atol=1e-8)
    assert not br.stability[0] and br.stability[-1]  # unstable at 0.80, stable below the first period doubling


#: from the 24-DOF path at commit 58ebd0d: the refined fold of continue_branch(0.80 -> 0.74, H=5, N=96,
#: max_step=0.01, max_points=1500) (the 370th point; the branch turns back and leaves the interval at 0.80).
FOLD_24DOF = 0.7692444358555501


# 570 continuation points (3.7 s since the HB speed-up of 0.5.0; it was slow-marked at 45-100 s): the steps shrink at the fold
def test_paper_fold_matches_the_24dof_path(paper):
    spec, system = paper
    br = continue_branch(system, 0.80, 0.74, 5, N=96, max_step=0.01, max_points=1500)
    assert [f["refined"] for f in br.folds] == [True]
    assert abs(br.folds[0]["w"] - FOLD_24DOF) < 1e-9


def _two_stage_integer(w: float) -> TrainConfig:
    """two-stage with 63 teeth on the stage-1 wheels (stage-1 mesh frequency = 3 x stage 2's: 21/63 = 1/3),
    stage 2 as the reference mesh, one stiffness harmonic, frozen cage, excitation omega_e = w."""
    data = load_train("two-stage").model_dump()
    data["cage"] = "frozen"
    for g in data["gears"]:
        if g["name"].startswith("wheel1"):
            g["teeth"] = 63
    for m in data["meshes"]:
        m["fourier_order"] = 1
    data["scaling"]["reference_mesh"] = "stage2"
    data["excitation"]["frequency_ratio"] = w
    return parse_train(data)


def test_two_stage_hb_equals_the_rk4_steady_state():
    """omega_e = 0.015 (stage 1 at 0.045, both below the first elastic mode 0.0786; teeth in contact): HB with
    H = 9 against the compiled RK4 after 30 periods from the static equilibrium (transients decay below
    e^-20 there: the slowest damped mode has zeta omega >= 0.0016). RK4 with 1,024 and 2,048 steps per
    period agree to 2e-6; the HB error falls with H (max |delta_HB - delta_RK4| / ptp: 4.6e-3 at H = 6,
    4.3e-4 at H = 9, 4e-5 at H = 12: the Hertz contacts' kinks make the harmonics decay slowly)."""
    w = 0.015
    spec = build_train(_two_stage_integer(w))
    # 3 to round-off (the ratio is a product of tooth-number quotients): harmonic balance accepts it as 3
    assert spec.families["helical_mesh"].shared["freq_ratio"] == pytest.approx([3.0, 3.0, 1.0, 1.0], rel=1e-14)
    eq = static_equilibrium(spec)
    sol = solve_hb(train_second_order(spec, q_static=eq.q), w, 9, N=96)
    assert sol.success, sol.message
    spp, periods = 1024, 30
    y = np.ascontiguousarray(np.concatenate([eq.q, np.zeros(spec.n_dof)])[:, None])
    diverged = np.full(1, -1, dtype=np.int64)
    batch = train_batch([spec])
    batch.advance(y, 0, periods * spp, spp, np.zeros((0, y.shape[0], 1)), 0, spp, diverged)
    out = np.zeros((64, y.shape[0], 1))
    batch.advance(y, periods * spp, spp, spp, out, 0, spp // 64, diverged)
    assert diverged[0] < 0
    psi = 2 * np.pi * np.arange(1, 65) / 64  # the recorded phases (a record after every spp/64 steps)
    rk4 = spec.observe_dynamic(psi, out[:, :spec.n_dof, 0].T, out[:, spec.n_dof:, 0].T)["helical_mesh"]
    hb = spec.observe_dynamic(psi, *sol.state(psi))["helical_mesh"]
    d_rk4, d_hb = rk4["mesh_deflection"], hb["mesh_deflection"]
    assert np.all(np.abs(d_hb) > spec.families["helical_mesh"].per_point["b"][:, None])  # in contact throughout
    err = np.abs(d_hb - d_rk4).max(axis=1) / np.ptp(d_rk4, axis=1)
    assert err.max() < 1e-3, err
    np.testing.assert_allclose(hb["mesh_force"], rk4["mesh_force"], rtol=0, atol=1e-3 * np.ptp(rk4["mesh_force"]))


def _linear_limit(name: str, w: float) -> TrainConfig:
    """Time-invariant variant: mean mesh stiffness, frozen cage, no load fluctuation, TE 1e-4 um."""
    data = (_two_stage_integer(w) if name == "two-stage" else load_train(name)).model_dump()
    data.update(cage="frozen")
    data["excitation"]["frequency_ratio"] = w
    data["load"]["fluctuation_ratio"] = 0.0
    for m in data["meshes"]:
        m.update(fourier_order=0, te_amplitude_um=1e-4)
    return parse_train(data)


@pytest.mark.parametrize("name, w", [("paper", 0.9), ("paper", 1.8), ("two-stage", 0.5)])
def test_hb_in_the_linear_limit_equals_the_closed_form_response(name, w):
    """Closed form (derived as in docs/model.md §4, §7): with the teeth and loaded rolling elements in contact
    and a TE e_h sin(r_h psi + phi_h) small, the motion is linear about the static state q_s; harmonic k of
    q, X_k (q = Re sum X_k e^{i k psi}), solves (K_t - (k w)^2 M + i k w C_t) X_k = sum_{h: r_h = k} G_h^T e_h
    e^{i phi_h} (-i kappa_h + c_h k w), K_t the static tangent stiffness, C_t = C + sum_h c_h G_h^T G_h. The
    two-stage variant has its stage-1 TE at harmonic 3 (r = 3), which checks the frequency-ratio factor of the
    TE rate. The nonlinear corrections are O(e) relative (rectification by the Hertz laws): 7e-9 measured,
    1e-7 required on the driven harmonics; the others are second order in e (below 1e-4 of the response)."""
    spec = build_train(_linear_limit(name, w))
    eq = static_equilibrium(spec)
    H = 4
    sol = solve_hb(train_second_order(spec, q_static=eq.q), w, H, N=64)
    assert sol.success, sol.message
    Q = sol.coeff_matrix()
    mesh = spec.families["helical_mesh"]
    p, s = mesh.per_point, mesh.shared
    Kt = spec.static_tangent(eq.q)
    Ct = spec.C.copy()
    G = np.zeros((len(mesh), spec.n_dof))
    for h in range(len(mesh)):
        G[h, mesh.dof[h]] = p["g"][h]
        Ct += p["c"][h] * np.outer(G[h], G[h])
    X = np.zeros((H + 1, spec.n_dof), dtype=complex)
    for k in range(1, H + 1):
        on = np.isclose(s["freq_ratio"], k)
        F = G[on].T @ (p["te_amp"][on] * np.exp(1j * s["te_phase"][on]) * (-1j * p["kap0"][on] + p["c"][on] * k * w))
        X[k] = np.linalg.solve(Kt - (k * w) ** 2 * spec.M + 1j * k * w * Ct, F)
    scale = np.abs(X).max()
    driven = set(np.rint(s["freq_ratio"]).astype(int))
    for k in range(1, H + 1):
        if k in driven:
            np.testing.assert_allclose(Q[2 * k - 1] - 1j * Q[2 * k], X[k], rtol=0, atol=1e-7 * scale)
        else:  # harmonics no TE drives are second order in e
            assert np.abs(Q[2 * k - 1 : 2 * k + 1]).max() < 1e-4 * scale
    if name == "two-stage":
        assert driven == {1, 3} and np.abs(X[3]).max() > 0.1 * scale  # stage 1 drives harmonic 3
    np.testing.assert_allclose(Q[0], eq.q, rtol=0, atol=1e-3 * scale)  # the mean shift is second order in e


def test_refuses_a_rotating_cage_and_non_integer_ratios(paper):
    rotating = build_train(load_train("paper"))
    with pytest.raises(ValueError, match="cage = 'frozen'"):
        train_second_order(rotating)
    two = build_train(TrainConfig.model_validate({**load_train("two-stage").model_dump(), "cage": "frozen"}))
    with pytest.raises(ValueError, match=r"helix 'stage2.1' meshes at 0.29577464788\d* times the reference"):
        train_second_order(two)
    spec, system = paper
    br = continue_branch(system, 1.8, 1.79, 3, N=48, max_points=3)
    with pytest.raises(ValueError, match="cage = 'frozen'"):
        train_branch_stability(rotating, br)


def test_kernel_floquet_matches_variational_floquet(paper):
    """Monodromy by forward differences through the compiled kernel (train_branch_stability) against the
    variational equations integrated in NumPy with the analytic piecewise Jacobian of the element families
    (herringbone.resonance.floquet.floquet_batch, all branch points in one batch_w integration): two methods,
    both RK4 with 512 steps per period. The six largest |multipliers| agree to 1e-6, the O(eps) truncation of
    forward differences with eps = 1e-6 (measured: 1.3e-8)."""
    from herringbone.resonance.floquet import floquet_batch

    spec, system = paper
    br = continue_branch(system, 2.0, 1.9, 5, N=96, max_points=4, max_step=0.05)
    fd = train_branch_stability(spec, br, steps_per_period=512)
    var = floquet_batch(system, br.w, br.coefficients, br.H, steps=512)
    for i in range(len(br.w)):
        a = np.sort(np.abs(var[i].multipliers))[::-1][:6]
        b = np.sort(np.abs(fd.multipliers[i]))[::-1][:6]
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-6)
