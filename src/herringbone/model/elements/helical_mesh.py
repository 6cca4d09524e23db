"""External helical mesh: one helix between a driving and a driven gear (docs/model.md §3-4).

A herringbone mesh is two of these on the same pair of shafts, of opposite hand, with a stagger
between their mesh phases. Each helix has the deflection

    delta = G q - e0 - e(t),   G = [n_d, lever_d | -n_n, -lever_n]   on (x y z theta) of (driver, driven),

with the unit normal n = s_a e_c + lam e_t + a s e_z: e_c points from the driver's centre to the
driven gear's centre (angle ``centre_angle`` from +x towards +y), e_t = sense_d (e_z x e_c) is the
direction of the driver's pitch-point velocity (sense_d = +1 when the driver turns about +z), and
a = +1 for a right-hand driver turning about +z (flipped by a left hand and by the opposite
sense); e0 is a constant position error of the helix (0 in the paper; model/train.py adds the lead error
and the axial misalignment of the configuration to it). For the paper's pair
(e_c = +x, sense +1) this is the G of docs/model.md §4. The force is
F = kappa(t) g(delta) + c delta' (the dead zone g of half-width b), applied as -G^T F.

Time-dependent terms are written in the phase psi of the reference mesh; a helix whose mesh
frequency is r times the reference one has kappa(r psi) and e sin(r psi + phi). A helix with a
measured TE curve (model/te_curve.py) adds the harmonic series
sum_k (a_k cos(k rho psi) + b_k sin(k rho psi)) to e(t), rho = r c with c the curve's periods per
mesh cycle (1, or 1/z_d for a curve over one revolution of the driver); its rate term in delta'
is the derivative sum_k k rho omega (-a_k sin + b_k cos). Without curves the series is empty.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry import GearPairGeometry
from ..mesh_stiffness import RectangularMeshStiffness
from .base import FamilyBlock

__all__ = ["FAMILY", "Helix", "build", "dead_zone", "static_force", "static_tangent", "with_clearance_scale", "observe"]

FAMILY = "helical_mesh"
#: Arrays of the block that the static contract (static_force, static_tangent, observe, with_clearance_scale)
#: never reads: the static equilibrium does not depend on them (systems.train_statics.static_key).
STATIC_UNUSED = ("c", "kap_a", "kap_b", "te_amp", "te_a", "te_b", "te_phase", "contact_only", "freq_ratio", "te_rate")


@dataclass(frozen=True)
class Helix:
    """One helix in SI units.

    Attributes
    ----------
    name : str
    driver, driven : str
        Node names (each with all four DOFs).
    geometry : GearPairGeometry
        Pair geometry with the driver as gear 1.
    wave : RectangularMeshStiffness
        Stiffness wave [N/m] including any scale factor.
    fourier_order : int
    damping : float
        c_m [N s/m].
    half_backlash, te_amplitude : float
        b_m and e [m].
    static_error : float
        Constant position error e0 of this helix [m] (delta = G q - e0 - e sin(...)).
    te_phase : float
        phi [rad].
    contact_only : bool
        Mesh damping only while the teeth touch.
    hand_sign : float
        +1 right-hand driver, -1 left-hand.
    driver_sense : float
        +1 if the driver turns about +z, -1 otherwise.
    centre_angle : float
        Direction of the centre line from driver to driven [rad].
    frequency_ratio : float
        This helix's mesh frequency over the reference mesh frequency.
    te_cos, te_sin : tuple of float
        a_k, b_k [m] (k = 1..K) of a measured TE curve; empty without one.
    te_cycles_per_mesh : float
        Periods of that curve per mesh cycle (1, or 1/z_d for a curve over one driver revolution).
    """

    name: str
    driver: str
    driven: str
    geometry: GearPairGeometry
    wave: RectangularMeshStiffness
    fourier_order: int
    damping: float
    half_backlash: float
    te_amplitude: float
    static_error: float
    te_phase: float
    contact_only: bool
    hand_sign: float
    driver_sense: float
    centre_angle: float
    frequency_ratio: float
    te_cos: tuple[float, ...] = ()
    te_sin: tuple[float, ...] = ()
    te_cycles_per_mesh: float = 1.0

    def projection(self) -> np.ndarray:
        """Physical G entries (8,) on (x, y, z, theta) of driver then driven [-, -, -, m]."""
        g = self.geometry
        cx, cy = math.cos(self.centre_angle), math.sin(self.centre_angle)
        tx, ty = -self.driver_sense * cy, self.driver_sense * cx
        nx, ny = g.s_a * cx + g.lam * tx, g.s_a * cy + g.lam * ty
        nz = self.hand_sign * self.driver_sense * g.s
        return np.array([nx, ny, nz, g.lever1, -nx, -ny, -nz, -g.lever2])


def build(helices: list[Helix], topology, k_ref: float, c_ref: float, length: float) -> FamilyBlock:
    """The family block of ``helices``: G_bar entries, kappa coefficients (per k_ref), c, b, e scaled.

    Per point: ``g`` (n, 8), ``kap0`` (n,), ``kap_a``, ``kap_b`` (n, order), ``c`` (n,), ``b`` (n,),
    ``te_amp`` (n,), ``e0`` (n,), ``te_a``, ``te_b`` (n, K) the TE curves' harmonics per L (K = 0 without
    curves). Shared: ``te_phase`` (n,), ``contact_only`` (n,) bool, ``freq_ratio`` (n,), ``te_rate`` (n,)
    the curves' base phase rate rho = r c over the reference mesh phase.
    """
    order = max([h.fourier_order for h in helices], default=0)
    n = len(helices)
    dof = np.zeros((n, 8), dtype=np.int64)
    g = np.zeros((n, 8))
    kap_a = np.zeros((n, order))
    kap_b = np.zeros((n, order))
    n_te = max([len(h.te_cos) for h in helices], default=0)
    te_a = np.zeros((n, n_te))
    te_b = np.zeros((n, n_te))
    S = topology.scale
    for e, h in enumerate(helices):
        te_a[e, : len(h.te_cos)] = np.asarray(h.te_cos, dtype=float) / length
        te_b[e, : len(h.te_sin)] = np.asarray(h.te_sin, dtype=float) / length
        dof[e] = [topology.index(node, d) for node in (h.driver, h.driven) for d in ("x", "y", "z", "theta")]
        g[e] = h.projection() * S[dof[e]]
        if h.fourier_order:
            a, b = h.wave.fourier(h.fourier_order)
            kap_a[e, : h.fourier_order] = np.asarray(a) / k_ref
            kap_b[e, : h.fourier_order] = np.asarray(b) / k_ref
    return FamilyBlock(
        family=FAMILY,
        names=tuple(h.name for h in helices),
        dof=dof,
        per_point={
            "g": g,
            "kap0": np.array([h.wave.mean / k_ref for h in helices]),
            "kap_a": kap_a,
            "kap_b": kap_b,
            "c": np.array([h.damping / c_ref for h in helices]),
            "b": np.array([h.half_backlash / length for h in helices]),
            "te_amp": np.array([h.te_amplitude / length for h in helices]),
            "e0": np.array([h.static_error / length for h in helices]),
            "te_a": te_a,
            "te_b": te_b,
        },
        shared={
            "te_phase": np.array([h.te_phase for h in helices]),
            "contact_only": np.array([h.contact_only for h in helices], dtype=bool),
            "freq_ratio": np.array([h.frequency_ratio for h in helices]),
            "te_rate": np.array([h.frequency_ratio * h.te_cycles_per_mesh for h in helices]),
        },
    )


def dead_zone(delta, b):
    """g(delta) of Eq. 3: delta - b above b, 0 inside [-b, b], delta + b below -b."""
    delta = np.asarray(delta, dtype=float)
    return np.where(delta > b, delta - b, np.where(delta < -b, delta + b, 0.0))


def deflections(block: FamilyBlock, q: np.ndarray) -> np.ndarray:
    """Static deflections delta_bar = G_bar q - e0_bar of every helix, shape (n,)."""
    return np.einsum("ek,ek->e", block.per_point["g"], q[block.dof]) - block.per_point["e0"]


def static_force(block: FamilyBlock, q: np.ndarray) -> np.ndarray:
    out = np.zeros(q.shape[0])
    p = block.per_point
    fm = p["kap0"] * dead_zone(deflections(block, q), p["b"])
    np.add.at(out, block.dof, p["g"] * fm[:, None])
    return out


def in_contact(block: FamilyBlock, q: np.ndarray) -> np.ndarray:
    """Helices whose static deflection is outside the backlash (or with no backlash), (n,) bool."""
    b = block.per_point["b"]
    return (np.abs(deflections(block, q)) > b) | (b == 0.0)


def static_tangent(block: FamilyBlock, q: np.ndarray, n_dof: int) -> np.ndarray:
    J = np.zeros((n_dof, n_dof))
    p = block.per_point
    for e in np.flatnonzero(in_contact(block, q)):
        d, g = block.dof[e], p["g"][e]
        J[np.ix_(d, d)] += p["kap0"][e] * np.outer(g, g)
    return J


def with_clearance_scale(block: FamilyBlock, s: float) -> FamilyBlock:
    return block.with_per_point(b=s * block.per_point["b"])


def observe(block: FamilyBlock, q: np.ndarray) -> dict:
    """``mesh_deflection`` and ``mesh_force`` (dimensionless) of every helix, (n,) each."""
    delta = deflections(block, q)
    return {"mesh_deflection": delta, "mesh_force": block.per_point["kap0"] * dead_zone(delta, block.per_point["b"])}


# ---- the dynamic part of the contract (NumPy, vectorised over N time samples) ----------------------------------
def _mesh_phase(block: FamilyBlock, psi: np.ndarray) -> np.ndarray:
    """r_e psi of every helix at the reference phases ``psi`` (N,), shape (n, N)."""
    return block.shared["freq_ratio"][:, None] * np.asarray(psi, dtype=float)[None, :]


def stiffness(block: FamilyBlock, psi: np.ndarray) -> np.ndarray:
    """kappa_e(r_e psi) = kap0 + sum_l (kap_a[l] cos((l+1) r psi) + kap_b[l] sin((l+1) r psi)), shape (n, N)."""
    p = block.per_point
    ph = _mesh_phase(block, psi)
    kap = np.repeat(p["kap0"][:, None], ph.shape[1], axis=1)
    for l in range(p["kap_a"].shape[1]):
        kap = kap + p["kap_a"][:, l, None] * np.cos((l + 1) * ph) + p["kap_b"][:, l, None] * np.sin((l + 1) * ph)
    return kap


def _per_helix(a: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """An (n,) array of the helices shaped (n, 1, ...) to broadcast against samples of ``psi``'s shape."""
    return a.reshape(a.shape[:1] + (1,) * psi.ndim)


