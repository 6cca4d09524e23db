"""Time-domain simulation of one operating point of a gear train and its labelled result.

:func:`simulate` builds the train (:class:`~herringbone.config.run.RunConfig`, any preset or
file), starts from the static equilibrium, integrates with the compiled RK4 (or DOP853 on the
same compiled right-hand side), and returns a :class:`SimulationResult` wrapping an
:class:`xarray.Dataset` in SI units, every quantity named by element (DOF names, helix and
bearing names as coordinates; units in ``attrs``; the full configuration in
``attrs["config_toml"]``). The variables are listed in :func:`state_dataset`.
"""

from __future__ import annotations

import json
import logging
import math
import tomllib

import numpy as np
import xarray as xr

from .base import DatasetResult
from .planetary import load_sharing_factor, planet_paths
from ..config.run import RunConfig, as_run_config
from ..errors import ConfigError, SimulationDiverged
from ..integrate.fixed_step import ProgressCallback, Trajectory, integrate_dop853, integrate_rk4
from ..model.elements import helical_mesh
from ..model.spec import DynamicsSpec, reported_bearings
from ..systems.train_batch import train_batch
from ..systems.train_statics import TrainEquilibrium, static_equilibrium

__all__ = ["SimulationResult", "simulate", "state_dataset", "divergence_message", "steps_needed",
           "suggested_steps_advice", "max_steps_per_period"]

log = logging.getLogger(__name__)


def _dof_units(spec: DynamicsSpec) -> list[str]:
    return ["rad" if name.endswith(".theta") else "m" for name in spec.dof_names]


def _mesh_variables(spec: DynamicsSpec, psi, q, v, outputs) -> dict:
    """The per-helix variables (time, helix) in SI and the paper's dimensionless pair."""
    blk = spec.families.get(helical_mesh.FAMILY)
    if blk is None:
        return {}
    sc = spec.scales
    mesh = outputs[helical_mesh.FAMILY]
    _, rate = helical_mesh.dynamic_deflections(blk, psi, q, v, spec.omega)
    delta = mesh["mesh_deflection"]
    dims = ("time", "helix")
    return {
        "mesh_deflection": (dims, delta.T * sc.length,
                            {"long_name": "mesh deflection delta = G q - e0 - e(t) of each helix", "units": "m"}),
        "mesh_velocity": (dims, rate.T * sc.length * sc.omega_n,
                          {"long_name": "mesh deflection rate d delta/dt", "units": "m/s"}),
        "mesh_deflection_nd": (dims, delta.T,
                               {"long_name": "dimensionless mesh deflection x_n = delta/L", "units": "1"}),
        "mesh_velocity_nd": (dims, rate.T, {"long_name": "dimensionless mesh velocity dx_n/dtau", "units": "1"}),
        "mesh_force": (dims, mesh["mesh_force"].T * sc.force,
                       {"long_name": "dynamic mesh force F = k(t) g(delta) + c d delta/dt of each helix "
                                     "(elastic plus damping; positive pushes the teeth apart)", "units": "N"}),
        "mesh_stiffness": (dims, helical_mesh.stiffness(blk, psi).T * sc.k_ref,
                           {"long_name": "time-varying mesh stiffness k(t) of each helix", "units": "N/m"}),
        "dynamic_te": (dims, mesh["dynamic_te"].T * sc.length,
                       {"long_name": "dynamic transmission error G q: displacement of the driver relative to the "
                                     "driven gear along the helix's normal (delta + e0 + e(t))", "units": "m"}),
    }


def mesh_helices(spec: DynamicsSpec) -> dict[str, list[int]]:
    """Mesh name -> positions of its helices in the helical-mesh block (one, or two for a herringbone mesh)."""
    blk = spec.families.get(helical_mesh.FAMILY)
    names = list(blk.names) if blk is not None else []
    return {m: [k for k, h in enumerate(names) if h == m or h.rsplit(".", 1)[0] == m]
            for m in spec.info.get("meshes", {})}


