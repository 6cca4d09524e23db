"""The paper's primary-resonance analysis (Eqs. 37-58, Figs. 22-24) and its cross-validation.

Four parts, each returning report sections (figures, tables) and writing netCDF data:

1. the multiple-scales analysis, corrected, for the reproduction parameter set: frequency
   responses of families of mesh damping, load fluctuation and stiffness fluctuation, and
   amplitudes versus those parameters at fixed frequencies with the critical points;
2. the reduced single-DOF model solved numerically: harmonic balance of the exact dead
   zone and of its cubic fit, pseudo-arclength continuation with Floquet stability, and
   frequency sweeps up and down by direct integration, against the multiple-scales curve,
   with each method's error and the forcing range where the first-order result holds;
3. the folds and period doublings of the reduced model in the (frequency, damping) plane;
4. the full train (the paper's 24 DOFs by default): a harmonic-balance branch with Floquet stability and its
   bifurcation points, against the up and down sweeps by direct integration, and the locus of its
   period doublings against the mesh damping.
"""

from __future__ import annotations

import math
import time

import numpy as np
import xarray as xr

from ..analysis.bifurcation import sweep
from ..config.run import RunConfig, as_run_config
from ..integrate.budget import Plan, RunSize
from ..resonance.continuation import continue_branch
from ..resonance.train import train_branch_stability, train_second_order
from ..resonance.hb import SecondOrderSystem, convergence_in_harmonics, dead_zone_system
from ..resonance.scalar_oscillator import ScalarLaw, scalar_oscillator
from ..resonance.multiple_scales import (
    MultipleScales,
    amplitude_vs_parameter,
    cubic_fit_dead_zone,
    frequency_response_family,
    projection_factor,
    reproduction_case,
)
from ..systems.ode import ODESystem
from .output import Writer

__all__ = ["mms_sections", "sdof_cross_validation", "sdof_locus_section", "gear_hb_section", "resonance_sections", "resonance_plan",
           "FAMILIES"]

#: parameter -> (figure, family values (a), parameter grid (b))
FAMILIES = {
    "damping": ("Fig. 22", (0.05, 0.07, 0.09, 0.12), (0.005, 0.2)),
    "load_fluctuation": ("Fig. 23", (0.0, 0.1, 0.4, 0.9), (0.0, 1.0)),
    "stiffness_fluctuation": ("Fig. 24", (0.4, 0.6, 0.8, 1.0), (0.0, 1.2)),
}
#: The frequencies of the (b) panels: the paper's for Figs. 22b and 23b; Fig. 24b keeps the module's
#: default set (its frequencies are not restated here).
PANEL_OMEGAS = {
    "damping": (0.4, 0.75, 1.25, 1.55),
    "load_fluctuation": (0.75, 1.05, 1.25),
    "stiffness_fluctuation": (0.5, 0.75, 1.0, 1.25),
}
CLAIMS = {
    "damping": "unstable fragments for xi = 0.05, 0.07, 0.09; none for 0.12",
    "load_fluctuation": "unstable fragments for f = 0.4, 0.9; none for 0.1 and 0",
    "stiffness_fluctuation": "unstable fragments for kappa = 0.4, 0.6; none for 0.8 and 1",
}


