"""Bifurcation diagrams and Lyapunov exponents versus a parameter (the paper's Figs. 17 and 21).

The datasets are those of :func:`herringbone.results.bifurcation.bifurcation` (coordinate
``helix``). ``observable`` is ``"delta"`` (x = delta/L) or ``"ddelta"`` (dx/dtau); ``helix`` a
helix name or 1-based position (default the first). The paper's names ``"delta1"``, ``"delta2"``
still select helices 1 and 2.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

__all__ = ["plot_bifurcation", "plot_lyapunov", "plot_waterfall", "plot_spatial_poincare", "distinct_points",
           "REGIME_COLOURS"]

REGIME_COLOURS = {"P1": "#4c9a2a", "P2": "#1f77b4", "P3": "#ff7f0e", "P4": "#8c564b", "P5": "#e377c2",
                  "P6": "#bcbd22", "P7": "#17becf", "P8": "#393b79", "QP": "#9467bd", "chaos": "#d62728",
                  "?": "#7f7f7f"}
#: Periods above P8 share this colour (their labels still differ in the legend and the tables).
HIGH_PERIOD_COLOUR = "#636363"


def _select(ds: xr.Dataset, observable: str, helix) -> tuple[str, str]:
    """(quantity, helix name) of an observable name ("delta", "ddelta", or "delta1"-style) and a helix."""
    import re

    from ..analysis.pipeline import pick_element

    m = re.fullmatch(r"(d?delta)(\d+)", observable)
    if m and helix is None:
        observable, helix = m.group(1), int(m.group(2))
    if observable not in ("delta", "ddelta"):
        raise ValueError(f"observable {observable!r} must be 'delta' or 'ddelta'")
    return observable, pick_element([str(h) for h in ds.helix.values], helix)


def _regime_colour(label: str) -> str:
    """A distinct colour for every regime up to P8; ``Pn+mod`` (mesh-locked with a bearing modulation) is Pn's
    colour lightened halfway to white, so the period reads at a glance and the modulation is still seen."""
    import re

    from matplotlib.colors import to_hex, to_rgb

    m = re.fullmatch(r"(P\d+)\+mod", label)
    if m:
        base = np.array(to_rgb(_regime_colour(m.group(1))))
        return to_hex(base + 0.5 * (1.0 - base))
    if label in REGIME_COLOURS:
        return REGIME_COLOURS[label]
    return HIGH_PERIOD_COLOUR if re.fullmatch(r"P\d+", label) else REGIME_COLOURS["?"]


def plot_bifurcation(ds: xr.Dataset, *, observable: str = "delta", helix=None, directions=None, ax=None,
                     title: str | None = None, show_regimes: bool = True):
    """Stroboscopic samples of ``observable`` of ``helix`` versus the swept parameter.

    Up-sweep samples are black, down-sweep samples red (coexisting attractors show where
    they differ); a strip at the top is coloured by the motion class of the up sweep. Values that
    started cold (variable ``cold_start``: a chain's first value, or after a divergence; hysteresis is
    not carried into them) are marked by triangles just above the top edge, pointing the way their
    direction sweeps.
    """
    quantity, h = _select(ds, observable, helix)
    if ax is None:
        fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    fig = ax.figure
    dirs = directions or list(ds.direction.values)
    colours = {"up": "k", "down": "tab:red"}
    for d in dirs:
        pts = ds[f"poincare_{quantity}"].sel(direction=d, helix=h).values  # (value, sample)
        x = np.repeat(ds.value.values[:, None], pts.shape[1], axis=1)
        ax.plot(x.ravel(), pts.ravel(), ",", color=colours.get(str(d), "k"), alpha=0.6, rasterized=True,
                label=f"sweep {d}")
        ax.plot([], [], "o", ms=3, color=colours.get(str(d), "k"), label=f"sweep {d}")
    if "cold_start" in ds:
        _mark_cold_starts(ax, ds, dirs, colours)
    if show_regimes:
        labels = ds.regime.sel(direction=dirs[0]).values
        v = ds.value.values
        edges = np.concatenate([[v[0]], 0.5 * (v[1:] + v[:-1]), [v[-1]]])
        ymin, ymax = ax.get_ylim()
        pad = 0.04 * (ymax - ymin)
        for i, lab in enumerate(labels):
            ax.axvspan(edges[i], edges[i + 1], ymin=0.96, ymax=1.0, color=_regime_colour(str(lab)), lw=0)
        handles = [plt.Rectangle((0, 0), 1, 1, color=_regime_colour(k)) for k in sorted(set(map(str, labels)))]
        leg2 = ax.legend(handles, sorted(set(map(str, labels))), loc="lower right", fontsize=7, ncol=6,
                         title="regime (top strip)", title_fontsize=7)
        ax.add_artist(leg2)
        ax.set_ylim(ymin, ymax + pad)
    handles, lbls = ax.get_legend_handles_labels()
    keep = [k for k, lab in enumerate(lbls) if lab.startswith("cold start")]
    keep = sorted(set(range(1, 2 * len(dirs), 2)) | set(keep))
    ax.legend([handles[k] for k in keep], [lbls[k] for k in keep], loc="upper left", fontsize=8)
    ax.set_xlabel(f"{ds.value.attrs.get('long_name', 'parameter')}")
    ax.set_ylabel(f"Poincaré samples of {quantity} (dimensionless)")
    ax.set_title(title or f"bifurcation diagram of {quantity}, helix {h}", pad=14 if "cold_start" in ds else None)
    return fig


def _mark_cold_starts(ax, ds: xr.Dataset, dirs, colours) -> None:
    """Triangles just above the top edge (clear of the legends and the data) at every value of ``dirs``
    that started cold."""
    from matplotlib.transforms import blended_transform_factory

    tr = blended_transform_factory(ax.transData, ax.transAxes)
    for d in dirs:
        cold = ds.cold_start.sel(direction=d).values.astype(bool)
        if not cold.any():
            continue
        v = ds.value.values[cold]
        up = str(d) == "up"
        ax.plot(v, np.full(len(v), 1.02 if up else 1.05), ">" if up else "<", ms=7, mew=1.3, transform=tr,
                clip_on=False, color=colours.get(str(d), "k"), mfc="none", label=f"cold start, sweep {d} ({len(v)})")


def plot_lyapunov(ds: xr.Dataset, *, direction: str = "up", ax=None):
    """Largest Lyapunov exponent per excitation period with its standard error."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(9, 3), constrained_layout=True)
    lam = ds.lyapunov.sel(direction=direction)
    err = ds.lyapunov_error.sel(direction=direction)
    ax.errorbar(ds.value, lam, yerr=3 * err, fmt=".", ms=3, lw=0.5)
    ax.axhline(0, color="0.5", lw=0.5)
    ax.set_xlabel(ds.value.attrs.get("long_name", "parameter"))
    ax.set_ylabel("largest Lyapunov exponent [1/period]")
    return ax.figure


