"""Steady-state response of a gear train against input shaft speed, in engineering units.

:func:`speed_sweep` sweeps ``excitation.input_speed_rpm`` up and down with continuation (the
bifurcation machinery, :func:`herringbone.analysis.bifurcation.sweep`, with an extended observation
:func:`speed_observables`) at a fixed input torque, and returns a :class:`SpeedSweepResult` whose
dataset (coordinates ``direction``, ``rpm`` [rpm], ``helix``, ``mesh``, ``bearing``) holds, in SI
units (lengths of the transmission error in um):

per helix (direction, rpm, helix) and per mesh (direction, rpm, mesh; a herringbone mesh is the
sum of its two helices' forces, the mean of their transmission errors):

* ``kv_helix``, ``kv_mesh``: the dynamic factor K_v = peak dynamic mesh force / static mesh force
  (the static force from :func:`herringbone.systems.train_statics.static_equilibrium` at the same
  torque, ``static_force_helix`` / ``static_force_mesh`` [N]);
* ``force_{max,min,mean,rms}_{helix,mesh}`` [N]: dynamic mesh force statistics (rms about the mean);
* ``dte_pp_{helix,mesh}``, ``dte_rms_{helix,mesh}``, ``dte_mean_{helix,mesh}`` [um]: the dynamic
  transmission error G q (peak-to-peak, rms about its mean, mean);
* ``separation_fraction``, ``backside_fraction`` (helix): fraction of the recorded time with the
  teeth apart (|delta| <= b) and in back-side contact (delta < -b);
* ``load_share`` (helix): the helix's mean force over its mesh's mean force;

per bearing (direction, rpm, bearing): ``bearing_force_max``, ``bearing_force_rms`` (root mean
square, not about the mean) and ``bearing_force_mean`` of the radial reaction magnitude [N], and
``bearing_loaded_fraction``, the time mean of the number of rolling elements in contact over Z
(NaN for a bearing without rolling elements); the bearing order map ``bearing_order_amplitude``
(direction, rpm, bearing, line) [N], the amplitude of |F| at every order line (coordinates ``line``,
``line_kind``, ``line_order`` per input revolution and ``line_cycles`` in the record: the mesh
harmonics, shaft orders, every bearing's FTF, BPFO and BPFI, and the load fluctuation;
:func:`bearing_order_lines`, :meth:`SpeedSweepResult.plot_bearing_order_map`);

per shaft with an axial DOF (direction, rpm, shaft): ``axial_force_peak`` and ``axial_force_mean``
[N], the net axial force of the mesh forces on the shaft (sum over its helices, +z; a symmetric
herringbone pair cancels it), and ``axial_motion_pp`` [um], the peak-to-peak of the mean axial
displacement of the shaft's stations (the axial shuttling of a floating pinion), and
``axial_position_mean`` [um], its time mean;

on the same speed axis (rpm, mesh), ISO 6336-1:2019 method B
(:func:`herringbone.model.dynamic_factor.iso_dynamic_factor_sweep`) for the same pair and load:
``iso_kv`` (as applied: the limits of ISO 6336-1:2019 6.3 and, for a low loaded pair, 6.2.6),
``iso_kv_formula`` (before them), ``iso_method_a_required``, ``iso_speed_parameter`` (6.4.2),
``iso_resonance_ratio`` N and ``iso_range``, and per mesh ``iso_n_E1`` (input shaft rpm), ``iso_N_S``,
``iso_line_load`` [N/mm], ``iso_low_load``, the deviations ``iso_f_pb``, ``iso_f_falpha`` and tip
relief ``iso_C_a`` used [um] (the accuracy class, material, sigma_Hlim, running-in and K_A in
``attrs["iso_*"]``); the order map ``dte_order_amplitude`` (direction, rpm, mesh, order) [um], the
amplitude of the mesh's dynamic TE at mesh orders k = 1, 2, 3 (a Fourier coefficient at each speed
over the recorded periods, :meth:`SpeedSweepResult.plot_order_map`); plus the motion ``regime``,
``contact`` regime, ``period``, ``diverged``, ``computed`` and the stroboscopic samples of the
bifurcation result (:func:`sweep_dataset`).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from ..analysis.classify import MotionClass
from ..analysis.pipeline import (PipelineSettings, classify_points, forcing_frequencies, helix_names,
                                 mesh_observables)
from ..config.run import as_run_config
from ..errors import ConfigError
from ..integrate.fixed_step import ProgressCallback
from ..model.dynamic_factor import GearAccuracy, iso_dynamic_factor_sweep
from ..model.elements import ball_bearing, helical_mesh, roller_bearing, rolling
from ..model.spec import reported_bearings
from ..systems.train_statics import static_equilibrium
from .base import DatasetResult
from .bifurcation import sweep_dataset, sweep_train
from .parameters import StudyParameter, train_builder
from .planetary import load_sharing_factor, planet_paths
from .simulation import mesh_helices

__all__ = ["SpeedSweepResult", "speed_sweep", "speed_observables", "SPEED", "ORDERS"]

#: Element families that follow the radial rolling-element law (:mod:`herringbone.model.elements.rolling`).
_ROLLING = (ball_bearing.FAMILY, roller_bearing.FAMILY)

#: Mesh orders of the order map (``dte_order_amplitude``).
ORDERS = (1, 2, 3)

#: The swept parameter: the input shaft speed (both configuration formats).
SPEED = StudyParameter("speed", ("excitation.input_speed_rpm",), "input shaft speed", "rpm")


#: ``_bearings`` by the families and element names of a spec (what it depends on), so that the observation of
#: every block of a sweep does not probe the spec again.
_BEARINGS: dict[tuple, list[tuple[str, int, str]]] = {}


def _bearings(spec) -> list[tuple[str, int, str]]:
    """``(family, position, name)`` of every element reporting a ``bearing_force``, in the order of
    :func:`herringbone.results.simulation.state_dataset`."""
    key = tuple((fam, tuple(blk.names)) for fam, blk in spec.families.items())
    if key not in _BEARINGS:
        out = []
        probe = spec.observe_dynamic(np.zeros(1), np.zeros((spec.n_dof, 1)), np.zeros((spec.n_dof, 1)))
        for fam, o in probe.items():
            if "bearing_force" in o:
                out += [(fam, k, n) for k, n in enumerate(reported_bearings(spec, fam, o))]
        _BEARINGS[key] = out
    return list(_BEARINGS[key])


def _shaft_axial(spec) -> dict[str, tuple[np.ndarray, list[int]]]:
    """Per shaft with an axial DOF: ``(a, z)`` with ``a`` (n_helix,) the axial force on the shaft per unit
    mesh force of each helix (the force on the gear bodies is -G^T F, its z entries -g_z F; summed over
    the shaft's gears) and ``z`` the indices of its stations' z DOFs (translations: q = L q_bar)."""
    block = spec.families[helical_mesh.FAMILY]
    names = spec.topology.dof_names
    out = {}
    for shaft in spec.topology.shafts:
        z = spec.topology.shaft_dofs(shaft, "z")
        if not z:
            continue
        a = np.zeros(len(block))
        for e in range(len(block)):
            for k in (2, 6):  # z of driver, z of driven (:meth:`Helix.projection`)
                if block.dof[e, k] in z and names[block.dof[e, k]].endswith(".z"):
                    a[e] -= block.per_point["g"][e, k]
        out[shaft] = (a, z)
    return out


def _loaded_elements(block, e: int, psi: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Fraction of the Z rolling elements of bearing ``e`` of a rolling family ``block`` in contact,
    delta_k = x cos(theta_k) + y sin(theta_k) - c_r > 0 (the law of :mod:`herringbone.model.elements.rolling`),
    at each sample, (N,). ``q`` (n_dof, N) dimensionless. theta_k = a_k + rho psi with a_k the angles at
    psi = 0 (:func:`~herringbone.model.elements.rolling.element_angles`), so the projection is
    cos(a_k) (x cos + y sin)(rho psi) + sin(a_k) (y cos - x sin)(rho psi): no (N, Z) trigonometry."""
    a = rolling.element_angles(block, e)  # (Z,)
    r = block.shared["cage_ratio"][e] * np.asarray(psi, dtype=float)
    cr, sr = np.cos(r), np.sin(r)
    x, y = q[block.dof[e, 0]], q[block.dof[e, 1]]
    delta = np.outer(x * cr + y * sr, np.cos(a)) + np.outer(y * cr - x * sr, np.sin(a))
    return (delta > block.per_point["clear"][e]).mean(axis=1)


def bearing_order_lines(run, spec, mesh_harmonics: int = 3) -> tuple[list[tuple[str, str, float]], np.ndarray]:
    """The lines of the bearing order map: ``(name, kind, order)`` of :func:`~herringbone.results.campbell.order_lines`
    (orders per input shaft revolution) plus ``("load fluctuation", "load", order)`` when the load fluctuates, and the
    phase of each line per radian of the reference mesh phase psi, (n_line,) (order f_1 T_m, with f_1 and T_m of
    :func:`~herringbone.analysis.orders.train_order_reference`)."""
    from ..analysis.orders import train_order_reference
    from .campbell import order_lines

    lines = order_lines(run, spec, mesh_harmonics)
    ref = train_order_reference(spec, lines, frozen_cage=getattr(run.train, "cage", "") == "frozen")
    if np.any(spec.f_fluct != 0.0):
        # the load term is cos(r psi) (:mod:`herringbone.model.spec`): order r / (f_1 T_m)
        lines.append(("load fluctuation", "load", spec.fluct_ratio / (ref.input_frequency_hz * ref.mesh_period_s)))
    per_psi = np.array([o for _, _, o in lines], dtype=float) * ref.input_frequency_hz * ref.mesh_period_s
    return lines, per_psi


def _unique_rates(per_psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct line rates (to 1e-9 relative) and the index of each line's rate."""
    rates, index = [], []
    for r in per_psi:
        hit = [k for k, u in enumerate(rates) if abs(u - r) <= 1e-9 * max(abs(r), 1e-300)]
        if not hit:
            rates.append(float(r))
        index.append(hit[0] if hit else len(rates) - 1)
    return np.array(rates), np.array(index, dtype=int)


def speed_observables(system, psi: np.ndarray, Y: np.ndarray, *, order_rates=(), full=None) -> dict[str, np.ndarray]:
    """The observation of a speed sweep: every name (N, P), dimensionless (lengths per L, forces per k_ref L).

    ``delta.<h>`` and ``ddelta.<h>`` (:func:`~herringbone.analysis.pipeline.mesh_observables`);
    ``force.<h>`` the dynamic mesh force, ``te.<h>`` the dynamic TE G q, ``sep.<h>`` 1 while the
    teeth are apart, ``back.<h>`` 1 in back-side contact, of every helix h; ``mforce.<m>`` (sum of the
    helices) and ``mte.<m>`` (their mean) of every mesh m, and ``mte_c<k>.<m>``, ``mte_s<k>.<m>``: the
    mean TE times cos and sin of k times the mesh phase (k in :data:`ORDERS`; their time means are half
    the Fourier coefficients of the TE at mesh order k); ``bforce.<b>`` the magnitude of the radial
    reaction of every bearing b; ``axial.<s>`` the net axial force of the meshes on shaft s (+z) and
    ``zmean.<s>`` the mean axial displacement of its stations, of every shaft with an axial DOF;
    ``loaded.<b>`` the fraction of the rolling elements of bearing b in contact (NaN for a bearing
    without rolling elements); for every rate w_j of ``order_rates`` (radians of a line's phase per
    radian of psi, :func:`bearing_order_lines`): ``ordc<j>``, ``ords<j>`` = cos, sin(w_j psi) and
    ``bordc<j>.<b>``, ``bords<j>.<b>`` = |F_b| times them (their time means give the Fourier
    coefficient of |F_b| at the line, :func:`_bearing_order_amplitudes`). ``Y`` (N, n_state, P)
    records at reference-mesh phases ``psi`` (N,). ``full`` (P,) bool, optional: the points that get every
    observable; the others (points in their transient in a sweep) only ``delta`` and ``ddelta``, the rest NaN
    (and when no point is full, only ``delta`` and ``ddelta`` are returned).
    """
    out = mesh_observables(system, psi, Y)
    spec0 = system.specs[0]
    names = helix_names(spec0)
    groups = mesh_helices(spec0)
    bearings = _bearings(spec0)
    extra = ([f"{k}.{h}" for k in ("force", "te", "sep", "back") for h in names]
             + [f"{k}.{m}" for k in ("mforce", "mte") for m in groups]
             + [f"mte_{c}{k}.{m}" for k in ORDERS for c in "cs" for m in groups]
             + [f"{k}.{b}" for k in ("bforce", "loaded") for _, _, b in bearings]
             + [f"{k}.{s}" for k in ("axial", "zmean") for s in _shaft_axial(spec0)]
             + [f"{k}{j}" for j in range(len(order_rates)) for k in ("ordc", "ords")]
             + [f"{k}{j}.{b}" for j in range(len(order_rates)) for k in ("bordc", "bords") for _, _, b in bearings])
    full = np.ones(system.size, dtype=bool) if full is None else np.asarray(full, dtype=bool)
    if not full.any():
        return out  # every point in its transient: the settling test's observables only
    block = np.full((len(extra), len(psi), system.size), np.nan)
    out.update(zip(extra, block))
    n = spec0.n_dof
    trig = [(np.cos(w * np.asarray(psi, dtype=float)), np.sin(w * np.asarray(psi, dtype=float))) for w in order_rates]
    for j, (c, s) in enumerate(trig):
        out[f"ordc{j}"][:] = c[:, None]
        out[f"ords{j}"][:] = s[:, None]
    for p, spec in enumerate(system.specs):
        if not full[p]:
            continue
        q, v = np.ascontiguousarray(Y[:, :n, p].T), np.ascontiguousarray(Y[:, n:, p].T)
        obs = spec.observe_dynamic(psi, q, v)
        mesh = obs[helical_mesh.FAMILY]
        b = spec.families[helical_mesh.FAMILY].per_point["b"][:, None]
        delta = mesh["mesh_deflection"]
        contact = (np.abs(delta) > b) | (b == 0.0)  # the rule of helical_mesh.in_contact
        for e, h in enumerate(names):
            out[f"force.{h}"][:, p] = mesh["mesh_force"][e]
            out[f"te.{h}"][:, p] = mesh["dynamic_te"][e]
            out[f"sep.{h}"][:, p] = ~contact[e]
            out[f"back.{h}"][:, p] = contact[e] & (delta[e] < -b[e])
        for m, idx in groups.items():
            out[f"mforce.{m}"][:, p] = mesh["mesh_force"][idx].sum(axis=0)
            out[f"mte.{m}"][:, p] = mesh["dynamic_te"][idx].mean(axis=0)
            phase = spec.families[helical_mesh.FAMILY].shared["freq_ratio"][idx[0]] * np.asarray(psi, dtype=float)
            for k in ORDERS:
                out[f"mte_c{k}.{m}"][:, p] = out[f"mte.{m}"][:, p] * np.cos(k * phase)
                out[f"mte_s{k}.{m}"][:, p] = out[f"mte.{m}"][:, p] * np.sin(k * phase)
        for fam, k, name in bearings:
            out[f"bforce.{name}"][:, p] = np.hypot(*obs[fam]["bearing_force"][k])
            out[f"loaded.{name}"][:, p] = (_loaded_elements(spec.families[fam], k, psi, q) if fam in _ROLLING
                                           else np.nan)
            for j, (c, s) in enumerate(trig):
                out[f"bordc{j}.{name}"][:, p] = out[f"bforce.{name}"][:, p] * c
                out[f"bords{j}.{name}"][:, p] = out[f"bforce.{name}"][:, p] * s
        for shaft, (a, z) in _shaft_axial(spec).items():
            out[f"axial.{shaft}"][:, p] = a @ mesh["mesh_force"]
            out[f"zmean.{shaft}"][:, p] = q[z].mean(axis=0)
    return out


class SpeedSweepResult(DatasetResult):
    """A speed sweep (see the module docstring for the variables) and its figures."""

    @property
    def helices(self) -> list[str]:
        return [str(h) for h in self.dataset.helix.values]

    @property
    def meshes(self) -> list[str]:
        return [str(m) for m in self.dataset.mesh.values]

    def peak_speed(self, mesh=None, direction: str = "up") -> float:
        """Input speed [rpm] of the largest K_v of ``mesh`` (name; default the first) in ``direction``."""
        kv = self.dataset.kv_mesh.sel(direction=direction, mesh=mesh or self.meshes[0])
        if not np.any(np.isfinite(kv.values)):
            return float("nan")
        return float(kv.rpm[int(np.nanargmax(kv.values))])

    def plot_dynamic_factor(self, **kwargs):
        """K_v of every mesh against speed with ISO 6336-1 method B on the same axes."""
        from ..plotting.speed_sweep import plot_dynamic_factor

        return plot_dynamic_factor(self.dataset, **kwargs)

    def plot_transmission_error(self, **kwargs):
        """Dynamic transmission error peak-to-peak and rms [um] against speed."""
        from ..plotting.speed_sweep import plot_transmission_error

        return plot_transmission_error(self.dataset, **kwargs)

    def plot_contact(self, **kwargs):
        """Fractions of time in tooth separation and back-side contact, and the load share of each helix."""
        from ..plotting.speed_sweep import plot_contact

        return plot_contact(self.dataset, **kwargs)

    def plot_order_map(self, **kwargs):
        """Order map: amplitude of the dynamic TE [um] at mesh orders 1 to 3 against speed."""
        from ..plotting.speed_sweep import plot_order_map

        return plot_order_map(self.dataset, **kwargs)

    def plot_axial(self, **kwargs):
        """Net axial mesh force and axial motion of every shaft, loaded fraction of every bearing."""
        from ..plotting.speed_sweep import plot_axial

        return plot_axial(self.dataset, **kwargs)

    def plot_bearing_forces(self, **kwargs):
        """Peak and rms reaction of every bearing [N] against speed."""
        from ..plotting.speed_sweep import plot_bearing_forces

        return plot_bearing_forces(self.dataset, **kwargs)

    def plot_bearing_order_map(self, bearing=None, **kwargs):
        """Order map of a bearing's reaction [N] at the mesh, shaft, cage and ball-pass orders against speed."""
        from ..plotting.speed_sweep import plot_bearing_order_map

        return plot_bearing_order_map(self.dataset, bearing=bearing, **kwargs)


def _check(rpm, points, torque, directions) -> tuple[float, float]:
    problems = []
    try:
        a, b = (float(v) for v in rpm)
    except (TypeError, ValueError):
        raise ConfigError([f"rpm = {rpm!r}: give (first, last) input shaft speeds in rpm"], "speed sweep") from None
    if not (math.isfinite(a) and math.isfinite(b) and 0.0 < a < b):
        problems.append(f"rpm = ({a:g}, {b:g}): need 0 < first < last, both finite (input shaft speed in rpm; "
                        "a range that crosses zero reverses the rotation, which the model does not describe)")
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or not 2 <= points <= 100000:
        problems.append(f"points = {points!r}: must be an integer from 2 to 100000")
    if torque is not None and not (isinstance(torque, (int, float, np.number)) and math.isfinite(torque)
                                   and torque > 0.0):
        problems.append(f"torque = {torque!r}: the input torque must be a finite number > 0 N m (zero unloads the "
                        "mesh, a negative torque reverses it onto the back flanks); to drive the train the other "
                        "way round give a positive torque and swap load.input_stations and load.output_stations")
    if not directions or any(d not in ("up", "down") for d in directions) or len(set(directions)) < len(directions):
        problems.append(f"directions = {directions!r}: give 'up' and/or 'down', each once")
    if problems:
        raise ConfigError(problems, "speed sweep")
    return a, b


def _check_steps(build, values: np.ndarray, spp: int) -> None:
    """Refuse before any work a step count below what RK4 needs at either end of the speed range (the lowest
    speed has the longest mesh period: it needs the most steps per period), naming the speed, the setting and the
    number needed (the rule of :func:`herringbone.systems.stepping.check_steps_per_period`)."""
    from ..systems.stepping import steps_needed as needed_for, train_max_rate

    for v in (values[0], values[-1]):
        spec = build(np.array([v])).specs[0]
        need = needed_for(train_max_rate(spec), 2.0 * math.pi / spec.omega)
        if spp < need:
            raise ConfigError([f"rpm = ({values[0]:g}, {values[-1]:g}): at {v:g} rpm the train's fastest linearised "
                               f"mode needs {need} RK4 steps per mesh period and steps_per_period "
                               f"(integration.steps_per_period) is {spp}; raise it to at least {need} (a multiple of "
                               f"samples_per_period), or start the range at {v * need / spp:.6g} rpm or above"],
                              "speed sweep")


def _iso(run, spec, meshes: list[str], rpm: np.ndarray, accuracy: GearAccuracy | None,
         application_factor: float = 1.0) -> tuple[dict, dict]:
    """ISO 6336-1 method B K_v of every mesh at input speeds ``rpm``: variables (rpm, mesh) and (mesh), and the
    dataset attributes that record the accuracy, material and K_A used. A planetary stage's meshes carry no ISO
    gear geometry (they are given by base radii and stiffnesses): no ISO variables, the reason in the attributes."""
    stage_note = {"iso_not_computed": "a planetary stage's meshes are given by base radii and mesh stiffnesses, "
                                      "without the ISO 6336 gear geometry method B needs"}
    parallel = [m for m in meshes if not isinstance(spec.info["meshes"][m], tuple)]  # a stage's meshes: tuples
    if not parallel:
        return {}, stage_note
    if len(parallel) < len(meshes):  # a stage beside shafts: ISO K_v of the parallel-axis meshes, NaN on the stage's
        data, attrs = _iso(run, spec, parallel, rpm, accuracy, application_factor)
        at = [meshes.index(m) for m in parallel]
        for name, (dims, values, va) in data.items():
            ax = dims.index("mesh")
            shape = list(values.shape)
            shape[ax] = len(meshes)
            full = (np.full(shape, "", dtype=values.dtype) if values.dtype.kind == "U" else
                    np.full(shape, -1, dtype=values.dtype) if values.dtype.kind == "i" else np.full(shape, np.nan))
            np.moveaxis(full, ax, 0)[at] = np.moveaxis(values, ax, 0)
            data[name] = (dims, full, va)
        return data, {**attrs, "iso_not_computed": stage_note["iso_not_computed"] + " (NaN, -1 or '' on those meshes)"}
    speed = spec.info["shaft_speed"]
    shaft_of = run.train.station_shaft()
    t_in = spec.info.get("input_torque")
    acc = accuracy or GearAccuracy()
    res, n_e1 = [], []
    for name in meshes:
        rec = spec.info["meshes"][name]
        s_d = speed[shaft_of[run.train.gear(rec.spec.driver[0]).station]]
        j = spec.info["gear_inertia"]
        f_t = t_in / s_d / rec.geometry.r1  # total over the helices (the power through the driving shaft)
        res.append(iso_dynamic_factor_sweep(rec.geometry, rec.iso, inertia_pinion=j[rec.spec.driver[0]],
                                            inertia_gear=j[rec.spec.driven[0]], tangential_load=f_t,
                                            pinion_speeds=rpm * s_d * math.pi / 30.0, helices=rec.spec.n_helices,
                                            accuracy=acc, application_factor=application_factor))
        n_e1.append(res[-1].n_E1_rpm / s_d)
    dims = ("rpm", "mesh")

    def per_mesh(field):
        return np.array([getattr(r, field) for r in res], dtype=float)

    data = {
        "iso_kv": (dims, np.stack([r.K_v for r in res], axis=1),
                   {"long_name": "ISO 6336-1:2019 method B dynamic factor K_v as applied (>= 1, 6.3; low loaded "
                                 "pairs: <= 2 outside the main resonance and NaN inside it where Method A is "
                                 "required, 6.2.6)", "units": "1"}),
        "iso_kv_formula": (dims, np.stack([r.K_v_formula for r in res], axis=1),
                           {"long_name": "ISO 6336-1:2019 method B K_v of Formulae (13), (20)-(22), before the "
                                         "limits of 6.3 and 6.2.6", "units": "1"}),
        "iso_method_a_required": (dims, np.stack([r.method_a_required for r in res], axis=1).astype(np.int8),
                                  {"long_name": "1 where ISO 6336-1:2019 6.2.6 gives no method B value (low loaded "
                                                "pair in its main resonance with K_v > 2): Method A"}),
        "iso_speed_parameter": (dims, np.stack([r.speed_parameter for r in res], axis=1),
                                {"long_name": "ISO (v z1/100) sqrt(u^2/(1+u^2)); method B is not recommended below "
                                              "3 m/s (ISO 6336-1:2019 6.4.2)", "units": "m/s"}),
        "iso_resonance_ratio": (dims, np.stack([r.N for r in res], axis=1),
                                {"long_name": "ISO resonance ratio N = n1/n_E1", "units": "1"}),
        "iso_range": (dims, np.stack([r.range for r in res], axis=1).astype(str),
                      {"long_name": "ISO speed range: subcritical, main_resonance, intermediate or supercritical"}),
        "iso_n_E1": (("mesh",), np.array(n_e1), {"long_name": "ISO resonance speed n_E1 as input shaft speed",
                                                 "units": "rpm"}),
        "iso_N_S": (("mesh",), per_mesh("N_S"), {"long_name": "ISO lower limit N_S of the main resonance range",
                                                 "units": "1"}),
        "iso_line_load": (("mesh",), per_mesh("line_load") * 1e-3,
                          {"long_name": "ISO specific load (F_t K_A)/b (b of both helices)", "units": "N/mm"}),
        "iso_low_load": (("mesh",), np.array([r.low_load for r in res], dtype=np.int8),
                         {"long_name": "1 for a low loaded pair, (F_t K_A)/b < 100 N/mm (ISO 6336-1:2019 6.2.6)"}),
        "iso_f_pb": (("mesh",), per_mesh("f_pb") * 1e6, {"long_name": "base pitch deviation f_pb used", "units": "um"}),
        "iso_f_falpha": (("mesh",), per_mesh("f_falpha") * 1e6,
                         {"long_name": "profile form deviation f_falpha used", "units": "um"}),
        "iso_C_a": (("mesh",), per_mesh("C_a") * 1e6,
                    {"long_name": "tip relief C_a used (C_ay of running-in when none is given)", "units": "um"}),
    }
    given = {"base_pitch_deviation": "iso_f_pb_given_um", "profile_form_deviation": "iso_f_falpha_given_um",
             "tip_relief": "iso_tip_relief_given_um"}
    attrs = {"iso_standard": "ISO 6336-1:2019 method B (6.5), limits of 6.3 and 6.2.6; tolerances ISO 1328-1:2013",
             "iso_accuracy_grade": int(acc.accuracy_grade), "iso_material": acc.material,
             "iso_sigma_h_lim_MPa": acc.sigma_h_lim * 1e-6, "iso_application_factor": float(application_factor),
             "iso_running_in": int(not (acc.running_in_pitch == 0.0 and acc.running_in_profile == 0.0)),
             **{key: ("from the accuracy grade" if getattr(acc, f) is None and f != "tip_relief" else
                      "C_ay of running-in" if getattr(acc, f) is None else getattr(acc, f) * 1e6)
                for f, key in given.items()}}
    return data, attrs


def _variables(runs, spec, eq, helices, groups, bearings, shafts) -> dict:
    """The engineering variables of the sweeps ``runs`` (one per direction) in SI; ``eq`` the static
    equilibrium of ``spec`` (the model has no speed-dependent terms: one for every speed)."""
    sc = spec.scales
    f_static = np.asarray(eq.outputs[helical_mesh.FAMILY]["mesh_force"], dtype=float) * sc.force
    f_static_mesh = np.array([f_static[idx].sum() for idx in groups.values()])

    def stack(keys, stat, scale=1.0):  # (direction, rpm, element)
        return np.stack([np.stack([r.stats[k][stat] for k in keys], axis=1) for r in runs]) * scale

    hd, md, bd = ("direction", "rpm", "helix"), ("direction", "rpm", "mesh"), ("direction", "rpm", "bearing")
    um = sc.length * 1e6
    data = {"static_force_helix": (("helix",), f_static, {"long_name": "static mesh force", "units": "N"}),
            "static_force_mesh": (("mesh",), f_static_mesh, {"long_name": "static mesh force", "units": "N"})}
    for suffix, dims, fk, tk, static, keys in (
            ("helix", hd, "force", "te", f_static, helices), ("mesh", md, "mforce", "mte", f_static_mesh, groups)):
        fkeys, tkeys = [f"{fk}.{x}" for x in keys], [f"{tk}.{x}" for x in keys]
        for k in ("max", "min", "mean", "rms"):
            data[f"force_{k}_{suffix}"] = (dims, stack(fkeys, k, sc.force),
                                           {"long_name": f"{k} of the dynamic mesh force"
                                                         f"{' (about the mean)' if k == 'rms' else ''}", "units": "N"})
        with np.errstate(invalid="ignore", divide="ignore"):
            data[f"kv_{suffix}"] = (dims, data[f"force_max_{suffix}"][1] / static[None, None, :],
                                    {"long_name": "dynamic factor K_v: peak dynamic / static mesh force",
                                     "units": "1"})
        data[f"dte_pp_{suffix}"] = (dims, (stack(tkeys, "max") - stack(tkeys, "min")) * um,
                                    {"long_name": "dynamic transmission error, peak to peak", "units": "um"})
        data[f"dte_rms_{suffix}"] = (dims, stack(tkeys, "rms", um),
                                     {"long_name": "dynamic transmission error, rms about its mean", "units": "um"})
        data[f"dte_mean_{suffix}"] = (dims, stack(tkeys, "mean", um),
                                      {"long_name": "dynamic transmission error, mean", "units": "um"})
    data["separation_fraction"] = (hd, stack([f"sep.{h}" for h in helices], "mean"),
                                   {"long_name": "fraction of the time with the teeth apart (|delta| <= b)",
                                    "units": "1"})
    data["backside_fraction"] = (hd, stack([f"back.{h}" for h in helices], "mean"),
                                 {"long_name": "fraction of the time in back-side contact (delta < -b)", "units": "1"})
    share = np.full_like(data["force_mean_helix"][1], np.nan)
    for m, idx in enumerate(groups.values()):
        with np.errstate(invalid="ignore", divide="ignore"):
            share[:, :, idx] = data["force_mean_helix"][1][:, :, idx] / data["force_mean_mesh"][1][:, :, m:m + 1]
    data["load_share"] = (hd, share, {"long_name": "mean force of the helix over the mean force of its mesh",
                                      "units": "1"})
    planets = planet_paths(spec, list(groups))
    if planets is not None:
        pd = ("direction", "rpm", "planet", "path")
        for var, stat, what in (("planet_load_share", "mean", "mean"), ("planet_load_share_peak", "max", "peak")):
            f = data[f"force_{stat}_mesh"][1]
            data[var] = (pd, np.stack([load_sharing_factor(f, pos) for pos in planets[1].values()], axis=-1),
                         {"long_name": f"load-sharing factor of each planet in each mesh path from the {what} "
                                       "mesh forces: N F_n / sum F (1: equal sharing)", "units": "1"})
    if bearings:
        bkeys = [f"bforce.{b}" for _, _, b in bearings]
        mean, std = stack(bkeys, "mean", sc.force), stack(bkeys, "rms", sc.force)
        data["bearing_force_max"] = (bd, stack(bkeys, "max", sc.force),
                                     {"long_name": "peak radial bearing reaction |F|", "units": "N"})
        data["bearing_force_rms"] = (bd, np.sqrt(mean**2 + std**2),
                                     {"long_name": "root mean square of the radial bearing reaction |F|", "units": "N"})
        data["bearing_force_mean"] = (bd, mean, {"long_name": "mean radial bearing reaction |F|", "units": "N"})
        data["bearing_loaded_fraction"] = (bd, stack([f"loaded.{b}" for _, _, b in bearings], "mean"),
                                           {"long_name": "time mean of the loaded rolling elements over Z "
                                                         "(NaN without rolling elements)", "units": "1"})
    data["dte_order_amplitude"] = (("direction", "rpm", "mesh", "order"), _order_amplitudes(stack, groups) * um,
                                   {"long_name": "amplitude of the dynamic transmission error at mesh order k",
                                    "units": "um"})
    if shafts:
        sd = ("direction", "rpm", "shaft")
        akeys, zkeys = [f"axial.{x}" for x in shafts], [f"zmean.{x}" for x in shafts]
        fmax, fmin = stack(akeys, "max", sc.force), stack(akeys, "min", sc.force)
        data["axial_force_peak"] = (sd, np.maximum(np.abs(fmax), np.abs(fmin)),
                                    {"long_name": "peak |net axial force of the meshes on the shaft|", "units": "N"})
        data["axial_force_mean"] = (sd, stack(akeys, "mean", sc.force),
                                    {"long_name": "mean net axial force of the meshes on the shaft (+z)",
                                     "units": "N"})
        data["axial_motion_pp"] = (sd, (stack(zkeys, "max") - stack(zkeys, "min")) * um,
                                   {"long_name": "axial motion: peak to peak of the mean z of the shaft's stations",
                                    "units": "um"})
        data["axial_position_mean"] = (sd, stack(zkeys, "mean", um),
                                       {"long_name": "mean of the mean z of the shaft's stations", "units": "um"})
    return data


def _bearing_order_amplitudes(runs, bearings, rates, index, force_scale: float) -> np.ndarray:
    """2 |<(|F| - <|F|>) e^{-i w psi}>| of every bearing at every line, (direction, rpm, bearing, line) [N].

    The mean is removed exactly, <(x - <x>) c> = <x c> - <x><c> (no leakage of the static reaction into a
    line whose cycles in the record are not whole); a line at a whole number of cycles of the record (the
    mesh orders) reads its amplitude exactly, another one to within its own image and the leakage of the
    other components, of order (amplitude) / (pi (cycles between them))."""
    out = np.full((len(runs), len(runs[0].values), len(bearings), len(index)), np.nan)
    for d, r in enumerate(runs):
        for e, (_, _, b) in enumerate(bearings):
            mean = r.stats[f"bforce.{b}"]["mean"]
            amp = [2.0 * np.hypot(r.stats[f"bordc{j}.{b}"]["mean"] - mean * r.stats[f"ordc{j}"]["mean"],
                                  r.stats[f"bords{j}.{b}"]["mean"] - mean * r.stats[f"ords{j}"]["mean"])
                   for j in range(len(rates))]
            out[d, :, e, :] = np.stack(amp, axis=1)[:, index] * force_scale
    return out


def _order_amplitudes(stack, groups) -> np.ndarray:
    """2 |<te e^{i k phi}>| of every mesh at every order of :data:`ORDERS`, (direction, rpm, mesh, order)
    dimensionless: the one-sided amplitude of the mesh-order-k harmonic of the mesh's TE (a discrete
    Fourier coefficient over the recorded samples, uniform in phase over an integer number of reference
    mesh periods: exact for a mesh at the reference frequency, leakage of order 1/recorded periods for a
    mesh at another frequency ratio)."""
    return np.stack([2.0 * np.hypot(stack([f"mte_c{k}.{m}" for m in groups], "mean"),
                                     stack([f"mte_s{k}.{m}" for m in groups], "mean")) for k in ORDERS], axis=-1)


def _reclassify(result, settings: PipelineSettings, keys: list[str], forcing: np.ndarray):
    """The motion classes from the mesh deflections alone (as :func:`~herringbone.results.bifurcation.bifurcation`
    classifies), not from every observable of the sweep; ``forcing`` (N, k) the bearing and other-mesh
    frequencies (:func:`~herringbone.analysis.pipeline.forcing_frequencies`)."""
    valid = result.completed & ~result.diverged if result.completed is not None else ~result.diverged
    motion = classify_points(result.poincare, result.stats, settings, keys=keys, valid=valid, forcing=forcing)
    for i in np.flatnonzero(~valid):
        motion[i] = MotionClass(kind="unresolved", period=None,
                                evidence={"diverged": bool(result.diverged[i]), "computed": bool(valid[i])})
    return dataclasses.replace(result, motion=motion)


def speed_sweep(
    config,
    rpm: tuple[float, float],
    points: int = 200,
    *,
    torque: float | None = None,
    directions: tuple[str, ...] = ("up", "down"),
    transient_periods: int = 300,
    recorded_periods: int = 100,
    steps_per_period: int | None = None,
    samples_per_period: int = 32,
    lanes: int = 1,
    accuracy: GearAccuracy | None = None,
    application_factor: float = 1.0,
    progress: ProgressCallback | None = None,
) -> SpeedSweepResult:
    """Steady-state response of ``config`` at ``points`` input speeds from ``rpm[0]`` to ``rpm[1]``.

    Parameters
    ----------
    config : RunConfig, HerringboneConfig or TrainConfig
    rpm : (float, float)
        First and last input shaft speed [rpm], 0 < first < last.
    points : int
        Speeds, evenly spaced, 2 to 100000.
    torque : float, optional
        Input torque [N m], > 0 (``load.input_torque_Nm``); default the configuration's load.
    directions : tuple of {"up", "down"}
        Sweep directions (continuation: the state is carried from one speed to the next).
    transient_periods, recorded_periods : int
        Mesh periods discarded and recorded at every speed.
    steps_per_period : int, optional
        RK4 steps per mesh period (default the configuration's); a multiple of ``samples_per_period``.
    samples_per_period : int
        Samples per mesh period for the statistics.
    lanes : int
        1 (default): one continuation chain per direction over the whole range, the directions integrated
        together; k > 1 splits each direction into k independently started segments, faster on many cores but
        losing hysteresis at every segment start (each flagged in ``cold_start``;
        :func:`~herringbone.analysis.bifurcation.sweep_directions`).
    accuracy : GearAccuracy, optional
        Deviations and material of the ISO 6336-1 K_v (default ``GearAccuracy()``: grade 6, case hardened);
        :func:`herringbone.model.dynamic_factor.gear_accuracy` builds one from user units.
    application_factor : float
        K_A (>= 1) of the ISO line load (F_t K_A)/b; the model's own K_v is at the given torque.
    progress : callable, optional
        ``progress(done, total)``.

    Returns
    -------
    SpeedSweepResult
        After Ctrl-C once some speeds are finished: those, with ``attrs["interrupted"] = 1``,
        ``attrs["partial"] = 1`` and the variable ``computed``.

    Raises
    ------
    ConfigError
        A speed range that is not positive and increasing, a torque <= 0, a speed outside the range of
        ``excitation.frequency_ratio``, fewer RK4 steps per period than the train's fastest mode needs at
        the lowest speed (naming the speed, the setting and the number needed), or another invalid option
        (each named); all before any integration.
    SimulationDiverged
        If every speed diverged (with the step to try).
    """
    a, b = _check(rpm, points, torque, directions)
    run = as_run_config(config)
    if torque is not None:
        try:
            run = run.with_values({"load.input_torque_Nm": float(torque)})
        except ConfigError as e:
            raise ConfigError([f"torque = {torque!r}: {p}" for p in e.problems], "speed sweep") from None
    values = np.linspace(a, b, points)
    if not np.all(np.diff(values) > 0):
        raise ConfigError([f"rpm = ({a!r}, {b!r}) with points = {points}: the speeds are not distinct in double "
                           "precision; widen the range or use fewer points"], "speed sweep")
    spp = steps_per_period or run.integration.steps_per_period
    if spp % samples_per_period:
        raise ConfigError([f"steps_per_period = {spp}: must be a multiple of samples_per_period = "
                           f"{samples_per_period}"], "speed sweep")
    build = train_builder(run, SPEED)
    try:
        first = build(values[:1]).specs[0]
        build(values[-1:])
    except ConfigError as e:
        raise ConfigError([f"rpm = ({a:g}, {b:g}): {p}" for p in e.problems], "speed sweep") from None
    if first.info.get("input_torque") is None or not first.info["input_torque"] > 0.0:
        raise ConfigError([f"torque: the configuration has no positive input torque "
                           f"({first.info.get('input_torque')!r} N m); give torque > 0"], "speed sweep")
    if isinstance(application_factor, bool) or not (isinstance(application_factor, (int, float, np.number))
                                                    and math.isfinite(application_factor) and application_factor >= 1):
        raise ConfigError([f"application_factor = {application_factor!r}: K_A must be a finite number >= 1 "
                           "(ISO 6336-1:2019 clause 5)"], "speed sweep")
    _check_steps(build, values, spp)
    helices = list(helix_names(first))
    if not helices:
        raise ConfigError(["config: the train has no mesh; a speed sweep reports mesh forces"], "speed sweep")
    groups = mesh_helices(first)
    bearings = _bearings(first)
    shafts = list(_shaft_axial(first))
    lines, per_psi = bearing_order_lines(run, first) if bearings else ([], np.zeros(0))
    rates, line_index = _unique_rates(per_psi)
    observe = functools.partial(speed_observables, order_rates=tuple(rates))
    observables = list(observe(build(values[:1]), np.zeros(1), np.zeros((1, 2 * first.n_dof, 1))))
    res, interrupted = sweep_train(build, values, first, directions=directions, steps_per_period=spp,
                                   transient_periods=transient_periods, recorded_periods=recorded_periods,
                                   samples_per_period=samples_per_period, observables=observables,
                                   classify_on=f"delta.{helices[0]}", lanes=lanes, progress=progress,
                                   observe=observe)  # classified again below on every helix's delta, ddelta
    settings = PipelineSettings(spp, transient_periods, recorded_periods, samples_per_period)
    forcing = forcing_frequencies(build(values))
    runs = [_reclassify(r, settings, [f"{q}.{h}" for q in ("delta", "ddelta") for h in helices], forcing)
            for r in res]
    b_half = np.broadcast_to(first.families[helical_mesh.FAMILY].per_point["b"], (points, len(helices)))
    ds = sweep_dataset(runs, helices, b_half).rename({"value": "rpm"})
    ds = ds.assign_coords(rpm=("rpm", values, {"long_name": "input shaft speed", "units": "rpm"}),
                          mesh=("mesh", list(groups), {"long_name": "mesh (a herringbone mesh: both helices)"}),
                          bearing=("bearing", [n for _, _, n in bearings]),
                          bearing_family=("bearing", [f for f, _, _ in bearings]),
                          shaft=("shaft", shafts, {"long_name": "shaft with an axial degree of freedom"}),
                          order=("order", list(ORDERS), {"long_name": "mesh order", "units": "1"}))
    eq = static_equilibrium(first)
    ds = ds.assign(_variables(runs, first, eq, helices, groups, bearings, shafts))
    planets = planet_paths(first, list(groups))
    if planets is not None:
        ds = ds.assign_coords(planet=("planet", planets[0]), path=("path", list(planets[1])))
    iso_vars, iso_attrs = _iso(run, first, list(groups), values, accuracy, float(application_factor))
    ds = ds.assign(iso_vars)
    sc = first.scales
    if bearings and lines:
        ds = ds.assign_coords(line=("line", [n for n, _, _ in lines]), line_kind=("line", [k for _, k, _ in lines]),
                              line_order=("line", [o for _, _, o in lines],
                                          {"long_name": "order per input shaft revolution", "units": "1"}),
                              line_cycles=("line", per_psi * recorded_periods,
                                           {"long_name": "cycles of the line in the recorded periods (below about 2 "
                                                         "the line is not resolved from its neighbours)",
                                            "units": "1"}))
        ds["bearing_order_amplitude"] = (("direction", "rpm", "bearing", "line"),
                                         _bearing_order_amplitudes(runs, bearings, rates, line_index, sc.force),
                                         {"long_name": "amplitude of the radial bearing reaction |F| at each order "
                                                       "line (order map)", "units": "N"})
    ds.attrs.update({
        "title": "herringbone speed sweep", "train": first.name, "input_torque_Nm": float(first.info["input_torque"]),
        "mesh_frequency_per_rpm_hz": float(sc.omega_m / (2 * math.pi) / a),
        "steps_per_period": spp, "transient_periods": transient_periods, "recorded_periods": recorded_periods,
        "samples_per_period": samples_per_period, "lanes": lanes, "length_scale_m": sc.length,
        "config_toml": run.to_toml(comments=False), "interrupted": int(interrupted), "partial": int(interrupted),
        "directions_requested": ",".join(directions),
        "static_equilibrium": eq.message, **iso_attrs,
    })
    return SpeedSweepResult(ds)
