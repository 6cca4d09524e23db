"""Pack a train of the paper topology into the C yardstick's arrays (:mod:`yardstick.layout`).

The yardstick computes the same right-hand side as the package's train kernel, but in its own
layout: the 24 DOFs of the paper model in the order :data:`~yardstick.layout.PAPER_DOFS`, two
helices, linear elements acting on q_i - q_j. :func:`pack` takes every number from the
:class:`~herringbone.model.spec.DynamicsSpec` of each point (the assembled train: diagonal mass,
linear element table, helical-mesh G rows and Fourier coefficients, rolling bearings, loads) and
only permutes and stacks them, so nothing about the model is derived here; a train the C code
cannot represent is refused with :class:`NotPaperTopology`, which says why.

Usage::

    from herringbone.config.run import load_run
    from herringbone.systems.train_batch import train_batch
    from yardstick.build import build
    from yardstick.pack import pack

    batch = train_batch([load_run("paper").spec()])
    arrays = pack(batch)                        # or pack(batch.specs)
    yard = build(specialize_for=arrays)
    dy = arrays.to_train_order(yard.rhs(arrays, 0.3, arrays.to_paper_order(y)))   # == batch.rhs(0.3, y)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from herringbone.errors import HerringboneError

from .layout import N_HELICES, NQ, PAPER_DOFS, PARAM_ORDER

__all__ = ["NotPaperTopology", "PaperArrays", "pack"]

_MESH = "helical_mesh"
#: Rolling-bearing families, in the order their bearings are packed (as the train kernel does).
_ROLLING = ("ball_bearing", "roller_bearing")


class NotPaperTopology(HerringboneError, ValueError):
    """The train cannot be written in the yardstick's layout (not of the paper topology)."""


@dataclass(frozen=True)
class PaperArrays:
    """The yardstick's arrays of P points of a train of the paper topology.

    Attributes
    ----------
    arrays : dict
        Array (or scalar) by the names of :data:`~yardstick.layout.PARAM_ORDER`, shapes as in
        :data:`~yardstick.layout.SHAPES`; per-point arrays have a trailing axis P.
    perm : ndarray (24,) int64
        ``perm[k]``: index in the train's DOF order of the yardstick's DOF k.
    """

    arrays: dict
    perm: np.ndarray

    @property
    def size(self) -> int:
        """Number of points P."""
        return int(np.shape(self.arrays["omega"])[0])

    @property
    def state_perm(self) -> np.ndarray:
        """(48,) index in the train's state of each yardstick state (displacements, then rates)."""
        n = self.perm.shape[0]
        return np.concatenate([self.perm, n + self.perm])

    def to_paper_order(self, y: np.ndarray) -> np.ndarray:
        """States ``y`` (..., 48, P) of the train, rows in the yardstick's order (a C-contiguous copy)."""
        return np.ascontiguousarray(np.asarray(y)[..., self.state_perm, :])

    def to_train_order(self, y: np.ndarray) -> np.ndarray:
        """States ``y`` (..., 48, P) in the yardstick's order, rows in the train's order (a copy)."""
        y = np.asarray(y)
        out = np.empty_like(y)
        out[..., self.state_perm, :] = y
        return out


def _refuse(name: str, why: str) -> NotPaperTopology:
    return NotPaperTopology(f"train {name!r} is not of the paper topology, so the C yardstick cannot run it: {why}")


def _few(names: list, k: int = 6) -> str:
    """The first ``k`` names, and how many more."""
    if not names:
        return "none"
    more = f" and {len(names) - k} more" if len(names) > k else ""
    return ", ".join(names[:k]) + more


def _shared(specs, what: str, get) -> np.ndarray:
    """``get(spec)`` of the first point, checked to be equal for every point."""
    ref = np.asarray(get(specs[0]))
    for k, s in enumerate(specs[1:], start=1):
        if not np.array_equal(np.asarray(get(s)), ref):
            raise ValueError(f"point {k} differs from point 0 in '{what}', which all points of a batch must share")
    return ref


def _stack(specs, get, dtype=float) -> np.ndarray:
    """``get(spec)`` of every point stacked along a new trailing axis P (C-contiguous)."""
    return np.ascontiguousarray(np.stack([np.asarray(get(s), dtype=dtype) for s in specs], axis=-1))


