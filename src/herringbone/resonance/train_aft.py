"""Compiled nonlinear force and Jacobian of a train's element families at fixed AFT samples.

The harmonic balance of a train (:func:`herringbone.resonance.train.train_second_order`) evaluates
the element families at the same N phases psi_j at every Newton or chord iteration. The terms that
depend on the phase only are computed once per set of phases by the families' own NumPy functions:
the mesh stiffness kappa_e(r psi) (:func:`herringbone.model.elements.helical_mesh.stiffness`), the
transmission error e(psi) and its rate per unit omega_e
(:func:`~herringbone.model.elements.helical_mesh.transmission_error` at omega_e = 1; the rate is
linear in omega_e), the rolling-element angles
(:func:`herringbone.model.elements.rolling.element_angles_over`) and their cosines and sines.
The state-dependent part, the same formulas as the families' ``force`` and ``jacobian`` applied
operation for operation, runs compiled over all samples at once:

* helical mesh e (DOFs d_e, direction g_e): delta = g_e . q - e0 - e(psi), delta' = g_e . v - de/dtau,
  g(delta) = delta - clip(delta, -b, b), F = kappa g(delta) + c delta' (the damping term dropped where
  g(delta) = 0 with ``contact_only``), force g_e F on d_e; Jacobian kappa [contact] g_e g_e^T and
  c [contact or not contact_only] g_e g_e^T, contact = |delta| > b or b = 0
  (:func:`herringbone.model.elements.helical_mesh.force`, ``jacobian``);
* rolling bearing (DOFs x, y): delta_k = x cos theta_k + y sin theta_k - c_r,
  Q_k = K_n [delta_k]_+^n, (F_x, F_y) = sum_k Q_k (cos, sin); Jacobian
  sum_k n K_n [delta_k > 0] delta_k^(n-1) (cos, sin)^T (cos, sin)
  (:func:`herringbone.model.bearing.bearing_force`, ``bearing_tangent_stiffness``).

``tests/resonance/test_hb_fast.py`` compares both with :meth:`DynamicsSpec.dynamic_force` and
``dynamic_jacobian`` to round-off. Trains with other families (journal bearings) are left to the
NumPy path (:func:`train_aft` returns None).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.elements import helical_mesh, rolling
from ..model.spec import DynamicsSpec

__all__ = ["TrainAFT", "train_aft", "COMPILED_FAMILIES"]

_ROLLING = ("ball_bearing", "roller_bearing")
#: The families evaluated by compiled code.
COMPILED_FAMILIES = (helical_mesh.FAMILY,) + _ROLLING


class TrainAFT:
    """The nonlinear force and Jacobian of ``spec``'s families at the phases ``psi`` (N,).

    Parameters
    ----------
    spec : DynamicsSpec
        Every family in :data:`COMPILED_FAMILIES`.
    psi : ndarray (N,)
        Reference-mesh phases.
    """

    def __init__(self, spec: DynamicsSpec, psi: np.ndarray):
        self.psi = np.array(psi, dtype=float)
        self.n = n = spec.n_dof
        N = self.psi.size
        mesh = spec.families.get(helical_mesh.FAMILY)
        if mesh is not None and len(mesh):
            p, s = mesh.per_point, mesh.shared
            e, de1 = helical_mesh.transmission_error(mesh, self.psi, 1.0)
            self.mesh = (np.ascontiguousarray(mesh.dof, dtype=np.int64), np.ascontiguousarray(p["g"], dtype=float),
                         np.ascontiguousarray(helical_mesh.stiffness(mesh, self.psi)), np.ascontiguousarray(e),
                         np.ascontiguousarray(de1), np.asarray(p["e0"], dtype=float), np.asarray(p["b"], dtype=float),
                         np.asarray(p["c"], dtype=float), np.asarray(s["contact_only"], dtype=np.int64))
        else:
            self.mesh = (np.zeros((0, 1), np.int64), np.zeros((0, 1)), np.zeros((0, N)), np.zeros((0, N)),
                         np.zeros((0, N)), np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, np.int64))
        dof, cos, sin, kn, clear, ex = [], [], [], [], [], []
        for fam in _ROLLING:
            blk = spec.families.get(fam)
            if blk is None:
                continue
            for e in range(len(blk)):
                a = rolling.element_angles_over(blk, e, self.psi)
                dof.append(blk.dof[e]), cos.append(np.cos(a)), sin.append(np.sin(a))
                kn.append(blk.per_point["kn"][e]), clear.append(blk.per_point["clear"][e])
                ex.append(blk.shared["exp"][e])
        z = max((c.shape[1] for c in cos), default=1)
        nb = len(dof)
        C, S = np.zeros((nb, N, z)), np.zeros((nb, N, z))
        # a bearing with fewer elements is padded with cos = sin = 0: delta = -c_r <= 0, no load
        for i in range(nb):
            C[i, :, : cos[i].shape[1]] = cos[i]
            S[i, :, : sin[i].shape[1]] = sin[i]
        self.bearings = (np.array(dof, dtype=np.int64).reshape(nb, 2), C, S, np.array(kn, dtype=float),
                         np.array(clear, dtype=float), np.array(ex, dtype=float))

    def matches(self, psi: np.ndarray) -> bool:
        """True if ``psi`` are this evaluator's phases."""
        return np.shape(psi) == self.psi.shape and np.array_equal(psi, self.psi)

    def force(self, q: np.ndarray, v: np.ndarray, w: float) -> np.ndarray:
        """f_nl (n, N) at the states q, v = dq/dtau (n, N) and excitation frequency w (a float)."""
        out = np.zeros((self.n, self.psi.size))
        _forces(np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(v, dtype=float), float(w),
                self.mesh, self.bearings, out)
        return out

    def jacobian(self, q: np.ndarray, v: np.ndarray, w: float) -> tuple[np.ndarray, np.ndarray]:
        """``(dfdq, dfdv)`` each (N, n, n), ``[j, i, l] = d f_i / d x_l`` at sample j."""
        N = self.psi.size
        dq, dv = np.zeros((N, self.n, self.n)), np.zeros((N, self.n, self.n))
        _jacobians(np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(v, dtype=float), float(w),
                   self.mesh, self.bearings, dq, dv)
        return dq, dv


