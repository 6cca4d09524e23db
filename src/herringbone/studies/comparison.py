"""The paper's stated regime boundaries and frequencies, and their comparison with ours.

The paper's numbers (Figs. 14-21 text) with the reinterpretation of its frequency
labels in model-notes §6.1: every "x omega_e" value there equals omega_e/2pi (the
excitation frequency in cycles per unit tau) or omega_e/4pi (its period-2
subharmonic), the omega_e = 1 and 0.9 pairs printed times 10.
"""

from __future__ import annotations

import numpy as np

__all__ = ["PAPER_REGIMES", "PAPER_FREQUENCY_CLAIMS", "our_boundaries", "compare_regimes"]

#: Regime boundaries in omega_e as stated for line 1 (Fig. 17) and line 2 (Fig. 21).
PAPER_REGIMES = {
    "end of period-1 (onset of multi-periodic motion)": (0.70, 0.63),
    "onset of chaos": (1.25, 1.21),
    "end of chaos": (1.72, 1.75),
    "period-1 again above": (1.88, 1.90),
}

#: (line, omega_e): (stated state, stated frequencies, reinterpreted prediction [cycles per unit tau])
PAPER_FREQUENCY_CLAIMS = {
    (1, 1.0): ("P2", "peaks between 0.1 and 0.2; wavelet '0.8, 1.6 omega_e'", (0.0796, 0.159)),
    (1, 1.55): ("chaos", "broadband 0-0.4, '0.25 omega_e'", (0.247,)),
    (1, 2.2): ("P1", "-", (0.350,)),
    (2, 0.9): ("P2", "'0.7, 1.5 omega_e'", (0.0716, 0.143)),
    (2, 1.45): ("chaos", "'0.23 omega_e'", (0.231,)),
    (2, 2.1): ("P1", "'0.35 omega_e'", (0.334,)),
}

_NONPERIODIC = ("QP", "chaos", "?")


def our_boundaries(bif, direction: str = "up") -> dict[str, float | None]:
    """The same four boundaries read from one of our sweeps (midpoints between samples)."""
    intervals = bif.regimes(direction)
    labels = [iv.label for iv in intervals]
    out: dict[str, float | None] = dict.fromkeys(PAPER_REGIMES, None)
    if not intervals:
        return out
    if labels[0] == "P1" and len(intervals) > 1:
        out["end of period-1 (onset of multi-periodic motion)"] = float(intervals[0].end)
    # the chaotic band: the widest run of non-periodic intervals, merging gaps (periodic windows inside
    # the band) narrower than 5 % of the swept range, as the paper's "chaos between 1.25 and 1.72"
    span = float(intervals[-1].end - intervals[0].start) or 1.0
    bands: list[list[float]] = []
    for iv in intervals:
        if iv.label not in _NONPERIODIC:
            continue
        if bands and iv.start - bands[-1][1] <= 0.05 * span:
            bands[-1][1] = float(iv.end)
        else:
            bands.append([float(iv.start), float(iv.end)])
    if bands:
        start, end = max(bands, key=lambda b: b[1] - b[0])
        out["onset of chaos"] = start
        out["end of chaos"] = end
    if labels[-1] == "P1" and len(intervals) > 1:
        out["period-1 again above"] = float(intervals[-1].start)
    return out


def _fmt(x) -> str:
    return "-" if x is None or (isinstance(x, float) and not np.isfinite(x)) else f"{x:.3g}"


def compare_regimes(bifs: dict, responses: dict) -> dict:
    """Side-by-side table of the paper's regime boundaries and frequencies and ours, with explanations.

    Parameters
    ----------
    bifs : dict
        Configuration name -> BifurcationResult of the frequency sweep.
    responses : dict
        (configuration name, line label) -> (frequencies, list of ResponseResult).
    """
    names = list(bifs)
    bounds = {n: our_boundaries(b) for n, b in bifs.items()}
    columns = ["quantity", "paper, line 1", "paper, line 2"] + [f"ours, {n}" for n in names] + ["difference explained by"]
    rows = []
    why = ("the paper omits the TE normalisation, the mesh damping actually used (its Eqs. 32-36 drop the factor 2), "
           "the mean load, the support stiffnesses, the bearing damping and the cage; our symmetric model has "
           "identical lines, the paper's line-1/line-2 differences need an asymmetry it does not state")
    for q, (l1, l2) in PAPER_REGIMES.items():
        rows.append([q, _fmt(l1), _fmt(l2)] + [_fmt(bounds[n][q]) for n in names] + [why])
    for (line, w), (state, text, pred) in PAPER_FREQUENCY_CLAIMS.items():
        cells = []
        for n in names:
            found = None
            for (cfg, _label), (freqs, res) in responses.items():
                if cfg == n and w in freqs and f"line {line}" in _label:
                    found = res[list(freqs).index(w)]
            if found is None:
                cells.append("-")
                continue
            peaks = found.dominant_frequencies(helix=line, n=2)
            cells.append(f"{found.regime}; peaks " + ", ".join(f"{f:.4f}" for f, _ in peaks))
        rows.append([f"omega_e = {w}, line {line}: state and dominant frequencies [1/tau]",
                     f"{state}; {text}" if line == 1 else "-", f"{state}; {text}" if line == 2 else "-"]
                    + cells + [f"predicted from the paper's labels: {', '.join(str(p) for p in pred)} "
                               "(the fundamental omega_e/2pi follows by construction)"])
    return {"columns": columns, "rows": rows}
