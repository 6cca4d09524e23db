"""Herringbone specifics and manufacturing errors of a mesh (issue 10): stagger in mm, measured TE curves,
lead error and axial misalignment.

Sources of truth, each stated at its test:

* stagger: the overlap-ratio formula of ISO 21771 / ISO 6336-1, eps_beta = b sin(beta)/(pi m_n), for an
  axial length b = the stagger, worked out by hand for the floating-pinion gear (m_n = 5 mm, beta = 22 deg);
* TE curves: a sampled sinusoid must give the same model as the amplitude/phase fields (a second method,
  the single-harmonic path of the kernel); a two-harmonic curve's least-squares Fourier coefficients equal
  the ones it was sampled from; the kernel's harmonic series (and its rate term) equals NumPy's
  :func:`helical_mesh.force`, whose rate term is checked against a finite difference;
* lead error and misalignment: a train built so that each helix is a spring in series with its own
  supports, the two joined only by torsion, solved by hand (springs in parallel with an offset); the
  floating pinion's axial shift by hand, as in tests/train/test_floating_pinion.py;
* bad CSV files: each refused naming the file and the line.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from herringbone.config.run import load_run
from herringbone.config.train import TrainConfig, load_train, parse_train
from herringbone.errors import ConfigError
from herringbone.model.elements import helical_mesh
from herringbone.model.te_curve import fit_te_curve
from herringbone.model.train import build_train
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import static_equilibrium

PRESET = Path(__file__).parents[2] / "src" / "herringbone" / "config" / "presets" / "floating-pinion.toml"


def _fp(**mesh) -> dict:
    data = load_train("floating-pinion").model_dump()
    data["meshes"][0].update(mesh)
    return data


def _spec(data: dict):
    return build_train(parse_train(data))


def _write(path: Path, rows, header="mesh_cycles,te_um") -> Path:
    path.write_text(header + "\n" + "\n".join(f"{float(a)!r},{float(t)!r}" for a, t in rows) + "\n")
    return path


# --------------------------------------------------------------------------------------------- stagger
def test_stagger_in_mm_gives_the_hand_computed_mesh_phase():
    """m_n = 5 mm, beta = 22 deg: one mm of axial offset is sin(22 deg)/(5 pi) = 0.3746066/15.7079633 = 0.02384820
    mesh cycles (eps_beta per mm of face, ISO 21771); 4 mm -> 0.0953928; -4 mm -> 1 - 0.0953928."""
    for mm, phase in ((4.0, 0.0953927857), (-4.0, 1.0 - 0.0953927857), (45.0, 45 * 0.0953927856911 / 4 - 1.0)):
        rec = _spec(_fp(mesh_phase=None, stagger_mm=mm)).info["meshes"]["main"]
        assert rec.raw_waves[0].phase == 0.0
        assert rec.raw_waves[1].phase == pytest.approx(phase, abs=2e-10)
    # the same model as the phase given directly (second method: the mesh_phase path)
    a = _spec(_fp(mesh_phase=None, stagger_mm=4.0)).families["helical_mesh"].per_point
    b = _spec(_fp(mesh_phase=[0.0, 0.0953927856911332])).families["helical_mesh"].per_point
    for k in ("kap_a", "kap_b", "kap0"):
        np.testing.assert_allclose(a[k], b[k], rtol=1e-12, atol=1e-12 * np.abs(b[k]).max())


def test_stagger_refusals_name_the_fields():
    with pytest.raises(ConfigError, match=r"mesh_phase \(= \[0.0, 0.5\]\) or stagger_mm \(= 3.0\)"):
        parse_train(_fp(mesh_phase=[0.0, 0.5], stagger_mm=3.0))
    data = load_train("single-helical").model_dump()
    data["meshes"][0]["stagger_mm"] = 3.0
    with pytest.raises(ConfigError, match="stagger_mm = 3.0 needs kind = 'herringbone'"):
        parse_train(data)
    with pytest.raises(ConfigError, match=r"stagger_mm = 5000.0: Input should be less than or equal to 2000"):
        parse_train(_fp(mesh_phase=None, stagger_mm=5000.0))


# --------------------------------------------------------------------------------------------- TE curves
E_UM, PHI_DEG = (2.0, 1.5), (30.0, -50.0)


@pytest.fixture(scope="module")
def sine_pair(tmp_path_factory):
    """The floating pinion with TE e_h sin(r psi + phi_h) from the fields, and the same from two CSV curves."""
    d = tmp_path_factory.mktemp("te")
    z = 22
    paths = []
    for h in range(2):
        deg = np.arange(36) * (360.0 / z) / 36  # one mesh cycle, 36 samples, the closing one left out
        te = E_UM[h] * np.sin(2 * np.pi * deg * z / 360.0 + math.radians(PHI_DEG[h]))
        paths.append(str(_write(d / f"helix{h + 1}.csv", zip(deg, te), "roll_angle_deg,te_um")))
    fields = _spec(_fp(te_amplitude_um=list(E_UM), te_phase_deg=list(PHI_DEG)))
    curves = _spec(_fp(te_amplitude_um=0.0, te_curve=paths, te_curve_harmonics=4))
    return fields, curves, paths


def test_sinusoid_curve_fit_has_the_analytic_coefficients(sine_pair):
    """e sin(t + phi) = e sin(phi) cos(t) + e cos(phi) sin(t): a_1 = e sin(phi), b_1 = e cos(phi), others 0."""
    _, curves, paths = sine_pair
    for h, p in enumerate(paths):
        fit = fit_te_curve(p, teeth=22, period="mesh", harmonics=4)
        phi = math.radians(PHI_DEG[h])
        np.testing.assert_allclose(fit.cos, [E_UM[h] * 1e-6 * math.sin(phi), 0, 0, 0], atol=1e-20)
        np.testing.assert_allclose(fit.sin, [E_UM[h] * 1e-6 * math.cos(phi), 0, 0, 0], atol=1e-20)
        assert fit.cycles_per_mesh == 1.0 and fit.n_samples == 36
    assert curves.families["helical_mesh"].per_point["te_amp"].tolist() == [0.0, 0.0]


def test_sinusoid_curve_reproduces_the_amplitude_phase_model_in_the_kernel(sine_pair):
    """Second method: the kernel's single-harmonic TE term (fields) against its harmonic series (curves)."""
    fields, curves, _ = sine_pair
    n = fields.n_dof
    rng = np.random.default_rng(3)
    eq = static_equilibrium(fields, tol=1e-12)
    y0 = np.zeros((2 * n, 1))
    y0[:n, 0] = eq.q
    y0[n:, 0] = 1e-3 * rng.standard_normal(n)
    outs = []
    for spec in (fields, curves):
        y = y0.copy()
        out = np.full((64, 2 * n, 1), np.nan)
        div = np.full(1, -1, dtype=np.int64)
        train_batch([spec]).advance(y, 0, 256, 64, out, 0, 4, div)
        assert div[0] < 0
        outs.append(out)
    scale = np.abs(outs[0]).max(axis=(0, 2))
    assert (np.abs(outs[1] - outs[0]).max(axis=(0, 2)) / scale).max() <= 1e-10
    assert np.abs(outs[0][-1, :n] - y0[:n]).max() > 1e-3 * np.abs(y0[:n]).max()  # it moved: the test can fail
    psi = np.linspace(0.0, 2 * np.pi, 7)
    d0, d1 = (train_batch([s]).observe(psi, np.repeat(y0[None], 7, axis=0)) for s in (fields, curves))
    for h in ("delta.main.1", "delta.main.2"):  # observe() carries the same TE
        np.testing.assert_allclose(d1[h], d0[h], rtol=0, atol=1e-12 * np.abs(d0[h]).max())


