"""The paper's numerical studies as data and one function: Figs. 9-21 of Mo et al. (2023).

:func:`run_paper_study` runs every study, writes the figures (PNG and SVG), the data
(netCDF) and ``summary.json``, from which :mod:`herringbone.report` builds
``report.html``. What the paper leaves unstated (the excitation frequency of Figs.
9-13, the TE amplitude that reproduces its regime sequence, the cage) is chosen here
and said in the report.

Two configurations are studied:

* **as printed**: the built-in paper configuration (Table 2 read literally: TE
  amplitude 1 um; the cage rotates, so its ball-pass frequencies, which are not
  harmonics of the mesh frequency, make strict period-1 motion impossible);
* **reproduction**: the same with a TE amplitude of 0.2 um and a frozen cage
  (docs/model.md §11 and model-notes §6.5), the setting in which the regime sequence
  the paper reports is expected.
"""

from __future__ import annotations

import json
import logging
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import HerringboneConfig, config_to_toml, load_config, with_values
from ..config.io import REPRODUCTION_OVERRIDES
from ..integrate.budget import Plan, bifurcation_size, response_size
from ..integrate.fixed_step import ProgressCallback
from ..integrate.side_by_side import side_by_side
from ..config.run import as_run_config
from ..results.bifurcation import BifurcationResult, bifurcation, bifurcations
from ..results.parameters import STUDY_PARAMETERS
from ..results.response import ResponseResult, response_batch
from ..systems.train_statics import modal_analysis
from ..plotting.stiffness import plot_bearing_loads, plot_mesh_stiffness
from .cache import StudyCache
from .output import Writer
from .comparison import PAPER_FREQUENCY_CLAIMS, PAPER_REGIMES, compare_regimes, our_boundaries, regime_sentences
from .resonance import resonance_plan

__all__ = ["Fidelity", "FIDELITY", "PARAMETER_STUDIES", "run_paper_study", "study_plan", "REPRODUCTION"]

log = logging.getLogger(__name__)

#: Overrides of the reproduction configuration (see the module docstring; the built-in ``reproduction``).
REPRODUCTION = REPRODUCTION_OVERRIDES


@dataclass(frozen=True)
class Fidelity:
    """Resolution of a study run."""

    steps_per_period: int
    frequencies: int
    transient: int
    recorded: int
    parameter_values: int
    response_transient: int
    response_recorded: int
    lyapunov_periods: int
    lanes: int = 64


FIDELITY = {
    # the paper's diagram at full fidelity: >= 400 frequencies, 500 + 300 periods, 256 steps
    "full": Fidelity(256, 401, 500, 300, 41, 500, 200, 300),
    "quick": Fidelity(128, 41, 150, 60, 9, 150, 80, 100, lanes=16),
    # for the test suite: every figure and table, seconds of integration
    "tiny": Fidelity(64, 9, 30, 16, 5, 30, 16, 20, lanes=9),
}


@dataclass(frozen=True)
class ParameterStudy:
    """A time-history study of one parameter (the paper's Figs. 9-13)."""

    key: str
    figure: str
    title: str
    parameter: str
    values: tuple[float, ...]
    sweep: tuple[float, float]
    note: str
    paper_claim: str


PARAMETER_STUDIES = (
    ParameterStudy("torque", "Fig. 9", "System response under different torques", "mean_load",
                   (0.05, 0.1, 0.2, 0.4), (0.02, 0.6),
                   "The torque enters as the dimensionless mean load f_m = lam F/(k L) (T_p = 6.0, 12.0, 24.0, 48.0 N m).",
                   "Changing T_p does not change the trend of the displacement; the mean displacement rises with T_p."),
    ParameterStudy("mesh_damping", "Fig. 10", "System response under different mesh damping", "mesh_damping",
                   (0.075, 0.1, 0.125, 0.15), (0.02, 0.3),
                   "The paper's values 0.15-0.3 are halved: its Eqs. 32-36 omit the factor 2 of 2 xi (docs/model.md).",
                   "Peak velocity falls with xi_m (8 -> 4.3); more damping stabilises (abstract, conclusion 2)."),
    ParameterStudy("backlash", "Fig. 11", "System response under different backlashes", "backlash",
                   (1.0, 2.0, 3.0, 4.0), (0.0, 5.0),
                   "b_m is the half backlash in um (Table 2: 1 um).",
                   "As b_m rises from 1 to 4 um the motion goes P1 -> P2 -> multi-period."),
    ParameterStudy("mesh_stiffness", "Fig. 12", "System response under different mean mesh stiffness", "mesh_stiffness",
                   (0.6, 0.8, 1.0, 1.2), (0.4, 1.6),
                   "The whole stiffness wave is scaled; time and load scales stay those of the reference stiffness.",
                   "As K_m rises the motion goes chaos -> multi-period -> P2 -> P1."),
    ParameterStudy("bearing_damping", "Fig. 13", "System response under different bearing damping", "bearing_damping",
                   (0.01, 0.05, 0.1, 0.2), (0.005, 0.3),
                   "xi_b in the paper's normalisation c = 2 xi_b m_node omega_n, on all four bearings.",
                   "As xi_b rises the motion goes multi-period/quasi-periodic -> P1."),
)