def transmission_error(block: FamilyBlock, psi: np.ndarray, omega) -> tuple[np.ndarray, np.ndarray]:
    """e(psi) and de/dtau of every helix, each (n, N): e sin(r psi + phi) plus the curves' series.

    de/dtau = e r omega cos(r psi + phi) + sum_k k rho omega (b_k cos(k rho psi) - a_k sin(k rho psi)).
    ``psi`` (N,); ``omega`` a float or an (N,) array. More generally ``psi`` of any shape S and ``omega``
    broadcastable against it give e of shape ``(n, *S)`` and de of the broadcast shape (e.g. ``psi`` (N, 1) and
    ``omega`` (G,): de (n, N, G), each column the numbers of its omega alone, to the last bit).
    """
    p, s = block.per_point, block.shared
    psi = np.asarray(psi, dtype=float)
    ph = _per_helix(s["freq_ratio"], psi) * psi[None] + _per_helix(s["te_phase"], psi)
    e = _per_helix(p["te_amp"], psi) * np.sin(ph)
    de = _per_helix(p["te_amp"], psi) * _per_helix(s["freq_ratio"], psi) * omega * np.cos(ph)
    te_a, te_b = p.get("te_a"), p.get("te_b")
    if te_a is not None and te_a.shape[1]:
        rho = _per_helix(s["te_rate"], psi)
        th = rho * psi[None]
        for k in range(te_a.shape[1]):
            ck, sk = np.cos((k + 1) * th), np.sin((k + 1) * th)
            a_k, b_k = _per_helix(te_a[:, k], psi), _per_helix(te_b[:, k], psi)
            e = e + a_k * ck + b_k * sk
            de = de + (k + 1) * rho * omega * (b_k * ck - a_k * sk)
    return e, de


