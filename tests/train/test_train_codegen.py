"""The kernel generated per family set (herringbone.kernels.codegen, herringbone.systems.train_batch).

(When it replaced the single compiled kernel of all families, kernels/train_rk4.py, its trajectories
were checked bit-identical to that kernel's for the four presets, rotating and frozen cage, one point
and a batch; that kernel is gone. Its correctness is anchored by tests/train/test_train_kernel.py
(the stored 24-DOF trajectories, a dense NumPy right-hand side), tests/train/test_si_equations.py and
tests/train/test_dynamic_forces.py.)
* A point's trajectory is bit-identical whatever batch it is integrated in and however the run
  is cut into calls.
* The generated source is written once per family set to a file named by the hash of what it
  depends on, and imported from there.
"""

from __future__ import annotations

import numpy as np
import pytest

from herringbone.config.train import TrainConfig, load_train
from herringbone.kernels import codegen
from herringbone.model.train import build_train
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import static_equilibrium

from .test_train_kernel import _run as _run_kernel


def _run(batch, y0, n_steps, spp=128, record_every=10, step0=0, out=None, rec0=0):
    return _run_kernel(batch, y0, n_steps, spp, record_every, step0, out, rec0)


def _specs(preset, cage, omegas):
    data = load_train(preset).model_dump()
    return [build_train(TrainConfig.model_validate({**data, "cage": cage, "excitation": {"frequency_ratio": w}}))
            for w in omegas]


def _start(specs):
    y0 = np.tile(static_equilibrium(specs[0]).state[:, None], (1, len(specs)))
    y0[3, :] += 0.2  # off the equilibrium, so that bearings and meshes move through contact changes
    return y0


def test_bit_identical_across_batches_and_chunks():
    specs = _specs("two-stage", "rotating", (0.7, 0.9, 1.1, 1.3, 1.6, 1.9, 2.2))
    specs = specs * 6  # 42 points: two blocks or more, of different widths
    y0 = _start(specs)
    y0[5, :] += 0.05 * np.arange(len(specs))
    y_all, out_all = _run(train_batch(specs), y0, 300)
    for p in (0, 3, 41):
        y_one, out_one = _run(train_batch([specs[p]]), y0[:, p:p + 1], 300)
        assert np.array_equal(y_one[:, 0], y_all[:, p])
        assert np.array_equal(out_one[:, :, 0], out_all[:, :, p])
    sub = [4, 5, 6, 7, 8]
    y_sub, _ = _run(train_batch([specs[i] for i in sub]), y0[:, sub], 300)
    assert np.array_equal(y_sub, y_all[:, sub])
    out = np.full_like(out_all, np.nan)
    y, _ = _run(train_batch(specs), y0, 130, out=out)
    y, _ = _run(train_batch(specs), y, 170, step0=130, out=out, rec0=13)
    assert np.array_equal(y, y_all) and np.array_equal(out, out_all)


def test_kernel_file_is_written_once_and_named_by_its_inputs(tmp_path, monkeypatch):
    fams = ("helical_mesh", "ball_bearing")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    path = codegen.kernel_path(fams)
    assert path.parent == tmp_path / "herringbone" / "kernels"
    assert codegen.kernel_path(fams) == path
    assert codegen.kernel_path(("helical_mesh", "ball_bearing", "roller_bearing")) != path
    src = codegen.kernel_source(fams)
    assert "_accumulate_1(nb, Y, si, n, acc, t1, t2, lv, fl[1], flev[1])" in src
    assert "roller_bearing" not in src
    compile(src, str(path), "exec")  # the generated text is valid Python
    codegen._write_atomic(path, src)
    assert path.read_text() == src and not list(path.parent.glob("*.tmp"))
    stamp = path.stat().st_mtime_ns, path.stat().st_ino
    codegen._write_atomic(path, src + "# another writer\n")  # a concurrent process: the first file stays
    assert path.read_text() == src and (path.stat().st_mtime_ns, path.stat().st_ino) == stamp
    assert not list(path.parent.glob("*.tmp"))


def test_unknown_family_or_incomplete_kernel_module_is_refused(monkeypatch):
    with pytest.raises(ValueError, match="unknown element family 'gearbox_ghost'"):
        codegen.kernel_path(("gearbox_ghost",))
    from herringbone.model.elements import helical_mesh

    monkeypatch.setattr(helical_mesh, "KERNEL", "herringbone.model.elements.packing", raising=False)
    with pytest.raises(ValueError, match="'herringbone.model.elements.packing' of element family 'helical_mesh' "
                                         "lacks pack, block_local, n_rates"):
        codegen.kernel_source(("helical_mesh",))
