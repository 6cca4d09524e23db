"""The gear geometry and ISO 6336-1 method B quantities of a model, as labelled values.

Used by ``herringbone stiffness``: a list of sections, each a list of
(key, value, unit, description) rows, in the units engineers read them in. The last
section lists where the pair lies outside the range of ISO 6336-1 method B (or the
geometry is undercut or a tip runs into the mating fillet): one row per
:class:`~herringbone.model.geometry.ValidityWarning`, its value and unit, and the
message with the clause.
"""

from __future__ import annotations

import math

from ..errors import ConfigError
from .geometry import ValidityWarning
from .iso6336 import specific_load_warnings
from .mesh_stiffness import normal_line_factor
from .spec import DynamicsSpec

__all__ = ["stiffness_report", "model_warnings"]


def _driver_torque(spec: DynamicsSpec, rec) -> float:
    """Mean torque [N m] on the driving shaft of mesh ``rec`` (power through the train, K_A = 1)."""
    t_in = spec.info.get("input_torque", 0.0)
    shaft = spec.topology.node_by_name[_driver_station(spec, rec)].shaft
    return t_in / spec.info["shaft_speed"][shaft]


def _driver_station(spec: DynamicsSpec, rec) -> str:
    name = rec.spec.name
    return next(h.driver for h in spec.info["helices"] if h.name in (name, f"{name}.1"))


def model_warnings(spec: DynamicsSpec) -> list[ValidityWarning]:
    """Every validity warning of the train's meshes: geometry, ISO ranges and the specific load.

    The specific load of a helix is F_t/b = T_d/(n_helices r1 b) with K_A = 1 (the model's mean
    torque T_d on the mesh's driving shaft), checked against ISO 6336-1:2019 9.3.1 g) and the NOTE
    of 9.3.2.2.
    """
    out: list[ValidityWarning] = []
    for rec in spec.info["meshes"].values():
        if getattr(rec, "iso", None) is None:  # a planetary stage's mesh: given stiffness, no ISO geometry
            continue
        g, iso = rec.geometry, rec.iso
        out += list(g.warnings) + [w for w in iso.warnings if w.quantity != "specific_load"]
        torque = _driver_torque(spec, rec)
        if torque > 0.0:
            load = torque / rec.spec.n_helices / g.r1 / g.face_width
            out += specific_load_warnings(load, rec.spec.low_load_correction, g.alpha_wt,
                                          setting=f"meshes.{rec.spec.name}.low_load_correction")
    return out


def _geometry_rows(g, iso) -> list:
    deg = math.degrees
    mm = 1e3
    return [
        ("alpha_t", deg(g.alpha_t), "deg", "transverse pressure angle"),
        ("alpha_wt", deg(g.alpha_wt), "deg", "working transverse pressure angle"),
        ("beta_b", deg(g.beta_b), "deg", "base helix angle"),
        ("m_t", g.m_t * mm, "mm", "transverse module"),
        ("p_bt", g.p_bt * mm, "mm", "transverse base pitch"),
        ("r1", g.r1 * mm, "mm", "pitch radius, pinion"),
        ("r2", g.r2 * mm, "mm", "pitch radius, wheel"),
        ("rb1", g.rb1 * mm, "mm", "base radius, pinion"),
        ("rb2", g.rb2 * mm, "mm", "base radius, wheel"),
        ("ra1", g.ra1 * mm, "mm", "tip radius, pinion"),
        ("ra2", g.ra2 * mm, "mm", "tip radius, wheel"),
        ("rf1", g.rf1 * mm, "mm", "root radius, pinion"),
        ("rf2", g.rf2 * mm, "mm", "root radius, wheel"),
        ("a_w", g.a_w * mm, "mm", "working centre distance"),
        ("zn1", iso.zn1, "-", "virtual number of teeth, pinion"),
        ("zn2", iso.zn2, "-", "virtual number of teeth, wheel"),
        ("g_alpha", g.g_alpha * mm, "mm", "length of path of contact"),
        ("eps_alpha", g.eps_alpha, "-", "transverse contact ratio"),
        ("eps_beta", g.eps_beta, "-", "overlap ratio"),
        ("eps_gamma", g.eps_gamma, "-", "total contact ratio"),
        ("s_a", g.s_a, "-", "direction cosine of the normal force, radial (x)"),
        ("lam", g.lam, "-", "direction cosine of the normal force, tangential (y)"),
        ("s", g.s, "-", "direction cosine of the normal force, axial (z)"),
        ("rho_fP", g.root_radius_coeff, "m_n", "basic-rack root fillet radius rho_fP/m_n"),
        ("r_form1", g.r_form1 * mm, "mm", "root form radius, pinion (involute starts here)"),
        ("r_form2", g.r_form2 * mm, "mm", "root form radius, wheel"),
        ("undercut1", float(g.undercut1), "-", "1 if the pinion is undercut"),
        ("undercut2", float(g.undercut2), "-", "1 if the wheel is undercut"),
        ("g_alpha_uncut", g.g_alpha_uncut * mm, "mm", "path between the tip circles (before the cut at the form circles)"),
        ("tip_clearance1", g.tip_clearance1 * mm, "mm", "bottom clearance a_w - ra1 - rf2"),
        ("tip_clearance2", g.tip_clearance2 * mm, "mm", "bottom clearance a_w - ra2 - rf1"),
    ]


