"""The RK4 loop of user systems with the function compiled in (herringbone.kernels.specialise).

Sources of the expected numbers: RK4 applied to y' = -a y multiplies y by the degree-4 Taylor
polynomial of exp(-a h) per step (exact algebra of the method); the generic loop
(generic_rk4.rk4_run_generic, f as an argument) for the bits; numba's own cache statistics for
"compiled in one process, loaded from disk in the next".
"""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
from numba import njit

from herringbone.kernels import specialise
from herringbone.kernels.generic_rk4 import rk4_run_generic
from herringbone.resonance.scalar_oscillator import ScalarLaw, scalar_oscillator
from herringbone.systems.ode import ODESystem


@njit(cache=True)
def decay(t, y, p, dy):
    dy[0] = -p[0] * y[0]


def _run(loop, f, y0, params, dt, n):
    y = y0.copy()
    P = y.shape[1]
    diverged = np.full(P, -1, dtype=np.int64)
    args = (y, np.zeros(P), np.full(P, dt), n, n, n + 1, np.empty((0, *y.shape)), 0, diverged, 0, np.inf, params)
    loop(f, *args)
    return y


def test_the_cached_loop_gives_the_generic_loops_bits():
    law = ScalarLaw(c=0.05, k=1.0, kappa=0.2, a_dz=0.7, b=0.1, a3=0.3, f0=0.1, f=0.25)
    w = np.linspace(0.6, 1.6, 7)
    y0 = np.vstack([np.linspace(-0.2, 0.3, 7), np.zeros(7), np.ones(7), np.zeros(7), np.zeros(7), np.ones(7)])
    assert specialise.cached_module(scalar_oscillator) is not None
    a = _run(specialise.rk4_run, scalar_oscillator, y0, law.params(w), 0.01, 700)
    b = _run(rk4_run_generic, scalar_oscillator, y0, law.params(w), 0.01, 700)
    assert np.array_equal(a, b) and np.all(np.isfinite(a))


def test_a_module_level_user_function_is_cached_and_exact():
    a, h, n = np.array([0.5, 2.0, 3.0]), 0.1, 50
    assert specialise.cached_module(decay) is not None
    y = _run(specialise.rk4_run, decay, np.ones((1, 3)), a[None, :], h, n)
    z = a * h
    expect = (1 - z + z**2 / 2 - z**3 / 6 + z**4 / 24) ** n  # RK4 on y' = -a y, per step
    np.testing.assert_allclose(y[0], expect, rtol=1e-13)
    sys_ = ODESystem(decay, params=a[None, :], period=1.0, state_names=("y",))
    np.testing.assert_array_equal(sys_.rhs_at(0.0, np.ones((1, 3)))[0], -a)


def test_a_closure_runs_through_the_generic_loop():
    @njit
    def local_decay(t, y, p, dy):
        dy[0] = -p[0] * y[0]

    assert specialise.module_path(local_decay) is None and specialise.cached_module(local_decay) is None
    a = np.array([[0.5, 2.0]])
    got = _run(specialise.rk4_run, local_decay, np.ones((1, 2)), a, 0.1, 20)
    np.testing.assert_array_equal(got, _run(specialise.rk4_run, decay, np.ones((1, 2)), a, 0.1, 20))


def test_an_edited_module_gets_a_new_file(tmp_path, monkeypatch):
    src = "from numba import njit\n\n@njit\ndef g(t, y, p, dy):\n    dy[0] = -{} * y[0]\n"
    (tmp_path / "hb_user_mod.py").write_text(src.format("p[0]"))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    mod = importlib.import_module("hb_user_mod")
    try:
        first = specialise.module_path(mod.g)
        assert first.parent == tmp_path / "cache" / "herringbone" / "kernels" and first.name.startswith("rk4_g_")
        assert specialise.module_path(mod.g) == first
        (tmp_path / "hb_user_mod.py").write_text(src.format("2.0 * p[0]"))
        mod = importlib.reload(mod)
        assert specialise.module_path(mod.g) != first
    finally:
        sys.modules.pop("hb_user_mod", None)


_CHILD = textwrap.dedent("""
    import json, numpy as np
    from herringbone.kernels import specialise
    from herringbone.resonance.scalar_oscillator import ScalarLaw, scalar_oscillator, variational_flow
    variational_flow(ScalarLaw(c=0.1, k=1.0, a3=0.5, f=0.3), np.array([0.8, 1.2]), np.zeros((2, 2)), 1, 32)
    st = specialise.cached_module(scalar_oscillator).rk4_run.stats
    print(json.dumps({"hits": sum(st.cache_hits.values()), "misses": sum(st.cache_misses.values())}))
""")


def test_the_loop_compiled_in_one_process_is_loaded_in_the_next(tmp_path):
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}
    runs = [json.loads(subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True,
                                      check=True).stdout.strip().splitlines()[-1]) for _ in range(2)]
    assert runs[0] == {"hits": 0, "misses": 1}  # compiled and written
    assert runs[1] == {"hits": 1, "misses": 0}  # loaded from the cache, nothing compiled
    assert len(list((tmp_path / "herringbone" / "kernels").glob("rk4_scalar_oscillator_*.py"))) == 1
