"""Any ODE system written as a numba function, as a :class:`~herringbone.systems.base.System`.

Example: the forced Duffing oscillator in a few lines::

    import numba, numpy as np
    from herringbone.systems.ode import ODESystem

    @numba.njit
    def duffing(t, y, p, dy):          # p = (delta, alpha, beta, gamma, omega)
        dy[0] = y[1]
        dy[1] = -p[0] * y[1] - p[1] * y[0] - p[2] * y[0] ** 3 + p[3] * np.cos(p[4] * t)

    sys = ODESystem(duffing, params=[[0.3], [-1.0], [1.0], [0.5], [1.2]],
                    period=2 * np.pi / 1.2, state_names=("x", "v"))

Any analysis function of :mod:`herringbone.analysis` then accepts ``sys``.

What a user passes is checked before anything runs, because the compiled kernel does no
bounds checking (a parameter vector shorter than the function reads, or fewer state
names than the function writes, would silently read or write the wrong memory):

* ``f`` must be a numba function (a plain Python function is refused with the advice to
  decorate it with ``numba.njit``), callable as ``f(t, y, p, dy)`` on float64 arrays;
* **probe calls with guarded arrays**: ``f`` is called, compiled as the kernel calls it,
  on ``y``, ``p`` and ``dy`` that are exact-length views into longer buffers whose tail
  (the guard) holds sentinels. A read beyond ``p`` or ``y`` shows as a result that turns
  non-finite when the guard holds NaN while it is finite when the guard holds a finite
  value; a write beyond ``dy`` changes the guard; a component of ``dy`` left unwritten
  keeps its sentinel. The views have the declared lengths, so ``len(y)`` and
  ``y.shape`` inside ``f`` behave exactly as in the kernel, and no access within the
  guard leaves the buffers. This was preferred to requiring an explicit parameter count
  (which the user can get wrong in the same way) and to calling the pure-Python
  ``f.py_func`` (which may use numba-only features). A read guarded by a branch the probe
  states do not take is not seen. A function that passed with ``n_par`` parameters and ``n``
  states is not probed again in the process for those sizes (a continuation or sweep builds a
  system per block of points: the probe calls cost more than the integration of a block);
* ``advance`` refuses fewer than 16 steps per period, and fewer than RK4 stability needs
  for the fastest mode of the finite-difference Jacobian at the state where integration
  starts (:mod:`herringbone.systems.stepping`, checked once per step count).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from ..kernels.specialise import rhs, rk4_run
from ..kernels.threads import threads_for
from .base import NamedStates
from .stepping import MIN_STEPS, max_step_rate, steps_needed

__all__ = ["ODESystem"]

#: Length of the guard zone behind each probed array.
_GUARD = 64
_SOURCE = "ODESystem"
#: (f, n_par, n_state) of the functions that passed their probe in this process.
_PROBED: set = set()


def _refuse(problem: str):
    raise ConfigError([problem], _SOURCE)


def checked_params(params, refuse) -> np.ndarray:
    """``params`` as a finite float array (n_par, P) (a 1-D array is one point), else ``refuse(message)``."""
    try:
        p = np.asarray(params, dtype=float)
    except (TypeError, ValueError):
        refuse("params: must be an array of numbers of shape (n_par, P) or (n_par,)")
    if p.ndim == 1:
        p = p[:, None]
    if p.ndim != 2 or p.shape[0] == 0 or p.shape[1] == 0:
        refuse(f"params: must have shape (n_par, P) with n_par >= 1 and P >= 1; got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        refuse(f"params: must be finite; got {int(np.sum(~np.isfinite(p)))} NaN or infinite value(s)")
    return p


def checked_state_names(state_names, refuse) -> tuple[str, ...]:
    """``state_names`` as a tuple of distinct strings, else ``refuse(message)``."""
    if isinstance(state_names, str) or not all(isinstance(s, str) for s in state_names):
        refuse(f"state_names = {state_names!r}: must be a sequence of strings, one per state component")
    names = tuple(state_names)
    if not names or len(set(names)) != len(names):
        refuse(f"state_names = {names!r}: must be non-empty and without repeats")
    return names


def _is_numba_function(f) -> bool:
    from numba.extending import is_jitted

    return is_jitted(f)


def _check_signature(f) -> None:
    """``f`` must take the four arguments (t, y, p, dy)."""
    import inspect

    try:
        inspect.signature(f.py_func).bind(0.0, None, None, None)
    except (TypeError, ValueError, AttributeError):
        try:
            shown = str(inspect.signature(f.py_func))
        except (TypeError, ValueError, AttributeError):
            shown = "(?)"
        _refuse(f"f{shown}: must take four arguments f(t, y, p, dy) and write dy/dt into dy")


def _guarded(values: np.ndarray, guard: float) -> tuple[np.ndarray, np.ndarray]:
    """(buffer, view): a view of ``values``' length into a buffer whose tail holds ``guard``."""
    buf = np.full(values.size + _GUARD, guard)
    buf[: values.size] = values
    return buf, buf[: values.size]