#: Operating points of Figs. 14-15 (line 1) and 18-19 (line 2).
RESPONSE_FREQUENCIES = {"line 1 (Figs. 14, 15)": (1.0, 1.55, 2.2), "line 2 (Figs. 18, 19)": (0.9, 1.45, 2.1)}
#: Excitation frequency of the parameter studies (the paper does not state it).
STUDY_FREQUENCY = 1.3


class _Progress:
    """Maps the progress of each sub-run onto one overall bar (in point-periods); sub-runs may run side by side.

    ``done`` is the weight of the parts handed out. The bar shows what every part has reported, and the whole
    weight of the parts handed out before the latest part that reported and not reporting themselves (cached)."""

    def __init__(self, callback: ProgressCallback | None, total: float):
        self.callback, self.total, self.done = callback, total, 0.0
        self._parts: list[list[float]] = []  # [start, weight, reported] of every part
        self._lock = threading.Lock()
        self._shown = 0.0

    def part(self, weight: float):
        entry = [self.done, weight, 0.0]
        self._parts.append(entry)
        self.done += weight

        def cb(done, total):
            if self.callback is None or not total:
                return
            with self._lock:
                entry[2] = weight * min(done / total, 1.0)
                last = max((e[0] for e in self._parts if e[2] > 0.0), default=entry[0])
                # (a part side by side with the latest that has not reported yet counts whole until it does:
                # the bar holds still rather than go back)
                self._shown = max(self._shown, sum(e[2] if e[2] > 0.0 or e[0] >= last else e[1] for e in self._parts))
                self.callback(int(self._shown), int(self.total))

        return cb


def _regime_rows(results: list[ResponseResult], values, unit: str) -> list[list]:
    rows = []
    for v, r in zip(values, results):
        a = r.dataset.attrs
        f, amp = r.dominant_frequencies(1, 1)[0]
        lam = a["lyapunov_per_period"]
        rows.append([f"{v:g} {'' if unit == '1' else unit}".strip(), a["regime"], r.contact()[r.helices[0]], f"{f:.4f}", f"{amp:.3g}",
                     "" if not np.isfinite(lam) else f"{lam:.3f} +- {3 * a['lyapunov_error']:.3f}",
                     f"{float(np.abs(r.dataset.velocity.isel(helix=0)).max()):.3g}"])
    return rows


REGIME_COLUMNS = ["value", "motion", "contact (line 1)", "dominant frequency [1/tau]", "its amplitude",
                  "largest Lyapunov exponent [1/period] (3 sigma)", "peak |dx_n/dtau| (line 1)"]


#: Share of the primary-resonance sections in the study's time at full fidelity: 40 s of 135 s on the 2-core
#: machine (2026-12-24, idle), for the progress bar only.
RESONANCE_SHARE = 0.3


