"""The weights of the Galerkin projection of a time-domain Jacobian in harmonic balance.

Block (g, h) of the harmonic-balance Jacobian of a time-domain Jacobian A_j at the AFT samples
theta_j is ``sum_j P[g, j] E[j, h] A_j`` (:mod:`herringbone.resonance.hb`: E the (N, 2H+1) Fourier
basis, P = (2/N) E^T with its first row halved). By the product-to-sum identities the weights
``P[g, j] E[j, h]`` are fixed combinations of cos(k theta_j) and sin(k theta_j), k = 0..2H, so the
sums are combinations of the 2(2H+1) discrete Fourier coefficients of A: computing those first
costs 2(2H+1) N products per entry of A instead of (2H+1)^2 N.
"""

from __future__ import annotations

import numpy as np

__all__ = ["galerkin_weights"]


def galerkin_weights(theta: np.ndarray, H: int, N: int) -> tuple[np.ndarray, np.ndarray]:
    """The rows F (2(2H+1), N) = [cos(k theta); sin(k theta)], k = 0..2H, and the weights
    W (G^2, 2(2H+1)) with ``(W @ F)[g*G + h, j] = P[g, j] E[j, h]`` (P = (2/N) E^T, first row halved).

    Column g of E is (c, k) = cos(k theta) (g = 0 or 2k-1) or (s, k) = sin(k theta) (g = 2k), and, with
    ``c_m`` = cos(m theta) and ``s_m`` = sin(m theta),
    ``(c,k)(c,l) = [c_|k-l| + c_k+l]/2``, ``(s,k)(s,l) = [c_|k-l| - c_k+l]/2``,
    ``(c,k)(s,l) = [s_k+l + sgn(l-k) s_|l-k|]/2``, ``(s,k)(c,l) = [s_k+l + sgn(k-l) s_|k-l|]/2``.

    Parameters
    ----------
    theta : ndarray (N,)
        The AFT sample angles 2 pi j / N.
    H : int
        Harmonics.
    N : int
        Samples.
    """
    G = 2 * H + 1          # basis functions
    K = 2 * H + 1          # frequencies 0..2H of the products
    F = np.concatenate([np.cos(np.outer(np.arange(K), theta)), np.sin(np.outer(np.arange(K), theta))])
    kind = ["c"] + ["c", "s"] * H
    order = [0] + [k for k in range(1, H + 1) for _ in (0, 1)]
    W = np.zeros((G, G, 2 * K))
    for g in range(G):
        for h in range(G):
            k, l = order[g], order[h]
            d, sm = abs(k - l), k + l
            if kind[g] == "c" and kind[h] == "c":
                W[g, h, d] += 0.5
                W[g, h, sm] += 0.5
            elif kind[g] == "s" and kind[h] == "s":
                W[g, h, d] += 0.5
                W[g, h, sm] -= 0.5
            else:
                sg = np.sign(l - k) if kind[g] == "c" else np.sign(k - l)
                W[g, h, K + sm] += 0.5
                W[g, h, K + d] += 0.5 * sg
    W *= 2.0 / N
    W[0] *= 0.5
    return F, W.reshape(G * G, 2 * K)