def _call(f, t: float, y: np.ndarray, p: np.ndarray, n: int, y_guard: float, p_guard: float, dy_fill: float):
    """One probe call; returns the whole dy buffer (n + guard)."""
    _, yv = _guarded(y, y_guard)
    _, pv = _guarded(p, p_guard)
    dbuf, dv = _guarded(np.full(n, dy_fill), dy_fill)
    f(float(t), yv, pv, dv)
    return dbuf


def _first_read(f, t, y, p, n, which: str) -> int | None:
    """Index (>= len) of the first guard element of ``which`` ('y' or 'p') whose NaN spoils the result."""
    base = y if which == "y" else p
    for j in range(_GUARD):
        buf = np.full(base.size + _GUARD, 0.5)
        buf[: base.size] = base
        buf[base.size + j] = np.nan
        view = buf[: base.size]
        _, other = _guarded(p if which == "y" else y, 0.5)
        dbuf, dv = _guarded(np.zeros(n), 0.0)
        if which == "y":
            f(float(t), view, other, dv)
        else:
            f(float(t), other, view, dv)
        if not np.all(np.isfinite(dv)):
            return base.size + j
    return None


def _probe(f, params: np.ndarray, period: np.ndarray, n: int) -> None:
    """Probe calls of ``f`` with guarded arrays (module docstring); a ConfigError for what they reveal."""
    n_par = params.shape[0]
    cols = sorted({0, params.shape[1] - 1})
    states = [0.1 * (1.0 + np.arange(n)), -0.37 * (1.0 + 0.5 * np.arange(n))]
    unwritten = set(range(n))
    called = False  # at least one probe call returned
    for c in cols:
        p = params[:, c].copy()
        for k, y in enumerate(states):
            t = (0.0, 0.3)[k] * period[c]
            try:
                finite = _call(f, t, y, p, n, 0.5, 0.5, np.nan)
                other = _call(f, t, y, p, n, 0.5, 0.5, 1.5e300)
            except Exception as err:  # noqa: BLE001 - the user's function; its error becomes the message
                if type(err).__module__.startswith("numba"):
                    first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
                    _refuse(f"f: calling f(t, y, p, dy) with t a float64 and y (length {n}), p (length {n_par}) "
                            f"and dy (length {n}) float64 arrays failed: {first}")
                continue  # a failure at this probe state (e.g. a domain error) says nothing about the sizes
            called = True
            wrote_beyond = [n + j for j in range(_GUARD) if not (np.isnan(finite[n + j]) and other[n + j] == 1.5e300)]
            if wrote_beyond:
                _refuse(f"state_names: f writes dy[{wrote_beyond[-1]}], but state_names has {n} name(s) (the state "
                        f"dimension); give one name per state component (at least {wrote_beyond[-1] + 1})")
            unwritten &= {i for i in range(n) if np.isnan(finite[i]) and other[i] == 1.5e300}
            if not np.all(np.isfinite(finite[:n])):
                continue  # not finite even with finite guards: inconclusive at this state
            for which, guard_nan in (("p", (0.5, np.nan)), ("y", (np.nan, 0.5))):
                spoiled = _call(f, t, y, p, n, guard_nan[0], guard_nan[1], 0.0)
                if np.all(np.isfinite(spoiled[:n])):
                    continue
                j = _first_read(f, t, y, p, n, which)
                j = (n_par if which == "p" else n) if j is None else j
                if which == "p":
                    _refuse(f"params: f reads p[{j}], but params has {n_par} rows (one row per parameter, one "
                            f"column per point); give at least {j + 1} parameters")
                _refuse(f"state_names: f reads y[{j}], but state_names has {n} name(s) (the state dimension); "
                        f"give one name per state component (at least {j + 1})")
    if called and unwritten:
        i = min(unwritten)
        _refuse(f"state_names: f never writes dy[{i}] although state_names has {n} name(s); f must write every "
                f"component of dy (give as many names as f has states)")