def train_aft(spec: DynamicsSpec, psi: np.ndarray) -> TrainAFT | None:
    """A :class:`TrainAFT` of ``spec`` at ``psi``, or None if a family has no compiled evaluation."""
    if any(f not in COMPILED_FAMILIES for f in spec.families):
        return None
    return TrainAFT(spec, psi)


@njit(cache=True)
def _mesh_state(e, j, q, v, w, mesh):
    """delta, delta', g(delta) of helix e at sample j."""
    dof, g, kap, te, de1, e0, b, c, conly = mesh
    gq = 0.0
    gv = 0.0
    for a in range(dof.shape[1]):
        gq += g[e, a] * q[dof[e, a], j]
        gv += g[e, a] * v[dof[e, a], j]
    delta = gq - e0[e] - te[e, j]
    rate = gv - de1[e, j] * w
    gd = delta - min(max(delta, -b[e]), b[e])
    return delta, rate, gd


@njit(cache=True)
def _forces(q, v, w, mesh, bearings, out):
    dof, g, kap, te, de1, e0, b, c, conly = mesh
    N = q.shape[1]
    for e in range(dof.shape[0]):
        for j in range(N):
            delta, rate, gd = _mesh_state(e, j, q, v, w, mesh)
            damp = c[e] * rate
            if conly[e] != 0 and gd == 0.0:
                damp = 0.0
            F = kap[e, j] * gd + damp
            for a in range(dof.shape[1]):
                out[dof[e, a], j] += g[e, a] * F
    bdof, C, S, kn, clear, ex = bearings
    for i in range(bdof.shape[0]):
        ix, iy = bdof[i, 0], bdof[i, 1]
        for j in range(N):
            x, y = q[ix, j], q[iy, j]
            fx = 0.0
            fy = 0.0
            for k in range(C.shape[2]):
                d = x * C[i, j, k] + y * S[i, j, k] - clear[i]
                Q = kn[i] * max(d, 0.0) ** ex[i]
                fx += Q * C[i, j, k]
                fy += Q * S[i, j, k]
            out[ix, j] += fx
            out[iy, j] += fy


@njit(cache=True)
def _jacobians(q, v, w, mesh, bearings, dq, dv):
    dof, g, kap, te, de1, e0, b, c, conly = mesh
    N = q.shape[1]
    na = dof.shape[1]
    for e in range(dof.shape[0]):
        for j in range(N):
            delta, rate, gd = _mesh_state(e, j, q, v, w, mesh)
            contact = abs(delta) > b[e] or b[e] == 0.0
            kq = kap[e, j] if contact else 0.0
            kv = c[e] if (contact or conly[e] == 0) else 0.0
            for a in range(na):
                for a2 in range(na):
                    gg = g[e, a] * g[e, a2]
                    dq[j, dof[e, a], dof[e, a2]] += kq * gg
                    dv[j, dof[e, a], dof[e, a2]] += kv * gg
    bdof, C, S, kn, clear, ex = bearings
    for i in range(bdof.shape[0]):
        ix, iy = bdof[i, 0], bdof[i, 1]
        n = ex[i]
        for j in range(N):
            x, y = q[ix, j], q[iy, j]
            kxx = 0.0
            kxy = 0.0
            kyy = 0.0
            for k in range(C.shape[2]):
                cc, ss = C[i, j, k], S[i, j, k]
                d = x * cc + y * ss - clear[i]
                if d > 0.0:
                    kb = n * kn[i] * d ** (n - 1.0)
                    kxx += kb * cc * cc
                    kxy += kb * cc * ss
                    kyy += kb * ss * ss
            dq[j, ix, ix] += kxx
            dq[j, ix, iy] += kxy
            dq[j, iy, ix] += kxy
            dq[j, iy, iy] += kyy
