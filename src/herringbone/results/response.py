"""The nonlinear view of one operating point: phase portrait, Poincaré section, spectrum, wavelet map, regime.

:func:`response` integrates a gear train (any :class:`~herringbone.config.run.RunConfig`: the flat
``paper`` configuration or a train preset) to its steady state and returns a
:class:`ResponseResult` whose dataset has, for every helix (coordinate ``helix``, the helix names:
``main.1`` and ``main.2`` for the paper's herringbone, ``stage1.1`` ... for the two-stage reducer):

* ``delta`` (helix, tau) and ``velocity`` (helix, tau): the dimensionless mesh deflection
  x = delta/L and its rate dx/dtau, finely sampled over the recorded periods;
* ``poincare`` (helix, strobe, coord): their stroboscopic samples at psi = 2 pi k;
* ``spectrum`` (helix, frequency): amplitude spectra over an integer number of excitation periods
  (frequency in cycles per unit tau, coordinate ``order`` in orders of the excitation);
* ``wavelet`` (helix, wavelet_frequency, wavelet_tau): Morlet wavelet maps;
* ``contact`` (helix): the contact regime, ``half_backlash`` (helix): b/L;

and in its attributes the motion class (``regime``, ``motion_kind``, ``period``), the largest
Lyapunov exponent, the 0-1 test and the scales (the paper's Figs. 14, 15, 18 and 19).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..analysis.chaos01 import zero_one_test
from ..analysis.classify import contact_regime
from ..analysis.pipeline import (Collector, PipelineSettings, evaluate_batch, helix_names, mesh_observables,
                                 pick_element, static_start)
from ..analysis.poincare import section_crossings
from ..analysis.spectra import amplitude_spectrum
from ..analysis.wavelet import wavelet_map
from ..config.run import RunConfig, as_run_config
from ..errors import SimulationDiverged
from ..integrate.fixed_step import ProgressCallback, Trajectory
from .base import DatasetResult
from .simulation import divergence_message

__all__ = ["ResponseResult", "response", "response_batch", "MIN_PARTIAL_PERIODS"]

#: Fewest whole recorded periods from which an interrupted run still makes a result (the CLI's ``--recorded`` minimum).
MIN_PARTIAL_PERIODS = 4


class ResponseResult(DatasetResult):
    """Steady-state response of one operating point (dimensionless mesh quantities)."""

    @property
    def regime(self) -> str:
        return str(self.dataset.attrs["regime"])

    @property
    def frequency_ratio(self) -> float:
        return float(self.dataset.attrs["frequency_ratio"])

    @property
    def interrupted(self) -> bool:
        """Stopped by Ctrl-C: the dataset holds what was finished (``attrs["partial"]``, ``attrs["periods_done"]``)."""
        return bool(self.dataset.attrs.get("interrupted", 0))

    @property
    def helices(self) -> list[str]:
        """Helix names (the ``helix`` coordinate)."""
        return [str(h) for h in self.dataset.helix.values]

    def contact(self) -> dict[str, str]:
        """Helix name -> contact regime."""
        return {h: str(c) for h, c in zip(self.helices, self.dataset.contact.values)}

    def dominant_frequencies(self, helix=None, n: int = 3) -> list[tuple[float, float]]:
        """The n largest spectral peaks of ``helix`` (a name or a 1-based position; default the first):
        (frequency [cycles per unit tau], amplitude)."""
        from ..analysis.spectra import Spectrum

        h = pick_element(self.helices, helix)
        sp = Spectrum(frequency=self.dataset.frequency.values, amplitude=self.dataset.spectrum.sel(helix=h).values)
        pk = sp.peaks(n=n)
        return list(zip(np.asarray(pk.frequency).tolist(), np.asarray(pk.amplitude).tolist()))

    def section(self, helix=None, level: float | None = None, direction: int = +1) -> np.ndarray:
        """Poincaré section on the surface delta = level (default: the mean) of ``helix``, crossing upward.

        Returns the crossings as an array (n, 2) of (delta, delta') of that helix, located by
        cubic Hermite interpolation of the finely sampled trajectory.
        """
        ds = self.dataset
        tau = ds.tau.values
        h = pick_element(self.helices, helix)
        x = ds.delta.sel(helix=h).values
        v = ds.velocity.sel(helix=h).values
        a = np.gradient(v, tau)
        level = float(x.mean()) if level is None else level
        Y = np.stack([x, v], axis=1)
        dY = np.stack([v, a], axis=1)
        c = section_crossings(tau, Y, dY, normal=np.array([1.0, 0.0]), offset=level, direction=direction)
        return np.asarray(c.Y)

    def plot_overview(self, **kwargs):
        """Time history, phase portrait, Poincaré section and spectrum of every helix (Figs. 14, 18)."""
        from ..plotting.response import plot_response_overview

        return plot_response_overview(self.dataset, **kwargs)

    def plot_wavelet(self, **kwargs):
        """Wavelet time-frequency maps of every helix (Figs. 15, 19)."""
        from ..plotting.response import plot_wavelet

        return plot_wavelet(self.dataset, **kwargs)


def response(config, **kwargs) -> ResponseResult:
    """Steady-state response and its nonlinear diagnostics at one operating point.

    ``config``: a RunConfig, HerringboneConfig or TrainConfig. See :func:`response_batch` for the
    parameters.
    """
    return response_batch([config], **kwargs)[0]


def response_batch(
    configs: list,
    *,
    transient_periods: int | None = None,
    recorded_periods: int = 200,
    steps_per_period: int | None = None,
    samples_per_period: int = 64,
    wavelet_periods: int = 60,
    lyapunov: bool = True,
    lyapunov_periods: int = 300,
    progress: ProgressCallback | None = None,
    keep_partial: bool = False,
) -> list[ResponseResult]:
    """Steady-state responses of several operating points of one train, integrated together in one batch.

    Parameters
    ----------
    configs : list of RunConfig (or HerringboneConfig, TrainConfig)
        Operating points of one train; they may differ in any per-point parameter (torque,
        damping, backlash, stiffness, frequency ...), not in the phase structure of the
        excitation (see :mod:`herringbone.systems.train_batch`).
    transient_periods : int, optional
        Default: the first configuration's ``integration.transient_periods``.
    recorded_periods : int
        Periods recorded (the spectrum uses all of them: an integer number of periods).
    steps_per_period : int, optional
        Default: the first configuration's.
    samples_per_period : int
        Samples kept per excitation period (divides the steps per period).
    wavelet_periods : int
        The wavelet map covers the last this many periods.
    lyapunov : bool
        Compute the largest Lyapunov exponent where the motion is not periodic.
    keep_partial : bool
        What Ctrl-C (KeyboardInterrupt) does. False (default): it propagates. True: the
        results are made from what was finished, with ``attrs["interrupted"] = 1``,
        ``attrs["partial"] = 1`` and ``attrs["periods_done"]`` (transient plus recorded
        periods integrated): interrupted while recording, from the whole recorded periods
        (at least :data:`MIN_PARTIAL_PERIODS`, else KeyboardInterrupt propagates);
        interrupted while computing the Lyapunov exponent, from every recorded period,
        without the exponent (NaN). Finished runs have ``interrupted = partial = 0``.

    Raises
    ------
    SimulationDiverged
        If an operating point diverges (the message names it and the step to try).
    """
    from ..systems.train_batch import train_batch

    runs = [as_run_config(c) for c in configs]
    specs = [r.spec() for r in runs]
    integ = runs[0].integration
    spp = steps_per_period or integ.steps_per_period
    n_tr = integ.transient_periods if transient_periods is None else transient_periods
    if spp % samples_per_period:
        raise ValueError(f"samples_per_period = {samples_per_period} must divide steps_per_period = {spp}")
    settings = PipelineSettings(spp, n_tr, recorded_periods, samples_per_period, lyapunov_periods)
    batch = train_batch(specs)
    col = Collector(lambda psi, Y: mesh_observables(batch, psi, Y), samples_per_period, keep=True)
    run = evaluate_batch(batch, static_start(specs), settings, col, lyapunov="unsettled" if lyapunov else "none",
                         progress=progress)
    for p in np.flatnonzero(run.diverged):
        one = Trajectory(psi=np.zeros(0), y=np.zeros((0, batch.n_state, 1)),
                         diverged_at=run.status.diverged_at[p:p + 1], steps_per_period=spp, success=False,
                         message="diverged")
        msg, t, period = divergence_message(specs[p], one, spp)
        raise SimulationDiverged(f"operating point {p}: {msg}", t, period)
    periods_done = n_tr + recorded_periods
    if run.status.interrupted:
        done_rec = max(0, run.status.periods_done - n_tr)
        if not keep_partial or done_rec < MIN_PARTIAL_PERIODS:
            raise KeyboardInterrupt
        periods_done = n_tr + done_rec
    elif run.interrupted and not keep_partial:
        raise KeyboardInterrupt
    psi, obs = col.records()
    poincare = col.poincare()
    results = []
    for p, (spec, cfg) in enumerate(zip(specs, runs)):
        res = _response_dataset(spec, cfg, psi, obs, poincare, p, run, settings, wavelet_periods)
        res.dataset.attrs.update({"interrupted": int(run.interrupted), "partial": int(run.interrupted),
                                  "periods_done": int(periods_done)})
        results.append(res)
    return results


def _response_dataset(spec, config: RunConfig, psi, obs, poincare, p, run, settings: PipelineSettings,
                      wavelet_periods: int) -> ResponseResult:
    spp_rec = settings.samples_per_period
    names = list(helix_names(spec))
    motion, lam, lam_err = run.motion[p], float(run.lyapunov[p]), float(run.lyapunov_error[p])
    tau = psi / spec.omega
    dtau = tau[1] - tau[0]
    delta = np.stack([obs[f"delta.{h}"][:, p] for h in names])
    vel = np.stack([obs[f"ddelta.{h}"][:, p] for h in names])
    pts = np.stack([np.stack([poincare[f"delta.{h}"][p], poincare[f"ddelta.{h}"][p]], axis=1) for h in names])
    f_exc = spec.omega / (2 * np.pi)
    spec_amp = amplitude_spectrum(delta, dtau, detrend=True)
    f_max = min(0.5 / dtau, 4.0 * f_exc)
    keep = spec_amp.frequency <= f_max
    n_w = min(len(tau), wavelet_periods * spp_rec)
    wfreq = np.geomspace(f_exc / 20, min(3.0 * f_exc, 0.45 / dtau), 160)
    wmaps = [wavelet_map(delta[i, -n_w:], dtau, wfreq, t0=tau[-n_w]) for i in range(len(names))]
    k01 = zero_one_test(pts[0, :, 0]).K if pts.shape[1] >= 200 else np.nan
    b = spec.families["helical_mesh"].per_point["b"]
    contact = [str(np.asarray(contact_regime(delta[i].min(), delta[i].max(), b[i]))) for i in range(len(names))]
    ds = xr.Dataset(
        {
            "delta": (("helix", "tau"), delta,
                      {"long_name": "dimensionless mesh deflection x = delta/L", "units": "1"}),
            "velocity": (("helix", "tau"), vel, {"long_name": "dimensionless mesh velocity dx/dtau", "units": "1"}),
            "poincare": (("helix", "strobe", "coord"), pts,
                         {"long_name": "stroboscopic samples (x, dx/dtau) at psi = 2 pi k"}),
            "spectrum": (("helix", "frequency"), spec_amp.amplitude[:, keep],
                         {"long_name": "single-sided amplitude spectrum of x", "units": "1"}),
            "wavelet": (("helix", "wavelet_frequency", "wavelet_tau"), np.stack([w.amplitude for w in wmaps]),
                        {"long_name": "Morlet wavelet amplitude of x", "units": "1"}),
            "contact": (("helix",), np.array(contact, dtype=str),
                        {"long_name": "contact regime: no separation, single-sided or back-side impacts"}),
            "half_backlash": (("helix",), np.asarray(b, dtype=float), {"long_name": "half backlash b/L", "units": "1"}),
        },
        coords={
            "helix": ("helix", names, {"long_name": "helix (element name)"}),
            "tau": ("tau", tau, {"units": "1", "long_name": "dimensionless time omega_n t"}),
            "strobe": np.arange(pts.shape[1]),
            "coord": ["x", "dx"],
            "frequency": ("frequency", spec_amp.frequency[keep], {"units": "cycles per unit tau"}),
            "order": ("frequency", spec_amp.frequency[keep] / f_exc, {"long_name": "frequency / excitation frequency"}),
            "wavelet_frequency": ("wavelet_frequency", wfreq, {"units": "cycles per unit tau"}),
            "wavelet_tau": ("wavelet_tau", tau[-n_w:]),
        },
        attrs={
            "train": spec.name,
            "frequency_ratio": spec.omega,
            "excitation_frequency": f_exc,
            "regime": motion.label,
            "motion_kind": motion.kind,
            "period": motion.period or 0,
            "lyapunov_per_period": lam,
            "lyapunov_error": lam_err,
            "zero_one_K": k01,
            "omega_n_rad_s": spec.scales.omega_n,
            "length_scale_m": spec.scales.length,
            "force_scale_N": spec.scales.force,
            "steps_per_period": settings.steps_per_period,
            "transient_periods": settings.transient_periods,
            "recorded_periods": settings.recorded_periods,
            "config_toml": config.to_toml(comments=False),
        },
    )
    return ResponseResult(ds)