@dataclass(frozen=True)
class ODESystem(NamedStates):
    """P parameter points of ``y' = f(t, y; p)`` integrated by the compiled generic RK4.

    Parameters
    ----------
    f : numba dispatcher
        ``f(t, y, p, dy)`` writing dy/dt into ``dy``.
    params : array_like (n_par, P) or (n_par,)
        Parameters of each point (one column per point).
    period : float or array_like (P,)
        Excitation period of each point (the sampling interval for an autonomous system).
    state_names : sequence of str
        Names of the state components; their number is the state dimension.
    time_unit : str
    """

    f: object
    params: np.ndarray
    period_: np.ndarray
    state_names: tuple[str, ...]
    time_unit: str = "1"
    observables: dict = field(default_factory=dict)

    def __init__(self, f, params, period, state_names: Sequence[str], time_unit: str = "1", observables=None):
        if not _is_numba_function(f):
            name = getattr(f, "__name__", type(f).__name__)
            _refuse(f"f = {name}: a plain Python function; decorate it with numba.njit (the RK4 kernel calls "
                    "f(t, y, p, dy) from compiled code)")
        _check_signature(f)
        p = checked_params(params, _refuse)
        try:
            per = np.broadcast_to(np.asarray(period, dtype=float), (p.shape[1],)).copy()
        except (TypeError, ValueError):
            _refuse(f"period: must be a number or an array of {p.shape[1]} numbers (one per point)")
        if np.any(~np.isfinite(per)) or np.any(per <= 0):
            _refuse(f"period = {per}: must be positive and finite")
        names = checked_state_names(state_names, _refuse)
        p = np.ascontiguousarray(p)
        if (f, p.shape[0], len(names)) not in _PROBED:
            _probe(f, p, per, len(names))
            _PROBED.add((f, p.shape[0], len(names)))
        object.__setattr__(self, "f", f)
        object.__setattr__(self, "params", p)
        object.__setattr__(self, "period_", per)
        object.__setattr__(self, "state_names", names)
        object.__setattr__(self, "time_unit", time_unit)
        object.__setattr__(self, "observables", dict(observables or {}))
        object.__setattr__(self, "_steps_checked", set())

    @property
    def period(self) -> np.ndarray:
        return self.period_

    def times(self, psi) -> np.ndarray:
        """Time of excitation phase ``psi`` for every point, shape psi.shape + (P,)."""
        return np.asarray(psi, dtype=float)[..., None] / (2 * np.pi) * self.period_

    def check_steps(self, steps_per_period: int, y: np.ndarray, t: np.ndarray | float = 0.0) -> int:
        """Refuse ``steps_per_period`` below 16 or below RK4 stability for the Jacobian at state ``y`` (n, P), time ``t``.

        The Jacobian of every point is taken by forward differences of the compiled right-hand side;
        the count must satisfy ``steps_per_period >= period |lambda|_max / 1.414``
        (:func:`herringbone.systems.stepping.steps_needed`).

        Returns
        -------
        int
            The minimum over all points.

        Raises
        ------
        ConfigError
            Naming ``steps_per_period``, its value and the minimum.
        """
        if isinstance(steps_per_period, bool) or int(steps_per_period) != steps_per_period:
            _refuse(f"steps_per_period = {steps_per_period!r}: must be an integer >= {MIN_STEPS}")
        if steps_per_period < MIN_STEPS:
            _refuse(f"steps_per_period = {steps_per_period}: too few RK4 steps per excitation period "
                    f"(the minimum is {MIN_STEPS})")
        y = np.asarray(y, dtype=float).reshape(self.n_state, self.size)
        t = np.broadcast_to(np.asarray(t, dtype=float), (self.size,)).copy()
        f0 = rhs(self.f, t, np.ascontiguousarray(y), self.params)
        jac = np.empty((self.size, self.n_state, self.n_state))
        for j in range(self.n_state):
            eps = 1e-7 * (1.0 + np.abs(y[j]))
            yp = y.copy()
            yp[j] += eps
            jac[:, :, j] = ((rhs(self.f, t, np.ascontiguousarray(yp), self.params) - f0) / eps).T
        ok = np.all(np.isfinite(f0), axis=0) & np.all(np.isfinite(jac), axis=(1, 2))
        if not ok.any():
            return MIN_STEPS  # no linearisation anywhere (e.g. a non-finite start): nothing to judge
        rate = np.zeros(self.size)
        rate[ok] = np.abs(np.linalg.eigvals(jac[ok])).max(axis=1)
        need = np.array([steps_needed(r, T) for r, T in zip(rate, self.period_)])
        worst = int(np.argmax(need))
        if steps_per_period < need[worst]:
            _refuse(f"steps_per_period = {steps_per_period}: too few RK4 steps per excitation period; the minimum "
                    f"is {need[worst]} (point {worst}: fastest linear mode |lambda| = {rate[worst]:.4g} per unit of t, "
                    f"excitation period {self.period_[worst]:.4g}; RK4 needs "
                    f"|lambda| h <= {max_step_rate():.3f} with its safety factor)")
        return int(need.max())

    def advance(self, y, step0, n_steps, steps_per_period, out, rec0, record_every, diverged_at, psi0=0.0, limit=1e9):
        if steps_per_period not in self._steps_checked:
            self.check_steps(steps_per_period, y, (psi0 / (2 * np.pi)) * self.period_ + step0 * self.period_ / steps_per_period)
            self._steps_checked.add(steps_per_period)
        dt = self.period_ / steps_per_period
        t_start = (psi0 / (2 * np.pi)) * self.period_ + step0 * dt
        with threads_for(y.shape[1], n_steps):
            rk4_run(self.f, y, t_start, dt, int(n_steps), int(steps_per_period), int(record_every), out,
                    int(rec0), diverged_at, int(step0), float(limit), self.params)

    def rhs_at(self, psi: float, y: np.ndarray) -> np.ndarray:
        t = (psi / (2 * np.pi)) * self.period_
        return rhs(self.f, t, np.ascontiguousarray(y, dtype=float), self.params)

    def tiled(self, k: int) -> "ODESystem":
        return ODESystem(self.f, np.tile(self.params, (1, k)), np.tile(self.period_, k), self.state_names,
                         self.time_unit, self.observables)

    def take(self, indices) -> "ODESystem":
        idx = np.asarray(indices)
        return ODESystem(self.f, self.params[:, idx], self.period_[idx], self.state_names, self.time_unit,
                         self.observables)

    def with_params(self, params, period=None) -> "ODESystem":
        """The same system with other parameter points."""
        p = np.asarray(params, dtype=float)
        return ODESystem(self.f, p, self.period_[:1].repeat(p.shape[-1] if p.ndim == 2 else 1) if period is None
                         else period, self.state_names, self.time_unit, self.observables)