def _check_topology(spec) -> np.ndarray:
    """The DOF permutation of ``spec`` (train index of each paper DOF), or NotPaperTopology."""
    names = tuple(spec.dof_names)
    missing = [n for n in PAPER_DOFS if n not in names]
    extra = [n for n in names if n not in PAPER_DOFS]
    if missing or extra or len(names) != NQ:
        raise _refuse(spec.name, f"its {len(names)} DOFs are not the paper's {NQ} (x, y, z, theta of g1..g4; x, y "
                                 f"of nA1, nA2, nB1, nB2); missing: {_few(missing)}; not in the paper: {_few(extra)}")
    other = [f for f in spec.families if f not in (_MESH, *_ROLLING)]
    if other:
        raise _refuse(spec.name, f"it has element families the C code does not implement: {', '.join(other)} "
                                 f"(valid: {_MESH}, {', '.join(_ROLLING)})")
    mesh = spec.families.get(_MESH)
    if mesh is None or len(mesh.names) != N_HELICES:
        got = 0 if mesh is None else len(mesh.names)
        raise _refuse(spec.name, f"it has {got} helices; the paper has {N_HELICES} (one herringbone mesh)")
    e0 = np.asarray(mesh.per_point["e0"])
    if np.any(e0 != 0.0):
        raise _refuse(spec.name, f"helix static offsets e0 = {e0.tolist()}; the C code has none (valid: 0)")
    ratio = np.asarray(mesh.shared["freq_ratio"])
    if np.any(ratio != 1.0):
        raise _refuse(spec.name, f"helix frequency ratios {ratio.tolist()}; the C code has one mesh frequency "
                                 "(valid: 1 for every helix)")
    co = np.asarray(mesh.shared["contact_only"], dtype=bool)
    if co.any() != co.all():
        raise _refuse(spec.name, f"contact_only = {co.tolist()} differs between the helices; the C code has one "
                                 "setting for both")
    lin = spec.linear
    for e, name in enumerate(lin.names):
        if lin.j[e] >= 0 and lin.gj[e] != -lin.gi[e]:
            raise _refuse(spec.name, f"linear element {name!r} joins DOFs of different scales (gi = {lin.gi[e]!r}, "
                                     f"gj = {lin.gj[e]!r}); the C code's elements act on q_i - q_j (gj = -gi)")
    return np.array([names.index(n) for n in PAPER_DOFS], dtype=np.int64)


def _rolling(spec, get) -> np.ndarray:
    """``get(block)`` of every rolling-bearing family present, concatenated along the bearings."""
    parts = [np.asarray(get(spec.families[f])) for f in _ROLLING if f in spec.families]
    return np.concatenate(parts, axis=0) if parts else np.zeros((0,))


def _linear_arrays(specs, inv: np.ndarray) -> dict:
    """el_i, el_j (yardstick DOFs), el_k, el_c: k gi^2, c gi^2, the elementwise form on q_i - q_j (or
    on q_i for ground) of elements with gj = -gi, as the train kernel forms it; in the train's order."""
    li = _shared(specs, "linear i", lambda s: s.linear.i)
    lj = _shared(specs, "linear j", lambda s: s.linear.j)
    s2 = (_shared(specs, "linear gi", lambda s: s.linear.gi).astype(float) ** 2)[:, None]
    shape = (len(li), len(specs))
    return {"el_i": np.ascontiguousarray(inv[li], dtype=np.int64),
            "el_j": np.ascontiguousarray(np.where(lj >= 0, inv[np.maximum(lj, 0)], -1), dtype=np.int64),
            "el_k": np.ascontiguousarray(_stack(specs, lambda s: s.linear.k).reshape(shape) * s2),
            "el_c": np.ascontiguousarray(_stack(specs, lambda s: s.linear.c).reshape(shape) * s2)}


