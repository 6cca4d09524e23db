"""The interference (Campbell) diagram: natural frequencies, order lines and their crossings."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

__all__ = ["plot_campbell"]

_STYLE = {"mesh": ("tab:red", "-"), "shaft": ("0.4", ":"), "cage": ("tab:green", "--"),
          "ball_pass_outer": ("tab:blue", "--"), "ball_pass_inner": ("tab:purple", "--")}


def plot_campbell(ds: xr.Dataset, crossings: list[dict], *, kinds=("mesh", "shaft", "ball_pass_outer"),
                  max_frequency: float | None = None, ax=None):
    """Modes (horizontal, or curves when speed-dependent; grey by mesh-energy share) and order lines against input
    speed [rpm], in Hz.

    Parameters
    ----------
    ds : Dataset
        Of :func:`herringbone.results.campbell.campbell`.
    crossings : list of dict
        Its ``crossings()``: critical ones are marked with a red circle.
    kinds : tuple of str
        Line kinds drawn (``mesh``, ``shaft``, ``cage``, ``ball_pass_outer``, ``ball_pass_inner``).
    max_frequency : float, optional
        Upper limit of the frequency axis [Hz]; default the largest mesh line at the top speed.
    """
    if ax is None:
        fig, ax = plt.subplots(figsize=(9, 6), constrained_layout=True)
    rpm = ds.rpm.values
    shown = ds.line_frequency.sel(line=[k in kinds for k in ds.kind.values])
    top = max_frequency or float(shown.max()) * 1.05
    share = ds.mesh_energy.sum("helix").values if ds.sizes.get("helix") else np.zeros(ds.mode_frequency.shape)
    curves = ds.mode_frequency.ndim == 2  # speed-dependent modes (the carrier frame of a planetary stage)
    for m, f in enumerate(ds.mode_frequency.values):
        sh = float(np.max(share[m]))
        if ds.rigid.values[m] or np.min(f) > top:
            continue
        color, lw = plt.cm.Greys(0.25 + 0.75 * min(sh / 0.5, 1.0)), 0.8 + 2 * sh
        if curves:
            ax.plot(rpm, f, color=color, lw=lw)
        else:
            ax.axhline(f, color=color, lw=lw)
        ax.text(rpm[-1], f[-1] if curves else f, f" {m + 1}", va="center", fontsize=7)
    seen = set()
    for li, name in enumerate(ds.line.values):
        kind = str(ds.kind.values[li])
        if kind not in kinds:
            continue
        color, ls = _STYLE.get(kind, ("k", "-"))
        label = kind.replace("_", " ") if kind not in seen else None
        seen.add(kind)
        ax.plot(rpm, ds.line_frequency.values[li], ls, color=color, lw=1.0, label=label)
        if kind == "mesh":
            y = ds.line_frequency.values[li]
            k = int(np.searchsorted(y, top)) - 1
            if 0 <= k < len(y):
                ax.text(rpm[k], y[k], f" {name}", fontsize=7, color=color, va="bottom")
    crit = [c for c in crossings if c["critical"] and c["frequency_hz"] <= top]
    ax.plot([c["rpm"] for c in crit], [c["frequency_hz"] for c in crit], "o", mfc="none", mec="tab:red", ms=8,
            label="critical crossing (mesh order on a mode with mesh energy)")
    ax.set_xlim(rpm[0], rpm[-1])
    ax.set_ylim(0, top)
    ax.set_xlabel("input shaft speed [rpm]")
    ax.set_ylabel("frequency [Hz]")
    how = "at each speed, carrier frame" if curves else "grey by mesh strain-energy share"
    ax.set_title(f"Campbell diagram of '{ds.attrs.get('train', '')}' (modes: {how})")
    ax.legend(fontsize=7, loc="upper left")
    return ax.figure
