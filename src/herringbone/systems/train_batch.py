"""A batch of parameter points of one train, packed for the kernel generated per family set.

The System contract of :mod:`herringbone.systems.base`: points may differ in any per-point array of the spec; the shared arrays (topology, DOF indices, phases,
frequency and cage ratios, numbers of rolling elements) must be equal, because the kernel
evaluates the time-dependent terms once for all points. The kernel is
:func:`herringbone.kernels.codegen.train_kernel` of the spec's families; each family's arrays
are packed by its kernel module's ``pack``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from types import ModuleType

import numpy as np

from ..kernels.codegen import family_kernel, train_kernel
from ..kernels.threads import threads_for
from ..model.elements import helical_mesh, helical_mesh_kernel, linear_kernel
from ..model.elements.packing import same, stack
from ..model.spec import DynamicsSpec

__all__ = ["TrainBatch", "train_batch"]


@dataclass(frozen=True)
class TrainBatch:
    """P points of a train as kernel arrays (the System contract of :mod:`herringbone.systems.base`).

    Attributes
    ----------
    specs : tuple of DynamicsSpec
    glob : tuple
        minv, f_const, f_fluct (n, P), omega (P,), fluct_ratio (float).
    lin : tuple
        The linear element table (fields of :data:`herringbone.model.elements.linear_kernel.FIELDS`).
    fams : tuple of tuple
        Each family's packed arrays, in the order of ``kernel.FAMILIES`` (the spec's families).
    kernel : module
        The generated kernel (:func:`herringbone.kernels.codegen.train_kernel`).
    """

    specs: tuple[DynamicsSpec, ...]
    glob: tuple
    lin: tuple
    fams: tuple
    kernel: ModuleType

    time_unit = "1 (tau = omega_n t)"

    @property
    def size(self) -> int:
        return len(self.specs)

    @property
    def n_state(self) -> int:
        return 2 * self.specs[0].n_dof

    @property
    def omega(self) -> np.ndarray:
        return self.glob[3]

    @property
    def period(self) -> np.ndarray:
        return 2.0 * np.pi / self.glob[3]

    @property
    def state_names(self) -> tuple[str, ...]:
        names = self.specs[0].dof_names
        return tuple(names) + tuple(f"d{n}" for n in names)

    def family_arrays(self, family: str) -> tuple | None:
        """The packed arrays of ``family`` (None if the train has none)."""
        fams = self.kernel.FAMILIES
        return self.fams[fams.index(family)] if family in fams else None

    def rhs(self, psi: float, y: np.ndarray) -> np.ndarray:
        """Compiled dy/dtau of all points at reference-mesh phase ``psi``; ``y`` (2 n, P)."""
        return self.kernel.rhs_batch(float(psi), np.ascontiguousarray(y, dtype=float), self.glob, self.lin, self.fams)

    def rhs_at(self, psi: float, y: np.ndarray) -> np.ndarray:
        return self.rhs(psi, y)

    def advance(self, y, step0, n_steps, steps_per_period, out, rec0, record_every, diverged_at, psi0: float = 0.0,
                limit: float = 1e9) -> None:
        """Advance ``y`` (2 n, P) in place by ``n_steps`` compiled RK4 steps (records to ``out[rec0 + k]``)."""
        with threads_for(y.shape[1], n_steps):  # little work: fewer threads, no thread wake-ups
            self.kernel.rk4_run(y, int(step0), int(n_steps), int(steps_per_period), float(psi0), int(record_every),
                                out, int(rec0), diverged_at, float(limit), self.glob, self.lin, self.fams)

    def at_speed(self, omega, f_const=None) -> "TrainBatch":
        """The batch with other excitation frequencies (and mean loads), every other array shared.

        For a run with a time-varying speed (:mod:`herringbone.results.run_up`): the kernel reads omega_e
        (its step dtau = dpsi / omega_e and the rates of the time-dependent terms) from ``glob`` at
        every call, so a run continued by another :meth:`advance` call at the returned batch carries
        on at the new speed with a continuous phase. ``specs`` keep their own (nominal) ``omega``.

        Parameters
        ----------
        omega : float or ndarray (P,)
            omega_e = omega_m / omega_n of every point.
        f_const : ndarray (n, P), optional
            Mean load of every point (default: unchanged).
        """
        minv, fc, ff, _, ratio = self.glob
        w = np.ascontiguousarray(np.broadcast_to(np.asarray(omega, dtype=float), (self.size,)))
        fc = fc if f_const is None else np.ascontiguousarray(np.asarray(f_const, dtype=float).reshape(fc.shape))
        return replace(self, glob=(minv, fc, ff, w, ratio))

    def observe(self, psi: np.ndarray, y: np.ndarray) -> dict[str, np.ndarray]:
        """Dynamic deflection of every helix, ``delta.<helix>`` (n, P), of records y (n, 2 n_dof, P)."""
        mesh = self.family_arrays(helical_mesh.FAMILY)
        if mesh is None:
            return {}
        dof, g, e0 = mesh[0], mesh[1], mesh[8]
        psi = np.asarray(psi, dtype=float)
        te = helical_mesh_kernel.packed_transmission_error(mesh, psi)
        out = {}
        for h, name in enumerate(self.specs[0].families[helical_mesh.FAMILY].names):
            out[f"delta.{name}"] = np.einsum("kp,nkp->np", g[h], y[:, dof[h], :]) - e0[h][None, :] - te[h]
        return out

    def neutral_directions(self) -> np.ndarray | None:
        """The rigid rotation as a position and a velocity direction, (2 n, 2), or None."""
        phi = self.specs[0].rigid_modes
        if phi.shape[1] == 0:
            return None
        n = phi.shape[0]
        out = np.zeros((2 * n, 2))
        out[:n, 0] = phi[:, 0]
        out[n:, 1] = phi[:, 0]
        return out

    def take(self, indices) -> "TrainBatch":
        return train_batch([self.specs[i] for i in np.asarray(indices)])

    def tiled(self, k: int) -> "TrainBatch":
        return train_batch(list(self.specs) * k)


def train_batch(specs: Sequence[DynamicsSpec]) -> TrainBatch:
    """Pack specs of one train (differing only in per-point values) into a :class:`TrainBatch`."""
    if len(specs) == 0:
        raise ValueError("specs must contain at least one parameter point")
    specs = tuple(specs)
    same(specs, "DOF names", lambda s: np.array(s.dof_names))
    families = tuple(same(specs, "families", lambda s: np.array(list(s.families), dtype=str)).tolist())
    fluct = float(same(specs, "fluct_ratio", lambda s: s.fluct_ratio))
    glob = (stack([1.0 / s.mass for s in specs]), stack([s.f_const for s in specs]),
            stack([s.f_fluct for s in specs]), np.ascontiguousarray([s.omega for s in specs], dtype=float), fluct)
    lin = linear_kernel.pack([s.linear for s in specs])
    fams = tuple(family_kernel(f).pack([s.families[f] for s in specs]) for f in families)
    return TrainBatch(specs=specs, glob=glob, lin=lin, fams=fams, kernel=train_kernel(families))