def _per_mesh_variables(spec: DynamicsSpec, data: dict) -> tuple[dict, list[str]]:
    """``mesh_total_force`` and ``mesh_te`` (time, mesh), and the helices' ``load_share`` (time, helix)."""
    if "mesh_force" not in data:
        return {}, []
    groups = mesh_helices(spec)
    force, te = data["mesh_force"][1], data["dynamic_te"][1]  # (time, helix)
    total = np.stack([force[:, idx].sum(axis=1) for idx in groups.values()], axis=1)
    mean_te = np.stack([te[:, idx].mean(axis=1) for idx in groups.values()], axis=1)
    share = np.full_like(force, np.nan)
    for m, idx in enumerate(groups.values()):
        with np.errstate(invalid="ignore", divide="ignore"):
            share[:, idx] = np.where(total[:, m:m + 1] != 0.0, force[:, idx] / total[:, m:m + 1], np.nan)
    return {
        "mesh_total_force": (("time", "mesh"), total,
                             {"long_name": "normal force of each mesh: the sum over its helices", "units": "N"}),
        "mesh_te": (("time", "mesh"), mean_te,
                    {"long_name": "dynamic transmission error of each mesh: the mean of its helices' G q (the "
                                  "axial parts of a herringbone pair's two helices cancel)", "units": "m"}),
        "load_share": (("time", "helix"), share,
                       {"long_name": "share of its mesh's normal force that each helix carries (NaN where the "
                                     "mesh carries none)", "units": "1"}),
    }, list(groups)


def _bearing_variables(spec: DynamicsSpec, outputs) -> tuple[dict, list[str], list[str]]:
    """``bearing_force`` (time, bearing, component) of every family reporting one, and the bearing names."""
    forces, names, kinds = [], [], []
    for fam, out in outputs.items():
        if "bearing_force" in out:
            forces.append(out["bearing_force"])
            reported = reported_bearings(spec, fam, out)
            names.extend(reported)
            kinds.extend([fam] * len(reported))
    if not forces:
        return {}, [], []
    f = np.concatenate(forces, axis=0)  # (n_brg, 2, N)
    return {"bearing_force": (("time", "bearing", "component"), np.moveaxis(f, -1, 0) * spec.scales.force,
                              {"long_name": "bearing reaction: the force the shaft node exerts on the bearing "
                                            "(minus the force on the node)", "units": "N"})}, names, kinds