def mms_sections(w: Writer, n_grid: int = 200) -> list[dict]:
    """Figs. 22-24 by the corrected multiple-scales analysis (reproduction set)."""
    from ..plotting.resonance import plot_amplitude_vs_parameter, plot_frequency_family

    sections = []
    case = reproduction_case()
    for name, (fig, values, (lo, hi)) in FAMILIES.items():
        fam = frequency_response_family(name, values, base=case)
        omegas_b = PANEL_OMEGAS[name]
        amp = amplitude_vs_parameter(name, np.linspace(lo, hi, n_grid), omegas=omegas_b, base=case)
        w.data_ds(fam, f"mms_{name}_family")
        w.data_ds(amp, f"mms_{name}_vs_parameter")
        rows = []
        for v in values:
            ms = case.with_value(name, v).system()
            pk = ms.peak()
            rows.append([f"{v:g}", "yes" if ms.multivalued else "no", f"{pk.amplitude:.4g}", f"{pk.omega:.4g}"])
        crit = [[str(amp.critical_label.values[k]), f"{float(amp.critical_omega[k]):.4g}",
                 f"{float(amp.critical_value[k]):.4g}", f"{float(amp.critical_amplitude[k]):.4g}",
                 f"{float(amp.critical_jump_amplitude[k]):.4g}"] for k in range(amp.sizes.get("critical", 0))]
        beyond_a = [f"{v:g}" for i, v in enumerate(values) if bool(fam.beyond_fit.isel(value=i).any())]
        beyond_b = [f"{om:g}" for k, om in enumerate(omegas_b) if bool(amp.beyond_fit.isel(omega=k).any())]
        limit = fam.attrs["fit_amplitude_limit"]
        fit_note = (f" Curves whose response |X| + a leaves the cubic fit's range [-{case.fit.L:g}, {case.fit.L:g}] "
                    f"(a > {limit:.3g}; marked 'beyond fit' and shaded): (a) {name.replace('_', ' ')} = "
                    f"{', '.join(beyond_a) or 'none'}; (b) omega = {', '.join(beyond_b) or 'none'}. There the "
                    "first-order result describes the cubic, not the dead zone.")
        tables = [{"title": f"{fig}: which curves are multi-valued (paper: {CLAIMS[name]})",
                   "columns": [name, "multi-valued / unstable fragment", "peak amplitude", "at omega"], "rows": rows}]
        if crit:
            tables.append({"title": "critical points (b): where the number of steady states changes",
                           "columns": ["point", "omega", name, "amplitude", "jumps to"], "rows": crit})
        sections.append({
            "id": f"mms_{name}", "title": f"{fig}: primary resonance versus {name.replace('_', ' ')} (multiple scales)",
            "paper_figure": fig,
            "text": (f"Corrected Eqs. 51-58 (docs/model.md §8), reproduction set: omega0 = 1, delta0 = "
                     f"{case.fit.delta0:.4f} from the cubic fit on [-{case.fit.L:g}, {case.fit.L:g}] (delta1 = "
                     f"{case.fit.delta1:.4f}, delta2 = {case.fit.delta2:.4f}), p = cos(alpha_t), X = f0 = {case.f0}, "
                     f"f = {case.f}, xi = {case.xi}. Stable branches solid, unstable dashed; each curve's "
                     f"effective forcing F_eff = f - kappa f0 in its legend." + fit_note),
            "figures": [{"file": w.figure(plot_frequency_family(fam), f"mms_{name}_a"),
                         "caption": f"{fig}a: amplitude versus frequency for {name.replace('_', ' ')} = "
                                    f"{', '.join(f'{v:g}' for v in values)}"},
                        {"file": w.figure(plot_amplitude_vs_parameter(amp), f"mms_{name}_b"),
                         "caption": f"{fig}b: amplitude versus {name.replace('_', ' ')} at omega = "
                                    f"{', '.join(f'{om:g}' for om in omegas_b)}, multi-valued regions shaded, "
                                    "critical points marked"}],
            "tables": tables,
        })
    return sections


def _cubic_system(xi, p, f0, f, d1, d2) -> SecondOrderSystem:
    """x'' + 2 xi p x' + p (d1 x + d2 x^3) = f0 + f cos(psi): the dead zone replaced by its cubic fit."""

    def nonlinear(psi, q, v, w):
        return p * (d1 * q + d2 * q**3)

    def jacobian(psi, q, v, w):
        n = psi.shape[0]
        return (p * (d1 + 3 * d2 * q[0] ** 2)).reshape(n, 1, 1), np.zeros((n, 1, 1))

    def forcing(psi, w):
        return np.atleast_2d(f0 + f * np.cos(psi))

    return SecondOrderSystem(M=[[1.0]], C=[[2 * xi * p]], K=[[0.0]], nonlinear=nonlinear, jacobian=jacobian,
                             forcing=forcing, name="cubic fit", q_static=np.array([0.0]), w_explicit=False,
                             scalar_law=ScalarLaw(c=2 * xi * p, a1=p * d1, a3=p * d2, f0=f0, f=f))