def study_plan(fidelity: str = "full") -> Plan:
    """Estimated work, time and peak memory of :func:`run_paper_study` at ``fidelity``, run by run.

    The same runs, with the same settings, as :func:`run_paper_study` makes (Lyapunov periods counted
    for every point, an upper bound), and the primary-resonance part
    (:func:`herringbone.studies.resonance.resonance_plan`).
    """
    import inspect

    from ..analysis.bifurcation import sweep

    fid = FIDELITY[fidelity]
    reduce = {"full": "use --fidelity quick (or tiny)", "quick": "use --fidelity tiny"}.get(
        fidelity, "free some memory (--fidelity tiny is the smallest study)")
    # the frequency bifurcations compute Lyapunov exponents with the sweep's default number of periods
    lyapunov_default = inspect.signature(sweep).parameters["lyapunov_periods"].default
    parts = []
    for st in PARAMETER_STUDIES:
        parts.append(response_size(points=len(st.values), steps_per_period=fid.steps_per_period,
                                   transient_periods=fid.transient, recorded_periods=fid.recorded // 2,
                                   samples_per_period=32, lyapunov_periods=fid.lyapunov_periods, reduce=reduce))
        parts.append(bifurcation_size(points=fid.parameter_values, directions=1, steps_per_period=fid.steps_per_period,
                                      transient_periods=fid.transient, recorded_periods=fid.recorded // 2,
                                      lyapunov_periods=0, reduce=reduce))
    for _variant in range(2):
        for freqs in RESPONSE_FREQUENCIES.values():
            parts.append(response_size(points=len(freqs), steps_per_period=fid.steps_per_period,
                                       transient_periods=fid.response_transient,
                                       recorded_periods=fid.response_recorded, samples_per_period=64,
                                       lyapunov_periods=fid.lyapunov_periods, reduce=reduce))
    for _variant in range(2):
        parts.append(bifurcation_size(points=fid.frequencies, directions=2, steps_per_period=fid.steps_per_period,
                                      transient_periods=fid.transient, recorded_periods=fid.recorded,
                                      lyapunov_periods=lyapunov_default, reduce=reduce))
    res = resonance_plan(fast=fidelity != "full")
    return Plan(parts=tuple(parts) + res.parts, capped_seconds=res.capped_seconds, capped_detail=res.capped_detail,
                reduce=reduce)


def _scales(spec) -> dict[str, float]:
    """Key derived quantities of the train for the report: scales, speed, torque, mesh damping."""
    sc = spec.scales
    h = spec.info["helices"][0]
    return {"k_ref_N_per_m": sc.k_ref, "m_e_kg": sc.m_e, "omega_n_rad_s": sc.omega_n,
            "f_n_hz": sc.omega_n / (2 * np.pi), "frequency_ratio": spec.omega,
            "mesh_frequency_hz": sc.omega_m / (2 * np.pi),
            "input_speed_rpm": sc.omega_m / h.geometry.z1 * 60 / (2 * np.pi),
            "input_torque_Nm": spec.info["input_torque"], "mesh_damping_Ns_per_m": h.damping}