def dynamic_deflections(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray,
                        omega) -> tuple[np.ndarray, np.ndarray]:
    """delta = G q - e0 - e(psi) and delta' = G v - de/dtau, each (n, N) (:func:`transmission_error`).

    ``psi`` (N,), ``q`` and ``v = dq/dtau`` (n_dof, N); ``omega`` the excitation frequency omega_e,
    a float or an (N,) array aligned with the samples. Samples on more axes: ``q``, ``v`` of shape
    ``(n_dof, *S)`` with ``psi`` and ``omega`` broadcastable to S (records of G points: ``psi`` (N, 1),
    ``omega`` (G,), S = (N, G)).
    """
    p = block.per_point
    psi = np.asarray(psi, dtype=float)
    gq = np.einsum("ek,ek...->e...", p["g"], q[block.dof])
    gv = np.einsum("ek,ek...->e...", p["g"], v[block.dof])
    e, de = transmission_error(block, psi, omega)
    return gq - _per_helix(p["e0"], psi) - e, gv - de


def _elastic_and_damping(block: FamilyBlock, psi, q, v, omega):
    """delta (n, N), the dead-zone value g(delta), and the elastic and damping parts of the mesh force."""
    p, s = block.per_point, block.shared
    delta, rate = dynamic_deflections(block, psi, q, v, omega)
    b = p["b"][:, None]
    gd = delta - np.clip(delta, -b, b)  # g(delta), written as the kernel writes it
    damp = p["c"][:, None] * rate
    damp = np.where(s["contact_only"][:, None] & (gd == 0.0), 0.0, damp)
    return delta, gd, stiffness(block, psi) * gd, damp