def _sweep_amplitudes(xi, p, f0, f, omegas, spp, transient, recorded):
    law = ScalarLaw(c=2.0 * xi * p, a_dz=p, b=1.0, f0=f0, f=f)  # x'' + 2 xi p x' + p g(x) = f0 + f cos(w t)

    def build(vals):
        v = np.asarray(vals, dtype=float)
        return ODESystem(scalar_oscillator, params=law.params(v), period=2 * np.pi / v, state_names=("x", "v"))

    x_static = 1.0 + f0 / p
    out = {}
    for direction in ("up", "down"):
        r = sweep(build, omegas, initial=lambda s: np.tile([[x_static], [0.0]], (1, s.size)), steps_per_period=spp,
                  transient_periods=transient, recorded_periods=recorded, samples_per_period=32, observables=("x",),
                  direction=direction, lanes=1)
        out[direction] = 0.5 * (r.stats["x"]["max"] - r.stats["x"]["min"])
    return out


#: Forcing levels of the reduced-model cross-validation (each also swept by direct integration), and
#: those shown in its figure.
SDOF_FORCINGS = (0.02, 0.05, 0.1, 0.2, 0.3)
SDOF_SHOWN = (0.05, 0.1)
#: Time limits [s] of one continuation of the reduced model, and of the 24-DOF branch (by ``fast``).
SDOF_MAX_SECONDS = 120
GEAR_MAX_SECONDS = {False: 300, True: 60}


def _sdof_resolution(fast: bool):
    """Frequencies, (RK4 steps per period, transient, recorded periods) of the sweeps, (harmonics, samples)."""
    omegas = np.linspace(0.3, 1.3, 41 if fast else 161)
    return omegas, ((64, 150, 40) if fast else (128, 400, 100)), ((5, 128) if fast else (9, 512))


def resonance_plan(*, fast: bool = False) -> Plan:
    """Estimated work of :func:`resonance_sections`: the reduced model's direct-integration sweeps (RK4
    point-steps) and the continuations, counted at their time limits (an upper bound); the Floquet
    stability of the 24-DOF branch and the multiple-scales curves (seconds) are not counted."""
    omegas, (spp, tr, rec), _ = _sdof_resolution(fast)
    reduce = "free some memory (--fidelity quick is the smallest study)" if fast else "use --fidelity quick"
    n = len(SDOF_FORCINGS) * 2 * len(omegas)  # forcings x directions x frequencies, one lane
    sweeps = RunSize(kind="ode", point_steps=n * (tr + rec) * spp, memory_bytes=2 * 8 * n * (rec + 4),
                     detail=f"{n} values x ({tr} + {rec} periods) x {spp} steps of the reduced model",
                     reduce=reduce)
    capped = (2 * len(SDOF_FORCINGS) * SDOF_MAX_SECONDS + GEAR_MAX_SECONDS[fast]
              + len(LOCUS_XI[fast]) * LOCUS_MAX_SECONDS + len(GEAR_LOCUS_SCALES[fast]) * GEAR_MAX_SECONDS[fast])
    return Plan(parts=(sweeps,), capped_seconds=capped,
                capped_detail=(f"the harmonic-balance continuations (their time limits: {2 * len(SDOF_FORCINGS)} x "
                               f"{SDOF_MAX_SECONDS} s, {len(LOCUS_XI[fast])} x {LOCUS_MAX_SECONDS} s for the locus, "
                               f"{1 + len(GEAR_LOCUS_SCALES[fast])} x {GEAR_MAX_SECONDS[fast]} s for the train's "
                               "branch and locus; the Floquet stability of the train's branches is not counted)"),
                reduce=reduce)


def _peak_text(br) -> tuple[str, float | None]:
    """'a at omega' of a completed branch's peak (:meth:`Branch.peak`), or '-' and None."""
    if not br.success or len(br) == 0:
        return "-", None
    pk = br.peak()
    return f"{pk.amplitude:.4g} at {pk.w:.3f}", pk.amplitude