TWO = {1: (0.8, -0.3), 3: (-0.25, 0.4)}  # k: (a_k, b_k) [um] of a curve over one revolution
C0 = 5.0  # its mean [um], left out by the fit


def _two_harmonic(path: Path, z=22, jitter=0.3, close=True) -> Path:
    """The curve c0 + sum a_k cos(k th) + b_k sin(k th), th the driver's roll angle, sampled at 120 jittered
    angles over 360 deg (plus the closing sample)."""
    rng = np.random.default_rng(7)
    deg = (np.arange(120) + jitter * rng.uniform(-1, 1, 120)) * 3.0
    deg[0] = 0.0
    if close:
        deg = np.append(deg, 360.0)
    th = np.radians(deg)
    te = C0 + sum(a * np.cos(k * th) + b * np.sin(k * th) for k, (a, b) in TWO.items())
    return _write(path, zip(deg, te), "roll_angle_deg,te_um")


def test_two_harmonic_curve_fit_has_the_analytic_coefficients(tmp_path):
    fit = fit_te_curve(_two_harmonic(tmp_path / "rev.csv"), teeth=22, period="revolution", harmonics=5)
    want_a = [TWO.get(k, (0, 0))[0] * 1e-6 for k in range(1, 6)]
    want_b = [TWO.get(k, (0, 0))[1] * 1e-6 for k in range(1, 6)]
    np.testing.assert_allclose(fit.cos, want_a, atol=1e-18)
    np.testing.assert_allclose(fit.sin, want_b, atol=1e-18)
    assert fit.cycles_per_mesh == pytest.approx(1 / 22, rel=1e-15) and fit.n_samples == 120
    assert fit.rms_residual <= 1e-18


