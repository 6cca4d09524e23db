"""The stored record of the pre-redesign 24-DOF model (issue 9) and its tolerances.

``paper_reference.npz`` was written once by ``make_paper_reference.py`` from a clean worktree of
commit 3130a46 (the last commit before the redesign). It is a regression record, not an independent
derivation. The redesigned model is compared with it in tests/train/test_paper_preset.py (arrays,
statics, frequencies, modes) and tests/train/test_train_kernel.py (1,000-step trajectories); this
module checks the record itself and holds the helpers and tolerances those tests share.

Tolerances (what round-off allows, measured on the stored case):

* statics, rtol 1e-12 of max|q|: the stored equilibrium was solved to a residual of 1e-13 of the
  largest load, the tightest tolerance that converges; restarted from a guess perturbed by 1e-9 the
  solver returns q within 3e-14 of max|q|. The solver's default tolerance (1e-10) leaves q uncertain
  by ~2e-11, so that answer is compared at 1e-10.
* natural frequencies: a backward-stable symmetric eigensolver delivers the eigenvalues omega^2 to
  ~eps ||M^-1 K|| absolute, so omega^2 is compared to 1e-13 of the largest omega^2, which is rtol
  1e-12 on omega for omega >= 0.2 and looser below it; the rigid-rotation mode (omega = 6e-9, pure
  round-off) is only required to stay below 1e-6.
* mode shapes (mass-normalised, compared up to sign), 1e-10 of the largest entry: eigenvector
  round-off is ~eps ||K|| / gap, with the smallest relative gap (modes 20-21, 1 %) giving 4e-14;
  mesh energy shares (fractions of 1) to 1e-11 absolute.
* trajectories, 1e-10 of each state component's largest magnitude over the run: a 1e-15 relative
  perturbation of the initial state grows to 4e-13 of that scale in the 1,000 steps (frozen and
  rotating cage alike), so 1e-10 leaves room for a different order of the same floating-point
  operations but not for any change of the equations.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .make_paper_reference import N_STEPS, RECORD_EVERY, STEPS_PER_PERIOD, initial_state

REF = np.load(Path(__file__).with_name("paper_reference.npz"))


def _close(actual, expected, scale_rtol, what):
    actual, expected = np.asarray(actual), np.asarray(expected)
    scale = np.abs(expected).max()
    err = np.abs(actual - expected).max()
    assert err <= scale_rtol * scale, f"{what}: max error {err:.3e} > {scale_rtol:g} x {scale:.3e}"


def assert_frequencies_match(omega, ref_omega):
    """Eigenvalues omega^2 within 1e-13 of the largest (module docstring); the rigid mode below 1e-6."""
    elastic = ref_omega > 1e-6
    err = np.abs(omega[elastic] ** 2 - ref_omega[elastic] ** 2).max()
    assert err <= 1e-13 * ref_omega.max() ** 2, f"omega^2 error {err:.3e}"
    assert omega[~elastic].max() < 1e-6


def test_reference_file_records_its_inputs():
    assert str(REF["commit"]) == "3130a4697f1782eec5e1bbc37aa44d9ed7a70d31"
    assert int(REF["n_steps"]) == N_STEPS == 1000
    assert int(REF["steps_per_period"]) == STEPS_PER_PERIOD
    assert REF["traj_rotating"].shape == (N_STEPS // RECORD_EVERY, 48)
    np.testing.assert_array_equal(REF["traj_y0"], initial_state(REF["static_q"]))


def test_cage_setting_matters():
    """The two stored runs differ (the cage setting reaches the dynamics), so each check above can fail."""
    diff = np.abs(REF["traj_rotating"] - REF["traj_frozen"]).max(axis=0) / np.abs(REF["traj_rotating"]).max(axis=0)
    assert diff.max() > 1e-3