def _cross_row(f, br, cub, ms, sw, omegas) -> tuple[list[str], float | None]:
    """One row of the cross-validation table, and the MMS-versus-exact error (None if not computed).

    Errors are computed only between completed continuations; a failed one is reported by its
    status and message (where it stopped and why) instead of an error against a partial branch.
    """
    hb_txt, hb = _peak_text(br)
    cub_txt, cu = _peak_text(cub)
    pk = ms.peak()
    mm = float(pk.amplitude)
    up, down = np.asarray(sw["up"]), np.asarray(sw["down"])
    iu, idn = int(np.nanargmax(up)), int(np.nanargmax(down))
    di = max(float(up[iu]), float(down[idn]))
    di_txt = f"{up[iu]:.4g} at {omegas[iu]:.3f} / {down[idn]:.4g} at {omegas[idn]:.3f}"

    def err(a, b):
        return "-" if a is None or b is None else f"{abs(a / b - 1):.1%}"

    notes = []
    for label, b in (("exact", br), ("cubic fit", cub)):
        if not b.success:
            notes.append(f"{label}: {b.status}: {b.message}")
    row = [f"{f:g}", hb_txt, cub_txt, f"{mm:.4g} at {float(pk.omega):.3f}", di_txt, err(cu, hb), err(mm, cu),
           err(mm, hb), err(di, hb), "; ".join(f"{b['kind']} at {b['w']:.3f}" for b in br.bifurcations[:4]) or "-",
           "; ".join(notes) or "completed"]
    return row, (None if hb is None else abs(mm / hb - 1))


def sdof_cross_validation(w: Writer, *, fast: bool = False) -> dict:
    """Multiple scales versus harmonic balance versus direct integration on the reduced model."""
    import matplotlib.pyplot as plt

    xi, p, f0 = 0.05, projection_factor("model"), 0.3
    fit = cubic_fit_dead_zone(3.5)
    omegas, (spp, tr, rec), (H, N) = _sdof_resolution(fast)
    forcings, show = SDOF_FORCINGS, SDOF_SHOWN
    rows, figs_data, t_hb, mms_err = [], {}, [], {}
    for f in forcings:
        exact = dead_zone_system(xi, p, f0, f)
        t0 = time.perf_counter()
        br = continue_branch(exact, omegas[0], omegas[-1], H, N=N, stability=True, max_seconds=SDOF_MAX_SECONDS,
                             max_step=0.02)
        t_hb.append((time.perf_counter() - t0, len(br.w)))
        cub = continue_branch(_cubic_system(xi, p, f0, f, fit.delta1, fit.delta2), omegas[0], omegas[-1], H, N=N,
                              max_seconds=SDOF_MAX_SECONDS, max_step=0.02)
        ms = MultipleScales.from_physical(xi=xi, p=p, delta1=fit.delta1, delta2=fit.delta2, f0=f0, f=f, kappa=0.0)
        curve = ms.response_curve(omega=omegas)
        mms_amp = np.nanmax(np.asarray(curve.amplitude), axis=-1) if np.ndim(curve.amplitude) > 1 else curve.amplitude
        sw = _sweep_amplitudes(xi, p, f0, f, omegas, spp, tr, rec)
        row, err = _cross_row(f, br, cub, ms, sw, omegas)
        rows.append(row)
        mms_err[f] = err
        if f in show:
            figs_data[f] = (br, cub, mms_amp, sw)
    conv = convergence_in_harmonics(dead_zone_system(xi, p, f0, 0.05), 0.9, Hs=(1, 3, 5, 7, 9, 11, 15, 21),
                                    N_per_H=32, N_min=256)
    conv_rows = [[str(r["H"]), str(r["N"]), f"{r['amplitude'][0]:.8g}",
                  "-" if not np.isfinite(r["relative_change"][0]) else f"{r['relative_change'][0]:.2e}",
                  "yes" if r["success"] else "no"] for r in conv.rows]
    trusted = [f for f in forcings if mms_err[f] is not None and mms_err[f] < 0.10]
    fig, axes = plt.subplots(1, len(show), figsize=(12, 4.5), constrained_layout=True)
    for ax, f in zip(np.atleast_1d(axes), show):
        br, cub, mms_amp, sw = figs_data[f]
        st = br.stability if br.stability is not None else np.ones(len(br.w), bool)
        a = br.amplitude[:, 0]
        ax.plot(br.w, np.where(st, a, np.nan), "k-", lw=1.5, label=f"HB exact dead zone, H = {H} (stable)")
        ax.plot(br.w, np.where(~st, a, np.nan), "k--", lw=1.0, label="HB exact, unstable (Floquet)")
        ax.plot(cub.w, cub.amplitude[:, 0], "-", color="tab:blue", lw=1.0, label="HB cubic fit")
        ax.plot(omegas, mms_amp, "-", color="tab:green", lw=1.0, label="multiple scales (first order)")
        ax.plot(omegas, sw["up"], "^", ms=3, color="tab:red", label="direct integration, sweep up")
        ax.plot(omegas, sw["down"], "v", ms=3, color="tab:orange", label="direct integration, sweep down")
        ax.set_title(f"reduced model, f = {f}")
        ax.set_xlabel("omega")
        ax.set_ylabel("amplitude (max - min)/2 of x")
        ax.legend(fontsize=7)
    fig_file = w.figure(fig, "resonance_cross_validation")
    ds = xr.Dataset({f"sweep_{d}_f{f:g}": (("omega",), figs_data[f][3][d]) for f in show for d in ("up", "down")},
                    coords={"omega": omegas})
    w.data_ds(ds, "resonance_sweeps")
    return {
        "id": "resonance_cross_validation", "title": "Primary resonance: multiple scales vs harmonic balance vs "
                                                     "direct integration", "paper_figure": "Eqs. 37-58",
        "text": (f"Reduced torsional model x'' + 2 xi p x' + p g(x) = f0 + f cos(omega tau), xi = {xi}, p = lam^2 = "
                 f"{p:.4f}, f0 = {f0}. Harmonic balance with {H} harmonics ({N} time samples for the non-smooth force), "
                 "pseudo-arclength continuation, Floquet stability by shooting; direct integration swept up and down "
                 f"with continuation. The first-order multiple-scales peak is within 10 % of the exact one for "
                 f"f in {', '.join(map(str, trusted)) or 'none of the levels tried'}; the symmetric cubic fit ignores "
                 "the one-sided operating point, which is why it misplaces the resonance (docs/model.md §8)."),
        "figures": [{"file": fig_file, "caption": "frequency response of the reduced model by every method"}],
        "tables": [{"title": "peak amplitude by method and the errors (a failed continuation: where it stopped "
                             "and why, no error computed from it)",
                    "columns": ["f", "HB exact (peak at omega)", "HB cubic fit", "multiple scales (at omega)",
                                "direct integration (peak at omega, up / down)", "cubic fit vs exact",
                                "MMS vs cubic HB (first-order error)", "MMS vs exact",
                                "direct integration vs HB exact", "bifurcations on the exact branch",
                                "continuation"], "rows": rows},
                   {"title": "convergence in the number of harmonics (exact dead zone, f = 0.05, omega = 0.9, teeth separating)",
                    "columns": ["H", "time samples", "amplitude", "relative change", "converged"], "rows": conv_rows},
                   {"title": "continuation speed (exact dead zone)", "columns": ["f", "seconds", "points"],
                    "rows": [[f"{f:g}", f"{t:.2f}", str(n)] for f, (t, n) in zip(forcings, t_hb)]}],
    }