def _scatter(block: FamilyBlock, per_element: np.ndarray, n_dof: int) -> np.ndarray:
    """sum_e G_e^T F_e: the generalised force (n_dof, N) of element forces F (n, N)."""
    out = np.zeros((n_dof, per_element.shape[1]))
    for e in range(len(block)):
        np.add.at(out, block.dof[e], block.per_point["g"][e][:, None] * per_element[e][None, :])
    return out


def force(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray, omega) -> np.ndarray:
    """Generalised mesh force sum_e G_e^T F_e, F = kappa(r psi) g(delta) + c delta', shape (n_dof, N).

    The sign of :func:`static_force` (added to ``M q'' + C q' + K q``). With ``contact_only`` the
    damping term is dropped where g(delta) = 0. ``psi`` (N,), ``q``, ``v = dq/dtau`` (n_dof, N),
    ``omega`` a float or (N,) (see :func:`dynamic_deflections`).
    """
    _, _, fel, fd = _elastic_and_damping(block, psi, q, v, omega)
    return _scatter(block, fel + fd, q.shape[0])


def _contact(block: FamilyBlock, delta: np.ndarray) -> np.ndarray:
    """Samples in contact, |delta| > b or b = 0, (n, N) bool (the rule of :func:`in_contact`)."""
    b = block.per_point["b"][:, None]
    return (np.abs(delta) > b) | (b == 0.0)


def jacobian(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray,
             omega) -> tuple[np.ndarray, np.ndarray]:
    """Exact piecewise derivatives of :func:`force`, ``(dfdq, dfdv)`` each (N, n_dof, n_dof).

    A helix in contact adds kappa G^T G to dfdq and c G^T G to dfdv; inside the backlash it adds
    nothing to dfdq, and to dfdv only without ``contact_only``. ``dfdq[j, i, l] = d f_i / d q_l``.
    """
    p, s = block.per_point, block.shared
    n_dof, N = q.shape
    delta, _ = dynamic_deflections(block, psi, q, v, omega)
    contact = _contact(block, delta)
    kap = stiffness(block, psi) * contact
    damp = p["c"][:, None] * np.where(s["contact_only"][:, None], contact, True)
    dq = np.zeros((N, n_dof, n_dof))
    dv = np.zeros((N, n_dof, n_dof))
    for e in range(len(block)):
        d = block.dof[e]
        gg = np.outer(p["g"][e], p["g"][e])
        ix = (slice(None),) + np.ix_(d, d)
        dq[ix] += kap[e][:, None, None] * gg
        dv[ix] += damp[e][:, None, None] * gg
    return dq, dv


def observe_dynamic(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray, omega) -> dict:
    """Dynamic outputs of every helix (dimensionless, lengths per L and forces per k_ref L), each (n, N).

    * ``mesh_deflection``: delta = G q - e0 - e(psi), the tooth-pair compression (e: the sinusoid
      e sin(r psi + phi) plus any TE curve's series, :func:`transmission_error`);
    * ``mesh_force``: F = kappa(r psi) g(delta) + c delta' (elastic plus damping; positive pushes
      the teeth apart);
    * ``dynamic_te``: G q, the displacement of the driver relative to the driven gear along the
      helix's normal (the kinematic transmission error an encoder pair measures, projected on
      the line of action): the deflection plus the errors, delta + e0 + e(psi).
    """
    delta, _, fel, fd = _elastic_and_damping(block, psi, q, v, omega)
    return {"mesh_deflection": delta, "mesh_force": fel + fd,
            "dynamic_te": np.einsum("ek,ekN->eN", block.per_point["g"], q[block.dof])}


__all__ += ["stiffness", "transmission_error", "dynamic_deflections", "force", "jacobian", "observe_dynamic"]