def state_dataset(spec: DynamicsSpec, psi: np.ndarray, y: np.ndarray) -> xr.Dataset:
    """Labelled physical quantities of recorded dimensionless states of a train.

    Parameters
    ----------
    spec : DynamicsSpec
    psi : ndarray (N,)
        Reference-mesh phases of the records.
    y : ndarray (N, 2 n_dof)
        Dimensionless states (q, dq/dtau).

    Returns
    -------
    xarray.Dataset
        Coordinates ``time`` [s], ``tau`` (omega_n t), ``dof`` (the spec's DOF names, e.g. ``g1.x``,
        ``nA1.y``, ``g1.theta``) with ``dof_units``, ``helix`` (helix names, e.g. ``main.1``),
        ``bearing`` (bearing names, with ``bearing_family``) and ``component`` (x, y). Variables:

        * ``q`` (time, dof) [m or rad], ``qdot`` (time, dof) [m/s or rad/s]: DOF displacements and rates;
        * ``mesh_deflection`` [m], ``mesh_velocity`` [m/s], ``mesh_force`` [N], ``mesh_stiffness`` [N/m],
          ``dynamic_te`` [m], and the dimensionless ``mesh_deflection_nd``, ``mesh_velocity_nd``,
          each (time, helix);
        * ``mesh_total_force`` [N] and ``mesh_te`` [m] (time, mesh): the sum of a mesh's helix forces and the
          mean of their dynamic TE (coordinate ``mesh``: mesh names); ``load_share`` (time, helix): each
          helix's share of its mesh's force;
        * ``bearing_force`` (time, bearing, component) [N].
    """
    y = np.asarray(y, dtype=float).reshape(-1, 2 * spec.n_dof)
    psi = np.asarray(psi, dtype=float)
    n = spec.n_dof
    q, v = y[:, :n].T, y[:, n:].T  # (n_dof, N)
    sc = spec.scales
    outputs = spec.observe_dynamic(psi, q, v)
    tau = psi / spec.omega
    data = {
        "q": (("time", "dof"), spec.to_si(q).T,
              {"long_name": "DOF displacements", "units": "m or rad (see dof_units)"}),
        "qdot": (("time", "dof"), spec.to_si(v).T * sc.omega_n,
                 {"long_name": "DOF velocities", "units": "m/s or rad/s (see dof_units)"}),
        **_mesh_variables(spec, psi, q, v, outputs),
    }
    per_mesh, mesh_names = _per_mesh_variables(spec, data)
    data.update(per_mesh)
    planets = planet_paths(spec, mesh_names)
    if planets is not None and "mesh_total_force" in data:
        data["planet_load_share"] = (("time", "planet", "path"), np.stack(
            [load_sharing_factor(data["mesh_total_force"][1], pos) for pos in planets[1].values()], axis=-1),
            {"long_name": "load-sharing factor of each planet in each mesh path: N F_n / sum F (1: equal "
                          "sharing)", "units": "1"})
    brg, names, kinds = _bearing_variables(spec, outputs)
    data.update(brg)
    mesh = spec.families.get(helical_mesh.FAMILY)
    coords = {
        "time": ("time", tau / sc.omega_n, {"units": "s", "long_name": "time"}),
        "tau": ("time", tau, {"units": "1", "long_name": "dimensionless time omega_n t"}),
        "dof": ("dof", list(spec.dof_names)),
        "dof_units": ("dof", _dof_units(spec)),
        "helix": ("helix", list(mesh.names) if mesh is not None else [],
                  {"long_name": "helix (mesh.k: helix k of a herringbone mesh)"}),
        "mesh": ("mesh", mesh_names, {"long_name": "mesh (a herringbone mesh: its two helices together)"}),
        "bearing": ("bearing", names),
        "bearing_family": ("bearing", kinds),
        "component": ("component", ["x", "y"]),
    }
    if "planet_load_share" in data:
        coords.update(planet=("planet", planets[0]), path=("path", list(planets[1]),
                                                           {"long_name": "the planets' mesh path: sun-planet or "
                                                                         "ring-planet meshes"}))
    return xr.Dataset(data_vars=data, coords=coords)


def divergence_message(spec: DynamicsSpec, trajectory: Trajectory, steps_per_period: int,
                       equilibrium: TrainEquilibrium | None = None) -> tuple[str, float, int]:
    """A user-facing explanation of a divergence: when, the likely cause, and the step to try.

    Returns
    -------
    message : str
    time : float
        Physical time of the divergence [s].
    period : int
        Excitation period (1-based) in which it happened.
    """
    step = int(trajectory.diverged_at.max())
    period = step // steps_per_period + 1
    omega_n = spec.scales.omega_n
    t = (step + 1) * 2 * math.pi / (steps_per_period * spec.omega) / omega_n
    rate, needed = steps_needed(spec, equilibrium)
    msg = (
        f"the simulation diverged at t = {t:.6g} s (excitation period {period}, tau = {t * omega_n:.6g}): "
        "the state became non-finite or grew without bound. "
        f"Likely cause: the RK4 step is too large for the fastest mode (|lambda|_max = {rate:.3g} omega_n "
        f"needs at least {needed:.0f} steps per period at omega_e = {spec.omega:.3g}, {steps_per_period} were used), "
        "or a configuration without a load path (e.g. a bearing far out of contact). "
        + suggested_steps_advice(steps_per_period, needed)
    )
    return msg, t, period