#: Damping ratios of the reduced model's two-parameter locus (by ``fast``), its forcing and time limit per value.
LOCUS_XI = {False: (0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.085, 0.1), True: (0.035, 0.05, 0.07, 0.1)}
LOCUS_F = 0.1
LOCUS_MAX_SECONDS = 60


def sdof_locus_section(w: Writer, *, fast: bool = False) -> dict:
    """Folds and period doublings of the reduced model in the plane of frequency and damping ratio."""
    from ..plotting.resonance import plot_locus
    from ..resonance.locus import two_parameter_locus
    from ..resonance.parameter import ContinuationParameter

    p, f0 = projection_factor("model"), 0.3
    _, _, (H, N) = _sdof_resolution(fast)
    par = ContinuationParameter("xi", lambda x: dead_zone_system(x, p, f0, LOCUS_F), linear=True,
                                bounds=(0.0, math.inf), label="damping ratio xi", unit="1")
    loc = two_parameter_locus(par, LOCUS_XI[fast], (0.3, 1.3), H, N=N, stability="shooting", max_step=0.02,
                              max_seconds=LOCUS_MAX_SECONDS)
    w.data_ds(loc.dataset(), "resonance_locus_xi")
    fig_file = w.figure(plot_locus(loc), "resonance_locus_xi")
    rows = _locus_rows(loc, ("folds", "period_doublings"), "{:g}")
    return {
        "id": "resonance_locus", "title": "Reduced model: folds and period doublings, frequency against damping",
        "paper_figure": "(extension)",
        "text": (f"x'' + 2 xi p x' + p g(x) = f0 + f cos(omega tau), p = {p:.4f}, f0 = {f0}, f = {LOCUS_F}: the "
                 f"period-1 branch continued in omega over [0.3, 1.3] for each damping ratio (H = {H}, N = {N}), "
                 "folds refined on the tangent, period doublings on the Floquet multipliers (shooting). Repeated "
                 "one-parameter continuation rather than an augmented fold system: the dead zone makes the "
                 f"discrete residual piecewise linear (herringbone.resonance.locus). {loc.elapsed:.1f} s."),
        "figures": [{"file": fig_file, "caption": "folds (saddle-nodes) and period doublings in the (omega, xi) plane"}],
        "tables": [{"title": "folds and period doublings per damping ratio",
                    "columns": ["xi", "folds at omega", "period doublings at omega", "continuation"], "rows": rows}],
    }


