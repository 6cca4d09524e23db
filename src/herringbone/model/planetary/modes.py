"""Natural frequencies and modes of a planetary stage, and their classification.

Lin and Parker (1999, J. Vib. Acoust. 121:316-321) proved that, for equally spaced identical
planets, every mode of the model of :mod:`.matrices` is one of three kinds:

* rotational: the central members only rotate (x_j = y_j = 0), every planet moves identically;
  simple (multiplicity 1);
* translational: the central members only translate (u_j = 0); in degenerate pairs
  (multiplicity 2);
* planet mode: the central members do not move; multiplicity N - 3 (none for N = 3).

:func:`classify` tests each group of equal frequencies against these rules on the whole
eigenspace (so the choice of basis of a degenerate pair does not matter); a group that fits
none (unequal spacing, accidental coincidences) is ``"mixed"``. With the carrier rotating the
eigenproblem is the gyroscopic one, ``(-w^2 M + i w Omega G + K - Omega^2 K_Omega) phi = 0``,
solved in state space; Omega = 0 gives the symmetric problem ``K phi = w^2 M phi``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from ..gyroscopic import gyroscopic_modes
from .matrices import (central_index, centripetal_matrix, dof_names, free_dofs, gyroscopic_matrix,
                       mass_matrix, planet_index, stiffness_matrix)
from .stage import CENTRAL, PlanetaryStage

__all__ = ["PlanetaryModes", "natural_modes", "classify", "frequency_groups",
           "ROTATIONAL", "TRANSLATIONAL", "PLANET", "MIXED"]

ROTATIONAL, TRANSLATIONAL, PLANET, MIXED = "rotational", "translational", "planet", "mixed"


@dataclass(frozen=True)
class PlanetaryModes:
    """Natural modes of a stage.

    Attributes
    ----------
    frequencies_Hz : ndarray (n_modes,)
        Ascending; rigid-body modes at 0.
    shapes : ndarray (n_dof, n_modes)
        Mode shapes on the full DOF table (grounded DOFs 0); real and mass-normalised at
        Omega_c = 0, complex (unit mass norm, ``phi^H M phi = 1``) otherwise.
    dof_names : list of str
    classes : list of str
        Per mode: ``rotational``, ``translational``, ``planet`` or ``mixed``.
    multiplicity : ndarray of int (n_modes,)
        Size of the group of equal frequencies the mode belongs to.
    carrier_speed_rad_s : float
    groups : list of (float, int, str)
        Per group of equal frequencies: its frequency [Hz], multiplicity and class.
    """

    frequencies_Hz: np.ndarray
    shapes: np.ndarray
    dof_names: list[str]
    classes: list[str]
    multiplicity: np.ndarray
    carrier_speed_rad_s: float = 0.0
    groups: list[tuple[float, int, str]] = field(default_factory=list)

    def to_dataset(self):
        """An xarray Dataset: ``frequency`` (mode) [Hz], ``shape`` (dof, mode) [m], ``mode_class``."""
        import xarray as xr
        ds = xr.Dataset(
            {"frequency": ("mode", self.frequencies_Hz, {"units": "Hz"}),
             "shape": (("dof", "mode"), self.shapes, {"units": "m", "normalisation": "phi^H M phi = 1 kg"}),
             "mode_class": ("mode", np.asarray(self.classes)),
             "multiplicity": ("mode", self.multiplicity)},
            coords={"dof": self.dof_names, "mode": np.arange(len(self.frequencies_Hz))},
            attrs={"carrier_speed_rad_s": self.carrier_speed_rad_s, "model": "Lin and Parker (1999)"})
        return ds


def frequency_groups(freq_hz: np.ndarray, rel_tol: float = 1e-6) -> list[np.ndarray]:
    """Indices of the modes grouped by equal frequency (ascending input), within ``rel_tol`` of the largest."""
    scale = max(float(np.max(np.abs(freq_hz))) if len(freq_hz) else 1.0, 1.0)
    groups, cur = [], [0]
    for i in range(1, len(freq_hz)):
        if abs(freq_hz[i] - freq_hz[cur[0]]) <= rel_tol * scale:
            cur.append(i)
        else:
            groups.append(np.array(cur))
            cur = [i]
    if len(freq_hz):
        groups.append(np.array(cur))
    return groups


def _rows(stage: PlanetaryStage, what: str) -> np.ndarray:
    idx = []
    for m in CENTRAL:
        j = central_index(m)
        idx += {"translation": [j, j + 1], "rotation": [j + 2], "all": [j, j + 1, j + 2]}[what]
    return np.array(idx)


def classify(stage: PlanetaryStage, shapes: np.ndarray, tol: float = 1e-6) -> str:
    """Class of one eigenspace (columns of ``shapes``, full DOF table) by Lin and Parker's rules.

    Parameters
    ----------
    shapes : ndarray (n_dof, k)
        A basis of the eigenspace (real or complex).
    tol : float
        Relative size below which a part of the motion counts as zero.
    """
    v = np.asarray(shapes)
    if v.ndim == 1:
        v = v[:, None]
    total = np.linalg.norm(v)
    if total == 0.0:
        return MIXED

    def small(rows):
        return np.linalg.norm(v[rows]) <= tol * total

    if small(_rows(stage, "all")):
        return PLANET
    planets = np.stack([v[planet_index(n):planet_index(n) + 3] for n in range(stage.n_planets)])
    identical = np.linalg.norm(planets - planets[0]) <= tol * total
    if small(_rows(stage, "translation")) and identical:
        return ROTATIONAL
    if small(_rows(stage, "rotation")):
        return TRANSLATIONAL
    return MIXED


def _stationary(m, k):
    w2, phi = sla.eigh(k, m)
    w2 = np.where(w2 < 0.0, 0.0, w2)          # rigid-body modes come out at -1e-9 relative
    return np.sqrt(w2), phi


def natural_modes(stage: PlanetaryStage, carrier_speed_rad_s: float = 0.0,
                  rel_tol: float = 1e-6) -> PlanetaryModes:
    """Natural frequencies and modes, classified.

    Parameters
    ----------
    stage : PlanetaryStage
    carrier_speed_rad_s : float
        Omega_c; 0 gives the stationary model (no gyroscopic or centripetal terms).
    rel_tol : float
        Relative tolerance for equal frequencies and for zero parts of a mode.

    Returns
    -------
    PlanetaryModes
    """
    free = free_dofs(stage)
    m = mass_matrix(stage)[np.ix_(free, free)]
    k = stiffness_matrix(stage)[np.ix_(free, free)]
    if carrier_speed_rad_s == 0.0:
        w, phi_r = _stationary(m, k)
    else:
        om = float(carrier_speed_rad_s)
        k_eff = k - om ** 2 * centripetal_matrix(stage)[np.ix_(free, free)]
        w, phi_r = gyroscopic_modes(m, k_eff, om * gyroscopic_matrix(stage)[np.ix_(free, free)])
    phi = np.zeros((len(free), len(w)), dtype=phi_r.dtype)
    phi[free] = phi_r
    f = w / (2.0 * np.pi)
    classes = [""] * len(f)
    mult = np.zeros(len(f), dtype=int)
    groups = []
    for grp in frequency_groups(f, rel_tol):
        c = classify(stage, phi[:, grp], tol=max(rel_tol, 1e-9) * 10.0)
        for i in grp:
            classes[i] = c
            mult[i] = len(grp)
        groups.append((float(np.mean(f[grp])), len(grp), c))
    return PlanetaryModes(f, phi, dof_names(stage), classes, mult, float(carrier_speed_rad_s), groups)