def test_kernel_harmonic_series_and_its_rate_equal_numpy(tmp_path):
    """The compiled TE series (cos/sin by angle addition, rate amplitudes k rho omega) against NumPy's force; NumPy's
    rate term de/dtau against a central difference of e(psi) times omega_e."""
    path = str(_two_harmonic(tmp_path / "rev.csv"))
    spec = _spec(_fp(te_amplitude_um=[0.0, 1.0], te_curve=[path, ""], te_curve_period="revolution",
                     te_curve_harmonics=5, damping_ratio=0.3))
    plain = _spec(_fp(te_amplitude_um=[0.0, 1.0], damping_ratio=0.3))
    blk, blk0 = spec.families["helical_mesh"], plain.families["helical_mesh"]
    assert blk.shared["te_rate"][0] == pytest.approx(blk.shared["freq_ratio"][0] / 22, rel=1e-15)
    n = spec.n_dof
    eq = static_equilibrium(plain, tol=1e-12)
    rng = np.random.default_rng(11)
    for psi in (0.3, 2.0, 17.0, 95.0):  # 95 rad of reference phase: past a full revolution of the pinion
        y = np.zeros((2 * n, 1))
        y[:n, 0] = eq.q + 0.05 * rng.standard_normal(n)
        y[n:, 0] = 0.05 * rng.standard_normal(n)
        dk = (train_batch([spec]).rhs(psi, y) - train_batch([plain]).rhs(psi, y))[n:, 0]
        fq, fv = y[:n], y[n:]
        dn = -(helical_mesh.force(blk, np.array([psi]), fq, fv, spec.omega)
               - helical_mesh.force(blk0, np.array([psi]), fq, fv, spec.omega))[:, 0] / spec.mass
        assert np.abs(dn).max() > 1e-3 * np.abs(train_batch([plain]).rhs(psi, y)[n:]).max()
        np.testing.assert_allclose(dk, dn, rtol=0, atol=1e-11 * np.abs(dn).max())
    psi = np.array([0.7, 40.0])
    h = 1e-5
    e, de = helical_mesh.transmission_error(blk, psi, spec.omega)
    ep, _ = helical_mesh.transmission_error(blk, psi + h, spec.omega)
    em, _ = helical_mesh.transmission_error(blk, psi - h, spec.omega)
    np.testing.assert_allclose(de, (ep - em) / (2 * h) * spec.omega, rtol=1e-7, atol=1e-9 * np.abs(de).max())


def test_harmonic_balance_refuses_a_curve_over_a_revolution(tmp_path, sine_pair):
    """A curve over one revolution has the fundamental r/z_d = 1/22 of the mesh frequency: no periodic solution at the
    excitation period (resonance/train.py check_periodic); a curve over one mesh cycle is accepted."""
    from herringbone.resonance.train import check_periodic

    path = str(_two_harmonic(tmp_path / "rev.csv"))
    spec = _spec({**_fp(te_amplitude_um=0.0, te_curve=[path], te_curve_period="revolution"), "cage": "frozen"})
    with pytest.raises(ConfigError, match=r"helix 'main.1' has a TE curve whose fundamental is 0.0454545454545"):
        check_periodic(spec)
    check_periodic(_spec({**_fp(te_amplitude_um=0.0, te_curve=sine_pair[2]), "cage": "frozen"}))