def gear_hb_section(w: Writer, config: RunConfig, bif_ds: xr.Dataset | None, *, fast: bool = False,
                    events: list | None = None) -> dict:
    """Harmonic-balance branch of the train with Floquet stability, against direct integration (first helix).

    ``events``, if given, receives the branch's bifurcations (dicts of ``kind``, ``w``)."""
    import matplotlib.pyplot as plt

    config = as_run_config(config)
    freq = "excitation.frequency_ratio"
    spec = config.with_values({freq: 2.5}).spec()
    system = train_second_order(spec)
    H, N = (5, 96) if fast else (9, 256)
    t0 = time.perf_counter()
    br = continue_branch(system, 2.5, 0.5, H, N=N, stability=False, max_seconds=GEAR_MAX_SECONDS[fast],
                         max_step=0.02)
    t_hb = time.perf_counter() - t0
    br = train_branch_stability(spec, br)
    if events is not None:
        events.extend(br.bifurcations)
    elapsed = time.perf_counter() - t0
    coef = br.coefficients.reshape(len(br.w), 2 * H + 1, spec.n_dof)
    # delta of the first helix along the branch: G q - e0 - e sin(r psi + phi): amplitude from a time grid
    mesh = spec.families["helical_mesh"]
    helix = mesh.names[0]
    G = np.zeros(spec.n_dof)
    G[mesh.dof[0]] = mesh.per_point["g"][0]
    psi = np.linspace(0, 2 * np.pi, 128, endpoint=False)
    from ..resonance.hb import fourier_basis

    E = fourier_basis(psi, H)  # (N, 2H+1)
    te = mesh.per_point["te_amp"][0] * np.sin(mesh.shared["freq_ratio"][0] * psi + mesh.shared["te_phase"][0])
    delta = np.einsum("tk,mkj,j->mt", E, coef, G) - mesh.per_point["e0"][0] - te[None, :]
    amp = 0.5 * (delta.max(axis=1) - delta.min(axis=1))
    st = br.stability if br.stability is not None else np.ones(len(br.w), bool)
    fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    ax.plot(br.w, np.where(st, amp, np.nan), "k-", lw=1.5, label=f"harmonic balance, H = {H}, stable", zorder=5)
    ax.plot(br.w, np.where(~st, amp, np.nan), "k--", lw=1.0, label="harmonic balance, unstable (Floquet)", zorder=5)
    if bif_ds is not None:
        for d, mk, c in (("up", "^", "tab:red"), ("down", "v", "tab:orange")):
            a = 0.5 * (bif_ds.delta_max.sel(direction=d, helix=helix) - bif_ds.delta_min.sel(direction=d, helix=helix))
            ax.plot(bif_ds.value, a, mk, ms=2.5, color=c, label=f"direct integration, sweep {d}")
    tags = {"period_doubling": "PD", "neimark_sacker": "NS", "fold": "F", "branch_point": "BP"}
    for b in br.bifurcations:
        ax.axvline(b["w"], color="0.7", lw=0.6)
        ax.text(b["w"], ax.get_ylim()[1] * 0.97, tags.get(b["kind"], b["kind"]), fontsize=7, ha="center",
                va="top", backgroundcolor="w")
    ax.set_xlabel("excitation frequency omega_e")
    ax.set_ylabel(f"amplitude (max - min)/2 of x_n, helix {helix}")
    ax.set_title(f"train '{spec.name}' ({spec.n_dof} DOF): periodic branch by harmonic balance vs direct integration")
    ax.legend(fontsize=7)
    fig_file = w.figure(fig, "gear_hb_branch")
    ds = xr.Dataset({"amplitude_delta": (("point",), amp), "stable": (("point",), st.astype(np.int8))},
                    coords={"omega": (("point",), br.w)}, attrs={"H": H, "N": N, "status": br.status, "helix": helix,
                                                                "message": br.message, "seconds": elapsed})
    w.data_ds(ds, "gear_hb_branch")
    return {
        "id": "gear_hb", "title": f"Train '{spec.name}' ({spec.n_dof} DOF): harmonic balance, continuation and "
                                  "Floquet stability",
        "paper_figure": "(extension)",
        "findings": _bifurcation_findings(br.bifurcations),
        "text": (f"The period-1 branch of the full model (frozen cage) continued from "
                 f"omega_e = 2.5 down to 0.5 with {H} harmonics and {N} time samples, stability from the Floquet "
                 f"multipliers of the monodromy matrix (finite differences through the compiled kernel, rigid "
                 f"rotation deflated). {len(br.w)} points in {elapsed:.1f} s ({t_hb:.1f} s of continuation); status: "
                 f"{br.status}. Where the branch is unstable, direct integration leaves it "
                 "(period doubling to the P2 and multi-periodic motion of the bifurcation diagram)."),
        "figures": [{"file": fig_file, "caption": f"amplitude of the deflection of helix {helix} along the harmonic-balance branch, with the "
                                                  "up and down sweeps of the bifurcation diagram"}],
        "tables": [{"title": "bifurcations detected on the branch", "columns": ["kind", "omega_e", "max |multiplier|"],
                    "rows": [[b["kind"], f"{b['w']:.4f}",
                              f"{np.max(np.abs(b.get('multipliers', [np.nan]))):.4f}"] for b in br.bifurcations]
                    or [["none", "-", "-"]]}],
    }