def steps_needed(spec: DynamicsSpec, equilibrium: TrainEquilibrium | None = None) -> tuple[float, float]:
    """The fastest linearised rate ``|lambda|_max`` (per unit tau) and the RK4 steps per period it needs.

    From :mod:`herringbone.systems.stepping` (the same rule that ``config check`` applies);
    both NaN if the linearisation fails (the explanation of a failure must not fail itself).
    """
    from ..systems.stepping import steps_needed as _needed, train_max_rate

    try:
        rate = train_max_rate(spec, equilibrium)
    except Exception:  # noqa: BLE001 - see the docstring
        return float("nan"), float("nan")
    if not math.isfinite(rate):
        return rate, float("inf")
    return rate, float(_needed(rate, 2.0 * math.pi / spec.omega))


def max_steps_per_period() -> int:
    """The largest ``integration.steps_per_period`` the configuration schema allows."""
    from ..config.schema import IntegrationConfig

    for m in IntegrationConfig.model_fields["steps_per_period"].metadata:
        if getattr(m, "le", None) is not None:
            return int(m.le)
    return 2**31 - 1  # pragma: no cover - the schema states a bound


def suggested_steps_advice(steps_per_period: int, needed: float) -> str:
    """The fix to suggest after a divergence: a power of two of steps per period, never above the schema's maximum.

    Parameters
    ----------
    steps_per_period : int
        Steps used by the run that diverged.
    needed : float
        Steps per period the fastest mode needs for RK4 stability (NaN if unknown, inf if
        the linearised model is not finite).
    """
    top = max_steps_per_period()
    want = 2 * steps_per_period if math.isnan(needed) else max(2 * steps_per_period, needed)
    if want > top:
        return (f"No step count within the allowed maximum (integration.steps_per_period <= {top}) is enough: "
                "check the configuration for an unphysical value (a stiffness far too large or a mass far too "
                "small for the rest of the model).")
    suggest = min(2 ** math.ceil(math.log2(want)), top)
    return f"Suggested fix: set integration.steps_per_period = {suggest}."