def test_relative_curve_path_is_relative_to_the_toml_file(tmp_path, monkeypatch):
    d = tmp_path / "cfg"
    d.mkdir()
    _two_harmonic(d / "rev.csv")
    text = PRESET.read_text().replace("te_amplitude_um = 1.0", 'te_amplitude_um = 0.0\nte_curve = ["rev.csv"]\n'
                                      'te_curve_period = "revolution"')
    (d / "fp.toml").write_text(text)
    monkeypatch.chdir(tmp_path)
    for cfg in (load_train(d / "fp.toml"), load_run(d / "fp.toml").train):
        assert cfg.meshes[0].te_curve == [str((d / "rev.csv").resolve())]
        a = build_train(cfg).families["helical_mesh"].per_point["te_a"]
        np.testing.assert_allclose(a[:, 0], 0.8, rtol=1e-12)  # both helices, a_1 = 0.8 um per L = 1 um


def test_curve_and_sinusoid_on_one_helix_are_refused(tmp_path):
    p = str(_two_harmonic(tmp_path / "rev.csv"))
    with pytest.raises(ConfigError, match=r"helix 1 has te_curve = .* and te_amplitude_um = 1.0: .*set te_amplitude_um"):
        parse_train(_fp(te_curve=[p, ""]))
    with pytest.raises(ConfigError, match=r"te_phase_deg = \[10.0, 0.0\]"):
        parse_train(_fp(te_curve=[p, ""], te_amplitude_um=[0.0, 1.0], te_phase_deg=[10.0, 0.0]))
    with pytest.raises(ConfigError, match=r"te_amplitude_um = \[1.0, 2.0, 3.0\] must have 2 value"):
        parse_train(_fp(te_amplitude_um=[1.0, 2.0, 3.0]))
    with pytest.raises(ConfigError, match=r"te_amplitude_um = \[1.0, -2.0\] must lie in \[0, 1000\] um"):
        parse_train(_fp(te_amplitude_um=[1.0, -2.0]))


def test_curve_settings_without_a_curve_are_refused_not_ignored():
    """te_curve_period and te_curve_harmonics shape a measured curve only; set without one they would do nothing."""
    with pytest.raises(ConfigError, match=r"te_curve_harmonics = 12 without a te_curve"):
        parse_train(_fp(te_curve_harmonics=12))
    with pytest.raises(ConfigError, match=r"te_curve_period = 'revolution' without a te_curve"):
        parse_train(_fp(te_curve=["", ""], te_curve_period="revolution"))
    assert parse_train(_fp(te_curve_harmonics=10)).meshes[0].te_curve is None  # the default: accepted


_GOOD = [(i / 12, math.sin(2 * math.pi * i / 12)) for i in range(12)]


@pytest.mark.parametrize("name, text, harmonics, line, words", [
    ("missing column", "mesh_cycles\n0.0\n", 2, 1, "must name two columns"),
    ("wrong te column", "mesh_cycles,te\n0,0\n", 2, 1, "must name two columns"),
    ("non-numeric", "mesh_cycles,te_um\n0,0\n0.1,abc\n", 2, 3, "te_um = 'abc' is not a finite number"),
    ("missing cell", "mesh_cycles,te_um\n0,0\n0.1\n", 2, 3, "1 cell(s), expected 2"),
    ("non-monotonic", "# a comment\nmesh_cycles,te_um\n0,0\n0.2,1\n0.1,0\n", 2, 5, "does not increase (line 4"),
    ("too few", "mesh_cycles,te_um\n0,0\n0.25,1\n0.5,0\n0.75,-1\n", 2, 5, "too few for te_curve_harmonics = 2"),
    ("does not close", "mesh_cycles,te_um\n" + "".join(f"{a!r},{t!r}\n" for a, t in _GOOD) + "1.0,0.5\n", 2, 14,
     "does not close"),
    ("beyond a period", "mesh_cycles,te_um\n" + "".join(f"{a!r},{t!r}\n" for a, t in _GOOD) + "1.2,0.0\n", 2, 14,
     "beyond one period"),
    ("half a period", "mesh_cycles,te_um\n" + "".join(f"{a / 2!r},{t!r}\n" for a, t in _GOOD), 2, 13,
     "a gap of 0.541667 mesh cycles"),
    ("empty", "", 2, None, "the file is empty"),
])
def test_bad_csv_is_refused_naming_file_and_line(tmp_path, name, text, harmonics, line, words):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        fit_te_curve(path, teeth=22, period="mesh", harmonics=harmonics)
    msg = str(err.value)
    assert f"file '{path}'" in msg and words in msg
    if line is not None:
        assert f"line {line}:" in msg


