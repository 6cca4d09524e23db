"""Linear spring-dampers between two DOFs (or one DOF and ground): the spec's linear element table.

Physically an element of stiffness k and damping c acts on u = q_i - q_j (j = ground: u = q_i)
with the force -(k u + c u') on i and the opposite on j. In the scaled coordinates
q = L S q_bar (docs/model.md §7) this becomes u_bar = g_i q_bar_i + g_j q_bar_j with
g_i = S_i, g_j = -S_j, stiffness k_bar = k/k_ref and damping c_bar = c/(m_e omega_n); the
generalised force is -(g_i, g_j) (k_bar u_bar + c_bar u_bar'). Keeping both coefficients lets an
element join DOFs of different scales (a coupling between two shafts' rotations).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LinearElement", "LinearTable", "linear_table"]


@dataclass(frozen=True)
class LinearElement:
    """One physical spring-damper (SI).

    Attributes
    ----------
    name : str
    i, j : int
        DOF indices; ``j = -1`` for ground.
    k : float
        Stiffness [N/m or N m/rad].
    c : float
        Damping [N s/m or N m s/rad].
    """

    name: str
    i: int
    j: int
    k: float
    c: float


@dataclass(frozen=True)
class LinearTable:
    """Scaled linear elements as arrays, shape (E,) each.

    Attributes
    ----------
    names : tuple of str
    i, j : ndarray int64
        DOF indices (j = -1: ground).
    gi, gj : ndarray
        Coefficients of u_bar = gi q_i + gj q_j (gj = 0 for ground).
    k, c : ndarray
        Dimensionless stiffness and damping (per point).
    """

    names: tuple[str, ...]
    i: np.ndarray
    j: np.ndarray
    gi: np.ndarray
    gj: np.ndarray
    k: np.ndarray
    c: np.ndarray

    def _assemble(self, coef: np.ndarray, n: int) -> np.ndarray:
        A = np.zeros((n, n))
        for e in range(len(self.names)):
            i, j, a, b, v = self.i[e], self.j[e], self.gi[e], self.gj[e], coef[e]
            A[i, i] += v * a * a
            if j >= 0:
                A[j, j] += v * b * b
                A[i, j] += v * a * b
                A[j, i] += v * a * b
        return A

    def _assembled(self, which: str, n: int) -> np.ndarray:
        """A copy of the matrix of ``self.k`` or ``self.c`` (``which``), assembled once per table and n (a table is
        immutable: a static solve asks for K at every Newton iteration)."""
        memo = self.__dict__.setdefault("_memo", {})  # not a field: dataclass equality and repr ignore it
        if (which, n) not in memo:
            memo[which, n] = self._assemble(getattr(self, which), n)
        return memo[which, n].copy()

    def stiffness_matrix(self, n: int) -> np.ndarray:
        """K_bar (n, n) of the linear elements."""
        return self._assembled("k", n)

    def damping_matrix(self, n: int) -> np.ndarray:
        """C_bar (n, n) of the linear elements."""
        return self._assembled("c", n)


def linear_table(elements: list[LinearElement], scale: np.ndarray, k_ref: float, c_ref: float) -> LinearTable:
    """Scale physical elements: ``scale`` is S (n_dof,), ``k_ref`` [N/m] and ``c_ref`` = m_e omega_n [N s/m]."""
    i = np.array([e.i for e in elements], dtype=np.int64)
    j = np.array([e.j for e in elements], dtype=np.int64)
    gi = scale[i] if len(elements) else np.zeros(0)
    gj = np.where(j >= 0, -scale[np.maximum(j, 0)], 0.0) if len(elements) else np.zeros(0)
    return LinearTable(
        names=tuple(e.name for e in elements), i=i, j=j, gi=np.asarray(gi, dtype=float), gj=np.asarray(gj, dtype=float),
        k=np.array([e.k / k_ref for e in elements]), c=np.array([e.c / c_ref for e in elements]),
    )
