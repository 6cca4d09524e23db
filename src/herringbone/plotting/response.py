"""Figures of one operating point: time history, phase portrait with Poincaré points, spectrum, wavelet map.

The paper's Figs. 14 and 18 (phase plane, Poincaré map, spectrum) and 15 and 19
(wavelet time-frequency maps), one row or panel per helix (a dataset of
:func:`herringbone.results.response.response`, coordinate ``helix``). ``helices`` selects them by
name or 1-based position (the paper's lines 1 and 2 are helices 1 and 2); default: all.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

__all__ = ["plot_response_overview", "plot_wavelet", "plot_study_histories"]


def _helices(ds: xr.Dataset, helices) -> list[str]:
    from ..analysis.pipeline import pick_element

    names = [str(h) for h in ds.helix.values]
    return names if helices is None else [pick_element(names, h) for h in helices]


def _contact_text(ds: xr.Dataset) -> str:
    return ", ".join(f"{h} {c}" for h, c in zip(ds.helix.values, ds.contact.values))


def plot_response_overview(ds: xr.Dataset, *, history_periods: float = 20, helices=None, title: str | None = None):
    """For each helix: time history, phase portrait with Poincaré points (red), amplitude spectrum."""
    lines = _helices(ds, helices)
    fig, axes = plt.subplots(len(lines), 3, figsize=(13, 3.4 * len(lines)), constrained_layout=True, squeeze=False)
    period = 2 * np.pi / float(ds.attrs["frequency_ratio"])
    tau = ds.tau.values
    recent = tau >= tau[-1] - history_periods * period
    f_exc = float(ds.attrs["excitation_frequency"])
    for row, line in zip(axes, lines):
        x = ds.delta.sel(helix=line).values
        v = ds.velocity.sel(helix=line).values
        row[0].plot(tau[recent], x[recent], lw=0.7)
        row[0].set_xlabel("dimensionless time tau")
        row[0].set_ylabel("x = delta/L")
        row[0].set_title(f"helix {line}: mesh deflection")
        row[1].plot(x, v, lw=0.3, color="0.3")
        pts = ds.poincare.sel(helix=line).values
        row[1].plot(pts[:, 0], pts[:, 1], ".", color="tab:red", ms=4, label="Poincaré (stroboscopic)")
        row[1].set_xlabel("x")
        row[1].set_ylabel("dx/dtau")
        row[1].set_title(f"helix {line}: phase portrait")
        row[1].legend(fontsize=7, loc="upper right")
        row[2].plot(ds.frequency, ds.spectrum.sel(helix=line), lw=0.8)
        row[2].set_xlabel("frequency [cycles per unit tau]")
        row[2].set_ylabel("amplitude of x")
        row[2].set_title(f"helix {line}: spectrum")
        top = row[2].secondary_xaxis("top", functions=(lambda f: f / f_exc, lambda o: o * f_exc))
        top.set_xlabel("order of the excitation frequency")
    omega = float(ds.attrs["frequency_ratio"])
    fig.suptitle(title or f"omega_e = {omega:.4g}: {ds.attrs['regime']}; {_contact_text(ds)}")
    return fig


def plot_wavelet(ds: xr.Dataset, *, helices=None, title: str | None = None):
    """Morlet wavelet amplitude of x versus time and frequency, one panel per helix."""
    lines = _helices(ds, helices)
    fig, axes = plt.subplots(1, len(lines), figsize=(6.5 * len(lines), 3.8), constrained_layout=True, squeeze=False)
    for ax, line in zip(axes[0], lines):
        amp = ds.wavelet.sel(helix=line).values
        m = ax.pcolormesh(ds.wavelet_tau, ds.wavelet_frequency, amp, shading="auto", cmap="viridis", rasterized=True)
        ax.set_yscale("log")
        ax.set_xlabel("dimensionless time tau")
        ax.set_ylabel("frequency [cycles per unit tau]")
        ax.set_title(f"helix {line}: wavelet amplitude")
        fig.colorbar(m, ax=ax, label="amplitude of x")
    fig.suptitle(title or f"wavelet time-frequency map, omega_e = {float(ds.attrs['frequency_ratio']):.4g}")
    return fig


def plot_study_histories(datasets, labels, *, history_periods: float = 10, helices=(1, 2), title: str | None = None):
    """Displacement and velocity of the chosen helices (default the first two) for several parameter
    values, overlaid (Figs. 9-13)."""
    names = _helices(datasets[0], helices)
    fig, axes = plt.subplots(2, len(names), figsize=(5.5 * len(names), 6), sharex=False, constrained_layout=True,
                             squeeze=False)
    for ds, label in zip(datasets, labels):
        period = 2 * np.pi / float(ds.attrs["frequency_ratio"])
        tau = ds.tau.values
        recent = tau >= tau[-1] - history_periods * period
        t = tau[recent] - tau[recent][0]
        for col, h in enumerate(names):
            axes[0, col].plot(t, ds.delta.sel(helix=h).values[recent], lw=0.8, label=f"{label} ({ds.attrs['regime']})")
            axes[1, col].plot(t, ds.velocity.sel(helix=h).values[recent], lw=0.8, label=label)
    for col, h in enumerate(names):
        a, b = chr(ord("a") + col), chr(ord("a") + len(names) + col)  # (a) (b) on top, (c) (d) below
        axes[0, col].set_title(f"({a}) displacement of helix {h}")
        axes[1, col].set_title(f"({b}) velocity of helix {h}")
        axes[0, col].set_ylabel("x = delta/L")
        axes[1, col].set_ylabel("dx/dtau")
        axes[1, col].set_xlabel("dimensionless time tau (last periods)")
    axes[0, 0].legend(fontsize=7)
    if title:
        fig.suptitle(title)
    return fig
