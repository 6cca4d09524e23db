"""The interference (Campbell) diagram of a train: natural frequencies against input speed and the order lines.

The natural frequencies are those of the train linearised at its static equilibrium
(:func:`herringbone.systems.train_statics.modal_analysis`): mean mesh stiffness of every helix in
contact, the tangent stiffness of every loaded bearing. A parallel-axis train has no speed-dependent
stiffness (no gyroscopic or centrifugal terms), so they are horizontal lines in the diagram. A
planetary stage with its carrier frame's terms (``carrier_frame_terms``) has speed-dependent modes:
then ``mode_frequency`` is (mode, rpm), each speed's modes computed at that speed (mode k the k-th
lowest), and a crossing is where a line meets a mode's curve (``attrs["speed_dependent"]`` = 1). The excitation
lines are orders of the input shaft speed n [rpm], f = order n/60:

* every mesh, harmonics k = 1..K: order k z_d s_d (z_d the driving gear's teeth, s_d its shaft's
  speed over the input shaft's);
* every shaft: order s (1 for the input shaft);
* every rolling bearing (textbook kinematics, :mod:`herringbone.model.bearing_orders`, outer ring
  fixed): the cage (FTF), outer-race and inner-race ball-pass (BPFO, BPFI) orders times its shaft's s.

A crossing is a speed n_c = 60 f_mode / order inside the range. A crossing is *critical* when a mesh
line meets a mode whose mesh strain-energy share (summed over every helix) is at least
``critical_share``: such a mode is excited by the mesh stiffness and transmission error and is where
the dynamic mesh load peaks (the ISO 6336-1 main resonance is the crossing of the first mesh order with
the gear pair's torsional mode).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ..config.run import as_run_config
from ..errors import ConfigError
from ..model.bearing_orders import RollingElementSet, bearing_orders
from ..systems.train_statics import gyroscopic_matrix, modal_analysis
from .base import DatasetResult

__all__ = ["CampbellResult", "campbell", "order_lines"]


def order_lines(run, spec, mesh_harmonics: int = 3) -> list[tuple[str, str, float]]:
    """``(name, kind, order)`` of every excitation line, orders per revolution of the input shaft (-).

    Kinds: ``mesh`` (name ``<mesh> x<k>``), ``shaft``, ``cage``, ``ball_pass_outer``, ``ball_pass_inner``
    (name ``<bearing> FTF`` ...).
    """
    stage = _planetary_lines(spec, mesh_harmonics, run.train.planetary[0]) if "planetary" in spec.info else []
    if not run.train.shafts:
        return stage
    speed = spec.info["shaft_speed"]
    shaft_of = run.train.station_shaft()
    lines = []
    for name, rec in spec.info["meshes"].items():
        if isinstance(rec, tuple):  # a stage's mesh (its lines are the stage's)
            continue
        s_d = speed[shaft_of[run.train.gear(rec.spec.driver[0]).station]]
        for k in range(1, mesh_harmonics + 1):
            lines.append((f"{name} x{k}", "mesh", k * rec.geometry.z1 * s_d))
    for sh in run.train.shafts:
        if sh.name in speed:
            lines.append((f"shaft {sh.name}", "shaft", speed[sh.name]))
    sets = [(b.name, b.station, RollingElementSet(b.n_balls, b.ball_diameter_mm * 1e-3, b.pitch_diameter_mm * 1e-3,
                                                  math.radians(b.contact_angle_deg))) for b in run.train.ball_bearings]
    sets += [(b.name, b.station, RollingElementSet(b.n_rollers, b.roller_diameter_mm * 1e-3, b.pitch_diameter_mm * 1e-3))
             for b in run.train.roller_bearings]
    for name, station, geom in sets:
        s = speed.get(shaft_of[station], 0.0)
        o = bearing_orders(geom)
        lines += [(f"{name} FTF", "cage", o.cage * s), (f"{name} BPFO", "ball_pass_outer", o.ball_pass_outer * s),
                  (f"{name} BPFI", "ball_pass_inner", o.ball_pass_inner * s)]
    return stage + lines


def _planetary_lines(spec, mesh_harmonics: int, stage) -> list[tuple[str, str, float]]:
    """The order lines of a planetary stage: its mesh frequency Z_s |w_s - w_c| (every sun-planet and ring-planet
    mesh of the stage meshes at it) and its harmonics, the speed of every rotating central member, all per
    revolution of the input member (the speeds of :func:`herringbone.model.planetary.train_stage.stage_speeds`),
    and, for rolling planet bearings, their cage and ball-pass orders in the carrier frame.

    A planet bearing's pin (inner ring) is fixed in the carrier and the planet (outer ring) turns relative to
    it at s = Z_s |w_s - w_c| / Z_p; the textbook orders of a turning inner ring (cage (1 - gamma)/2, ball pass
    Z (1 -/+ gamma)/2 over the outer/inner ring, :func:`herringbone.model.bearing_orders.bearing_orders`) give,
    for a turning outer ring, the cage s (1 + gamma)/2 and the same ball-pass orders: over the planet's bore
    Z s (1 - gamma)/2 (``ball_pass_outer``), over the pin Z s (1 + gamma)/2 (``ball_pass_inner``)."""
    pl = spec.info["planetary"]
    lines = [(f"{pl['stage']} mesh x{k}", "mesh", k * pl["mesh_teeth_speed"]) for k in range(1, mesh_harmonics + 1)]
    lines += [(f"{pl['stage']}.{m}", "shaft", abs(w)) for m, w in pl["member_speed"].items() if w != 0.0]
    b = stage.planets.bearing
    if b is not None:
        if b.kind == "ball":
            geom = RollingElementSet(b.n_balls, b.ball_diameter_mm * 1e-3, b.pitch_diameter_mm * 1e-3,
                                     math.radians(b.contact_angle_deg))
        else:
            geom = RollingElementSet(b.n_rollers, b.roller_diameter_mm * 1e-3, b.pitch_diameter_mm * 1e-3)
        o = bearing_orders(geom)
        s = pl["mesh_teeth_speed"] / stage.teeth.planet
        name = f"{pl['stage']} planet bearings"
        lines += [(f"{name} FTF", "cage", s * (1.0 - o.cage)), (f"{name} BPFO", "ball_pass_outer", s * o.ball_pass_outer),
                  (f"{name} BPFI", "ball_pass_inner", s * o.ball_pass_inner)]
    return lines


class CampbellResult(DatasetResult):
    """A Campbell diagram: ``mode_frequency`` (mode) [Hz], ``mesh_energy`` (mode, helix),
    ``order`` (line), ``line_frequency`` (line, rpm) [Hz], and the ``crossings`` table."""

    def crossings(self) -> list[dict]:
        """Every crossing of a line with an elastic mode inside the speed range, by speed.

        Returns
        -------
        list of dict
            ``line``, ``kind``, ``order``, ``mode`` (1-based), ``frequency_hz``, ``rpm``, ``mesh_energy``
            (the mode's total mesh strain-energy share), ``critical`` (a mesh line on a mode with a mesh
            share of at least the result's ``critical_share``).
        """
        ds = self.dataset
        if ds.attrs.get("speed_dependent", 0):
            return self._crossings_over_speed()
        lo, hi = float(ds.rpm.min()), float(ds.rpm.max())
        share = ds.mesh_energy.sum("helix").values if ds.sizes.get("helix") else np.zeros(ds.sizes["mode"])
        out = []
        for li, name in enumerate(ds.line.values):
            order = float(ds.order.values[li])
            if order <= 0.0:
                continue
            for m, f in enumerate(ds.mode_frequency.values):
                if bool(ds.rigid.values[m]):
                    continue
                n_c = 60.0 * f / order
                if lo <= n_c <= hi:
                    kind = str(ds.kind.values[li])
                    out.append({"line": str(name), "kind": kind, "order": order, "mode": m + 1,
                                "frequency_hz": float(f), "rpm": n_c, "mesh_energy": float(share[m]),
                                "critical": kind == "mesh" and share[m] >= ds.attrs["critical_share"]})
        return sorted(out, key=lambda r: r["rpm"])

    def _crossings_over_speed(self) -> list[dict]:
        """Crossings of the lines with speed-dependent modes: where f_mode(n) - order n / 60 changes sign on the
        speed grid, the root of its linear interpolation (exact for lines against constant modes)."""
        ds = self.dataset
        rpm = ds.rpm.values
        freq = ds.mode_frequency.values
        share = ds.mesh_energy.sum("helix").values if ds.sizes.get("helix") else np.zeros_like(freq)
        out = []
        for li, name in enumerate(ds.line.values):
            order, kind = float(ds.order.values[li]), str(ds.kind.values[li])
            if order <= 0.0:
                continue
            for m in range(freq.shape[0]):
                if bool(ds.rigid.values[m]):
                    continue
                d = freq[m] - order * rpm / 60.0
                for i in np.flatnonzero((d[:-1] == 0.0) | (d[:-1] * d[1:] < 0.0)):
                    t = d[i] / (d[i] - d[i + 1]) if d[i] != 0.0 else 0.0
                    n_c = rpm[i] + t * (rpm[i + 1] - rpm[i])
                    e = share[m, i] + t * (share[m, i + 1] - share[m, i])
                    out.append({"line": str(name), "kind": kind, "order": order, "mode": m + 1,
                                "frequency_hz": order * n_c / 60.0, "rpm": float(n_c), "mesh_energy": float(e),
                                "critical": kind == "mesh" and e >= ds.attrs["critical_share"]})
        return sorted(out, key=lambda r: r["rpm"])

    def plot_campbell(self, **kwargs):
        """The interference diagram (see :func:`herringbone.plotting.campbell.plot_campbell`)."""
        from ..plotting.campbell import plot_campbell

        return plot_campbell(self.dataset, self.crossings(), **kwargs)


def campbell(config, rpm: tuple[float, float], *, mesh_harmonics: int = 3, points: int = 201,
             critical_share: float = 0.1) -> CampbellResult:
    """The Campbell diagram of ``config`` over input shaft speeds ``rpm`` = (first, last) [rpm].

    Parameters
    ----------
    config : RunConfig, HerringboneConfig or TrainConfig
    rpm : (float, float)
        Input shaft speed range [rpm], 0 < first < last.
    mesh_harmonics : int
        Mesh orders drawn per mesh, 1 to 20.
    points : int
        Speeds at which the lines are tabulated, 2 to 100000.
    critical_share : float
        Mesh strain-energy share, in (0, 1], above which a mesh crossing is critical.

    Raises
    ------
    ConfigError
        For a range that is not finite and positive and increasing, or an option out of range.
    """
    a, b = (float(v) for v in rpm)
    problems = []
    if not (math.isfinite(a) and math.isfinite(b) and 0.0 < a < b):
        problems.append(f"rpm = ({a:g}, {b:g}): need 0 < first < last, both finite (input shaft speed in rpm)")
    if not (isinstance(mesh_harmonics, int) and 1 <= mesh_harmonics <= 20):
        problems.append(f"mesh_harmonics = {mesh_harmonics!r}: must be an integer from 1 to 20")
    if not (isinstance(points, int) and 2 <= points <= 100000):
        problems.append(f"points = {points!r}: must be an integer from 2 to 100000")
    if not (0.0 < critical_share <= 1.0):
        problems.append(f"critical_share = {critical_share!r}: must lie in (0, 1]")
    if problems:
        raise ConfigError(problems, "Campbell diagram")
    run = as_run_config(config)
    spec = run.spec()
    lines = order_lines(run, spec, mesh_harmonics)
    speeds = np.linspace(a, b, points)
    orders = np.array([o for _, _, o in lines])
    if gyroscopic_matrix(spec) is None:
        modes = modal_analysis(spec)
        freq, share, dims = modes.frequency_hz, modes.mesh_energy_share, ("mode",)
    else:
        modes, freq, share = _modes_over_speed(spec, speeds)
        dims = ("mode", "rpm")
    ds = xr.Dataset(
        {"mode_frequency": (dims, freq, {"units": "Hz", "long_name": "natural frequency"}),
         "mesh_energy": (("mode", "helix", *dims[1:]), share,
                         {"units": "1", "long_name": "share of the mode's strain energy in each helix"}),
         "rigid": (("mode",), modes.rigid.astype(np.int8), {"long_name": "rigid-body mode (1)"}),
         "order": (("line",), orders, {"units": "1", "long_name": "order per input shaft revolution"}),
         "line_frequency": (("line", "rpm"), orders[:, None] * speeds[None, :] / 60.0,
                            {"units": "Hz", "long_name": "excitation frequency of each order line"})},
        coords={"mode": np.arange(1, len(modes.omega) + 1), "helix": list(modes.helix_names),
                "line": [n for n, _, _ in lines], "kind": ("line", [k for _, k, _ in lines]),
                "rpm": ("rpm", speeds, {"units": "rpm", "long_name": "input shaft speed"})},
        attrs={"train": spec.name, "critical_share": float(critical_share), "equilibrium": modes.equilibrium.message,
               "speed_dependent": int(len(dims) == 2)},
    )
    return CampbellResult(ds)


def _modes_over_speed(spec, speeds: np.ndarray):
    """Modes at every input speed [rpm] of a spec with speed-dependent terms (the carrier frame's gyroscopic and
    centripetal terms): the spec at each speed's excitation frequency, its static equilibrium (started from the
    previous speed's) and gyroscopic modes. Returns the first speed's modes, frequencies (mode, rpm) [Hz] and mesh
    energy shares (mode, helix, rpm); mode k is the k-th lowest frequency at each speed."""
    from ..systems.train_statics import static_equilibrium

    per_rpm = spec.info["ref_teeth_speed"] * 2.0 * math.pi / 60.0 / spec.scales.omega_n
    out, q = [], None
    for n in speeds:
        s = spec.at_excitation(per_rpm * float(n))
        eq = static_equilibrium(s, q0=q)
        if not eq.success:
            raise ConfigError([f"no static equilibrium at {n:g} rpm with the carrier frame's terms ({eq.message}): "
                               "the centripetal softening m Omega_c^2 may exceed a member's support stiffness; "
                               "lower the last speed of the range"], "Campbell diagram")
        q = eq.q
        out.append(modal_analysis(s, eq))
    return (out[0], np.stack([m.frequency_hz for m in out], axis=-1),
            np.stack([m.mesh_energy_share for m in out], axis=-1))
