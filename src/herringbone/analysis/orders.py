"""Order analysis: amplitude spectra of recorded time histories against orders of the input shaft.

An *order* is a frequency divided by the rotation frequency of the input shaft, f_1 [Hz]: a mesh
whose driving gear has z_d teeth on a shaft turning s_d times as fast as the input shaft excites
the orders k z_d s_d, a rolling bearing on a shaft of order s its cage (FTF s) and ball-pass
(BPFO s, BPFI s) orders (:func:`herringbone.results.campbell.order_lines`).

:func:`order_spectrum` cuts a recorded history to the largest whole number of periods of the
reference mesh (or of the input shaft) at its end, removes the mean and takes the single-sided
amplitude spectrum of :func:`herringbone.analysis.spectra.amplitude_spectrum`. The window:

* ``"auto"`` (default): none (rectangular) when every excitation the model contains (the harmonics
  of every mesh; the ball-pass order of every rolling bearing when the cage rotates; the load
  fluctuation) completes a whole number of cycles in the cut record, so that a steady response
  at those orders (and at their integer combinations) falls on bins and reads its amplitude
  exactly; a Hann window otherwise (e.g. the ball-pass orders of a rotating cage, which are not
  commensurate with the mesh), whose amplitude is corrected by its coherent gain (an off-bin line
  reads at least 0.849 of its amplitude in the bin nearest to it);
* ``"rectangular"`` (or None), ``"hann"`` or any other :func:`scipy.signal.get_window` name.

The caller describes the model by an :class:`OrderReference` (:func:`train_order_reference`
builds it for an assembled train).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.signal
import xarray as xr

from ..errors import ConfigError
from .spectra import amplitude_spectrum

__all__ = ["OrderReference", "order_spectrum", "train_order_reference", "spectrum_variables"]

#: Order-line kinds that are excitations of a rolling bearing with a rotating cage.
_CAGE_EXCITATION = ("ball_pass_outer",)
_SOURCE = "order spectrum"


@dataclass(frozen=True)
class OrderReference:
    """What the order axis of a spectrum refers to, and the lines to label on it.

    Attributes
    ----------
    input_frequency_hz : float
        Rotation frequency of the input shaft f_1 [Hz], > 0: order = frequency / f_1.
    mesh_period_s : float
        Period of the reference mesh (the excitation period of a simulation) [s], > 0.
    lines : tuple of (str, str, float)
        ``(name, kind, order)`` of every kinematic line (as :func:`~herringbone.results.campbell.order_lines`).
    excitation_orders : tuple of float
        Orders at which the model is excited (for the ``"auto"`` window choice); empty: none known.
    """

    input_frequency_hz: float
    mesh_period_s: float
    lines: tuple = ()
    excitation_orders: tuple = ()

    def __post_init__(self) -> None:
        for name in ("input_frequency_hz", "mesh_period_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ConfigError([f"{name} = {v!r}: must be a finite number > 0"], "order reference")


def train_order_reference(spec, lines, *, frozen_cage: bool) -> OrderReference:
    """The :class:`OrderReference` of an assembled train.

    Parameters
    ----------
    spec : DynamicsSpec
        The train (:meth:`herringbone.config.run.RunConfig.spec`).
    lines : list of (str, str, float)
        Its order lines, :func:`herringbone.results.campbell.order_lines`.
    frozen_cage : bool
        The train's ``cage = "frozen"``: the bearings then excite nothing.

    Notes
    -----
    f_1 = omega_m / (2 pi z s): omega_m the reference mesh frequency [rad/s] and z s its teeth times its
    driving shaft's speed over the input shaft's (``spec.info["ref_teeth_speed"]``, as ``herringbone config
    check`` reports the input speed; for a planetary stage Z_s |n_s - n_c| per unit input speed).
    """
    sc = spec.scales
    teeth_speed = spec.info["ref_teeth_speed"]  # the reference mesh's frequency per unit input speed
    excitation = [o for _, kind, o in lines if kind == "mesh" or (not frozen_cage and kind in _CAGE_EXCITATION)]
    if np.any(spec.f_fluct != 0.0):
        excitation.append(spec.fluct_ratio * teeth_speed)
    return OrderReference(input_frequency_hz=sc.omega_m / (2.0 * math.pi * teeth_speed),
                          mesh_period_s=2.0 * math.pi / sc.omega_m, lines=tuple(lines),
                          excitation_orders=tuple(dict.fromkeys(float(o) for o in excitation if o > 0.0)))


def spectrum_variables(ds: xr.Dataset) -> list[str]:
    """Names of the variables of ``ds`` that are time histories (first dimension ``time``)."""
    return [str(v) for v in ds.data_vars if ds[v].dims[:1] == ("time",)]


def order_spectrum(ds: xr.Dataset, variable: str, reference: OrderReference, *, element=None,
                   window: str | None = "auto", whole: str = "mesh") -> xr.Dataset:
    """Amplitude spectrum of a recorded time history in Hz and in orders of the input shaft.

    Parameters
    ----------
    ds : xarray.Dataset
        Records on a uniformly spaced coordinate ``time`` [s] (e.g. a simulation's dataset).
    variable : str
        A variable of ``ds`` whose first dimension is ``time``, e.g. ``mesh_te``, ``dynamic_te``,
        ``mesh_force``, ``mesh_total_force``, ``bearing_force``.
    reference : OrderReference
        Input shaft frequency, mesh period, order lines and excitation orders.
    element : str or list of str, optional
        Names along the variable's element dimension (``helix``, ``mesh``, ``bearing``, ``dof``);
        default every element. A single name drops that dimension.
    window : {"auto", "rectangular", None, "hann"} or str
        See the module docstring.
    whole : {"mesh", "shaft"}
        Cut the record to whole periods of the reference mesh or of the input shaft.

    Returns
    -------
    xarray.Dataset
        Dimension ``order`` (orders per input shaft revolution, spacing ``attrs["resolution_order"]``)
        with the coordinate ``frequency`` (order) [Hz]; ``amplitude`` (element..., order) and ``mean``
        (element...) in the variable's units; the line table on dimension ``line`` (the line names)
        with coordinate ``kind`` and variables ``line_order`` (line), ``line_frequency`` (line) [Hz] and
        ``line_amplitude`` (element..., line): the largest amplitude within one bin of the line (NaN
        above the Nyquist frequency). ``attrs``: ``variable``, ``units``, ``window``, ``whole``,
        ``periods``, ``record_s``, ``resolution_hz``, ``resolution_order``, ``input_frequency_hz``,
        ``input_speed_rpm``, ``mesh_frequency_hz``.

    Raises
    ------
    ConfigError
        For an unknown variable, element, window or ``whole``, or a record shorter than one period.
    """
    da = _select(ds, variable, element)
    if whole not in ("mesh", "shaft"):
        raise ConfigError([f"whole = {whole!r}: must be 'mesh' or 'shaft' (cut the record to whole periods of "
                           "the reference mesh or of the input shaft)"], _SOURCE)
    dt = _time_step(da)
    period = reference.mesh_period_s if whole == "mesh" else 1.0 / reference.input_frequency_hz
    n_per, m = _whole_periods(da.sizes["time"], dt, period, whole)
    da = da.isel(time=slice(da.sizes["time"] - m, None))
    record = m * dt
    win = _choose_window(window, reference, record)
    x = np.moveaxis(da.values, 0, -1)
    if not np.all(np.isfinite(x)):
        raise ConfigError([f"variable = {variable!r}: the record holds NaN or Inf values (e.g. load_share where "
                           "a mesh carries no load); choose another variable or element"], _SOURCE)
    spec = amplitude_spectrum(x, dt, detrend=True, window=win)
    f_in = reference.input_frequency_hz
    return _assemble(da, x.mean(axis=-1), spec, reference, attrs={
        "variable": variable, "long_name": da.attrs.get("long_name", variable), "units": da.attrs.get("units", ""),
        "window": win or "rectangular", "whole": whole, "periods": n_per, "record_s": record,
        "resolution_hz": 1.0 / record, "resolution_order": 1.0 / (record * f_in), "input_frequency_hz": f_in,
        "input_speed_rpm": 60.0 * f_in, "mesh_frequency_hz": 1.0 / reference.mesh_period_s,
        "start_time_s": float(da.time.values[0])})


def _select(ds: xr.Dataset, variable, element) -> xr.DataArray:
    """The variable's records, restricted to ``element``; a ConfigError names the argument and the choices."""
    names = spectrum_variables(ds)
    if not isinstance(variable, str) or variable not in names:
        raise ConfigError([f"variable = {variable!r}: not a recorded time history; choose one of "
                           f"{', '.join(names)}"], _SOURCE)
    da = ds[variable]
    if element is None:
        return da
    dims = [d for d in da.dims if d not in ("time", "component")]
    if not dims:
        raise ConfigError([f"element = {element!r}: variable {variable!r} has no element dimension; "
                           "leave element unset"], _SOURCE)
    dim = dims[0]
    valid = [str(v) for v in da[dim].values]
    wanted = [element] if isinstance(element, str) else list(element)
    bad = [e for e in wanted if e not in valid]
    if bad or not wanted:
        raise ConfigError([f"element = {element!r}: {variable} is recorded by {dim}; choose from "
                           f"{', '.join(valid)}"], _SOURCE)
    return da.sel({dim: element})


def _time_step(da: xr.DataArray) -> float:
    t = np.asarray(da["time"].values, dtype=float)
    if t.size < 2:
        raise ConfigError([f"{da.name}: {t.size} record(s); an order spectrum needs a recorded history of at "
                           "least one period (record more periods)"], _SOURCE)
    steps = np.diff(t)
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not (dt > 0.0 and np.all(np.abs(steps - dt) <= 1e-6 * dt)):
        raise ConfigError([f"{da.name}: the time coordinate is not uniformly spaced (steps from "
                           f"{steps.min():.6g} to {steps.max():.6g} s); an order spectrum needs uniform records"],
                          _SOURCE)
    return float(dt)


def _whole_periods(n: int, dt: float, period: float, whole: str) -> tuple[int, int]:
    """The number of whole periods in ``n`` records of step ``dt`` and the number of samples they span."""
    n_per = int(math.floor(n * dt / period * (1.0 + 1e-9)))
    if n_per < 1:
        raise ConfigError([f"whole = {whole!r}: the record spans {n * dt:.6g} s, less than one {whole} period "
                           f"({period:.6g} s); record more periods"], _SOURCE)
    return n_per, min(n, int(round(n_per * period / dt)))


def _choose_window(window, reference: OrderReference, record: float) -> str | None:
    """None (rectangular) or a scipy window name; ``auto`` as the module docstring says."""
    if window is None or window == "rectangular":
        return None
    if window == "auto":
        cycles = np.asarray(reference.excitation_orders, dtype=float) * reference.input_frequency_hz * record
        return None if np.all(np.abs(cycles - np.round(cycles)) <= 1e-6) else "hann"
    try:
        scipy.signal.get_window(window, 8, fftbins=True)
    except (ValueError, TypeError):
        raise ConfigError([f"window = {window!r}: must be 'auto', 'rectangular' (or None), 'hann' or another "
                           "scipy.signal.get_window name"], _SOURCE) from None
    return window


def _assemble(da: xr.DataArray, mean: np.ndarray, spec, reference: OrderReference, attrs: dict) -> xr.Dataset:
    """The spectrum, its mean and the line table as a labelled dataset."""
    dims = tuple(d for d in da.dims if d != "time")
    coords = {k: c for k, c in da.coords.items() if k != "time" and set(c.dims) <= set(dims)}
    f_in = reference.input_frequency_hz
    order = spec.frequency / f_in
    units = attrs["units"]
    names = [n for n, _, _ in reference.lines]
    line_order = np.array([o for _, _, o in reference.lines], dtype=float)
    return xr.Dataset(
        {"amplitude": ((*dims, "order"), spec.amplitude,
                       {"long_name": f"amplitude spectrum of {attrs['long_name']}", "units": units}),
         "mean": (dims, mean, {"long_name": f"mean of {da.name} over the record", "units": units}),
         "line_order": (("line",), line_order, {"units": "1", "long_name": "order per input shaft revolution"}),
         "line_frequency": (("line",), line_order * f_in, {"units": "Hz", "long_name": "frequency of the line"}),
         "line_amplitude": ((*dims, "line"), _line_amplitude(order, spec.amplitude, line_order),
                            {"units": units, "long_name": "largest amplitude within one bin of the line"})},
        coords={**coords, "order": ("order", order, {"units": "1", "long_name": "order per input shaft revolution"}),
                "frequency": ("order", spec.frequency, {"units": "Hz", "long_name": "frequency"}),
                "line": ("line", names), "kind": ("line", [k for _, k, _ in reference.lines])},
        attrs=attrs)


def _line_amplitude(order: np.ndarray, amplitude: np.ndarray, line_order: np.ndarray) -> np.ndarray:
    """(..., n_line): the maximum of ``amplitude`` over the bins within one bin spacing of each line."""
    out = np.full((*amplitude.shape[:-1], line_order.size), np.nan)
    d = order[1] - order[0]
    for i, o in enumerate(line_order):
        near = np.abs(order - o) <= d * (1.0 + 1e-9)
        if o <= order[-1] + 0.5 * d and near.any():
            out[..., i] = amplitude[..., near].max(axis=-1)
    return out