class SimulationResult(DatasetResult):
    """Result of :func:`simulate`: a labelled dataset and plot methods.

    Attributes
    ----------
    dataset : xarray.Dataset
        Time histories in SI by element (see :func:`state_dataset`), plus ``q_static`` (dof) [m or rad]
        and ``state_final`` (state) (dimensionless).
    success : bool
    message : str
    """

    @property
    def success(self) -> bool:
        return bool(self.dataset.attrs.get("success", 0))

    @property
    def message(self) -> str:
        return str(self.dataset.attrs.get("message", ""))

    @property
    def partial(self) -> bool:
        """The run was interrupted: the dataset holds the records finished before (``attrs["periods_done"]``)."""
        return bool(self.dataset.attrs.get("partial", 0))

    @property
    def interrupted(self) -> bool:
        """The run was stopped by Ctrl-C (KeyboardInterrupt), possibly after its last period."""
        return bool(self.dataset.attrs.get("interrupted", 0))

    @property
    def config(self) -> RunConfig:
        """The configuration that was run (in its source format: flat or train)."""
        data = tomllib.loads(self.dataset.attrs["config_toml"])
        if self.dataset.attrs.get("config_format", "flat") == "train":
            from ..config.train import parse_train

            return RunConfig(parse_train(data, "result attrs config_toml"))
        from ..config import parse_config

        return RunConfig.from_flat(parse_config(data))

    def __repr__(self) -> str:
        ds = self.dataset
        span = (f"t = {float(ds.time[0]):.4g}..{float(ds.time[-1]):.4g} s" if ds.sizes["time"] else "no records")
        return (f"<SimulationResult {ds.attrs.get('train', '')}: {ds.sizes['time']} records, {span}, "
                f"omega_e = {ds.attrs['frequency_ratio']:.4g}, success={self.success}: {self.message}>")

    # plotting: thin conveniences over herringbone.plotting (imported on use)
    def plot_mesh_response(self, **kwargs):
        """Deflection and velocity of every helix (as the paper's Figs. 9-13)."""
        from ..plotting.time_history import plot_mesh_response

        return plot_mesh_response(self.dataset, **kwargs)

    def plot_mesh_force(self, **kwargs):
        """Dynamic mesh force of every helix."""
        from ..plotting.time_history import plot_mesh_force

        return plot_mesh_force(self.dataset, **kwargs)

    def plot_bearing_forces(self, **kwargs):
        """Reaction forces of every bearing."""
        from ..plotting.time_history import plot_bearing_forces

        return plot_bearing_forces(self.dataset, **kwargs)

    def orbit_bodies(self) -> list[str]:
        """The bodies with both lateral DOFs (x, y): a planetary stage's sun, ring, carrier (those not held) and
        planets, or a train's stations."""
        names = [str(d) for d in self.dataset.dof.values]
        bodies = [d[:-2] for d in names if d.endswith(".x")]
        return [b for b in bodies if f"{b}.y" in names]

    def orbits(self, bodies=None) -> xr.DataArray:
        """Centre orbits (body, time, component) [m] of ``bodies`` (default :meth:`orbit_bodies`; a planetary
        stage's central members first): the recorded x and y of each body, in the carrier frame for a stage.

        Raises
        ------
        ConfigError
            A body without both x and y (grounded, or not in the train), naming the bodies that have them.
        """
        have = self.orbit_bodies()
        if bodies is None:
            central = [b for b in have if b.rsplit(".", 1)[-1] in ("sun", "ring", "carrier")]
            bodies = central or have
        bodies = [bodies] if isinstance(bodies, str) else list(bodies)
        bad = [b for b in bodies if b not in have]
        if bad:
            raise ConfigError([f"orbits of {', '.join(map(repr, bad))}: no x and y DOFs (grounded or not a body); "
                               f"bodies with both: {', '.join(have) or 'none'}"], "orbits")
        q = self.dataset.q
        out = xr.concat([xr.concat([q.sel(dof=f"{b}.{c}", drop=True) for c in ("x", "y")], dim="component")
                         for b in bodies], dim="body")
        frame = "carrier frame" if any(b.rsplit(".", 1)[-1] in ("sun", "ring", "carrier") for b in bodies) else "fixed"
        return out.assign_coords(body=bodies, component=["x", "y"]).transpose("body", "time", "component").assign_attrs(
            units="m", long_name="centre displacement", frame=frame)

    def plot_orbits(self, bodies=None, **kwargs):
        """x-y orbits of the bodies' centres (:func:`herringbone.plotting.time_history.plot_orbits`)."""
        from ..plotting.time_history import plot_orbits

        return plot_orbits(self.orbits(bodies), ds=self.dataset, **kwargs)

    # order analysis (herringbone.analysis.orders)
    def order_reference(self, mesh_harmonics: int = 3):
        """Input shaft frequency, mesh period, order lines (:func:`~herringbone.results.campbell.order_lines`,
        ``mesh_harmonics`` per mesh) and excitation orders of the simulated train (an ``OrderReference``)."""
        from ..analysis.orders import train_order_reference
        from .campbell import order_lines

        if isinstance(mesh_harmonics, bool) or not (isinstance(mesh_harmonics, int) and 1 <= mesh_harmonics <= 20):
            raise ConfigError([f"mesh_harmonics = {mesh_harmonics!r}: must be an integer from 1 to 20"],
                              "order spectrum")
        run = self.config
        spec = run.spec()
        lines = order_lines(run, spec, mesh_harmonics)
        return train_order_reference(spec, lines, frozen_cage=run.train.cage == "frozen")

    def order_spectrum(self, variable: str = "mesh_te", element=None, *, window: str | None = "auto",
                       whole: str = "mesh", mesh_harmonics: int = 3) -> xr.Dataset:
        """Amplitude spectrum of a recorded variable in Hz and in orders of the input shaft, with the order lines.

        ``variable``: ``mesh_te``, ``dynamic_te``, ``mesh_force``, ``mesh_total_force``, ``bearing_force``
        (its x and y components), ``bearing_force_magnitude`` (the radial reaction |F| [N] of every bearing,
        the quantity of the speed sweep's bearing order map) or any other time history of the dataset;
        ``element``: a name (or names) along its element dimension. Window and record cut:
        :func:`herringbone.analysis.orders.order_spectrum`, which returns the dataset.
        """
        from ..analysis.orders import order_spectrum

        ds = self.dataset
        if "bearing_force" in ds and "bearing_force_magnitude" not in ds:
            f = ds.bearing_force
            ds = ds.assign(bearing_force_magnitude=np.hypot(f.sel(component="x"), f.sel(component="y")).assign_attrs(
                long_name="radial bearing reaction |F|", units=f.attrs.get("units", "N")))
        return order_spectrum(ds, variable, self.order_reference(mesh_harmonics), element=element,
                              window=window, whole=whole)

    def plot_order_spectrum(self, variable: str = "mesh_te", element=None, *, window: str | None = "auto",
                            whole: str = "mesh", mesh_harmonics: int = 3, **kwargs):
        """The order spectrum with its lines labelled (:func:`herringbone.plotting.orders.plot_order_spectrum`)."""
        from ..plotting.orders import plot_order_spectrum

        return plot_order_spectrum(self.order_spectrum(variable, element, window=window, whole=whole,
                                                       mesh_harmonics=mesh_harmonics), **kwargs)


