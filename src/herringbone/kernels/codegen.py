"""The train kernel generated per set of element families, written to a file so that numba caches it.

:func:`train_kernel` takes the names of the families present in a train (in
:data:`herringbone.model.elements.FAMILIES` order) and returns a module with ``rk4_run``,
``rhs_batch`` and ``FAMILIES``: the fixed-step RK4 loop of :mod:`herringbone.kernels.train_template`
(the batched layout over parameter points, same phase tables by angle addition with a direct
re-evaluation every ``_RESYNC`` steps, same fast-math flags without FMA contraction), whose
right-hand side calls, for each family present and only for those, that family's kernel functions.

The source is the template :mod:`herringbone.kernels.train_template` filled in with one line per
family and call site. It is written to ``$XDG_CACHE_HOME/herringbone/kernels/<hash>.py`` (default
``~/.cache``; a temporary file linked into place, so concurrent processes never see half a file),
where the hash covers the generated text, the sources of every kernel module it imports, and the
numba and Python versions; it is imported from that file with :mod:`importlib`. Numba's
``cache=True`` then works as for any module: the per-family functions are module-level compiled
functions (inlined into the step loop at numba IR level), not closures, which numba cannot
cache (a variant compiled per family set as closures recompiled in every process, 40-80 s each). A changed family kernel changes
the hash and so makes a new file; an unchanged one reuses the cached machine code.

The family kernel contract
--------------------------
The family with module ``herringbone.model.elements.<name>`` has its kernel side in the module
named by the family module's ``KERNEL`` attribute, by default ``<family module>_kernel``. It
provides, all but ``pack`` compiled with numba (the state Y is (2, 2 n, nb), point index last):

``pack(blocks) -> tuple``
    NumPy: the family's :class:`~herringbone.model.elements.base.FamilyBlock` of each of the P
    points of a batch as one tuple of plain arrays (per-point arrays with a trailing P axis).
``block_local(p0, nb, arrays, glob) -> tuple``
    The block-local tuple of points p0..p0+nb-1 (contiguous copies of per-point columns, anything
    precomputed per block); ``glob`` the global arrays (minv, f_const, f_fluct, omega, fluct_ratio).
``n_rates(local) -> int`` and ``rates(local, w, o, r0)``
    The number of phase angles a_r = o_r + w_r psi its time-dependent terms need, and their rates
    and offsets written to w[r0:], o[r0:] (o is zero-initialised).
``levels(nlev, nb, local) -> tuple``
    Storage of its time-dependent terms for ``nlev`` time levels.
``fill(nb, lv, cc, cs, r0, local, lev)`` (``inline="always"``)
    Time level lv of its terms from cc[r0 + k], cs[r0 + k] = cos, sin of its angles at that level.
``accumulate(nb, Y, si, n, acc, t1, t2, lv, local, lev)`` (``inline="always"``)
    ``acc`` (n, nb) -= its generalised forces in state Y[si] at level lv; t1, t2 (nb,) scratch.

Families are evaluated in the order given; the forces of the linear element table come first
(:mod:`herringbone.model.elements.linear_kernel`).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import logging
import os
import string
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType

import numba

from . import train_template

__all__ = ["kernel_module_name", "family_kernel", "kernel_source", "kernel_path", "train_kernel", "cache_dir",
           "source_hash", "load_generated", "defining_sources"]

log = logging.getLogger(__name__)

#: Points per block at most. Every point loop of the kernel has a fixed cost (loop setup, run-time
#: overlap checks, remainder) that a wider block amortises: on the paper sweep, 128 ran 1.4-1.6x
#: faster than 32 (benchmarks/README.md, issue 13); wider, the block's arrays leave the L2 cache.
#: The width never changes a point's bits (see the template's docstring).
BLOCK = 128
_RESYNC = 16
_FUNCS = ("block_local", "n_rates", "rates", "levels", "fill", "accumulate")
_LOADED: dict[tuple[str, ...], ModuleType] = {}


def kernel_module_name(family: str) -> str:
    """The kernel module of a registered family (its ``KERNEL`` attribute, else ``<module>_kernel``)."""
    from ..model.elements import FAMILIES

    if family not in FAMILIES:
        raise ValueError(f"unknown element family {family!r}; registered: {', '.join(FAMILIES)}")
    mod = FAMILIES[family]
    return getattr(mod, "KERNEL", mod.__name__ + "_kernel")


def family_kernel(family: str) -> ModuleType:
    """The imported kernel module of ``family``, checked for the contract's functions.

    Raises
    ------
    ValueError
        An unknown family, or a kernel module that is missing or lacks some of ``pack`` and the
        compiled functions (named in the message).
    """
    name = kernel_module_name(family)
    try:
        mod = importlib.import_module(name)
    except ImportError as err:
        raise ValueError(f"element family {family!r} has no kernel module {name!r} ({err})") from None
    missing = [f for f in ("pack", *_FUNCS) if not hasattr(mod, f)]
    if missing:
        raise ValueError(f"kernel module {name!r} of element family {family!r} lacks {', '.join(missing)} "
                         "(the contract is in herringbone.kernels.codegen)")
    return mod


def _lines(families: tuple[str, ...]) -> dict[str, str]:
    ind = "    "
    subs = {k: [] for k in ("imports", "block_local", "offsets", "levels", "rates", "fill", "accumulate")}
    for i, fam in enumerate(families):
        mod = family_kernel(fam).__name__
        subs["imports"] += [f"from {mod} import {f} as _{f}_{i}  # {fam}" for f in _FUNCS]
        subs["block_local"].append(f"{ind}f{i} = _block_local_{i}(p0, nb, fams[{i}], glob)")
        subs["offsets"] += [f"{ind}o{i} = r0", f"{ind}r0 += _n_rates_{i}(fl[{i}])"]
        subs["levels"].append(f"{ind}v{i} = _levels_{i}(nlev, nb, fl[{i}])")
        subs["rates"].append(f"{ind}_rates_{i}(fl[{i}], w, o, offs[{i}])")
        subs["fill"].append(f"{ind}_fill_{i}(nb, lv, cc, cs, offs[{i}], fl[{i}], flev[{i}])")
        subs["accumulate"].append(f"{ind}_accumulate_{i}(nb, Y, si, n, acc, t1, t2, lv, fl[{i}], flev[{i}])")

    def tup(prefix):
        return "(" + "".join(f"{prefix}{i}, " for i in range(len(families))).rstrip(" ") + ")"

    subs["block_local"].append(f"{ind}fl = {tup('f')}")
    subs["unpack"] = [f"{ind}a{i} = fams[{i}]" for i in range(len(families))] or [f"{ind}pass"]
    subs["repack"] = [tup("a")]
    subs["offsets"].append(f"{ind}offs = {tup('o')}")
    subs["levels"].append(f"{ind}flev = {tup('v')}")
    for k in ("rates", "fill", "accumulate"):
        subs[k] = subs[k] or [f"{ind}pass"]
    return {k: "\n".join(v) for k, v in subs.items()}


def kernel_source(families) -> str:
    """The generated module's source for ``families`` (names, in evaluation order)."""
    families = tuple(families)
    steps = "".join(string.Template(train_template.STEPS).substitute(width=w, nb="1" if w else "Y.shape[2]")
                    for w in (0, 1))
    return string.Template(train_template.TEMPLATE).substitute(
        _lines(families), families=", ".join(families) or "none (linear elements only)", block=BLOCK,
        resync=_RESYNC, family_tuple=repr(families), steps=steps)