def test_bad_csv_through_the_train_names_the_field(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("roll_angle_deg,te_um\n0,1\n5,x\n")
    with pytest.raises(ConfigError, match=rf"meshes.main.te_curve: file '{path}', line 3: te_um = 'x'"):
        _spec(_fp(te_amplitude_um=0.0, te_curve=[str(path)]))
    with pytest.raises(ConfigError, match="does not exist"):
        _spec(_fp(te_amplitude_um=0.0, te_curve=[str(tmp_path / "none.csv")]))


# ------------------------------------------------------------------------ lead error and axial misalignment
Z1, Z2, MN, BETA, ALPHA_N = 22, 41, 5.0e-3, math.radians(22.0), math.radians(20.0)
K_LAT, K_AX, K_TP, K_TW, TORQUE = 2.0e9, 3.0e9, 4.0e6, 9.0e6, 400.0


def _springs_train(lead, misalign_um) -> dict:
    """Two helices, each between its own pinion and wheel station, each station on lateral and axial springs
    to ground; the pinion halves joined by a torsional spring K_TP, the wheel halves by K_TW, no gravity."""
    st = [{"name": n} for n in ("g1", "g3")]
    sw = [{"name": n} for n in ("g2", "g4")]
    gears = [{"name": n, "station": s, "teeth": z, "mass_kg": m} for n, s, z, m in
             (("p1", "g1", Z1, 5.0), ("p2", "g3", Z1, 5.0), ("w1", "g2", Z2, 15.0), ("w2", "g4", Z2, 15.0))]
    springs = [{"name": f"sup-{s}", "between": [s, "ground"], "lateral_N_per_m": K_LAT, "axial_N_per_m": K_AX}
               for s in ("g1", "g2", "g3", "g4")]
    springs += [{"name": "twist-p", "between": ["g1", "g3"], "torsional_Nm_per_rad": K_TP},
                {"name": "twist-w", "between": ["g2", "g4"], "torsional_Nm_per_rad": K_TW}]
    return {"name": "springs", "gravity_m_s2": 0.0, "shafts": [{"name": "pinion", "stations": st},
                                                                {"name": "wheel", "stations": sw}],
            "gears": gears, "springs": springs,
            "meshes": [{"name": "main", "kind": "herringbone", "driver": ["p1", "p2"], "driven": ["w1", "w2"],
                        "normal_module_mm": MN * 1e3, "helix_angle_deg": 22.0, "face_width_mm": 50.0,
                        "lead_error_um": lead, "axial_misalignment_um": misalign_um}],
            "load": {"input_stations": ["g1", "g3"], "output_stations": ["g2", "g4"], "input_torque_Nm": TORQUE}}


@pytest.mark.parametrize("lead, misalign_um", [([0.0, 12.0], 0.0), ([0.0, 0.0], 15.0), ([-6.0, 4.0], -10.0)])
def test_located_pinion_shares_as_two_springs_in_parallel_with_an_offset(lead, misalign_um):
    """Hand solution. Textbook geometry: m_t = m_n/cos(beta), alpha_t = atan(tan(alpha_n)/cos(beta)),
    r_b = z m_t cos(alpha_t)/2, beta_b = asin(sin(beta) cos(alpha_n)), lever = r_b cos(beta_b). Each helix h is its
    mesh spring k (the model's mean stiffness, an input here) in series with the supports of its two stations
    along the normal n = (cos(beta_b) in the transverse plane, +/- sin(beta_b) axially):
    c_s = 2 (cos^2(beta_b)/K_LAT + sin^2(beta_b)/K_AX); F_h = (R_h - e0_h - b)/(1/k + c_s), R_h the rotations'
    part. Torque balance of each half: lever_1 (F_1 - F_2) = -2 K_TP (theta_1 - theta_3) and
    lever_2 (F_1 - F_2) = 2 K_TW (theta_2 - theta_4), so R_1 - R_2 = -(F_1 - F_2) c_t,
    c_t = lever_1^2/(2 K_TP) + lever_2^2/(2 K_TW). Hence, with F_1 + F_2 = T/lever_1,
        F_1 - F_2 = (e0_2 - e0_1) / (1/k + c_s + c_t),
    e0_h = -cos(beta_b) f_Hbeta,h / 2 - n_z,h z (n_z = +sin(beta_b) on the right-hand helix 1, - on helix 2)."""
    spec = build_train(TrainConfig.model_validate(_springs_train(lead, misalign_um)))
    m_t = MN / math.cos(BETA)
    alpha_t = math.atan(math.tan(ALPHA_N) / math.cos(BETA))
    beta_b = math.asin(math.sin(BETA) * math.cos(ALPHA_N))
    lev1, lev2 = (z * m_t * math.cos(alpha_t) / 2 * math.cos(beta_b) for z in (Z1, Z2))
    k = spec.info["helices"][0].wave.mean
    c = 1 / k + 2 * (math.cos(beta_b) ** 2 / K_LAT + math.sin(beta_b) ** 2 / K_AX) \
        + lev1**2 / (2 * K_TP) + lev2**2 / (2 * K_TW)
    z = misalign_um * 1e-6
    e0 = [-math.cos(beta_b) * lead[0] * 1e-6 / 2 - math.sin(beta_b) * z,
          -math.cos(beta_b) * lead[1] * 1e-6 / 2 + math.sin(beta_b) * z]
    total = TORQUE / lev1
    diff = (e0[1] - e0[0]) / c
    want = np.array([(total + diff) / 2, (total - diff) / 2])
    assert want.min() > 0.2 * total / 2  # both helices stay in contact
    eq = static_equilibrium(spec, tol=1e-12)
    assert eq.success, eq.message
    f = eq.outputs["helical_mesh"]["mesh_force"] * spec.scales.k_ref * spec.scales.length
    np.testing.assert_allclose(f, want, rtol=1e-9)
    assert abs(diff) > 0.05 * total  # the errors matter: the test could fail


@pytest.fixture(scope="module")
def floating():
    spec = build_train(load_train("floating-pinion"))
    eq = static_equilibrium(spec, tol=1e-12)
    assert eq.success, eq.message
    return spec, eq


@pytest.mark.parametrize("change, dz_um", [
    # an axial offset z of the pinion is taken up by an equal and opposite float of the pinion
    ({"axial_misalignment_um": 7.0}, lambda g: -7.0),
    # f_Hbeta on helix 2: e0_2 = -cos(beta_b) f/2, and dz_p = -e0_2/(2 s) (tests/train/test_floating_pinion.py)
    ({"lead_error_um": [0.0, 9.0]}, lambda g: math.cos(g.beta_b) * 9.0 / 2 / (2 * g.s)),
])
def test_floating_pinion_absorbs_lead_error_and_misalignment_by_its_axial_float(floating, change, dz_um):
    spec0, eq0 = floating
    spec = _spec(_fp(**change))
    eq = static_equilibrium(spec, tol=1e-12)
    assert eq.success, eq.message
    np.testing.assert_allclose(eq.outputs["helical_mesh"]["mesh_force"], eq0.outputs["helical_mesh"]["mesh_force"],
                               rtol=1e-9)
    g = spec.info["meshes"]["main"].geometry
    dq = eq.q - eq0.q
    names = spec.dof_names
    for n in ("g1.z", "g3.z"):
        assert dq[names.index(n)] == pytest.approx(dz_um(g), rel=1e-9)  # L = 1 um
    lateral = [i for i, n in enumerate(names) if n.endswith((".x", ".y")) or n in ("g2.z", "g4.z")]
    assert np.abs(dq[lateral]).max() <= 1e-9 * np.abs(eq0.q).max()


def test_error_fields_are_validated_with_field_value_and_range():
    with pytest.raises(ConfigError, match=r"lead_error_um = \[0.0, 2000.0\] must lie in \[-1000, 1000\] um"):
        parse_train(_fp(lead_error_um=[0.0, 2000.0]))
    with pytest.raises(ConfigError, match=r"lead_error_um = \[1.0, 2.0, 3.0\] must have 2 value"):
        parse_train(_fp(lead_error_um=[1.0, 2.0, 3.0]))
    with pytest.raises(ConfigError, match=r"axial_misalignment_um = 20000.0: Input should be less than or equal to "
                                          r"10000"):
        parse_train(_fp(axial_misalignment_um=20000.0))