def _initial_state(start, eq: TrainEquilibrium, n_state: int) -> np.ndarray:
    if isinstance(start, str):
        if start == "static":
            if not eq.success:
                log.warning("static equilibrium: %s; starting from its last iterate", eq.message)
            return eq.state
        if start == "zero":
            return np.zeros(n_state)
        raise ConfigError([f"initial_state = {start!r} must be 'static', 'zero' or a state array of shape "
                           f"({n_state},)"], "simulation settings")
    y0 = np.asarray(start, dtype=float)
    if y0.size != n_state:
        raise ConfigError([f"initial_state: an array of shape {y0.shape}; this train needs shape ({n_state},) "
                           "(dimensionless q then dq/dtau)"], "simulation settings")
    return y0.reshape(n_state)


def _summary(run: RunConfig, spec: DynamicsSpec) -> dict:
    sc = spec.scales
    return {
        "train": run.name, "n_dof": spec.n_dof, "k_ref_N_per_m": sc.k_ref, "m_e_kg": sc.m_e,
        "omega_n_rad_s": sc.omega_n, "f_n_hz": sc.omega_n / (2 * math.pi), "frequency_ratio": spec.omega,
        "mesh_frequency_hz": sc.omega_m / (2 * math.pi), "input_torque_Nm": spec.info.get("input_torque"),
        "output_torque_Nm": spec.info.get("output_torque"),
    }