def plot_waterfall(ds: xr.Dataset, *, observable: str = "delta", helix=None, direction: str = "up", ax=None,
                   log: bool = True):
    """Amplitude spectrum of the mesh deflection of ``helix`` versus frequency (cycles per unit tau) and the
    parameter."""
    quantity, h = _select(ds, observable, helix)
    observable = f"{quantity} of helix {h}"
    if ax is None:
        fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    amp = ds[f"spectrum_{quantity}"].sel(direction=direction, helix=h).values  # (value, frequency)
    data = np.log10(np.maximum(amp, 1e-6)) if log else amp
    m = ax.pcolormesh(ds.value, ds.frequency, data.T, shading="auto", cmap="magma", rasterized=True)
    ax.figure.colorbar(m, ax=ax, label=("log10 " if log else "") + f"amplitude of {observable}")
    ax.plot(ds.value, ds.value / (2 * np.pi), "w--", lw=0.6, label="excitation frequency omega_e/2pi")
    ax.plot(ds.value, ds.value / (4 * np.pi), "w:", lw=0.6, label="half of it")
    ax.set_ylim(float(ds.frequency[0]), float(ds.frequency[-1]))
    ax.set_xlabel(ds.value.attrs.get("long_name", "parameter"))
    ax.set_ylabel("frequency [cycles per unit tau]")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"spectrum waterfall of {observable}")
    return ax.figure


#: Poincaré points of one parameter value closer than this fraction of both axis ranges are drawn once (a
#: quarter pixel of the 3-D view at 200 dpi): a period-n motion's samples repeat n points.
DISTINCT_RESOLUTION = 1.0 / 4000


def distinct_points(x: np.ndarray, v: np.ndarray, resolution: float = DISTINCT_RESOLUTION) -> np.ndarray:
    """Indices (value, sample) of the finite points of ``x``, ``v`` (value, sample) that are distinct within
    ``resolution`` of each axis's range, per value (the first of each group), as two arrays."""
    ok = np.isfinite(x) & np.isfinite(v)
    if not ok.any():
        return np.nonzero(ok)
    cells = []
    for a in (x, v):
        lo, hi = np.min(a[ok]), np.max(a[ok])
        cells.append(np.floor((np.where(ok, a, lo) - lo) / (max(hi - lo, 1e-300) * resolution)).astype(np.int64))
    n = int(round(1.0 / resolution)) + 2
    key = (np.arange(x.shape[0])[:, None] * n + cells[0]) * n + cells[1]
    _, first = np.unique(np.where(ok, key, -1).ravel(), return_index=True)
    first = first[ok.ravel()[first]]
    return np.unravel_index(np.sort(first), x.shape)


def plot_spatial_poincare(ds: xr.Dataset, *, helix=None, direction: str = "up"):
    """Poincaré points (x, dx/dtau) of one helix stacked along the parameter, in 3-D (each value's points that
    coincide within :data:`DISTINCT_RESOLUTION` of the axes drawn once)."""
    _, h = _select(ds, "delta", helix)
    fig = plt.figure(figsize=(8, 5.5), constrained_layout=True)
    ax = fig.add_subplot(projection="3d")
    x = ds["poincare_delta"].sel(direction=direction, helix=h).values
    v = ds["poincare_ddelta"].sel(direction=direction, helix=h).values
    i, j = distinct_points(x, v)
    p = ds.value.values[i]
    sc = ax.scatter(p, x[i, j], v[i, j], s=0.3, c=p, cmap="viridis", depthshade=False, rasterized=True)
    name = ds.value.attrs.get("long_name", "parameter")
    unit = ds.value.attrs.get("units", "")
    fig.colorbar(sc, ax=ax, shrink=0.7, pad=0.08, label=f"{name}{f' [{unit}]' if unit not in ('', '1') else ''}")
    ax.set_xlabel(name)
    ax.set_ylabel("x")
    ax.set_zlabel("dx/dtau")
    ax.set_title(f"Poincaré points of helix {h} versus the parameter")
    return fig