def _mesh_arrays(specs, inv: np.ndarray) -> dict:
    """The two helices: DOFs, G rows, stiffness Fourier coefficients, damping, backlash, TE."""
    a = {"mesh_dof": np.ascontiguousarray(inv[_shared(specs, "mesh DOFs", lambda s: s.families[_MESH].dof)],
                                          dtype=np.int64)}
    for old, new in (("mesh_g", "g"), ("kap0", "kap0"), ("kap_a", "kap_a"), ("kap_b", "kap_b"), ("mesh_c", "c"),
                     ("mesh_b", "b"), ("te_amp", "te_amp")):
        a[old] = _stack(specs, lambda s, new=new: s.families[_MESH].per_point[new])
    co = _shared(specs, "contact_only", lambda s: s.families[_MESH].shared["contact_only"])
    a["contact_only"] = bool(np.all(co))
    a["te_phase"] = np.ascontiguousarray(_shared(specs, "te_phase", lambda s: s.families[_MESH].shared["te_phase"]),
                                         dtype=float)
    return a


def _bearing_arrays(specs, inv: np.ndarray) -> dict:
    """The rolling bearings (balls, then rollers): DOFs, K_n, clearance, exponent, cage, element angles."""
    bdof = _shared(specs, "bearing DOFs", lambda s: _rolling(s, lambda b: b.dof).reshape(-1, 2)).astype(np.int64)
    a = {"brg_dof": np.ascontiguousarray(inv[bdof].reshape(-1, 2), dtype=np.int64)}
    nb = len(a["brg_dof"])
    for old, new in (("brg_kn", "kn"), ("brg_clear", "clear")):
        a[old] = _stack(specs, lambda s, new=new: _rolling(s, lambda b: b.per_point[new])).reshape(nb, len(specs))
    for old, new in (("brg_exp", "exp"), ("cage_ratio", "cage_ratio"), ("cage_phase", "cage_phase")):
        a[old] = np.ascontiguousarray(_shared(specs, new, lambda s, new=new: _rolling(s, lambda b: b.shared[new])),
                                      dtype=float)
    z = np.ascontiguousarray(_shared(specs, "n_balls", lambda s: _rolling(s, lambda b: b.shared["n_balls"])),
                             dtype=np.int64)
    c0 = np.zeros((nb, int(z.max()) if z.size else 0))
    s0 = np.zeros_like(c0)
    for b, n in enumerate(z):
        ang = 2.0 * np.pi * np.arange(n) / n  # the rolling elements' angles at psi = 0
        c0[b, :n], s0[b, :n] = np.cos(ang), np.sin(ang)
    a.update(n_balls=z, ball_c0=c0, ball_s0=s0)
    return a


def pack(points) -> PaperArrays:
    """The yardstick's arrays of a batch of points of one train of the paper topology.

    Parameters
    ----------
    points : TrainBatch, DynamicsSpec or sequence of DynamicsSpec
        The points (a batch's ``specs``); they may differ in per-point values only.

    Returns
    -------
    PaperArrays

    Raises
    ------
    NotPaperTopology
        The train is not of the paper topology (see the message: DOFs, families, helices, offsets,
        frequency ratios, linear elements the C code cannot represent).
    ValueError
        No points, or points that differ in an array all points of a batch must share.
    """
    specs = getattr(points, "specs", points)
    if hasattr(specs, "dof_names"):
        specs = (specs,)
    specs = tuple(specs) if isinstance(specs, Sequence) else ()
    if not specs:
        raise ValueError(f"points must be a TrainBatch or a non-empty sequence of DynamicsSpec; got {points!r:.80}")
    perm = _check_topology(specs[0])
    for s in specs[1:]:
        if not np.array_equal(_check_topology(s), perm):
            raise ValueError("the points of a batch must have the same DOF order")
    inv = np.empty(NQ, dtype=np.int64)
    inv[perm] = np.arange(NQ)  # yardstick index of each train DOF

    a = {"minv": _stack(specs, lambda s: 1.0 / s.mass[perm]),
         "f_const": _stack(specs, lambda s: s.f_const[perm]), "f_fluct": _stack(specs, lambda s: s.f_fluct[perm]),
         "fluct_ratio": float(_shared(specs, "fluct_ratio", lambda s: s.fluct_ratio)),
         "omega": np.ascontiguousarray([s.omega for s in specs], dtype=float)}
    a.update(_linear_arrays(specs, inv))
    a.update(_mesh_arrays(specs, inv))
    a.update(_bearing_arrays(specs, inv))
    return PaperArrays(arrays={name: a[name] for name in PARAM_ORDER}, perm=perm)