def simulate(
    config,
    *,
    method: str | None = None,
    steps_per_period: int | None = None,
    transient_periods: int | None = None,
    recorded_periods: int | None = None,
    record_every: int | None = None,
    initial_state: str | np.ndarray | None = None,
    progress: ProgressCallback | None = None,
) -> SimulationResult:
    """Integrate one operating point of a gear train.

    Parameters
    ----------
    config : RunConfig, HerringboneConfig or TrainConfig
        The train (:func:`herringbone.config.run.as_run_config`): the flat ``paper`` format or any
        train (presets ``floating-pinion``, ``single-helical``, ``two-stage``, or a file). Integration
        settings default to ``config.integration``.
    method : {"rk4", "dop853"}, optional
    steps_per_period, transient_periods, recorded_periods, record_every : int, optional
        Override the configuration's integration settings.
    initial_state : {"static", "zero"} or ndarray (2 n_dof,), optional
        Static equilibrium (default), q = 0, or an explicit dimensionless state (q, dq/dtau).
    progress : callable, optional
        ``progress(done_periods, total_periods)``.

    Returns
    -------
    SimulationResult
        Its dataset (:func:`state_dataset`): ``q``, ``qdot`` by ``dof``; ``mesh_deflection``,
        ``mesh_force``, ``dynamic_te`` (and ``mesh_velocity``, ``mesh_stiffness``, the dimensionless
        ``mesh_deflection_nd``, ``mesh_velocity_nd``) by ``helix``; ``bearing_force`` by ``bearing``
        and ``component``; ``q_static`` and ``state_final``. After Ctrl-C (KeyboardInterrupt) it holds
        the records finished before it, with ``attrs["interrupted"] = 1``, ``attrs["partial"] = 1``
        (fewer periods than requested) and ``attrs["periods_done"]``; interrupted in the transient, it
        holds no records, only ``state_final``.

    Raises
    ------
    SimulationDiverged
        With the time of divergence, the likely cause and a suggested step.
    ConfigError
        For an unknown method or initial state, or a ``record_every`` that does not divide the step count.
    """
    run = as_run_config(config)
    ic = run.integration
    method = method or ic.method
    spp = steps_per_period or ic.steps_per_period
    n_tr = ic.transient_periods if transient_periods is None else transient_periods
    n_rec = ic.recorded_periods if recorded_periods is None else recorded_periods
    every = record_every or ic.record_every
    if spp % every:
        raise ConfigError([f"record_every = {every} must divide steps_per_period = {spp}"], "simulation settings")
    if method not in ("rk4", "dop853"):
        raise ConfigError([f"method = {method!r} must be 'rk4' or 'dop853'"], "simulation settings")
    spec = run.spec()
    eq = static_equilibrium(spec)
    y0 = _initial_state(ic.initial_state if initial_state is None else initial_state, eq, 2 * spec.n_dof)
    batch = train_batch([spec])
    kwargs = dict(steps_per_period=spp, transient_periods=n_tr, recorded_periods=n_rec, record_every=every)
    if method == "rk4":
        traj = integrate_rk4(batch, y0, progress=progress, **kwargs)
    else:
        traj = integrate_dop853(batch, y0, rtol=ic.rtol, atol=ic.rtol, progress=progress, **kwargs)
    if traj.diverged_at[0] >= 0:
        msg, t, period = divergence_message(spec, traj, spp, eq)
        raise SimulationDiverged(msg, t, period)
    n_done = traj.records_done if traj.records_done >= 0 else traj.y.shape[0]
    keep = np.zeros(traj.y.shape[0], dtype=bool)
    keep[:n_done] = np.all(np.isfinite(traj.y[:n_done, :, 0]), axis=1)
    ds = state_dataset(spec, traj.psi[keep], traj.y[keep, :, 0])
    ds["q_static"] = (("dof",), spec.to_si(eq.q), {"long_name": "static equilibrium", "units": "m or rad"})
    periods_done = traj.periods_done if traj.periods_done >= 0 else n_tr + n_rec
    if traj.final_state is not None:
        ds = ds.assign_coords(state=("state", list(batch.state_names)))
        ds["state_final"] = (("state",), np.asarray(traj.final_state[:, 0], dtype=float),
                             {"long_name": f"dimensionless state (q, dq/dtau) after {periods_done} excitation "
                                           "periods (the state reached when the run stopped)", "units": "1"})
    ds.attrs.update(
        {
            "title": "herringbone simulation",
            "train": run.name,
            "success": int(traj.success),
            "interrupted": int(traj.interrupted),
            "partial": int(periods_done < n_tr + n_rec),
            "periods_done": int(periods_done),
            "message": traj.message,
            "method": method,
            "steps_per_period": spp,
            "transient_periods": n_tr,
            "recorded_periods": n_rec,
            "record_every": every,
            "static_equilibrium": eq.message,
            "length_scale_m": spec.scales.length,
            "omega_n_rad_s": spec.scales.omega_n,
            "frequency_ratio": spec.omega,
            "model_summary": json.dumps(_summary(run, spec)),
            "config_format": "flat" if run.flat is not None else "train",
            "config_toml": run.to_toml(comments=False),
        }
    )
    return SimulationResult(ds)