def _iso_rows(rec) -> list:
    g, iso, plane = rec.geometry, rec.iso, rec.spec.plane
    u = iso.as_iso_units()
    return [
        ("q_prime", u["q_prime"], "mm um/N", "minimum flexibility of a tooth pair q' (Eq. 7 with C1..C9)"),
        ("c_th", u["c_th"], "N/(mm um)", "theoretical single stiffness c'_th = 1/q'"),
        ("C_M", iso.c_m_factor, "-", "correction factor C_M"),
        ("C_R", iso.c_r_factor, "-", "gear blank factor C_R"),
        ("C_B", iso.c_b_factor, "-", "basic rack factor C_B"),
        ("low_load_factor", iso.low_load_factor, "-", "ISO low-load factor (1 when off)"),
        ("c_prime", u["c_prime"], "N/(mm um)", "single stiffness c' (Eq. 6 corrected)"),
        ("c_gamma_alpha", u["c_gamma_alpha"], "N/(mm um)", "mean mesh stiffness c_gamma_alpha (Eq. 8)"),
        ("c_gamma_beta", u["c_gamma_beta"], "N/(mm um)", "c_gamma_beta = 0.85 c_gamma_alpha"),
        ("k_single_iso", iso.k_single, "N/m", "c' b per helix"),
        ("k_mean_iso", iso.k_mean_iso, "N/m", "c_gamma_alpha b per helix (transverse plane, ISO 6336-1 9.1)"),
        ("normal_line_factor", normal_line_factor(g.beta_b, plane), "-",
         f"ISO stiffness -> normal mesh line (plane = {plane!r}: "
         + ("1/cos^2 beta_b" if plane == "transverse" else "unchanged") + ")"),
    ]


def _wave_rows(spec: DynamicsSpec, rec, helices) -> tuple[list, list]:
    waves = [h.wave for h in helices]
    n = waves[0].pairs_low
    omega_mesh = helices[0].frequency_ratio * spec.scales.omega_m
    T = 2.0 * math.pi / omega_mesh
    wave = []
    for i, w in enumerate(waves, start=1):
        wave += [
            (f"k_single_line{i}", w.k_single, "N/m", f"stiffness with {n} pair(s) in contact, helix {helices[i - 1].name} ({rec.spec.wave} wave)"),
            (f"k_double_line{i}", w.k_double, "N/m", f"stiffness with {n + 1} pairs in contact, helix {helices[i - 1].name}"),
            (f"k_mean_line{i}", w.mean, "N/m", f"mean mesh stiffness, helix {helices[i - 1].name} (Eq. 10)"),
            (f"phase_line{i}", w.phase, "periods", f"start of double contact, helix {helices[i - 1].name}"),
        ]
    shaft = spec.topology.node_by_name[helices[0].driver].shaft
    rpm = omega_mesh / rec.geometry.z1 * 60.0 / (2.0 * math.pi)
    wave += [
        ("mesh_frequency", omega_mesh / (2.0 * math.pi), "Hz", "mesh frequency at the configured speed"),
        ("mesh_period", T, "s", "mesh period T"),
        ("input_speed", rpm, "rpm", f"speed of the driving shaft '{shaft}'"),
        ("double_contact_duration", waves[0].double_contact_duration(T), "s", "two pairs: (eps_alpha - 1) T if eps_alpha < 2"),
        ("single_contact_duration", waves[0].single_contact_duration(T), "s", "one pair: (2 - eps_alpha) T if eps_alpha < 2"),
    ]
    if n >= 2:
        wave += [
            (f"contact_duration_{n}_pairs", waves[0].contact_duration(n, T), "s", f"(n + 1 - eps_alpha) T, n = {n}"),
            (f"contact_duration_{n + 1}_pairs", waves[0].contact_duration(n + 1, T), "s", "(eps_alpha - n) T"),
        ]
    fourier = []
    order = max(rec.spec.fourier_order, 1)
    for i, w in enumerate(waves, start=1):
        a, b = w.fourier(order)
        for l in range(order):
            fourier.append((f"a{l + 1}_line{i}", float(a[l]), "N/m", f"cosine coefficient, harmonic {l + 1} (Eq. 11 corrected)"))
            fourier.append((f"b{l + 1}_line{i}", float(b[l]), "N/m", f"sine coefficient, harmonic {l + 1}"))
    return wave, fourier


