"""How many RK4 steps per excitation period a system needs: stability judged on its fastest linear mode.

The classical RK4 method is stable for a linear mode with eigenvalue lambda while
``|R(lambda h)| <= 1``, ``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24``. On the imaginary axis
(undamped oscillation) the limit is ``|lambda h| <= 2 sqrt(2) = 2.83``; the region contains
the whole left half-disc ``|z| <= 2.6156`` (damped and overdamped modes included; the
radius is the smallest boundary distance over the left half-plane, computed from R).

The requirement used here is ``h |lambda|_max <= 2 sqrt(2) / SAFETY`` with ``SAFETY = 2``,
that is ``h |lambda|_max <= 1.414``: a factor 1.85 inside the half-disc, kept for what the
linearisation at the static equilibrium does not see (Hertz contacts stiffen under
dynamic load, contacts open and close). At that step the fastest mode is still
integrated with an amplification error below 5 % per step (``|R(i sqrt 2)| = 0.957``).

For a gear train (:class:`~herringbone.model.spec.DynamicsSpec`), ``lambda`` are the
eigenvalues of the first-order system linearised at the static equilibrium, with every
helix in contact at the peak (not the mean) of its mesh-stiffness wave, the tangent
stiffness of the loaded rolling elements, and every damping term (linear elements and the
damping of each family, e.g. the mesh damping). With the step ``h = 2 pi / (omega_e N)``
in dimensionless time tau, N steps per excitation period must satisfy
``N >= 2 pi |lambda|_max / (omega_e 1.414)``, and never fewer than :data:`MIN_STEPS`.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..errors import ConfigError

__all__ = [
    "RK4_IMAGINARY_LIMIT",
    "SAFETY",
    "MIN_STEPS",
    "max_step_rate",
    "steps_needed",
    "linearised_operator",
    "train_max_rate",
    "minimum_steps_per_period",
    "check_steps_per_period",
]

#: RK4's stability limit on the imaginary axis, |lambda h| <= 2 sqrt(2).
RK4_IMAGINARY_LIMIT = 2.0 * math.sqrt(2.0)
#: Safety factor on that limit (see the module docstring).
SAFETY = 2.0
#: The integrators' absolute floor of steps per excitation period.
MIN_STEPS = 16


def max_step_rate() -> float:
    """The largest allowed ``|lambda|_max h`` (= 2 sqrt(2) / SAFETY = 1.414)."""
    return RK4_IMAGINARY_LIMIT / SAFETY


def steps_needed(rate: float, period: float) -> int:
    """Steps per period needed for a fastest linear rate ``|lambda|_max`` = ``rate`` [1/time unit].

    Parameters
    ----------
    rate : float
        Largest eigenvalue modulus of the linearised system, in the reciprocal unit of ``period``.
    period : float
        Excitation period in the same time unit.

    Returns
    -------
    int
        ``max(MIN_STEPS, ceil(rate period / max_step_rate()))``; a huge number for a non-finite rate.
    """
    if not math.isfinite(rate * period):
        return 2**62
    return max(MIN_STEPS, math.ceil(rate * period / max_step_rate() - 1e-9))


def _teeth_in_contact_at_peak(spec):
    """``spec`` with every helix at the peak of its stiffness wave and no backlash (teeth in contact)."""
    from ..model.elements import helical_mesh

    blk = spec.families.get(helical_mesh.FAMILY)
    if blk is None:
        return spec
    phase = np.linspace(0.0, 2.0 * np.pi, 721)  # one mesh period of every helix (frequency ratio 1 below)
    unit = replace(blk, shared={**blk.shared, "freq_ratio": np.ones(len(blk))})
    peak = np.maximum(helical_mesh.stiffness(unit, phase).max(axis=1), blk.per_point["kap0"])
    stiff = blk.with_per_point(kap0=peak, b=np.zeros(len(blk)))
    return replace(spec, families={**spec.families, helical_mesh.FAMILY: stiff})


def linearised_operator(spec, q: np.ndarray) -> np.ndarray:
    """First-order system matrix A (2 n, 2 n) of ``spec`` linearised at ``q`` for the step rule.

    ``A = [[0, I], [-M^-1 K_t, -M^-1 C_t]]`` with K_t the static tangent of the spec with every helix
    in contact at its peak stiffness (:meth:`DynamicsSpec.static_tangent`), and C_t the velocity
    derivative of the whole restoring force (linear damping and every family's, e.g. the mesh damping)
    at (q, q' = 0, psi = 0) (:meth:`DynamicsSpec.dynamic_jacobian`).
    """
    stiff = _teeth_in_contact_at_peak(spec)
    q = np.asarray(q, dtype=float)
    K = stiff.static_tangent(q)
    C = stiff.dynamic_jacobian(np.zeros(1), q[:, None], np.zeros((spec.n_dof, 1)))[1][0]
    minv = 1.0 / spec.mass
    n = spec.n_dof
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -minv[:, None] * K
    A[n:, n:] = -minv[:, None] * C
    return A


def train_max_rate(spec, equilibrium=None) -> float:
    """``|lambda|_max`` [per unit tau] of the train linearised at its static equilibrium.

    Parameters
    ----------
    spec : DynamicsSpec
    equilibrium : TrainEquilibrium, optional
        Computed (:func:`herringbone.systems.train_statics.static_equilibrium`) if not given.
    """
    from .train_statics import static_equilibrium

    eq = equilibrium if equilibrium is not None else static_equilibrium(spec)
    A = linearised_operator(spec, eq.q)
    if not np.all(np.isfinite(A)):
        return math.inf
    return float(np.abs(np.linalg.eigvals(A)).max())


def minimum_steps_per_period(spec, equilibrium=None) -> int:
    """The fewest RK4 steps per excitation period that the train ``spec`` allows (module docstring)."""
    return steps_needed(train_max_rate(spec, equilibrium), 2.0 * np.pi / spec.omega)


def check_steps_per_period(config, steps_per_period: int | None = None, *, equilibrium=None,
                           source: str = "integration.steps_per_period") -> int:
    """Refuse a step count below what RK4 needs for the train's fastest linearised mode.

    Parameters
    ----------
    config : RunConfig, HerringboneConfig, TrainConfig or DynamicsSpec
        The train (anything :func:`herringbone.config.run.as_run_config` accepts, or its built spec).
    steps_per_period : int, optional
        The count to check; default: the configuration's ``integration.steps_per_period`` (required
        with a DynamicsSpec).
    equilibrium : TrainEquilibrium, optional
        The static equilibrium of the train, if already computed.
    source : str
        Name of the setting in the message (a CLI option such as ``--steps-per-period`` may be given).

    Returns
    -------
    int
        The minimum number of steps per period.

    Raises
    ------
    ConfigError
        Naming ``source``, its value and the minimum.
    """
    from ..model.spec import DynamicsSpec

    if isinstance(config, DynamicsSpec):
        spec = config
        if steps_per_period is None:
            raise ValueError("steps_per_period must be given with a DynamicsSpec")
    else:
        from ..config.run import as_run_config

        run = as_run_config(config)
        spec = run.spec()
        if steps_per_period is None:
            steps_per_period = run.integration.steps_per_period
    rate = train_max_rate(spec, equilibrium)
    need = steps_needed(rate, 2.0 * np.pi / spec.omega)
    if steps_per_period < need:
        raise ConfigError([
            f"{source} = {steps_per_period}: too few RK4 steps per excitation period for this model; the minimum "
            f"is {need} (fastest linearised mode |lambda| = {rate:.4g} omega_n at omega_e = {spec.omega:.4g}; RK4 is "
            f"stable for |lambda| h <= 2 sqrt(2), required <= {max_step_rate():.3f} for a safety factor "
            f"{SAFETY:g}). Set {source} to at least {need}"
        ])
    return need
