"""Natural modes of a gyroscopic linear system, ``M q'' + G q' + K q = 0`` with G skew (no damping).

The one solver of this eigenproblem (the planetary core, :mod:`herringbone.model.planetary.modes`,
and the trains, :func:`herringbone.systems.train_statics.modal_analysis`): in state space,
``z' = A z`` with ``A = [[0, I], [-M^-1 K, -M^-1 G]]``, eigenvalues ``i w`` of an undamped
gyroscopic system with K positive semi-definite; one of each conjugate pair is kept (the n
eigenvalues of largest imaginary part; rigid modes at 0), shapes normalised ``phi^H M phi = 1`` with
their largest entry real.
"""

from __future__ import annotations

import numpy as np

__all__ = ["gyroscopic_modes"]


def gyroscopic_modes(m: np.ndarray, k: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies and complex shapes of ``M q'' + G q' + K q = 0``.

    Parameters
    ----------
    m : ndarray (n, n)
        Mass matrix, symmetric positive definite.
    k : ndarray (n, n)
        Stiffness matrix (centripetal terms included).
    g : ndarray (n, n)
        The velocity coupling (skew for a gyroscopic system), in the units of ``m`` per time.

    Returns
    -------
    w : ndarray (n,)
        |Im lambda| ascending, in the inverse time unit of ``g`` and ``sqrt(k / m)``.
    phi : ndarray (n, n) complex
        Displacement part of each eigenvector, ``phi^H M phi = 1``, largest entry real.
    """
    n = m.shape[0]
    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ k, -minv @ g]])
    lam, z = np.linalg.eig(a)
    order = np.argsort(-lam.imag)[:n]
    lam, phi = lam[order], z[:n, order]
    w = np.abs(lam.imag)
    for i in range(n):
        norm = np.sqrt(np.real(np.conj(phi[:, i]) @ m @ phi[:, i]))
        if norm > 0:
            phi[:, i] /= norm
        j = np.argmax(np.abs(phi[:, i]))
        phi[:, i] *= np.exp(-1j * np.angle(phi[j, i]))
    s = np.argsort(w)
    return w[s], phi[:, s]
