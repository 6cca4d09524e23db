"""Order spectra: amplitude against order of the input shaft, with the kinematic order lines labelled.

Takes the dataset of :func:`herringbone.analysis.orders.order_spectrum` and returns a matplotlib
Figure (never calls ``show()``). Mesh orders are drawn in red (solid), shaft orders dotted grey,
cage and ball-pass orders dashed (the colours of the Campbell diagram). Lengths are shown in um,
forces in N; the top axis gives the frequency in Hz.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import xarray as xr  # noqa: E402

from .campbell import _STYLE as LINE_STYLE  # noqa: E402  one style for the order lines of every figure

__all__ = ["plot_order_spectrum", "display_units"]

#: SI unit -> (shown unit, factor).
_DISPLAY = {"m": ("um", 1e6), "m/s": ("mm/s", 1e3)}


def display_units(units: str) -> tuple[str, float]:
    """The unit an amplitude in SI ``units`` is drawn in, and the factor to it (m -> um, N stays N)."""
    return _DISPLAY.get(units, (units, 1.0))


def plot_order_spectrum(ds: xr.Dataset, *, kinds=("mesh", "shaft", "cage", "ball_pass_outer", "ball_pass_inner"),
                        max_order: float | None = None, log: bool = False, ax=None):
    """Amplitude spectrum against order per input shaft revolution, one curve per element (and component).

    Parameters
    ----------
    ds : Dataset
        Of :func:`herringbone.analysis.orders.order_spectrum`.
    kinds : tuple of str
        Order-line kinds drawn and labelled (``mesh``, ``shaft``, ``cage``, ``ball_pass_outer``,
        ``ball_pass_inner``).
    max_order : float, optional
        Upper limit of the order axis; default 1.05 times the highest mesh line below the Nyquist
        order (the whole spectrum when there is none).
    log : bool
        Logarithmic amplitude axis.
    ax : matplotlib Axes, optional
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(10, 5), constrained_layout=True)
    unit, factor = display_units(ds.attrs.get("units", ""))
    order = ds.order.values
    top = max_order or _default_top(ds)
    amp = ds.amplitude.stack(series=[d for d in ds.amplitude.dims if d != "order"]) if ds.amplitude.ndim > 1 \
        else ds.amplitude.expand_dims(series=[""])
    for i in range(amp.sizes["series"]):
        curve = amp.isel(series=i)
        label = _series_label(curve)
        ax.plot(order, curve.values * factor, lw=0.9, label=label or None, drawstyle="steps-mid")
    _draw_lines(ax, ds, kinds, top)
    ax.set_xlim(0.0, top)
    if log:
        ax.set_yscale("log")
    else:
        ax.set_ylim(bottom=0.0)
    f_in = float(ds.attrs["input_frequency_hz"])
    sec = ax.secondary_xaxis("top", functions=(lambda o: o * f_in, lambda f: f / f_in))
    sec.set_xlabel("frequency [Hz]")
    ax.set_xlabel(f"order [per input shaft revolution; input {ds.attrs['input_speed_rpm']:.6g} rpm]")
    ax.set_ylabel(f"amplitude of {ds.attrs.get('variable', '')} [{unit}]")
    ax.set_title(f"order spectrum of {ds.attrs.get('variable', '')}: {ds.attrs['periods']} {ds.attrs['whole']} "
                 f"periods, {ds.attrs['window']} window, resolution {ds.attrs['resolution_order']:.3g} orders",
                 fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return ax.figure


def _default_top(ds: xr.Dataset) -> float:
    nyquist = float(ds.order.values[-1])
    mesh = [o for o, k in zip(ds.line_order.values, ds.kind.values) if k == "mesh" and 0.0 < o <= nyquist]
    return 1.05 * max(mesh) if mesh else nyquist


def _series_label(curve: xr.DataArray) -> str:
    parts = [str(curve.coords[d].values) for d in ("helix", "mesh", "bearing", "dof", "component")
             if d in curve.coords and curve.coords[d].ndim == 0]
    return " ".join(parts)


def _draw_lines(ax, ds: xr.Dataset, kinds, top: float) -> None:
    """Vertical order lines inside the axis, labelled with their names (lines of one kind at one order share a
    label); one legend entry per kind."""
    groups: dict[tuple[str, float], list[str]] = {}
    for name, kind, o in zip(ds.line.values, ds.kind.values, ds.line_order.values):
        if str(kind) in kinds and 0.0 < o <= top:
            groups.setdefault((str(kind), round(float(o), 9)), []).append(str(name))
    seen = set()
    for (kind, o), names in groups.items():
        color, ls = LINE_STYLE.get(kind, ("k", "-"))
        ax.axvline(o, color=color, ls=ls, lw=0.8, alpha=0.8, label=kind.replace("_", " ") if kind not in seen else None)
        seen.add(kind)
        ax.text(o, 0.99, " " + ", ".join(names), transform=ax.get_xaxis_transform(), rotation=90, va="top",
                ha="right", fontsize=6, color=color)