def run_paper_study(out: str | Path, *, fidelity: str = "full", config: HerringboneConfig | None = None,
                    progress: ProgressCallback | None = None, cache: bool = True) -> Path:
    """Run every numerical study of the paper; write figures, data and ``summary.json`` under ``out``.

    Returns the path of ``summary.json``. Build the HTML with :func:`herringbone.report.write_report`.
    With ``cache`` (default), every sweep and batch of responses is kept in ``out/.cache`` under the hash
    of its inputs and of the package's source (:mod:`herringbone.studies.cache`): rerunning the study after
    a change recomputes only the computations whose inputs changed.
    """
    if fidelity not in FIDELITY:
        raise ValueError(f"fidelity = {fidelity!r} must be one of {', '.join(FIDELITY)}")
    fid = FIDELITY[fidelity]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    w = Writer(out)
    store = StudyCache(out, enabled=cache)
    printed = config or load_config("paper")
    repro = with_values(printed, REPRODUCTION)
    n_bif = fid.frequencies * (fid.transient + fid.recorded)
    n_par = len(PARAMETER_STUDIES) * (fid.parameter_values + 4) * (fid.transient + fid.recorded)
    n_resp = 2 * 6 * (fid.response_transient + fid.response_recorded + fid.lyapunov_periods)
    tracked = 2 * 4 * n_bif + n_par + n_resp  # the weights of the parts below: 4 n_bif per frequency diagram
    # the primary-resonance part, continuations rather than point-periods, weighted by its measured share of
    # the study's time at full fidelity (RESONANCE_SECONDS, about 37 s of 123 s, 2026-12-24): a guide for the bar
    tracker = _Progress(progress, tracked * (1.0 + RESONANCE_SHARE / (1.0 - RESONANCE_SHARE)))
    sections = []

    # ---- model and linear modes
    spec = as_run_config(repro).spec()
    modes = modal_analysis(spec)
    first = modes.helix_names[0]
    rows = [[r["mode"], f"{r['omega_over_omega_n']:.4f}", f"{r['frequency_hz']:.1f}", f"{r['mesh_energy'][first]:.3f}",
             ", ".join(r["dominant_dofs"])] for r in modes.table() if r["mesh_energy"][first] > 0.02]
    sections.append({
        "id": "model", "title": "Model, scales and linear modes", "paper_figure": "Eqs. 22-36",
        "text": ("Scales of the built-in configuration and the linearised modes with a mesh strain-energy share "
                 "above 2 %. The excitation frequency omega_e is the mesh frequency over omega_n."),
        "tables": [
            {"title": "scales", "columns": ["quantity", "value"],
             "rows": [[k, f"{v:.6g}"] for k, v in _scales(spec).items()]},
            {"title": "modes with mesh participation", "columns": ["mode", "omega/omega_n", "f [Hz]",
                                                                   "mesh energy share", "dominant DOFs"], "rows": rows},
        ],
        "figures": [{"file": w.figure(plot_mesh_stiffness(spec), "mesh_stiffness"),
                     "caption": "Fig. 3: the rectangular mesh-stiffness wave of each helix (Eq. 9) and the Fourier "
                                "series the model integrates (Eqs. 10-11)"},
                    {"file": w.figure(plot_bearing_loads(spec, modes.equilibrium), "bearing_loads"),
                     "caption": "rolling-element loads of each bearing at the static equilibrium"}],
    })

    # ---- parameter studies (Figs. 9-13) on the reproduction configuration at omega_e = STUDY_FREQUENCY
    base = with_values(repro, {"excitation.frequency_ratio": STUDY_FREQUENCY})
    from ..plotting.response import plot_study_histories

    # every study's histories and then every study's diagram integrated as one batch each (the points of all
    # five fill the kernel's blocks; each result is the one of computing it alone, to the last bit)
    cfgs = {st.key: [with_values(base, {p: v for p in STUDY_PARAMETERS[st.parameter].paths}) for v in st.values]
            for st in PARAMETER_STUDIES}
    kw_h = dict(transient_periods=fid.transient, recorded_periods=fid.recorded // 2,
                steps_per_period=fid.steps_per_period, samples_per_period=32, lyapunov_periods=fid.lyapunov_periods)
    part_h = tracker.part(len(PARAMETER_STUDIES) * 4 * (fid.transient + fid.recorded))

    def histories(todo: list[int]) -> list[list]:
        keys = [PARAMETER_STUDIES[i].key for i in todo]
        res = response_batch([c for k in keys for c in cfgs[k]], progress=part_h, **kw_h)
        ends = np.cumsum([0] + [len(cfgs[k]) for k in keys])
        return [res[a:b] for a, b in zip(ends[:-1], ends[1:])]

    responses = store.batch([(f"{st.key}_responses", {"configs": cfgs[st.key], **kw_h}) for st in PARAMETER_STUDIES],
                            histories, ResponseResult)
    sweeps = {st.key: np.linspace(*st.sweep, fid.parameter_values) for st in PARAMETER_STUDIES}
    kw_b = dict(directions=("up",), steps_per_period=fid.steps_per_period, transient_periods=fid.transient,
                recorded_periods=fid.recorded // 2, lanes=fid.lanes)
    part_b = tracker.part(len(PARAMETER_STUDIES) * fid.parameter_values * (fid.transient + fid.recorded))

    def diagrams(todo: list[int]) -> list[list]:
        studies = [(PARAMETER_STUDIES[i].parameter, sweeps[PARAMETER_STUDIES[i].key]) for i in todo]
        return [[b] for b in bifurcations(base, studies, progress=part_b, **kw_b)]

    diagrams_of = store.batch([(f"{st.key}_bifurcation", {"config": base, "parameter": st.parameter,
                                                            "values": sweeps[st.key], **kw_b})
                               for st in PARAMETER_STUDIES], diagrams, BifurcationResult)
    for st, res, (bif,) in zip(PARAMETER_STUDIES, responses, diagrams_of):
        par = STUDY_PARAMETERS[st.parameter]
        fig_th = w.figure(plot_study_histories([r.dataset for r in res], [f"{par.name} = {v:g}" for v in st.values],
                                               title=f"{st.figure}: {st.title} (omega_e = {STUDY_FREQUENCY})"),
                          f"{st.key}_histories")
        w.data(bif, f"{st.key}_bifurcation")
        fig_bd = w.figure(bif.plot_diagram(title=f"{st.figure} (extension): bifurcation diagram versus {par.label}"),
                          f"{st.key}_bifurcation")
        sections.append({
            "id": st.key, "title": f"{st.figure}: {st.title}", "paper_figure": st.figure,
            "text": f"{st.note} Paper: {st.paper_claim}",
            "figures": [{"file": fig_th, "caption": f"Displacement and velocity of meshing lines 1 and 2, {par.label} "
                                                    f"= {', '.join(f'{v:g}' for v in st.values)} {par.unit}"},
                        {"file": fig_bd, "caption": f"Poincaré samples of x_n (line 1) versus {par.label}"}],
            "tables": [{"title": "motion at each value", "columns": REGIME_COLUMNS,
                        "rows": _regime_rows(res, st.values, par.unit)},
                       {"title": "regime intervals (bifurcation sweep)", "columns": list(bif.REGIME_COLUMNS),
                        "rows": bif.regime_rows()}],
        })

    del responses, diagrams_of, res, bif  # drawn and tabled: not held through the rest of the study

    # ---- excitation frequency: responses (Figs. 14, 15, 18, 19)
    resp_tables = {}
    for variant_name, cfg in (("reproduction", repro), ("as printed", printed)):
        for line_name, freqs in RESPONSE_FREQUENCIES.items():
            cfgs = [with_values(cfg, {"excitation.frequency_ratio": f}) for f in freqs]
            kw = dict(transient_periods=fid.response_transient, recorded_periods=fid.response_recorded,
                      steps_per_period=fid.steps_per_period, lyapunov_periods=fid.lyapunov_periods)
            part = tracker.part(3 * (fid.response_transient + fid.response_recorded + fid.lyapunov_periods))
            res = store.results(f"responses_{variant_name.replace(' ', '_')}_{line_name.split(' (')[0].replace(' ', '')}",
                                {"configs": cfgs, **kw}, lambda: response_batch(cfgs, progress=part, **kw),
                                ResponseResult)
            # what the comparison with the paper reads (motion class, spectrum); the time series and wavelet
            # maps are not held while the frequency diagrams run
            resp_tables[(variant_name, line_name)] = (freqs, [ResponseResult(r.dataset[["spectrum"]]) for r in res])
            if variant_name != "reproduction":
                continue
            line = 1 if line_name.startswith("line 1") else 2
            figs = []
            for f, r in zip(freqs, res):
                tag = f"response_line{line}_w{f:g}".replace(".", "p")
                w.data(r, tag)
                figs.append({"file": w.figure(r.plot_overview(helices=(line,)), tag),
                             "caption": f"omega_e = {f:g}: time history, phase portrait with Poincaré points, spectrum"})
                figs.append({"file": w.figure(r.plot_wavelet(helices=(line,)), tag + "_wavelet"),
                             "caption": f"omega_e = {f:g}: wavelet time-frequency map"})
            sections.append({
                "id": f"response_line{line}", "title": f"Excitation frequency, {line_name}",
                "paper_figure": line_name.split("(")[1].rstrip(")"),
                "text": "Reproduction configuration. Frequencies in cycles per unit tau (the paper's '0.25 omega_e' etc. "
                        "are these plain dimensionless frequencies, model-notes §6.1).",
                "figures": figs,
                "tables": [{"title": "motion at each frequency", "columns": REGIME_COLUMNS,
                            "rows": _regime_rows(res, freqs, "")}],
            })

    del res, r

    # ---- bifurcation diagrams, waterfalls, spatial views (Figs. 16, 17, 20, 21) for both configurations
    freqs = np.linspace(0.5, 2.5, fid.frequencies)
    kw = dict(steps_per_period=fid.steps_per_period, transient_periods=fid.transient,
              recorded_periods=fid.recorded, lanes=fid.lanes, lyapunov=True, spectra=True)
    variants = (("reproduction", repro), ("as printed", printed))

    parts = [tracker.part(4 * n_bif) for _ in variants]

    def diagrams(todo: list[int]) -> list[list]:  # side by side, one numba thread each (integrate/side_by_side.py)
        return [[b] for b in side_by_side([lambda c=variants[i][1], p=parts[i]: bifurcation(
            c, "frequency", freqs, progress=p, **kw) for i in todo])]

    # computed side by side (the cache read and written here: netCDF/HDF5 is not thread-safe), drawn one by one
    bifs: dict[str, BifurcationResult] = {
        v: b for (v, _), (b,) in zip(variants, store.batch(
            [(f"frequency_bifurcation_{v.replace(' ', '_')}", {"config": c, "values": freqs, **kw}) for v, c in variants],
            diagrams, BifurcationResult))}
    for variant_name, cfg in variants:
        bif = bifs[variant_name]
        tag = variant_name.replace(" ", "_")
        w.data(bif, f"frequency_bifurcation_{tag}")
        figs = []
        for line, (fw, fs, fb) in ((1, ("Fig. 16a", "Fig. 16b", "Fig. 17")), (2, ("Fig. 20a", "Fig. 20b", "Fig. 21"))):
            figs.append({"file": w.figure(bif.plot_diagram(helix=line,
                                                           title=f"{fb}: bifurcation diagram of line {line} ({variant_name})"),
                                          f"bifurcation_line{line}_{tag}"),
                         "caption": f"{fb}: Poincaré samples of x_n of line {line} versus omega_e, swept up (black) "
                                    "and down (red)"})
            figs.append({"file": w.figure(bif.plot_waterfall(helix=line), f"waterfall_line{line}_{tag}"),
                         "caption": f"{fw}: spectrum of x_n of line {line} versus omega_e"})
            figs.append({"file": w.figure(bif.plot_spatial(helix=line), f"spatial_line{line}_{tag}"),
                         "caption": f"{fs}: Poincaré points of line {line} in (omega_e, x_n, dx_n/dtau)"})
        figs.append({"file": w.figure(bif.plot_lyapunov(), f"lyapunov_{tag}"),
                     "caption": "largest Lyapunov exponent per excitation period where the motion is not periodic"})
        hyst = bif.hysteresis()
        differ = (f"Up and down sweeps reach different motion classes at {len(hyst)} of {len(freqs)} frequencies "
                  "(coexisting attractors)." if len(hyst) else
                  f"Up and down sweeps reach the same motion class at all {len(freqs)} frequencies.")
        sections.append({
            "id": f"bifurcation_{tag}", "title": f"Bifurcation versus excitation frequency ({variant_name})",
            "paper_figure": "Figs. 16, 17, 20, 21",
            "text": " ".join([f"{fid.frequencies} frequencies from 0.5 to 2.5, {fid.transient} transient and "
                              f"{fid.recorded} recorded periods, {fid.steps_per_period} RK4 steps per period, swept up "
                              f"and down with the state carried over in {fid.lanes} continuation lanes.", differ]
                             + regime_sentences(bif, "up") + regime_sentences(bif, "down")),
            "figures": figs,
            "tables": [{"title": f"regime intervals, sweep {d}", "columns": list(bif.REGIME_COLUMNS),
                        "rows": bif.regime_rows(d)} for d in ("up", "down")],
        })

    # ---- primary resonance (Eqs. 37-58, Figs. 22-24) and its cross-validation
    from .resonance import resonance_sections

    sections += resonance_sections(w, repro, bifs["reproduction"].dataset, fast=fidelity != "full",
                                   progress=tracker.part(tracker.total - tracker.done))
    if progress is not None:
        progress(int(tracker.total), int(tracker.total))

    # ---- comparison with the paper's stated numbers
    comparison = compare_regimes(bifs, resp_tables)
    summary = {
        "cache": {"reused": store.hits, "computed": store.misses, "enabled": cache},
        "title": "herringbone: the numerical studies of Mo et al. (2023)",
        "fidelity": fidelity,
        "settings": fid.__dict__,
        "configurations": {"as printed": config_to_toml(printed), "reproduction overrides": REPRODUCTION},
        "study_frequency": STUDY_FREQUENCY,
        "sections": sections,
        "comparison": comparison,
        "paper_regimes": PAPER_REGIMES,
        "paper_frequency_claims": [
            {"line": line, "omega_e": w, "state": st, "stated": txt, "reinterpreted": list(pred)}
            for (line, w), (st, txt, pred) in PAPER_FREQUENCY_CLAIMS.items()
        ],
        "boundaries": {k: our_boundaries(b) for k, b in bifs.items()},
    }
    from ..io.atomic import write_text  # written whole or not at all

    return write_text(out / "summary.json", json.dumps(summary, indent=1, default=float))
