"""Figures of a speed sweep (:mod:`herringbone.results.speed_sweep`): axes in rpm, N and um."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

__all__ = ["plot_dynamic_factor", "plot_transmission_error", "plot_contact", "plot_bearing_forces", "plot_order_map",
           "plot_axial", "plot_bearing_order_map", "iso_inputs_text"]

_DIRECTION_STYLE = {"up": "-", "down": "--"}
_RANGE_COLOR = {"subcritical": "0.95", "main_resonance": "#fde0dd", "intermediate": "#fff5e6",
                "supercritical": "#e8f4ea"}


def _by_direction(ax, ds: xr.Dataset, var: str, dim: str, scale: float = 1.0, label: str = "") -> None:
    for d in ds.direction.values:
        for name in ds[dim].values:
            y = ds[var].sel(direction=d, **{dim: name}).values * scale
            ax.plot(ds.rpm.values, y, _DIRECTION_STYLE.get(str(d), "-"), lw=1.2,
                    label=f"{label}{name} ({d})")


def _iso_ranges(ax, ds: xr.Dataset, mesh) -> None:
    """Shade the ISO 6336-1 speed ranges of ``mesh`` and mark n_E1."""
    rpm, rng = ds.rpm.values, ds.iso_range.sel(mesh=mesh).values
    edges = np.concatenate([[rpm[0]], 0.5 * (rpm[1:] + rpm[:-1]), [rpm[-1]]])
    for k, r in enumerate(rng):
        ax.axvspan(edges[k], edges[k + 1], color=_RANGE_COLOR.get(str(r), "white"), lw=0, zorder=0)
    n_e1 = float(ds.iso_n_E1.sel(mesh=mesh))
    if rpm[0] <= n_e1 <= rpm[-1]:
        ax.axvline(n_e1, color="tab:red", ls=":", lw=1)
        ax.text(n_e1, 1.0, " ISO n_E1", transform=ax.get_xaxis_transform(), va="top", fontsize=8, color="tab:red")


def plot_dynamic_factor(ds: xr.Dataset, *, mesh=None, ax=None):
    """Model K_v (peak dynamic / static mesh force) of ``mesh`` (default every mesh) and its helices against
    input speed [rpm], with ISO 6336-1 method B K_v on the same axes and its speed ranges shaded (first mesh)."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(9, 5), constrained_layout=True)
    meshes = [mesh] if mesh is not None else list(ds.mesh.values)
    iso = "iso_kv" in ds  # not for a planetary stage (no ISO gear geometry: attrs iso_not_computed)
    if iso:
        _iso_ranges(ax, ds, meshes[0])
    for m in meshes:
        for d in ds.direction.values:
            ax.plot(ds.rpm.values, ds.kv_mesh.sel(direction=d, mesh=m).values, _DIRECTION_STYLE.get(str(d), "-"),
                    lw=1.5, label=f"model K_v {m} ({d})")
        if not iso:
            continue
        ax.plot(ds.rpm.values, ds.iso_kv.sel(mesh=m).values, "k-.", lw=1.2, label=f"ISO 6336-1 method B {m}")
        if "iso_kv_formula" in ds and not np.allclose(ds.iso_kv_formula.sel(mesh=m).values,
                                                      ds.iso_kv.sel(mesh=m).values, equal_nan=True):
            ax.plot(ds.rpm.values, ds.iso_kv_formula.sel(mesh=m).values, color="0.5", ls=":", lw=1,
                    label=f"ISO formula before the limits of 6.3, 6.2.6 {m}")
        if "iso_method_a_required" in ds and ds.iso_method_a_required.sel(mesh=m).values.any():
            need = ds.iso_method_a_required.sel(mesh=m).values.astype(bool)
            ax.plot(ds.rpm.values[need], np.ones(need.sum()), "rx", ms=4,
                    label=f"ISO 6.2.6: Method A required (no method B value) {m}")
    helices = [h for h in ds.helix.values if any(str(h).startswith(f"{m}.") for m in meshes)]
    for h in helices:
        ax.plot(ds.rpm.values, ds.kv_helix.sel(direction=ds.direction.values[0], helix=h).values, ":", lw=1,
                label=f"model K_v helix {h}")
    ax.set_xlabel("input shaft speed [rpm]")
    ax.set_ylabel("dynamic factor K_v [-]")
    torque = ds.attrs.get("input_torque_Nm", float("nan"))
    ax.set_title(f"{ds.attrs.get('train', '')}: dynamic factor at {torque:.4g} N m")
    ax.legend(fontsize=7, loc="upper left")
    text = iso_inputs_text(ds, meshes[0]) if iso else f"no ISO 6336 K_v: {ds.attrs.get('iso_not_computed', '')}"
    if text:
        ax.text(0.99, 0.99, text, transform=ax.transAxes, ha="right", va="top", fontsize=7, family="monospace",
                bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.7"})
    return ax.figure


def iso_inputs_text(ds: xr.Dataset, mesh) -> str:
    """The inputs of the ISO curve of ``mesh`` as the figure states them (empty for a dataset without them)."""
    a = ds.attrs
    if "iso_accuracy_grade" not in a or "iso_f_pb" not in ds:
        return ""
    m = ds.sel(mesh=mesh)
    low = " (low loaded, 6.2.6)" if int(m.iso_low_load) else ""
    return "\n".join([
        f"ISO 6336-1:2019 method B, mesh {mesh}",
        f"ISO 1328-1 class {a['iso_accuracy_grade']}: f_pb = {float(m.iso_f_pb):.3g} um, "
        f"f_falpha = {float(m.iso_f_falpha):.3g} um",
        f"material {a['iso_material']}, sigma_Hlim = {a['iso_sigma_h_lim_MPa']:.4g} N/mm^2, "
        f"running-in {'yes' if a['iso_running_in'] else 'no'}, C_a = {float(m.iso_C_a):.3g} um",
        f"K_A = {a['iso_application_factor']:.3g}, (F_t K_A)/b = {float(m.iso_line_load):.4g} N/mm{low}",
        f"n_E1 = {float(m.iso_n_E1):.5g} rpm, N_S = {float(m.iso_N_S):.3g}"])


def plot_transmission_error(ds: xr.Dataset, *, ax=None):
    """Dynamic transmission error of every mesh: peak-to-peak and rms about the mean [um] against speed."""
    if ax is None:
        fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True, constrained_layout=True)
    _by_direction(ax[0], ds, "dte_pp_mesh", "mesh")
    _by_direction(ax[1], ds, "dte_rms_mesh", "mesh")
    ax[0].set_ylabel("DTE peak to peak [um]")
    ax[1].set_ylabel("DTE rms [um]")
    ax[1].set_xlabel("input shaft speed [rpm]")
    ax[0].legend(fontsize=7)
    return ax[0].figure