def _locus_rows(loc, kinds: tuple[str, ...], value_format: str) -> list[list[str]]:
    """One table row per value of a two-parameter locus: the value, the frequencies of each of ``kinds``
    (attributes of the locus, arrays of (frequency, value) rows) at it, and its continuation's status."""
    rows = []
    for v, st, msg in zip(loc.values, loc.status, loc.messages):
        found = [np.sort(getattr(loc, k)[getattr(loc, k)[:, 1] == v, 0]) for k in kinds]
        rows.append([value_format.format(v), *(", ".join(f"{x:.4f}" for x in f) or "none" for f in found),
                     "completed" if st == "completed" else f"{st}: {msg}"])
    return rows


def _bifurcation_findings(bifurcations: list[dict]) -> list[str]:
    """One sentence per kind of bifurcation found on a branch, with every parameter value where it occurs."""
    names = {"period_doubling": "period doubling", "neimark_sacker": "Neimark-Sacker", "fold": "fold",
             "branch_point": "branch point"}
    by_kind: dict[str, list[float]] = {}
    for b in bifurcations:
        kind = names.get(str(b["kind"]), str(b["kind"]).replace("_", " "))
        by_kind.setdefault(kind, []).append(float(b["w"]))
    if not by_kind:
        return ["the harmonic-balance branch stays stable over the whole range (no bifurcation detected)"]
    return [f"the harmonic-balance branch has a {kind} at omega_e = {', '.join(f'{x:.3f}' for x in sorted(ws))}"
            for kind, ws in by_kind.items()]


#: Relative cost of the parts of :func:`resonance_sections` for its progress: their seconds at full fidelity on
#: the 2-core machine (2026-12-24, 0.7.0, load average about 1), in the order they run. Their sum is
#: :data:`RESONANCE_SECONDS`.
RESONANCE_PARTS = (("multiple scales", 4.0), ("cross-validation", 14.8), ("reduced-model locus", 7.6),
                   ("train branch", 9.0), ("train locus", 1.3))
RESONANCE_SECONDS = sum(s for _, s in RESONANCE_PARTS)


