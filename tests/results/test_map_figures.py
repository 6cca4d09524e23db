"""The map's period panel (issue 12: it was blank): an integer colour scale, one distinct colour per period, the
ticks named by period, cells that were not computed left empty. The expected cells are set by hand here."""

from __future__ import annotations

import numpy as np
import xarray as xr

from herringbone.plotting.maps import plot_map


def _map(period: np.ndarray) -> xr.Dataset:
    ny, nx = period.shape
    return xr.Dataset({"period": (("y", "x"), period)},
                      coords={"x": ("x", np.linspace(0.5, 2.5, nx), {"long_name": "omega_e"}),
                              "y": ("y", np.linspace(0.02, 0.3, ny), {"long_name": "mesh damping ratio"})},
                      attrs={"chunks_done": 1, "chunks_total": 1})


def test_every_period_has_its_own_colour_and_tick():
    period = np.array([[0.0, 1.0, 2.0], [4.0, 1.0, np.nan]])
    fig = plot_map(_map(period), "period")
    ax, cax = fig.axes
    assert [t.get_text() for t in cax.get_yticklabels()] == ["not periodic", "P1", "P2", "P4"]
    mesh = ax.collections[0]
    arr = np.ma.masked_invalid(np.ma.filled(np.ma.asarray(mesh.get_array(), dtype=float), np.nan)).ravel()
    assert list(arr[:5]) == [0, 1, 2, 3, 1] and arr.mask[5]  # colour index of each cell; not computed: empty
    rgba = mesh.to_rgba(arr)
    colours = [tuple(rgba[i]) for i in range(5)]
    assert len(set(colours[:4])) == 4  # 0, P1, P2, P4: four distinct colours
    assert colours[1] == colours[4]  # both P1 cells alike
    assert tuple(rgba[0][:3]) == (0xbd / 255,) * 3  # not periodic: grey
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_every_regime_up_to_p8_has_its_own_colour_and_a_modulated_period_its_period_lightened():
    """Issue 12: P4 and P5 shared a colour. Lightened halfway to white by hand: each channel c of P1's #4c9a2a
    becomes c + (255 - c) / 2, rounded as matplotlib's to_hex rounds."""
    from herringbone.plotting.bifurcation import _regime_colour

    labels = ["P1", "P2", "P3", "P4", "P5", "P6", "P7", "P8", "QP", "chaos", "?"]
    assert len({_regime_colour(x) for x in labels}) == len(labels)
    r, g, b = (int(v) for v in (0x4C, 0x9A, 0x2A))
    expect = "#" + "".join(f"{round((c / 255 + (1 - c / 255) / 2) * 255):02x}" for c in (r, g, b))
    assert _regime_colour("P1+mod") == expect
    assert _regime_colour("P12") == _regime_colour("P9") != _regime_colour("P8")


def test_the_3d_poincare_view_has_a_colour_bar_and_equal_mesh_forces_stay_visible():
    """Issue 12: colour bars on the 3-D Poincaré views; both helices' mesh-force curves visible when equal, and
    the sign convention stated (positive: drive flanks pressed, the convention of docs/model.md section 4)."""
    import matplotlib.pyplot as plt

    from herringbone.plotting.bifurcation import plot_spatial_poincare
    from herringbone.plotting.time_history import plot_mesh_force

    values = np.linspace(0.5, 2.5, 3)
    ds = xr.Dataset({q: (("direction", "value", "helix", "sample"), np.random.default_rng(1).normal(size=(1, 3, 1, 4)))
                     for q in ("poincare_delta", "poincare_ddelta")},
                    coords={"direction": ["up"], "value": ("value", values, {"long_name": "omega_e"}),
                            "helix": ["main.1"], "sample": np.arange(4)})
    fig = plot_spatial_poincare(ds)
    assert len(fig.axes) == 2 and fig.axes[1].get_ylabel() == "omega_e"  # the 3-D axes and its colour bar
    plt.close(fig)
    t = np.linspace(0.0, 1e-2, 50)
    f = np.sin(t * 1e3)
    sim = xr.Dataset({"mesh_force": (("time", "helix"), np.stack([f, f], axis=1))},
                     coords={"time": t, "helix": ["main.1", "main.2"]}, attrs={"excitation_period_s": 1e-3})
    fig = plot_mesh_force(sim, n_periods=None)
    a, b = fig.axes[0].lines[:2]
    assert a.get_linewidth() > 2 * b.get_linewidth() and b.get_linestyle() == "--"
    assert "> 0: drive flanks" in fig.axes[0].get_title()
    plt.close(fig)


def test_the_3d_view_draws_each_distinct_poincare_point_once():
    """A P1 value (300 equal samples), a P3 value (3 points repeated 100 times, with a 1e-9 jitter below the
    drawing resolution), a chaotic value (300 random points) and a value with NaN samples: 1 + 3 + 300 + 2 points
    drawn, each an actual sample (counted by hand)."""
    import matplotlib.pyplot as plt

    from herringbone.plotting.bifurcation import distinct_points, plot_spatial_poincare

    rng = np.random.default_rng(4)
    x = np.empty((4, 300))
    v = np.empty((4, 300))
    x[0], v[0] = 0.7, -0.1
    x[1], v[1] = np.tile([0.2, 0.9, 1.4], 100) + 1e-9 * rng.normal(size=300), np.tile([0.0, 0.3, -0.2], 100)
    x[2], v[2] = rng.uniform(-1, 2, 300), rng.uniform(-1, 1, 300)
    x[3], v[3] = np.nan, np.nan
    x[3, :2], v[3, :2] = (0.1, 0.5), (0.2, 0.4)
    i, j = distinct_points(x, v)
    assert np.bincount(i, minlength=4).tolist() == [1, 3, 300, 2]
    assert np.all(np.isfinite(x[i, j]))
    ds = xr.Dataset({"poincare_delta": (("direction", "value", "helix", "sample"), x[None, :, None, :]),
                     "poincare_ddelta": (("direction", "value", "helix", "sample"), v[None, :, None, :])},
                    coords={"direction": ["up"], "value": ("value", [0.5, 1.0, 1.5, 2.0], {"long_name": "omega_e"}),
                            "helix": ["main.1"], "sample": np.arange(300)})
    fig = plot_spatial_poincare(ds)
    assert len(fig.axes[0].collections[0].get_offsets()) == 306
    plt.close(fig)