def _bearing_rows(spec: DynamicsSpec) -> list:
    omega_m = spec.scales.omega_m
    rows = []
    for b in (*spec.info.get("ball_bearings", ()), *spec.info.get("roller_bearings", ())):
        rows += [
            (f"K_n_{b.name}", b.contact_constant, f"N/m^{b.exponent:.4g}", f"load-deflection constant of one rolling element, bearing {b.name}"),
            (f"clearance_{b.name}", b.clearance * 1e6, "um", "per-element radial offset c_r (Eq. 17)"),
            (f"cage_frequency_{b.name}", abs(b.cage_ratio) * omega_m / (2 * math.pi), "Hz", "cage rotation (Eq. 14)"),
            (f"ball_pass_frequency_{b.name}", b.n_elements * abs(b.cage_ratio) * omega_m / (2 * math.pi), "Hz",
             "varying-compliance frequency Z omega_c"),
        ]
    return rows


def stiffness_report(spec: DynamicsSpec) -> dict[str, list[tuple[str, float, str, str]]]:
    """Geometry, ISO 6336 stiffness, mesh wave and Fourier coefficients of every mesh of a train.

    Returns
    -------
    dict
        Section title -> rows ``(key, value, unit, description)``; a train of several meshes has
        one set of mesh sections per mesh, titled ``"<section>: <mesh>"``. Lengths in mm, angles in
        degrees, ISO stiffness per unit face width in N/(mm um), mesh stiffness per helix in N/m,
        times in s; ``_line<i>`` keys are the i-th helix of the mesh.
    """
    meshes = {k: v for k, v in spec.info["meshes"].items() if not isinstance(v, tuple)}  # a stage's meshes: tuples
    if "planetary" in spec.info and not meshes:
        raise ConfigError([f"train '{spec.name}' is a planetary stage: the ISO 6336 stiffness report covers "
                           "parallel-axis meshes; a stage's mean mesh stiffnesses are given "
                           f"(planetary.{spec.info['planetary']['stage']}.meshes, docs/planetary.md)"])
    out: dict[str, list] = {}
    for name, rec in meshes.items():
        tag = "" if len(meshes) == 1 else f": {name}"
        helices = [h for h in spec.info["helices"] if h.name == name or h.name.startswith(f"{name}.")]
        wave, fourier = _wave_rows(spec, rec, helices)
        out[f"geometry{tag}"] = _geometry_rows(rec.geometry, rec.iso)
        out[f"ISO 6336-1 method B{tag}"] = _iso_rows(rec)
        out[f"mesh stiffness wave (Eq. 9){tag}"] = wave
        out[f"Fourier series (Eqs. 10-11){tag}"] = fourier
    out["bearings (Eqs. 13-21)"] = _bearing_rows(spec)
    out["validity (ISO 6336-1 method B, ISO 21771)"] = [(w.quantity, float(w.value), w.unit, str(w))
                                                         for w in model_warnings(spec)]
    return out
