"""Pseudo-arclength continuation of harmonic-balance solutions in the excitation frequency.

The loop itself, :func:`trace`, works on any continuation variable lam: the frequency here, a
parameter at fixed frequency in :mod:`herringbone.resonance.parameter`, the period-2 branch born
at a period doubling in :mod:`herringbone.resonance.switching`.

The branch is followed in ``z = (x, w)`` (x the stacked Fourier coefficients of
:mod:`herringbone.resonance.hb`, w the frequency) with the unweighted Euclidean arclength:

* **tangent**: the unit null vector of the augmented Jacobian ``[dR/dx, dR/dw]`` (``m+k`` rows,
  ``m+1`` columns), computed from the bordered system ``[dR/dx, dR/dw; t_prev^T] t = [0; 1]``
  and oriented along the previous tangent (the first one towards ``w_end``);
* **predictor** ``z + s t``, **corrector** Newton on ``R(z) = 0``, ``t . (z - z_pred) = 0``, or (for
  large problems, ``corrector`` of :func:`continue_branch`) the chord iteration with the LU factors
  of the last point's tangent system (:mod:`herringbone.resonance.chord`), Newton if it converges
  slowly;
* **adaptive step**: grown after fast convergence (<= 3 Newton or <= 5 chord iterations), shrunk
  after slow convergence (>= 8 Newton or >= 10 chord iterations), halved after a failed corrector
  or a tangent that turned by more than ``max_turn`` radians; never below ``min_step`` nor above ``max_step``;
* **folds** (turning points) are passed naturally; they are detected where the w-component of
  the tangent changes sign and refined by an Illinois (regula falsi) search on that component
  along the arc.

**Fold clusters of non-smooth forces.** With AFT the discrete residual of a piecewise-linear
force (dead zone) is itself piecewise linear in the coefficients: the branch has tiny corners
wherever a time sample crosses a contact boundary. Next to a true fold, where the branch is
nearly vertical, these corners can make the w-component of the tangent change sign several
times within a very small w range (a zig-zag; its width shrinks as N grows). Consecutive sign
changes closer than ``fold_merge`` (relative to ``|w_end - w_start|``) in w are therefore
grouped: an odd group is one fold (the outermost turning of the group, ``members`` > 1), an even
group is a zig-zag with no net turning and is dropped. ``Branch.raw_folds`` keeps every sign
change; ``fold_merge=0`` disables the grouping. So that the same sign changes are found
whatever the step size, the arclength step is capped at ``fold_merge |w_end - w_start|`` near a
sign change, and a larger step that jumped over one is walked again with that cap from the
points before it (see ``fold_merge`` of :func:`continue_branch`).

It never hangs: every corrector is bounded by ``corrector_max_iter`` Newton iterations, the
branch by ``max_points``, the step by ``min_step`` and the run by the optional ``max_seconds``.
On failure it returns the branch computed so far with ``success = False`` and a message saying
where it stopped, why, and what to change.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from .blas_threads import single_blas_thread
from .chord import BorderedLU, _augmented, _rhs, chord_correct, oriented_unit
from .hb import HBProblem, HBSolution, SecondOrderSystem, _lin_solve, fourier_extrema, illinois, solve_hb

__all__ = ["Branch", "BranchPeak", "continue_branch", "trace", "CHORD_MIN_UNKNOWNS"]

#: ``corrector = "auto"`` uses the chord corrector from this many HB unknowns n (2H+1) on: the 24-DOF
#: train with 9 harmonics (456 unknowns), where a Jacobian with its LU costs 5-15 ms and a residual
#: 0.3-0.5 ms. Smaller problems keep Newton's corrector, and with it the points of their branches as
#: they were before the chord corrector existed (the train with 5 harmonics has 264 unknowns).
CHORD_MIN_UNKNOWNS = 300


@dataclass
class Branch:
    """A computed solution branch.

    Attributes
    ----------
    w : ndarray (m,)
    coefficients : ndarray (m, n (2H+1))
    amplitude : ndarray (m, n)
        Half the peak-to-peak value, (max - min)/2, of every DOF over a period (all harmonics);
        see also :attr:`first_harmonic_amplitude` and :meth:`peak`.
    mean : ndarray (m, n)
        Constant harmonic of every DOF.
    tangents : ndarray (m, n (2H+1) + 1)
        Unit tangents in (x, w).
    steps : ndarray (m,)
        Arclength step that produced each point (0 for the first).
    iterations : ndarray (m,)
        Corrector iterations of each point (Newton or chord, see ``continue_branch(corrector=...)``).
    residual_norms : ndarray (m,)
    folds : list of dict
        Turning points: ``index`` (the fold lies between points index and index+1), ``w``,
        ``amplitude`` (n,), ``coefficients``, ``refined`` (bool: the tangent's w-component was
        driven to zero; False: interpolated), ``members`` (number of raw sign changes grouped
        into it, see the module docstring) and ``index_range`` (first and last raw index).
    raw_folds : list of dict
        Every sign change of the tangent's w-component, ungrouped.
    success : bool
        True if w_end was reached.
    status : str
        "completed", "start_failed", "min_step", "max_points", "time_limit", "left_interval".
    message : str
    stability : ndarray (m,) of bool or None
        Filled by Floquet analysis (``continue_branch(..., stability=...)``).
    multipliers : ndarray (m, 2n - excluded) complex or None
        Of the method ``stability_method`` (shooting for "both").
    stability_method : str or None
        "shooting", "hill" or "both" (see :func:`~herringbone.resonance.floquet.branch_stability`).
    hill_multipliers, hill_stability : ndarray or None
        Hill's method's multipliers (m, 2n - excluded) and labels (m,) ("hill" and "both").
    stability_disagrees : ndarray (m,) of bool or None
        With "both": True where shooting and Hill's method label the point differently.
    bifurcations : list of dict
        ``kind`` ("fold", "branch_point", "period_doubling", "neimark_sacker"), ``w``,
        ``amplitude``, ``multipliers``, ``index``; for the non-fold kinds also ``refined`` and
        ``evaluations`` (see :func:`~herringbone.resonance.floquet.detect_bifurcations`).
    switch : dict or None
        Of a branch born at a period doubling
        (:func:`~herringbone.resonance.switching.period_doubling_branch`): where and how it was left.
    evaluations : int
        Residual-and-Jacobian evaluations of the correctors (continuation steps, rejected ones
        included, fold refinement and landing on w_end; not the first point's solve): a
        machine-independent measure of the work done.
    residual_evaluations : int
        Residual-only evaluations of the chord corrector (``continue_branch(corrector=...)``; 0 with
        Newton's method).
    """

    system: SecondOrderSystem = field(repr=False)
    H: int
    nu: int
    N: int
    w: np.ndarray
    coefficients: np.ndarray
    amplitude: np.ndarray
    mean: np.ndarray
    tangents: np.ndarray
    steps: np.ndarray
    iterations: np.ndarray
    residual_norms: np.ndarray
    folds: list
    success: bool
    status: str
    message: str
    elapsed: float
    stability: np.ndarray | None = None
    multipliers: np.ndarray | None = None
    bifurcations: list = field(default_factory=list)
    floquet: list | None = field(default=None, repr=False)
    raw_folds: list = field(default_factory=list, repr=False)
    evaluations: int = 0
    stability_method: str | None = None
    hill_multipliers: np.ndarray | None = field(default=None, repr=False)
    hill_stability: np.ndarray | None = field(default=None, repr=False)
    stability_disagrees: np.ndarray | None = None
    switch: dict | None = None
    residual_evaluations: int = 0

    def __len__(self) -> int:
        return int(self.w.size)

    @property
    def n_points(self) -> int:
        return len(self)

    @property
    def half_peak_to_peak(self) -> np.ndarray:
        """(m, n) ``(max - min)/2`` of every DOF over a period, all harmonics: the same array as
        :attr:`amplitude`, under the name of what it is."""
        return self.amplitude

    @property
    def first_harmonic_amplitude(self) -> np.ndarray:
        """(m, n) ``sqrt(a_1^2 + b_1^2)``: the amplitude of the first harmonic (of ``w / nu``, the
        fundamental of the solution) of every DOF, in the units of the coordinates."""
        Q = self.coefficients.reshape(len(self), 2 * self.H + 1, -1)
        return np.hypot(Q[:, 1, :], Q[:, 2, :])

    def peak(self, dof: int = 0, measure: str = "amplitude") -> BranchPeak:
        """The largest response of one DOF along the branch.

        Parameters
        ----------
        dof : int
            Degree of freedom, 0 <= dof < n.
        measure : {"amplitude", "first_harmonic"}
            Half peak-to-peak (:attr:`amplitude`) or :attr:`first_harmonic_amplitude`.

        Returns
        -------
        BranchPeak
            The largest point, refined by the vertex of the parabola through it and its two
            neighbours, with w(s) and a(s) both quadratic in the chord arclength s of (x, w)
            (error O(h^3) in the step h; exact for a quadratic peak). At an end of the branch,
            or if a neighbour is missing, the point itself (``refined`` False).
        """
        n = self.system.n
        if not (isinstance(dof, (int, np.integer)) and 0 <= dof < n):
            raise ValueError(f"dof = {dof!r} is not a degree of freedom: need an integer 0 <= dof < {n}")
        if measure == "amplitude":
            a = self.amplitude[:, dof]
        elif measure == "first_harmonic":
            a = self.first_harmonic_amplitude[:, dof]
        else:
            raise ValueError(f"measure = {measure!r}: need 'amplitude' or 'first_harmonic'")
        if len(self) == 0:
            raise ValueError("the branch has no points: no peak")
        i = int(np.argmax(a))
        if i == 0 or i == len(self) - 1:
            return BranchPeak(w=float(self.w[i]), amplitude=float(a[i]), index=i, refined=False, measure=measure)
        z = np.column_stack([self.coefficients[i - 1:i + 2], self.w[i - 1:i + 2]])
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(z, axis=0), axis=1))])
        ca = np.polyfit(s, a[i - 1:i + 2], 2)
        if not ca[0] < 0:
            return BranchPeak(w=float(self.w[i]), amplitude=float(a[i]), index=i, refined=False, measure=measure)
        s_star = -ca[1] / (2 * ca[0])
        cw = np.polyfit(s, self.w[i - 1:i + 2], 2)
        return BranchPeak(w=float(np.polyval(cw, s_star)), amplitude=float(np.polyval(ca, s_star)), index=i,
                          refined=True, measure=measure)

    def solve_at(self, w: float, x0) -> HBSolution:
        """The HB solution at the value ``w`` of the continuation variable, from the guess ``x0``."""
        return solve_hb(self.system, w, self.H, x0=x0, nu=self.nu, N=self.N)

    def solution(self, i: int) -> HBSolution:
        """Point i as an HBSolution."""
        return HBSolution(coeffs=self.coefficients[i].copy(), w=float(self.w[i]), H=self.H,
                          residual_norm=float(self.residual_norms[i]), iterations=int(self.iterations[i]),
                          success=True, message="branch point", nu=self.nu, N=self.N, system=self.system)


@dataclass(frozen=True)
class BranchPeak:
    """Frequency and amplitude of the largest response along a branch (:meth:`Branch.peak`).

    Attributes
    ----------
    w : float
        Excitation frequency of the peak (the units of the branch's w).
    amplitude : float
        The peak value of ``measure`` (the units of the coordinates).
    index : int
        The branch point with the largest value.
    refined : bool
        True: the vertex of the parabola through the three points around ``index``.
    measure : str
        "amplitude" (half peak-to-peak) or "first_harmonic".
    """

    w: float
    amplitude: float
    index: int
    refined: bool
    measure: str


def _amplitudes(coeffs: np.ndarray, H: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    Q = np.asarray(coeffs).reshape(-1, 2 * H + 1, n).transpose(0, 2, 1)   # (m, n, G)
    mx, mn = fourier_extrema(Q)
    return 0.5 * (mx - mn), Q[..., 0]


def _group_folds(raw: list[dict], tol_w: float) -> list[dict]:
    """Group consecutive folds closer than tol_w in w (see the module docstring)."""
    groups: list[list[dict]] = []
    for fd in raw:
        if groups and tol_w > 0 and abs(fd["w"] - groups[-1][-1]["w"]) < tol_w:
            groups[-1].append(fd)
        else:
            groups.append([fd])
    out = []
    for g in groups:
        if len(g) % 2 == 0:
            continue
        # members alternate between w-maxima and w-minima; the first one's type is the net type
        kind = g[0]["turn"]
        same = [fd for fd in g if fd["turn"] == kind]
        best = max(same, key=lambda fd: kind * fd["w"])
        merged = dict(best)
        merged["members"] = len(g)
        merged["index_range"] = (g[0]["index"], g[-1]["index"])
        out.append(merged)
    return out


def _tangent(J: np.ndarray, Jw: np.ndarray, t_prev: np.ndarray | None, direction: float, m: int, k: int) -> np.ndarray:
    """Unit null vector of [dR/dx, dR/dw], oriented along t_prev (or towards ``direction`` in w)."""
    if t_prev is None:
        e_w = np.zeros(J.shape[1] + 1)
        e_w[-1] = 1.0
        t = _lin_solve(_augmented(J, Jw, e_w, m, k), _rhs(np.zeros(J.shape[0]), 1.0, m, k), k, m)
        resid = np.linalg.norm(np.hstack([J, Jw[:, None]]) @ t) if np.all(np.isfinite(t)) else np.inf
        if not resid <= 1e-8 * (1.0 + np.abs(J).max()) * np.linalg.norm(t):
            # starting at a fold (dR/dx singular): the smallest right singular vector
            _, _, Vt = np.linalg.svd(np.hstack([J, Jw[:, None]]), full_matrices=True)
            t = Vt[-1].copy()
        if t[-1] * direction < 0 or (t[-1] == 0 and t[0] < 0):
            t = -t
        return t / np.linalg.norm(t)
    return oriented_unit(_lin_solve(_augmented(J, Jw, t_prev, m, k), _rhs(np.zeros(J.shape[0]), 1.0, m, k), k, m),
                         t_prev)


class _Corrector:
    """Newton on ``R(x, w) = 0`` plus one linear constraint ``a . z = c``.

    With ``chord``: while :attr:`factor` holds the factors of the last accepted point
    (:class:`~herringbone.resonance.chord.BorderedLU`, set by :func:`trace`), the chord iteration
    of :func:`~herringbone.resonance.chord.chord_correct` first, Newton from ``z0`` if it does not
    converge; the Jacobian is then evaluated once, at the converged point.
    """

    def __init__(self, prob: HBProblem, tol: float, max_iter: int, valid: Callable[[float], bool] | None = None,
                 chord: bool = False):
        self.prob = prob
        self.tol = tol
        self.max_iter = max_iter
        self.evaluations = 0
        # the continuation variable's admissible values (a frequency: w > 0)
        self.valid = valid if valid is not None else (lambda lam: lam > 0)
        self.chord = chord
        self.factor: BorderedLU | None = None
        self.last_chord = False      # the last successful call converged by the chord iteration
        self.residual_evaluations = 0

    def step_factor(self, its: int) -> float:
        """Arclength step multiplier after an accepted point whose corrector took ``its`` iterations."""
        if self.last_chord:
            return 2.0 if its <= 3 else 1.3 if its <= 5 else 1.0 if its <= 9 else 0.7
        return 2.0 if its <= 2 else 1.3 if its <= 3 else 1.0 if its < 8 else 0.7

    def __call__(self, z0: np.ndarray, a: np.ndarray, c: float):
        """Returns (ok, z, iterations, residual_norm, J, Jw) with J, Jw at the returned z."""
        self.last_chord = False
        if self.chord and self.factor is not None and self.factor.ok:
            ok, z, its, rn = chord_correct(self.prob, self.factor, z0, a, c, self.tol, self.valid)
            self.residual_evaluations += its + 1
            if ok:
                R, J, Jw = self.prob.residual_jacobian(z[:-1], float(z[-1]))
                self.evaluations += 1
                self.last_chord = True
                return True, z, its, float(np.linalg.norm(R)), J, Jw
        return self._newton(z0, a, c)

    def _newton(self, z0: np.ndarray, a: np.ndarray, c: float):
        prob = self.prob
        z = z0.copy()
        rn0 = None
        rn = np.inf
        for it in range(self.max_iter + 1):
            x, w = z[:-1], float(z[-1])
            if not np.isfinite(w) or not self.valid(w):
                return False, z, it, np.inf, None, None
            R, J, Jw = prob.residual_jacobian(x, w)
            self.evaluations += 1
            rn = float(np.linalg.norm(R))
            if not np.isfinite(rn):
                return False, z, it, rn, None, None
            g = float(a @ z - c)
            scale = prob.residual_scale(w)
            if rn <= self.tol * scale and abs(g) <= 1e-12 * (1.0 + abs(c)):
                return True, z, it, rn, J, Jw
            if rn0 is None:
                rn0 = rn
            elif rn > 1e4 * max(rn0, self.tol * scale):
                return False, z, it, rn, None, None   # diverging
            if it == self.max_iter:
                break
            m, k = prob.m, prob.k_gauge
            dz = _lin_solve(_augmented(J, Jw, a, m, k), -_rhs(R, g, m, k), k, m)
            if not np.all(np.isfinite(dz)):
                return False, z, it, rn, None, None
            z = z + dz
            if np.linalg.norm(dz) <= 1e-14 * (1.0 + np.linalg.norm(z)):
                # stagnation at round-off: accept if the residual is near the tolerance
                x, w = z[:-1], float(z[-1])
                R, J, Jw = prob.residual_jacobian(x, w)
                self.evaluations += 1
                rn = float(np.linalg.norm(R))
                ok = rn <= math.sqrt(self.tol) * prob.residual_scale(w)
                return ok, z, it + 1, rn, J, Jw
        return False, z, self.max_iter, rn, None, None


def _refine_fold(corr: _Corrector, z_i, t_i, s_hi, tw_hi, direction, max_iter: int = 40):
    """Zero of the tangent's w-component on the arc from z_i (tangent t_i) to arclength s_hi.

    Returns (z, refined) with refined False when no corrector converged and the fold was interpolated.
    """
    prob = corr.prob

    def tangent_w(s):
        zp = z_i + s * t_i
        ok, z, _, _, J, Jw = corr(zp, t_i, float(t_i @ zp))
        if not ok:
            return None
        lu = BorderedLU(J, Jw, t_i, prob.m, prob.k_gauge) if corr.chord else None
        if lu is not None and lu.ok:   # the LU of scipy.linalg, as the chord's (one BLAS thread pool)
            return float(lu.tangent(t_i)[-1]), z
        return float(_tangent(J, Jw, t_i, direction, prob.m, prob.k_gauge)[-1]), z

    _, z_best, _, _ = illinois(tangent_w, 0.0, float(s_hi), float(t_i[-1]), float(tw_hi), 1e-13 * s_hi,
                               max_iter=max_iter)
    if z_best is None:
        # linear interpolation of the w-component
        s = s_hi * t_i[-1] / (t_i[-1] - tw_hi)
        return z_i + s * t_i, False
    return z_best, True


def _stability_method(stability) -> str | None:
    if stability is False or stability is None:
        return None
    if stability is True:
        return "shooting"
    if isinstance(stability, str) and stability in ("shooting", "hill", "both"):
        return stability
    raise ConfigError([f"stability = {stability!r}: need False, True (= 'shooting'), 'shooting', 'hill' or 'both'"],
                      source="continuation options")


@single_blas_thread()
def continue_branch(
    system: SecondOrderSystem,
    w_start: float,
    w_end: float,
    H: int,
    *,
    step: float | None = None,
    max_points: int = 2000,
    min_step: float | None = None,
    max_step: float | None = None,
    nu: int = 1,
    x0=None,
    N: int | None = None,
    tol: float = 1e-10,
    corrector_max_iter: int = 12,
    max_turn: float = 0.5,
    progress: Callable[[int, float, np.ndarray], None] | None = None,
    max_seconds: float | None = None,
    stability: bool | str = False,
    floquet_steps: int = 512,
    fold_merge: float = 1e-3,
    refine_bifurcations: bool = False,
    corrector: str = "auto",
) -> Branch:
    """Follow the periodic solution from ``w_start`` towards ``w_end`` by pseudo-arclength continuation.

    Parameters
    ----------
    system : SecondOrderSystem
    w_start, w_end : float
        Start and target frequencies (either order). The first point is solved by
        :func:`~herringbone.resonance.hb.solve_hb` at ``w_start`` from ``x0``.
    H : int
        Harmonics of ``w / nu``.
    step, min_step, max_step : float, optional
        Initial, smallest and largest arclength step in (x, w). Defaults: ``|dw|/100``,
        ``1e-6 |dw|`` and ``|dw|/20`` with ``dw = w_end - w_start``.
    max_points : int
        Largest number of points (the run stops there with status "max_points").
    nu : int
        Period multiple (2 for period-2 branches).
    x0 : None, HBSolution or array
        Initial guess at ``w_start``.
    N : int, optional
        AFT samples (default 8H).
    tol : float
        Residual tolerance (relative to ``max(1, |forcing coefficients|)``).
    corrector_max_iter : int
        Newton iterations per corrector.
    max_turn : float
        Largest accepted angle [rad] between successive tangents (above it the step is halved,
        unless already at ``min_step``).
    progress : callable, optional
        ``progress(i, w, amplitude)`` after each accepted point i (amplitude (n,)).
    max_seconds : float, optional
        Wall-time limit; the run stops with status "time_limit" when it is exceeded.
    stability : bool or {"shooting", "hill", "both"}
        Floquet multipliers of every point, ``Branch.stability``, ``Branch.multipliers`` and
        ``Branch.bifurcations`` (:func:`~herringbone.resonance.floquet.branch_stability`):
        "shooting" (or True) from the monodromy of the orbit corrected by shooting, "hill" by
        Hill's method from the HB Jacobian, "both" with ``Branch.stability_disagrees`` flagging
        the points where the two differ. False: none.
    floquet_steps : int
        RK4 steps per period of the shooting.
    fold_merge : float
        Sign changes of the tangent's w-component closer than ``fold_merge |w_end - w_start|``
        in w are grouped into one fold or dropped as a zig-zag (module docstring); 0: no grouping.
        Near a sign change (within that w distance) the arclength step is capped at
        ``max(fold_merge |w_end - w_start|, min_step)``, and a step that jumped over a sign
        change with a larger step is walked again with that cap, from the points before it that
        lie within twice that w distance: the folds found do not depend on ``step`` and
        ``max_step``.
    refine_bifurcations : bool
        With ``stability``: locate period-doubling, Neimark-Sacker and branch points by a root
        search on the crossing multiplier instead of interpolating between points
        (:func:`~herringbone.resonance.floquet.detect_bifurcations`).

    corrector : {"auto", "chord", "newton"}
        "chord": the corrector iterates with the LU factors of the last accepted point (one
        residual evaluation per iteration) and falls back to Newton's method when that converges
        slowly (:mod:`herringbone.resonance.chord`); "newton": Newton's method (a Jacobian and an
        LU per iteration). Both converge to the same points to the tolerance ``tol``; the step
        control differs (a chord corrector takes more, cheaper iterations), so the points are
        placed differently along the branch. "auto": "chord" when the HB problem has at least
        :data:`CHORD_MIN_UNKNOWNS` coefficients (where an LU and a Jacobian cost much more than a
        residual), else "newton".

    Returns
    -------
    Branch
        Also on failure: ``success`` False, ``message`` explaining, the points computed so far.
    """
    t_begin = time.perf_counter()
    if corrector not in ("auto", "chord", "newton"):
        raise ConfigError([f"corrector = {corrector!r}: need 'auto', 'chord' or 'newton'"],
                          source="continuation options")
    w_start, w_end = float(w_start), float(w_end)
    if w_start == w_end:
        raise ValueError("w_start and w_end must differ")
    if w_start <= 0 or w_end <= 0:
        raise ValueError("frequencies must be positive")
    method = _stability_method(stability)
    opts = _options(abs(w_end - w_start), step, min_step, max_step, max_points, tol, corrector_max_iter, max_turn,
                    fold_merge, max_seconds)
    prob = HBProblem(system, H, nu, N)
    chord = corrector == "chord" or (corrector == "auto" and prob.m >= CHORD_MIN_UNKNOWNS)
    corr = _Corrector(prob, tol, corrector_max_iter, chord=chord)

    def build(tr: _Trace) -> Branch:
        br = _branch_from_trace(Branch, tr, prob, corr, system=system)
        if method is not None and len(br):
            from .floquet import branch_stability
            branch_stability(br, steps=floquet_steps, refine=refine_bifurcations, method=method,
                             fold_merge=fold_merge)
        br.elapsed = time.perf_counter() - t_begin
        return br

    sol = solve_hb(system, w_start, H, x0=x0, nu=nu, N=prob.N, tol=tol, problem=prob)
    if not sol.success:
        return build(_Trace.failed(
            f"no periodic solution found at w_start = {w_start:.6g}: {sol.message}. Give a better initial guess "
            f"x0 (e.g. a solution at a nearby frequency), set system.q_static, or start at a frequency away from "
            f"resonance."))
    z = np.concatenate([sol.coeffs, [w_start]])
    _, J, Jw = prob.residual_jacobian(sol.coeffs, w_start)
    t = _tangent(J, Jw, None, 1.0 if w_end > w_start else -1.0, prob.m, prob.k_gauge)
    if corr.chord:
        corr.factor = BorderedLU(J, Jw, t, prob.m, prob.k_gauge)
    tr = trace(prob, corr, z, t, w_start, w_end, opts, first=(sol.iterations, sol.residual_norm),
               progress=progress, t_begin=t_begin, var="w")
    return build(tr)


@dataclass
class _Options:
    """Step control and limits of :func:`trace` (see :func:`continue_branch` for their meaning)."""

    span: float
    step: float
    min_step: float
    max_step: float
    max_points: int
    tol: float
    corrector_max_iter: int
    max_turn: float
    fold_merge: float
    max_seconds: float | None


def _options(span, step, min_step, max_step, max_points, tol, corrector_max_iter, max_turn, fold_merge,
             max_seconds) -> _Options:
    """Defaults and checks of the step control for an interval of length ``span``."""
    step = span / 100 if step is None else float(step)
    min_step = 1e-6 * span if min_step is None else float(min_step)
    max_step = span / 20 if max_step is None else float(max_step)
    if not (0 < min_step <= max_step):
        raise ValueError(f"need 0 < min_step <= max_step; got min_step={min_step}, max_step={max_step}")
    if int(max_points) < 1:
        raise ValueError("max_points must be >= 1")
    return _Options(span=span, step=min(max(step, min_step), max_step), min_step=min_step, max_step=max_step,
                    max_points=int(max_points), tol=float(tol), corrector_max_iter=int(corrector_max_iter),
                    max_turn=float(max_turn), fold_merge=float(fold_merge), max_seconds=max_seconds)


@dataclass
class _Trace:
    """The points of a traced branch (lists of the continuation variable, coefficients, tangents,
    steps, iterations, residual norms), its raw folds and how it ended."""

    W: list = field(default_factory=list)
    X: list = field(default_factory=list)
    T: list = field(default_factory=list)
    S: list = field(default_factory=list)
    IT: list = field(default_factory=list)
    RN: list = field(default_factory=list)
    folds: list = field(default_factory=list)
    success: bool = False
    status: str = ""
    message: str = ""
    fold_tol: float = 0.0     # raw folds closer than this in lam are grouped (fold_merge * span)

    @classmethod
    def failed(cls, message: str) -> _Trace:
        return cls(status="start_failed", message=message)

    def append(self, z, t, s, its, rn) -> None:
        self.W.append(float(z[-1])), self.X.append(np.array(z[:-1])), self.T.append(t), self.S.append(s)
        self.IT.append(its), self.RN.append(rn)

    def pop(self) -> None:
        for lst in (self.W, self.X, self.T, self.S, self.IT, self.RN):
            lst.pop()


def _branch_from_trace(cls, tr: _Trace, prob, corr: _Corrector, **extra):
    """A Branch (or subclass ``cls``) from a trace, with amplitudes and the grouped folds."""
    n = prob.n
    m = len(tr.W)
    Xa = np.array(tr.X).reshape(m, prob.m)
    amp, mean = _amplitudes(Xa, prob.H, n) if m else (np.zeros((0, n)), np.zeros((0, n)))
    for fd in tr.folds:
        fd["amplitude"] = _amplitudes(fd["coefficients"][None, :], prob.H, n)[0][0]
    br = cls(H=prob.H, nu=prob.nu, N=prob.N, w=np.array(tr.W, dtype=float), coefficients=Xa, amplitude=amp,
             mean=mean, tangents=np.array(tr.T).reshape(m, prob.m + 1), steps=np.array(tr.S, dtype=float),
             iterations=np.array(tr.IT, dtype=int), residual_norms=np.array(tr.RN, dtype=float), folds=[],
             success=tr.success, status=tr.status, message=tr.message, elapsed=0.0, evaluations=corr.evaluations,
             residual_evaluations=corr.residual_evaluations, **extra)
    br.raw_folds = list(tr.folds)
    br.folds = _group_folds(tr.folds, tr.fold_tol)
    return br


@single_blas_thread()
def trace(prob, corr: _Corrector, z: np.ndarray, t: np.ndarray, lam_start: float, lam_end: float, opts: _Options,
          *, first: tuple[int, float] = (0, 0.0), progress=None, t_begin: float | None = None,
          var: str = "w") -> _Trace:
    """Pseudo-arclength continuation from the solution ``z = (x, lam)`` with unit tangent ``t``
    towards ``lam_end`` (module docstring): the loop shared by every continuation variable.

    ``prob`` gives ``residual_jacobian(x, lam) -> (R, dR/dx, dR/dlam)``, ``residual_scale(lam)``,
    ``m``, ``k_gauge``, ``n``, ``H``; ``corr`` is its corrector. ``lam_start`` is the start of the
    interval (the branch stops with "left_interval" below it), ``first`` the Newton iterations and
    residual norm of the first point, ``var`` the variable's name in the messages.
    """
    t_begin = time.perf_counter() if t_begin is None else t_begin
    span, fold_merge, min_step, max_step = opts.span, opts.fold_merge, opts.min_step, opts.max_step
    direction = 1.0 if lam_end > lam_start else -1.0
    n = prob.n
    tr = _Trace()
    tr.fold_tol = fold_merge * span
    W, X, S, folds = tr.W, tr.X, tr.S, tr.folds

    def stop(success: bool, status: str, message: str) -> _Trace:
        tr.success, tr.status, tr.message = success, status, message
        return tr

    def where() -> str:
        amp, _ = _amplitudes(np.asarray(X[-1])[None, :], prob.H, n)
        k = int(np.argmax(amp[0]))
        return (f"at {var} = {W[-1]:.6g} (amplitude {amp[0, k]:.4g} of dof {k}) after {len(W)} points, "
                f"{abs(W[-1] - lam_start) / span:.0%} of the way from {var} = {lam_start:.6g} to {lam_end:.6g}")

    def report(zn):
        if progress is not None:
            progress(len(W) - 1, float(zn[-1]), _amplitudes(zn[:-1][None, :], prob.H, n)[0][0])

    tr.append(z, t, 0.0, first[0], first[1])
    report(z)
    cos_turn = math.cos(opts.max_turn)
    s = opts.step
    # fold zone: within fold_merge |dlam| of the last sign change of the tangent's lam-component
    # the step is capped at fold_step, so that fold clusters are resolved alike for every max_step
    fold_step = max(fold_merge * span, min_step) if fold_merge > 0 else None
    w_zone, cap_arc = None, 0.0
    while True:
        if fold_step is not None and w_zone is not None:
            if cap_arc > 0 or abs(float(z[-1]) - w_zone) < fold_merge * span:
                s = min(s, fold_step)
            else:
                w_zone = None
        if len(W) >= opts.max_points:
            return stop(False, "max_points", f"continuation stopped {where()}: the maximum number of points "
                                             f"({opts.max_points}) was reached before {var} = {lam_end:.6g}. "
                                             f"Raise max_points or max_step.")
        if opts.max_seconds is not None and time.perf_counter() - t_begin > opts.max_seconds:
            return stop(False, "time_limit", f"continuation stopped {where()}: the wall-time limit of "
                                             f"{opts.max_seconds:g} s was reached. Raise max_seconds, or use a larger "
                                             f"max_step or fewer harmonics.")
        zp = z + s * t
        ok, zn, its, rn, Jn, Jwn = corr(zp, t, float(t @ zp))
        if ok:
            lu_n = BorderedLU(Jn, Jwn, t, prob.m, prob.k_gauge) if corr.chord else None
            if lu_n is not None and lu_n.ok:
                tn = lu_n.tangent(t)         # its factors serve the next corrector (chord)
            else:
                tn = _tangent(Jn, Jwn, t, direction, prob.m, prob.k_gauge)
            if not float(tn @ t) >= cos_turn and s > min_step * (1 + 1e-9):
                s = max(0.5 * s, min_step)
                continue
        else:
            if s <= min_step * (1 + 1e-9):
                return stop(False, "min_step",
                            f"continuation stopped {where()}: Newton did not converge in {opts.corrector_max_iter} "
                            f"iterations (residual {rn:.2e}) at the minimum step {min_step:.3g}. Try more harmonics "
                            f"H (or more samples N for non-smooth forces), a smaller min_step, a larger "
                            f"corrector_max_iter, or a smaller max_step.")
            s = max(0.5 * s, min_step)
            continue

        # accepted point
        wn = float(zn[-1])
        crossed_end = (wn - lam_end) * direction >= 0
        # fold: sign change of the lam-component of the tangent
        if t[-1] != 0 and tn[-1] != 0 and (t[-1] > 0) != (tn[-1] > 0):
            if fold_step is not None and s > fold_step * (1 + 1e-9):
                # walk the fold zone again with the fold step, from points further back (pairs of
                # sign changes may hide in the previous steps): at least one, and all within
                # 2 fold_merge |dlam| (at most 8), but not before a fold already found
                # (the cap holds over the arclength walked again, cap_arc)
                cap_arc = s + fold_step
                for k in range(8):
                    if len(W) <= 1 or (folds and folds[-1]["index"] >= len(W) - 2):
                        break
                    if k and abs(W[-1] - wn) >= 2 * fold_merge * span:
                        break
                    cap_arc += S[-1]
                    tr.pop()
                    corr.factor = None   # the factors are of a later point: Newton until the next one
                    z = np.concatenate([X[-1], [W[-1]]])
                    t = tr.T[-1]
                w_zone, s = wn, fold_step
                continue
            w_zone = wn
            zf, refined = _refine_fold(corr, z, t, s, tn[-1], direction)
            folds.append(dict(index=len(W) - 1, w=float(zf[-1]), coefficients=zf[:-1].copy(), refined=refined,
                              turn=1.0 if t[-1] > 0 else -1.0, members=1, index_range=(len(W) - 1, len(W) - 1)))
        if crossed_end:
            # land exactly on lam_end
            w0 = float(z[-1])
            frac = (lam_end - w0) / (wn - w0) if wn != w0 else 1.0
            zg = z + frac * (zn - z)
            e_w = np.zeros_like(z)
            e_w[-1] = 1.0
            ok_e, ze, its_e, rn_e, Je, Jwe = corr(zg, e_w, lam_end)
            if ok_e:
                zn, tn, its, rn = ze, _tangent(Je, Jwe, t, direction, prob.m, prob.k_gauge), its_e, rn_e
            tr.append(zn, tn, s, its, rn)
            report(zn)
            return stop(True, "completed", f"reached {var} = {lam_end:.6g} with {len(W)} points")
        tr.append(zn, tn, s, its, rn)
        if corr.chord:
            corr.factor = lu_n
        cap_arc -= s
        report(zn)
        if (wn - lam_start) * direction < -1e-3 * span:
            return stop(False, "left_interval",
                        f"continuation stopped {where()}: the branch turned back and left the interval beyond "
                        f"{var} = {lam_start:.6g} without reaching {lam_end:.6g} (a closed or detached branch). "
                        f"Start from the other end, or widen the interval.")
        z, t = zn, tn
        s = min(max(corr.step_factor(its) * s, min_step), max_step)
