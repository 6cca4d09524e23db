"""Time-history figures of a simulation (the paper's Figs. 9-13 and the force histories), by element.

Functions take an :class:`xarray.Dataset` as written by
:func:`herringbone.results.simulation.state_dataset` and return a matplotlib Figure; they
never call ``show()``.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import xarray as xr  # noqa: E402

__all__ = ["plot_mesh_response", "plot_mesh_force", "plot_bearing_forces", "last_periods"]


def last_periods(ds: xr.Dataset, n_periods: float | None) -> xr.Dataset:
    """The last ``n_periods`` excitation periods of ``ds`` (all of it when None)."""
    if n_periods is None:
        return ds
    period = 2 * 3.141592653589793 / float(ds.attrs["frequency_ratio"])
    tau_end = float(ds.tau[-1])
    return ds.where(ds.tau >= tau_end - n_periods * period, drop=True)


def plot_mesh_response(ds: xr.Dataset, *, n_periods: float | None = 20, dimensionless: bool = True, label: str | None = None,
                       fig=None):
    """Deflection and velocity of every helix versus time (2 rows x one column per helix, as Figs. 9-13).

    Parameters
    ----------
    n_periods : float or None
        Show the last n excitation periods (None: everything recorded).
    dimensionless : bool
        Plot x_n = delta/L against tau (the paper's axes) or delta [um] against t [ms].
    label : str, optional
        Legend label; call again with the same ``fig`` to overlay a parameter study.
    """
    d = last_periods(ds, n_periods)
    helices = [str(h) for h in d.helix.values]
    n = max(len(helices), 1)
    if fig is None:
        fig, _ = plt.subplots(2, n, figsize=(5 * n, 6), sharex=True, constrained_layout=True, squeeze=False)
    axes = fig.axes
    if dimensionless:
        t, tl = d.tau.values, "dimensionless time tau"
        disp, vel = d.mesh_deflection_nd, d.mesh_velocity_nd
        dl, vl = "x_n", "dx_n/dtau"
    else:
        t, tl = d.time.values * 1e3, "time [ms]"
        disp, vel = d.mesh_deflection * 1e6, d.mesh_velocity * 1e3
        dl, vl = "delta [um]", "d delta/dt [mm/s]"
    for col, helix in enumerate(helices):
        axes[col].plot(t, disp.sel(helix=helix).values, lw=0.8, label=label)
        axes[col].set_title(f"deflection of helix {helix}")
        axes[col].set_ylabel(dl)
        axes[n + col].plot(t, vel.sel(helix=helix).values, lw=0.8, label=label)
        axes[n + col].set_title(f"velocity of helix {helix}")
        axes[n + col].set_ylabel(vl)
        axes[n + col].set_xlabel(tl)
    if label is not None:
        axes[0].legend(fontsize=8)
    return fig


def plot_mesh_force(ds: xr.Dataset, *, n_periods: float | None = 20, fig=None):
    """Dynamic mesh force of every helix [N] versus time [ms]."""
    d = last_periods(ds, n_periods)
    if fig is None:
        fig, _ = plt.subplots(1, 1, figsize=(8, 3.5), constrained_layout=True)
    ax = fig.axes[0]
    # equal curves (the two helices of a symmetric herringbone) stay visible: wide and light under narrow and dark
    styles = [dict(lw=2.4, alpha=0.45), dict(lw=0.9, ls="--"), dict(lw=0.8, ls=":"), dict(lw=0.8, ls="-.")]
    for k, helix in enumerate(d.helix.values):
        ax.plot(d.time * 1e3, d.mesh_force.sel(helix=helix), label=f"helix {helix}", **styles[k % len(styles)])
    ax.axhline(0.0, color="0.6", lw=0.5)
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("mesh force [N]")
    ax.set_title("dynamic mesh force (> 0: drive flanks pressed together, < 0: back flanks; no elastic force "
                 "while the teeth are apart)", fontsize=9)
    ax.legend(fontsize=8)
    return fig


def plot_bearing_forces(ds: xr.Dataset, *, n_periods: float | None = 20, fig=None):
    """x and y reactions of every bearing [N] versus time [ms]."""
    d = last_periods(ds, n_periods)
    if fig is None:
        fig, _ = plt.subplots(2, 1, figsize=(8, 5), sharex=True, constrained_layout=True)
    for ax, comp in zip(fig.axes, ("x", "y")):
        for b in d.bearing.values:
            ax.plot(d.time * 1e3, d.bearing_force.sel(bearing=b, component=comp), lw=0.8, label=str(b))
        ax.set_ylabel(f"F_{comp} [N]")
        ax.legend(fontsize=8, ncol=4)
    fig.axes[0].set_title("bearing forces")
    fig.axes[-1].set_xlabel("time [ms]")
    return fig


def plot_orbits(orbits: xr.DataArray, *, n_periods: float | None = 20, ds: xr.Dataset | None = None, fig=None):
    """The x-y orbit of every body of ``orbits`` (body, time, component) [m], in um, one panel each, equal axes.

    ``ds`` (the simulation dataset) cuts the last ``n_periods`` excitation periods; the bodies of a planetary stage
    are in the carrier frame.
    """
    if ds is not None and n_periods is not None:
        keep = last_periods(ds[["tau"]], n_periods).time
        orbits = orbits.sel(time=keep)
    n = orbits.sizes["body"]
    cols = min(n, 3)
    rows = -(-n // cols)
    if fig is None:
        fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.4 * rows), constrained_layout=True, squeeze=False)
    else:
        axes = fig.subplots(rows, cols, squeeze=False)
    for k, body in enumerate(orbits.body.values):
        ax = axes[k // cols][k % cols]
        o = orbits.sel(body=body) * 1e6
        ax.plot(o.sel(component="x"), o.sel(component="y"), lw=0.7)
        ax.plot(float(o.sel(component="x")[-1]), float(o.sel(component="y")[-1]), "o", ms=3)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(str(body), fontsize=9)
        ax.set_xlabel("x [um]")
        ax.set_ylabel("y [um]")
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].set_visible(False)
    frame = " (carrier frame)" if "carrier frame" in orbits.attrs.get("frame", "") else ""
    fig.suptitle(f"orbits of the bodies' centres{frame}", fontsize=10)
    return fig