def plot_contact(ds: xr.Dataset, *, direction: str = "up", ax=None):
    """Fractions of time in tooth separation and in back-side contact, and the load share, of every helix."""
    if ax is None:
        fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True, constrained_layout=True)
    sel = ds.sel(direction=direction)
    for h in ds.helix.values:
        ax[0].plot(ds.rpm.values, sel.separation_fraction.sel(helix=h).values, "-", label=f"separation {h}")
        ax[0].plot(ds.rpm.values, sel.backside_fraction.sel(helix=h).values, "--", label=f"back side {h}")
        ax[1].plot(ds.rpm.values, sel.load_share.sel(helix=h).values, "-", label=str(h))
    ax[0].set_ylabel("fraction of time [-]")
    ax[1].set_ylabel("load share of the helix [-]")
    ax[1].set_xlabel("input shaft speed [rpm]")
    ax[0].legend(fontsize=7)
    ax[1].legend(fontsize=7)
    return ax[0].figure


def plot_bearing_forces(ds: xr.Dataset, *, direction: str = "up", ax=None):
    """Peak (solid) and rms (dashed) radial reaction of every bearing [N] against speed."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(9, 5), constrained_layout=True)
    sel = ds.sel(direction=direction)
    if "bearing_force_max" in ds:
        for b in ds.bearing.values:
            line, = ax.plot(ds.rpm.values, sel.bearing_force_max.sel(bearing=b).values, "-", label=f"{b} peak")
            ax.plot(ds.rpm.values, sel.bearing_force_rms.sel(bearing=b).values, "--", color=line.get_color(),
                    label=f"{b} rms")
        ax.legend(fontsize=7, ncol=2)
    ax.set_xlabel("input shaft speed [rpm]")
    ax.set_ylabel("bearing reaction [N]")
    return ax.figure


def plot_order_map(ds: xr.Dataset, *, mesh=None, direction: str = "up", ax=None):
    """Order map of ``mesh`` (default the first): the amplitude of the dynamic TE [um] at each mesh order
    (``dte_order_amplitude``) against input speed [rpm], as an image (top) and as one line per order (bottom)."""
    if ax is None:
        fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True, constrained_layout=True)
    m = mesh if mesh is not None else ds.mesh.values[0]
    amp = ds.dte_order_amplitude.sel(direction=direction, mesh=m)  # (rpm, order)
    rpm, orders = ds.rpm.values, ds.order.values
    im = ax[0].pcolormesh(rpm, orders, amp.values.T, shading="nearest", cmap="viridis")
    ax[0].figure.colorbar(im, ax=ax[0], label="DTE amplitude [um]")
    ax[0].set_yticks(orders)
    ax[0].set_ylabel("mesh order [-]")
    ax[0].set_title(f"{ds.attrs.get('train', '')}: order map of the dynamic TE, mesh {m} ({direction})")
    for k in orders:
        ax[1].plot(rpm, amp.sel(order=k).values, "-", lw=1.2, label=f"{k}x mesh")
    ax[1].set_xlabel("input shaft speed [rpm]")
    ax[1].set_ylabel("DTE amplitude [um]")
    ax[1].legend(fontsize=7)
    return ax[0].figure


def plot_axial(ds: xr.Dataset, *, direction: str = "up", ax=None):
    """Per shaft: peak and mean net axial mesh force [N] and axial motion peak to peak [um]; per rolling
    bearing: the fraction of its rolling elements loaded, each against input speed [rpm]."""
    if ax is None:
        fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True, constrained_layout=True)
    sel, rpm = ds.sel(direction=direction), ds.rpm.values
    if "axial_force_peak" in ds:
        for s in ds.shaft.values:
            line, = ax[0].plot(rpm, sel.axial_force_peak.sel(shaft=s).values, "-", label=f"{s} peak |F_z|")
            ax[0].plot(rpm, sel.axial_force_mean.sel(shaft=s).values, "--", color=line.get_color(),
                       label=f"{s} mean F_z")
            ax[1].plot(rpm, sel.axial_motion_pp.sel(shaft=s).values, "-", label=str(s))
        ax[0].legend(fontsize=7)
        ax[1].legend(fontsize=7)
    if "bearing_loaded_fraction" in ds:
        for b in ds.bearing.values:
            ax[2].plot(rpm, sel.bearing_loaded_fraction.sel(bearing=b).values, "-", label=str(b))
        ax[2].legend(fontsize=7, ncol=2)
    ax[0].set_ylabel("net axial mesh force [N]")
    ax[1].set_ylabel("axial motion p-p [um]")
    ax[2].set_ylabel("loaded rolling elements [-]")
    ax[2].set_xlabel("input shaft speed [rpm]")
    return ax[0].figure


def plot_bearing_order_map(ds: xr.Dataset, *, bearing=None, direction: str = "up", ax=None):
    """Order map of the radial reaction |F| of ``bearing`` (default the first): its amplitude [N] at every order line
    (mesh, shaft, cage FTF, ball-pass BPFO/BPFI, load) against input speed [rpm] (``bearing_order_amplitude``), as an
    image with one row per line sorted by order, rows labelled with the line and its order and coloured by kind
    (top), and one curve per line (bottom)."""
    from .campbell import _STYLE

    if ax is None:
        fig, ax = plt.subplots(2, 1, figsize=(10, 8), sharex=True, constrained_layout=True)
    b = bearing if bearing is not None else ds.bearing.values[0]
    amp = ds.bearing_order_amplitude.sel(direction=direction, bearing=b)  # (rpm, line)
    order = np.argsort(ds.line_order.values, kind="stable")
    rpm = ds.rpm.values
    im = ax[0].pcolormesh(rpm, np.arange(order.size), amp.values[:, order].T, shading="nearest", cmap="viridis")
    ax[0].figure.colorbar(im, ax=ax[0], label="|F| amplitude [N]")
    ax[0].set_yticks(np.arange(order.size))
    cycles = ds.line_cycles.values if "line_cycles" in ds.coords else np.full(order.size, np.inf)
    labels = [f"{'* ' if cycles[i] < 2 else ''}{ds.line.values[i]} ({ds.line_order.values[i]:.4g})" for i in order]
    ax[0].set_yticklabels(labels, fontsize=6)
    for tick, i in zip(ax[0].get_yticklabels(), order):
        tick.set_color(_STYLE.get(str(ds.line_kind.values[i]), ("k", "-"))[0])
    ax[0].set_ylabel("order line (order per input revolution)")
    title = f"{ds.attrs.get('train', '')}: order map of the reaction of bearing {b} ({direction})"
    if np.any(cycles < 2):
        title += "\n* fewer than 2 cycles in the record: not resolved (record more periods)"
    ax[0].set_title(title, fontsize=9)
    for i in order:
        kind = str(ds.line_kind.values[i])
        color, ls = _STYLE.get(kind, ("k", "-"))
        ax[1].plot(rpm, amp.isel(line=i).values, ls=ls, color=color if kind != "mesh" else None, lw=1.0,
                   label=f"{ds.line.values[i]} ({ds.line_order.values[i]:.4g})")
    ax[1].set_xlabel("input shaft speed [rpm]")
    ax[1].set_ylabel("|F| amplitude [N]")
    ax[1].legend(fontsize=6, ncol=3)
    return ax[0].figure
