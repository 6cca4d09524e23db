"""Outputs of a planetary stage in planetary terms: the load-sharing factor of every planet in each mesh path.

A stage's meshes are named ``<stage>.<member>-<planet>`` (``stage1.sun-p1``, ``stage1.ring-p2``; their two
helices ``.1``, ``.2`` for a herringbone stage; :mod:`herringbone.model.planetary.train_stage`). The
load-sharing factor of planet n in a path (sun-planet or ring-planet meshes) is

    L_n = N F_n / sum_m F_m,

N the number of planets and F the mesh force (both helices of a herringbone mesh): 1 for every planet
when they share the load equally (Kahraman 1994; Ligata, Kahraman and Singh 2008 use its peak over a
mesh cycle).
"""

from __future__ import annotations

import numpy as np

__all__ = ["planet_paths", "load_sharing_factor"]

#: The mesh paths of a stage, by the central member that meshes with the planets.
PATHS = ("sun", "ring")


def planet_paths(spec, meshes: list[str]) -> tuple[list[str], dict[str, list[int]]] | None:
    """Planet names and, per path, the positions in ``meshes`` of its meshes in planet order; None unless
    ``spec`` is a planetary stage."""
    info = spec.info.get("planetary")
    if info is None:
        return None
    stage = info["stage"]
    planets: list[str] = []
    where: dict[tuple[str, str], int] = {}
    for k, m in enumerate(meshes):
        if not m.startswith(f"{stage}.") or "-" not in m:  # a shaft mesh of a train with a stage beside shafts
            continue
        body, planet = m.rsplit("-", 1)
        member = body.removeprefix(f"{stage}.")
        if member in PATHS:
            where[(member, planet)] = k
            if planet not in planets:
                planets.append(planet)
    return planets, {path: [where[(path, p)] for p in planets] for path in PATHS}


def load_sharing_factor(force: np.ndarray, positions: list[int]) -> np.ndarray:
    """L_n = N F_n / sum F of the meshes at ``positions`` (last axis of ``force``, any leading axes);
    NaN where the path carries no load."""
    f = np.asarray(force, dtype=float)[..., positions]
    total = f.sum(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total != 0.0, len(positions) * f / total, np.nan)