def _dependencies(families: tuple[str, ...]) -> list[Path]:
    """Source files the generated kernel's machine code depends on (for the hash): this generator, the
    template, the shared kernel helpers, and the files that define each family's kernel functions and
    the compiled functions those files' modules hold (a re-exported function counts by its own file)."""
    here = Path(__file__).parent
    files = {Path(__file__), here / "train_template.py", here / "kernel_util.py", here / "threads.py",
             here.parent / "model" / "elements" / "linear_kernel.py"}
    for fam in families:
        mod = family_kernel(fam)
        files.add(Path(mod.__file__))
        for f in _FUNCS:
            files |= defining_sources(getattr(mod, f))
    return sorted(files)


def defining_sources(func) -> set[Path]:
    """The source file of the module that defines the compiled function ``func``, and those of the compiled
    functions that module holds (which ``func`` may call; a re-exported function counts by its own file)."""
    defining = sys.modules[func.py_func.__module__]
    files = {Path(defining.__file__)}
    for obj in vars(defining).values():
        py = getattr(obj, "py_func", None)
        if py is not None and getattr(sys.modules.get(py.__module__), "__file__", None):
            files.add(Path(sys.modules[py.__module__].__file__))
    return files


def cache_dir() -> Path:
    """``$XDG_CACHE_HOME/herringbone/kernels`` (``~/.cache`` when unset)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "herringbone" / "kernels"


def kernel_path(families) -> Path:
    """Where the kernel of ``families`` is (or will be) written: a hash of all it depends on."""
    families = tuple(families)
    return cache_dir() / f"train_kernel_{source_hash(kernel_source(families), _dependencies(families))}.py"


def source_hash(text: str, files) -> str:
    """20 hex digits of the SHA-256 of a generated module's ``text``, the names and contents of the source
    ``files`` its machine code depends on, and the numba and Python versions."""
    h = hashlib.sha256()
    h.update(text.encode())
    for f in files:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    h.update(f"numba {numba.__version__} python {sys.version}".encode())
    return h.hexdigest()[:20]


def _write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file next to ``path`` and move it into place; a file another process
    put there first is kept (hard link, never replaced, so its time stamp stays valid for numba's index),
    ``os.replace`` where the file system has no hard links."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        try:
            os.link(tmp, path)
        except FileExistsError:
            pass
        except OSError:
            os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def train_kernel(families) -> ModuleType:
    """The compiled kernel module for ``families`` (generated and written on first use, then cached).

    Parameters
    ----------
    families : sequence of str
        Registered family names, in the order their forces are accumulated (a spec's
        ``families`` keys).

    Returns
    -------
    module
        With ``rk4_run(y, step0, n_steps, steps_per_period, psi0, record_every, out, rec0,
        diverged_at, limit, glob, lin, fams)``, ``rhs_batch(psi, y, glob, lin, fams)`` and
        ``FAMILIES``; ``fams`` is the tuple of the families' packed arrays in that order.
    """
    families = tuple(families)
    mod = _LOADED.get(families)
    if mod is not None:
        return mod
    mod = load_generated(kernel_path(families), lambda: kernel_source(families),
                         f"the train kernel for {families or 'linear elements'}")
    _LOADED[families] = mod
    return mod


def load_generated(path: Path, source, what: str) -> ModuleType:
    """Import the generated module at ``path``, first writing ``source()`` there if it is absent.

    The file is never rewritten once there (numba's cache index keys on its time stamp); an unwritable
    cache folder is replaced by a private temporary one (compiled once per process, with a warning).
    """
    if not path.exists():
        try:
            _write_atomic(path, source())
        except OSError as err:
            path = Path(tempfile.mkdtemp(prefix="herringbone-kernels-")) / path.name
            log.warning("cannot write the kernel cache %s (%s); using %s", cache_dir(), err, path.parent)
            _write_atomic(path, source())
        log.info("wrote %s to %s", what, path)
    name = f"_herringbone_{path.stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    t0 = time.perf_counter()
    spec.loader.exec_module(mod)
    log.debug("imported %s in %.2f s", path.name, time.perf_counter() - t0)
    return mod