def resonance_sections(w: Writer, config, bif_ds: xr.Dataset | None = None, *,
                       fast: bool = False, progress=None) -> list[dict]:
    """All primary-resonance sections: Figs. 22-24, the reduced-model cross-validation, the train's branch.

    ``config``: anything :func:`~herringbone.config.run.as_run_config` accepts. The branch needs a frozen
    cage (a periodic solution must exist); a configuration with a rotating cage is studied with the cage
    frozen and the section says so. ``progress(done, total)``, optional, after each part, in the measured
    seconds of :data:`RESONANCE_PARTS` (a guide: the parts are continuations of unknown length).
    """
    done = [0.0]

    def finished(k: int) -> None:
        done[0] += RESONANCE_PARTS[k][1]
        if progress is not None:
            progress(done[0], RESONANCE_SECONDS)

    sections = mms_sections(w, n_grid=80 if fast else 200)
    finished(0)
    sections.append(sdof_cross_validation(w, fast=fast))
    finished(1)
    sections.append(sdof_locus_section(w, fast=fast))
    finished(2)
    config = as_run_config(config)
    frozen = {"bearings.cage": "frozen"} if config.flat is not None else {"cage": "frozen"}
    rotating = (config.flat.bearings.cage if config.flat is not None else config.train.cage) != "frozen"
    cfg = config.with_values(frozen) if rotating else config
    events: list = []
    sec = gear_hb_section(w, cfg, bif_ds, fast=fast, events=events)
    if cfg is not config:
        sec["text"] += " (The configuration's cage rotates; this branch is computed with the cage frozen.)"
    sections.append(sec)
    finished(3)
    pds = [e["w"] for e in events if e["kind"] == "period_doubling"]
    if pds:
        sections.append(gear_locus_section(w, cfg, max(pds), fast=fast))
    finished(4)
    return sections


#: Mesh damping ratios of the train's locus, relative to the configuration's (by ``fast``), and the
#: half-width of its frequency window around the branch's highest period doubling.
GEAR_LOCUS_SCALES = {False: (0.6, 0.8, 1.0, 1.25, 1.5), True: (0.7, 1.0, 1.4)}
GEAR_LOCUS_HALF_WIDTH = 0.1


def gear_locus_section(w: Writer, config: RunConfig, w_pd: float, *, fast: bool = False) -> dict:
    """Period doublings (and folds) of the train in the plane of excitation frequency and mesh damping."""
    from ..plotting.resonance import plot_locus
    from ..resonance.locus import two_parameter_locus
    from ..results.parameters import configs_for, resolve_parameter
    from ..results.resonance_parameters import train_parameter

    config = as_run_config(config)
    par = train_parameter(config, "mesh_damping")
    named = resolve_parameter("mesh_damping", config)
    base = float(config.get(named.paths[0]))   # a wildcard path: the first mesh's
    values = [base * k for k in GEAR_LOCUS_SCALES[fast]]
    H, N = (5, 96) if fast else (7, 128)
    window = (w_pd + GEAR_LOCUS_HALF_WIDTH, max(w_pd - GEAR_LOCUS_HALF_WIDTH, 0.05))

    def stability(value, branch):
        return train_branch_stability(configs_for(config, named, [value])[0].spec(), branch)

    loc = two_parameter_locus(par, values, window, H, N=N, max_step=0.01, stability_of=stability,
                              max_seconds=GEAR_MAX_SECONDS[fast])
    w.data_ds(loc.dataset(), "gear_locus_mesh_damping")
    fig_file = w.figure(plot_locus(loc, cusp=False), "gear_locus_mesh_damping")
    rows = _locus_rows(loc, ("period_doublings", "folds"), "{:.4g}")
    return {
        "id": "gear_locus", "title": "Train: period doublings in the plane of excitation frequency and mesh damping",
        "paper_figure": "(extension)",
        "text": (f"The period-1 branch continued over omega_e in [{window[1]:.3f}, {window[0]:.3f}] (around the "
                 f"highest period doubling of the branch above, {w_pd:.4f}) for mesh damping ratios "
                 f"{', '.join(f'{v:.4g}' for v in values)} (the configuration's {base:g} times "
                 f"{', '.join(f'{k:g}' for k in GEAR_LOCUS_SCALES[fast])}), H = {H}, N = {N}, stability from "
                 f"the kernel's monodromy; {loc.elapsed:.1f} s."),
        "figures": [{"file": fig_file, "caption": "period doublings and folds against mesh damping"}],
        "tables": [{"title": "bifurcations per mesh damping ratio",
                    "columns": ["mesh damping ratio", "period doublings at omega_e", "folds at omega_e",
                                "continuation"], "rows": rows}],
    }
