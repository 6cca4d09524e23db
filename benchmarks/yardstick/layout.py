"""The yardstick's own array layout: the argument record of ``paper_rk4.c`` (``yard_params``).

This is the packed layout of the 24-DOF paper model that the C code was written for (it was the
layout of the numba kernel before the gear-train redesign, and is the yardstick's own now): the
24 displacements in the order of :data:`PAPER_DOFS`, then their tau-derivatives; two helices;
linear elements acting on q_i - q_j (or on q_i, j = -1); rolling bearings on (x, y) DOF pairs.
:func:`yardstick.pack.pack` fills it from a train of the paper topology.

Shapes use the symbols P (points), ne (linear elements), nk (DOFs per helix), nh (stiffness
harmonics), nb (bearings), z (largest number of rolling elements); ``None`` marks a scalar.
"""

from __future__ import annotations

__all__ = ["NQ", "NS", "N_HELICES", "PAPER_DOFS", "PARAM_ORDER", "SHAPES", "INTEGER", "TOPOLOGY"]

#: Displacement DOFs and states (displacements, then their tau-derivatives) of the C code.
NQ = 24
NS = 48
#: Helices of the C code's mesh loop (the two halves of the herringbone pair).
N_HELICES = 2

#: The DOFs of the C layout, in its order, by their names in the ``paper`` train: x, y, z, theta of
#: the gears g1..g4 (g1, g3 the pinion's helices, g2, g4 the wheel's), then x, y of the bearing
#: nodes nA1, nA2, nB1, nB2 (the 24-DOF model's order before the redesign).
PAPER_DOFS = tuple(f"g{j}.{c}" for j in (1, 2, 3, 4) for c in ("x", "y", "z", "theta")) + tuple(
    f"n{b}.{c}" for b in ("A1", "A2", "B1", "B2") for c in ("x", "y"))

#: The arrays of the record, in the field order of ``yard_params`` (per-point ones have a trailing P axis).
PARAM_ORDER = (
    "minv", "el_i", "el_j", "el_k", "el_c",
    "mesh_dof", "mesh_g", "kap0", "kap_a", "kap_b", "mesh_c", "mesh_b", "contact_only", "te_amp", "te_phase",
    "f_const", "f_fluct", "fluct_ratio",
    "brg_dof", "brg_kn", "brg_clear", "brg_exp", "n_balls", "cage_ratio", "cage_phase", "ball_c0", "ball_s0",
    "omega",
)

#: Shape of each array (see the module docstring for the symbols).
SHAPES = {
    "minv": (NQ, "P"), "el_i": ("ne",), "el_j": ("ne",), "el_k": ("ne", "P"), "el_c": ("ne", "P"),
    "mesh_dof": (N_HELICES, "nk"), "mesh_g": (N_HELICES, "nk", "P"), "kap0": (N_HELICES, "P"),
    "kap_a": (N_HELICES, "nh", "P"), "kap_b": (N_HELICES, "nh", "P"), "mesh_c": (N_HELICES, "P"),
    "mesh_b": (N_HELICES, "P"), "contact_only": None, "te_amp": (N_HELICES, "P"), "te_phase": (N_HELICES,),
    "f_const": (NQ, "P"), "f_fluct": (NQ, "P"), "fluct_ratio": None,
    "brg_dof": ("nb", 2), "brg_kn": ("nb", "P"), "brg_clear": ("nb", "P"), "brg_exp": ("nb",),
    "n_balls": ("nb",), "cage_ratio": ("nb",), "cage_phase": ("nb",), "ball_c0": ("nb", "z"),
    "ball_s0": ("nb", "z"), "omega": ("P",),
}
#: Arrays of int64 (every other array is float64).
INTEGER = frozenset({"el_i", "el_j", "mesh_dof", "brg_dof", "n_balls"})
#: Arrays fixed at compile time by ``build(specialize_for=...)`` (with ``contact_only``).
TOPOLOGY = ("el_i", "el_j", "mesh_dof", "brg_dof", "n_balls", "brg_exp")
