"""Compile the C yardstick (``paper_rk4.c``) with the system's C compiler and call it through ctypes.

The yardstick is a hand-tuned C implementation of the right-hand side and batched RK4 step loop
of the paper train (the 24-DOF herringbone model), the same equations as the package's train
kernel (:class:`herringbone.systems.train_batch.TrainBatch`). It takes its own packed arrays
(:mod:`yardstick.layout`), which :func:`yardstick.pack.pack` fills from the train's spec, so
nothing about the model is re-derived here.

The compiler is the first of ``$CC``, ``cc``, ``gcc``, ``clang`` on the PATH (``shutil.which``). The
shared library goes to a cache folder under the system's temporary directory (never into the
repository), keyed by a hash of the source, the compiler and the flags, so it is compiled once per
machine. Every flag set has ``-std=c99 -O3 -fno-math-errno -fno-trapping-math -ffp-contract=fast``
(no ``-ffast-math``: non-finite values must stay visible to the divergence check); in order of
preference, the first that compiles wins:

1. ``-march=native -mprefer-vector-width=512 -fopenmp`` (the AVX-512 path of the source is compiled
   in when the CPU has it: ``__AVX512F__``);
2. the same without ``-fopenmp`` (one thread);
3. portable: without ``-march=native`` (also what ``native=False`` asks for), with and without OpenMP.

A fallback is logged and recorded in ``Yardstick.info.fallbacks``. ``build(specialize_for=arrays)``
also compiles in the topology of those packed arrays (a generated header), which is what the
benchmark measures.

Usage (states in the yardstick's DOF order: ``arrays.to_paper_order`` / ``to_train_order``)::

    from yardstick.build import build
    from yardstick.pack import pack
    arrays = pack(batch)                            # a TrainBatch of the paper train
    yard = build(specialize_for=arrays)
    yard.advance(arrays, y, 0, n_steps, steps_per_period, out, 0, record_every, diverged_at)
    yard.rhs(arrays, psi, y)                        # (48, P)
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from herringbone.errors import HerringboneError

from .layout import INTEGER as _INTEGER
from .layout import NQ, NS, PARAM_ORDER
from .layout import SHAPES as _SHAPES
from .layout import TOPOLOGY as _TOPOLOGY

__all__ = ["SOURCE", "BuildInfo", "Yardstick", "YardstickUnavailable", "build", "find_compiler"]

log = logging.getLogger(__name__)

#: The C source of the yardstick (it includes paper_rk4_registers.h from its folder).
SOURCE = Path(__file__).with_name("paper_rk4.c")

_COMMON = ("-std=c99", "-O3", "-fPIC", "-shared", "-fno-math-errno", "-fno-trapping-math", "-ffp-contract=fast")
_NATIVE = ("-march=native", "-mprefer-vector-width=512")
_OPENMP = ("-fopenmp",)


class YardstickUnavailable(HerringboneError, RuntimeError):
    """No C compiler on the PATH, or the yardstick does not compile with it."""


@dataclass(frozen=True)
class BuildInfo:
    """How the yardstick was built.

    Attributes
    ----------
    compiler : str
        Path of the C compiler.
    compiler_version : str
        First line of ``compiler --version``.
    flags : tuple of str
        Compiler flags used.
    library : str
        Path of the shared library.
    avx512 : bool
        Whether the AVX-512 path was compiled in (``__AVX512F__`` defined by ``-march=native``).
    block_width : int
        Points per block (``YARD_BW``).
    openmp : bool
        Whether OpenMP is enabled.
    max_threads : int
        OpenMP's default thread count (1 without OpenMP).
    specialized : bool
        Whether the topology was compiled in (``build(specialize_for=...)``).
    fallbacks : tuple of str
        Compiler messages of the preferred flag sets that failed before ``flags`` compiled.
    """

    compiler: str
    compiler_version: str
    flags: tuple[str, ...]
    library: str
    avx512: bool
    block_width: int
    openmp: bool
    max_threads: int
    specialized: bool = False
    fallbacks: tuple[str, ...] = ()


class _Params(ctypes.Structure):
    """Mirror of ``yard_params`` in paper_rk4.c (same field order)."""

    _dbl = ctypes.POINTER(ctypes.c_double)
    _i64 = ctypes.POINTER(ctypes.c_int64)
    _fields_ = [
        ("n_points", ctypes.c_int64), ("n_el", ctypes.c_int64), ("n_mesh_dof", ctypes.c_int64),
        ("n_harm", ctypes.c_int64), ("n_bear", ctypes.c_int64), ("zmax", ctypes.c_int64),
        ("minv", _dbl), ("el_i", _i64), ("el_j", _i64), ("el_k", _dbl), ("el_c", _dbl),
        ("mesh_dof", _i64), ("mesh_g", _dbl), ("kap0", _dbl), ("kap_a", _dbl), ("kap_b", _dbl),
        ("mesh_c", _dbl), ("mesh_b", _dbl), ("contact_only", ctypes.c_int64),
        ("te_amp", _dbl), ("te_phase", _dbl), ("f_const", _dbl), ("f_fluct", _dbl),
        ("fluct_ratio", ctypes.c_double),
        ("brg_dof", _i64), ("brg_kn", _dbl), ("brg_clear", _dbl), ("brg_exp", _dbl), ("n_balls", _i64),
        ("cage_ratio", _dbl), ("cage_phase", _dbl), ("ball_c0", _dbl), ("ball_s0", _dbl),
        ("omega", _dbl),
    ]


# ----------------------------------------------------------------------------------------------
# compiling
# ----------------------------------------------------------------------------------------------


def find_compiler() -> str | None:
    """Path of the C compiler to use (``$CC``, then cc, gcc, clang on the PATH), or None."""
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name:
            path = shutil.which(name)
            if path:
                return path
    return None


def _compiler_version(cc: str) -> str:
    try:
        res = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError) as exc:
        return f"unknown ({exc})"
    lines = (res.stdout or res.stderr).strip().splitlines()
    return lines[0] if lines else "unknown"


def _default_cache() -> Path:
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    return Path(tempfile.gettempdir()) / f"herringbone-yardstick-{uid}"


def _compile(cc: str, version: str, flags: tuple[str, ...], cache: Path) -> tuple[Path | None, str]:
    """Compile SOURCE with ``flags`` into ``cache`` (reusing a library built with the same inputs)."""
    src = b"".join(f.read_bytes() for f in (SOURCE, *sorted(SOURCE.parent.glob("*.h"))))  # with its headers
    key = hashlib.sha256(src + "\0".join((cc, version, *flags)).encode()).hexdigest()[:16]
    lib = cache / f"paper_rk4-{key}.so"
    if lib.exists():
        return lib, ""
    cache.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".so", dir=cache)
    os.close(fd)
    cmd = [cc, *flags, str(SOURCE), "-o", tmp, "-lm"]
    log.info("compiling the C yardstick: %s", " ".join(cmd))
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    except (OSError, subprocess.SubprocessError) as exc:
        os.unlink(tmp)
        return None, str(exc)
    if res.returncode != 0:
        os.unlink(tmp)
        return None, res.stderr.strip()
    os.replace(tmp, lib)  # atomic: concurrent builds of the same key are harmless
    return lib, ""


def _topology_header(arrays, cache: Path) -> tuple[Path, dict]:
    """A header fixing the topology of the packed ``arrays`` at compile time."""
    a = _named(arrays)
    _pack(a, np.asarray(a["omega"]).shape[-1])  # the same checks as a call
    topo = {name: np.ascontiguousarray(a[name], dtype=np.int64 if name in _INTEGER else np.float64)
            for name in _TOPOLOGY}
    topo["contact_only"] = bool(a["contact_only"])
    topo["n_harm"] = int(np.shape(a["kap_a"])[1])
    topo["zmax"] = int(np.shape(a["ball_c0"])[1])

    def arr(cname, v, ctype):
        vals = ", ".join(repr(float(x)) if ctype == "double" else str(int(x)) for x in np.ravel(v))
        return f"static const {ctype} {cname}[{max(np.size(v), 1)}] = {{{vals or '0'}}};"

    text = "\n".join([
        "/* generated by benchmarks/yardstick/build.py: the topology of one packed batch */",
        "#include <stdint.h>",
        "#define YARD_FIXED 1",
        f"#define YF_NEL {topo['el_i'].size}", f"#define YF_NMD {topo['mesh_dof'].shape[1]}",
        f"#define YF_NH {topo['n_harm']}", f"#define YF_NBEAR {topo['n_balls'].size}",
        f"#define YF_ZMAX {topo['zmax']}", f"#define YF_CONTACT_ONLY {int(topo['contact_only'])}",
        arr("YF_EL_I", topo["el_i"], "int64_t"), arr("YF_EL_J", topo["el_j"], "int64_t"),
        arr("YF_MESH_DOF", topo["mesh_dof"], "int64_t"), arr("YF_BRG_DOF", topo["brg_dof"], "int64_t"),
        arr("YF_N_BALLS", topo["n_balls"], "int64_t"), arr("YF_BRG_EXP", topo["brg_exp"], "double"),
    ]) + "\n"
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"topology-{hashlib.sha256(text.encode()).hexdigest()[:16]}.h"
    if not path.exists():
        fd, tmp = tempfile.mkstemp(suffix=".h", dir=cache)
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    return path, topo


def build(cache_dir: str | os.PathLike | None = None, native: bool = True, block_width: int | None = None,
          specialize_for=None, intrinsics: bool = True) -> "Yardstick":
    """Compile (or reuse) the yardstick library and load it.

    Parameters
    ----------
    cache_dir : path, optional
        Folder of the compiled library; default ``<tmp>/herringbone-yardstick-<uid>``.
    native : bool
        Compile for this CPU (``-march=native``, the AVX-512 path where available); False gives
        the portable C path.
    block_width : int, optional
        Points per block (``-DYARD_BW``; a multiple of 8 on AVX-512); default 8 with the topology
        compiled in and AVX-512, else 16.
    specialize_for : PaperArrays or dict, optional
        Packed arrays (:func:`yardstick.pack.pack`) whose topology (the DOF indices of the
        elements, meshes and bearings, the numbers of harmonics and balls, the contact exponents,
        contact-only damping) is compiled in as constants, so the compiler unrolls those loops.
        The library then only accepts arrays of that topology. Default: read at run time.
    intrinsics : bool
        Use the AVX-512 intrinsics where the CPU has them; False compiles the plain C loops
        (``-DYARD_NO_AVX512``) even there.

    Raises
    ------
    YardstickUnavailable
        No C compiler on the PATH, or the source does not compile.
    """
    cc = find_compiler()
    if cc is None:
        raise YardstickUnavailable("no C compiler on the PATH (looked for $CC, cc, gcc, clang); "
                                   "the C yardstick cannot be built")
    if block_width is not None and (int(block_width) < 1 or int(block_width) > 1024):
        raise ValueError(f"block_width = {block_width!r} is out of range; valid: an integer in 1..1024 "
                         "(a multiple of 8 on AVX-512)")
    version = _compiler_version(cc)
    cache = Path(cache_dir) if cache_dir is not None else _default_cache()
    extra = (f"-DYARD_BW={int(block_width)}",) if block_width is not None else ()
    if not intrinsics:
        extra += ("-DYARD_NO_AVX512",)
    topo = None
    if specialize_for is not None:
        header, topo = _topology_header(specialize_for, cache)
        extra += ("-include", str(header))
    if native:
        attempts = [_COMMON + _NATIVE + _OPENMP + extra, _COMMON + _NATIVE + extra,
                    _COMMON + _OPENMP + extra, _COMMON + extra]
    else:
        attempts = [_COMMON + _OPENMP + extra, _COMMON + extra]
    errors = []
    for flags in attempts:
        lib, err = _compile(cc, version, flags, cache)
        if lib is not None:
            if errors:
                log.warning("the C yardstick compiled only with the fallback flags %s", " ".join(flags))
            return Yardstick(lib, cc, version, flags, fallbacks=tuple(errors), topology=topo)
        errors.append(f"{' '.join(flags)}:\n{err}")
    raise YardstickUnavailable(f"the C yardstick {SOURCE} does not compile with {cc} ({version}):\n"
                               + "\n".join(errors))


# ----------------------------------------------------------------------------------------------
# calling
# ----------------------------------------------------------------------------------------------


def _check_range(name: str, a: np.ndarray, lo: int, hi: int) -> None:
    if a.size and (a.min() < lo or a.max() > hi):
        bad = a[(a < lo) | (a > hi)].ravel()[0]
        raise ValueError(f"{name} contains {bad}, out of range; valid: integers in {lo}..{hi}")


def _named(arrays) -> dict:
    """The packed arrays by name, from a :class:`yardstick.pack.PaperArrays` or a dict keyed by PARAM_ORDER."""
    a = getattr(arrays, "arrays", arrays)
    if not isinstance(a, Mapping):
        raise ValueError(f"arrays must be the packed arrays (yardstick.pack.PaperArrays, or a dict keyed by the "
                         f"names of yardstick.layout.PARAM_ORDER); got {type(arrays).__name__}")
    missing = [n for n in PARAM_ORDER if n not in a]
    unknown = [str(n) for n in a if n not in PARAM_ORDER]
    if missing or unknown:
        raise ValueError(f"the packed arrays lack {', '.join(missing) or 'nothing'} and have unknown entries "
                         f"{', '.join(unknown) or 'none'}; valid names: {', '.join(PARAM_ORDER)}")
    return dict(a)


def _pack(named: dict, n_points: int) -> tuple[_Params, list]:
    """The ctypes parameter record of the packed arrays (by name), with the arrays it points into."""
    arrays: dict = {}
    dims = {"P": n_points}
    for name in PARAM_ORDER:
        value = named[name]
        shape = _SHAPES[name]
        if shape is None:
            arrays[name] = value
            continue
        a = np.ascontiguousarray(value, dtype=np.int64 if name in _INTEGER else np.float64)
        if a.ndim != len(shape):
            raise ValueError(f"{name} has shape {a.shape}; valid: {len(shape)} axes {shape}")
        for ax, (want, got) in enumerate(zip(shape, a.shape)):
            if isinstance(want, str):
                want = dims.setdefault(want, got)
            if got != want:
                raise ValueError(f"{name} has shape {a.shape}; axis {ax} must be {want} ({shape[ax]}), "
                                 f"consistent with the other arrays and y (P = {n_points})")
        arrays[name] = a
    _check_range("el_i", arrays["el_i"], 0, NQ - 1)
    _check_range("el_j", arrays["el_j"], -1, NQ - 1)
    _check_range("mesh_dof", arrays["mesh_dof"], 0, NQ - 1)
    _check_range("brg_dof", arrays["brg_dof"], 0, NQ - 1)
    _check_range("n_balls", arrays["n_balls"], 0, dims["z"])
    prm = _Params(n_points=n_points, n_el=dims["ne"], n_mesh_dof=dims["nk"], n_harm=dims["nh"],
                  n_bear=dims["nb"], zmax=dims["z"], contact_only=int(bool(arrays["contact_only"])),
                  fluct_ratio=float(arrays["fluct_ratio"]))
    for name, a in arrays.items():
        if isinstance(a, np.ndarray):
            ptype = _Params._i64 if name in _INTEGER else _Params._dbl
            setattr(prm, name, a.ctypes.data_as(ptype))
    return prm, list(arrays.values())


def _inout(name: str, a, shape: tuple, dtype) -> np.ndarray:
    """``a`` itself, checked to be a writable C-contiguous array of this shape and dtype (written in place)."""
    if not isinstance(a, np.ndarray) or a.dtype != dtype or a.shape != shape or not a.flags.c_contiguous \
            or not a.flags.writeable:
        got = f"{a.dtype} array of shape {a.shape}" if isinstance(a, np.ndarray) else type(a).__name__
        raise ValueError(f"{name} must be a writable C-contiguous {np.dtype(dtype)} array of shape {shape} "
                         f"(written in place); got {got}")
    return a


class Yardstick:
    """The compiled C yardstick (see :func:`build`); ``info`` says how it was built."""

    def __init__(self, library: Path, cc: str, version: str, flags: tuple[str, ...], fallbacks: tuple[str, ...] = (),
                 topology: dict | None = None):
        self._topology = topology
        self._lib = ctypes.CDLL(str(library))
        p_prm = ctypes.POINTER(_Params)
        dbl = ctypes.POINTER(ctypes.c_double)
        i64 = ctypes.POINTER(ctypes.c_int64)
        self._run = self._lib.yard_rk4_run
        self._run.restype = ctypes.c_int
        self._run.argtypes = [p_prm, dbl, ctypes.c_int64, ctypes.c_int64, ctypes.c_int64, ctypes.c_double,
                              ctypes.c_int64, dbl, ctypes.c_int64, ctypes.c_int64, i64, ctypes.c_double,
                              ctypes.c_int]
        self._rhs = self._lib.yard_rhs
        self._rhs.restype = ctypes.c_int
        self._rhs.argtypes = [p_prm, ctypes.c_double, dbl, dbl]
        info = (ctypes.c_int64 * 4)()
        self._lib.yard_info(info)
        self.info = BuildInfo(compiler=cc, compiler_version=version, flags=tuple(flags), library=str(library),
                              avx512=bool(info[0]), block_width=int(info[1]), openmp=bool(info[2]),
                              max_threads=int(info[3]), specialized=topology is not None,
                              fallbacks=tuple(fallbacks))

    def _params(self, arrays, n_points: int) -> tuple[_Params, list]:
        got = _named(arrays)
        prm, keep = _pack(got, n_points)
        if self._topology is not None:
            for name in (*_TOPOLOGY, "contact_only"):
                if not np.array_equal(np.asarray(got[name]), np.asarray(self._topology[name])):
                    raise ValueError(f"{name} = {np.asarray(got[name]).tolist()} differs from the topology this "
                                     f"yardstick was compiled for ({np.asarray(self._topology[name]).tolist()}); "
                                     "build one with build(specialize_for=these arrays)")
            if prm.n_harm != self._topology["n_harm"] or prm.zmax != self._topology["zmax"]:
                raise ValueError(f"kap_a has {prm.n_harm} harmonics and ball_c0 {prm.zmax} ball slots; this yardstick "
                                 f"was compiled for {self._topology['n_harm']} and {self._topology['zmax']}")
        return prm, keep

    def advance(self, arrays, y, step0, n_steps, steps_per_period, out, rec0, record_every, diverged_at,
                psi0: float = 0.0, limit: float = 1e9, n_threads: int = 0) -> None:
        """Advance every point ``n_steps`` RK4 steps in place, as ``TrainBatch.advance`` (same arguments
        after ``arrays``).

        Parameters
        ----------
        arrays : PaperArrays or dict
            The packed arrays (:func:`yardstick.pack.pack`) of the P points.
        y : ndarray (48, P)
            States in the yardstick's DOF order (``arrays.to_paper_order``), advanced in place.
        step0 : int
            Global index of the first step (the phase at half-step j is psi0 + j pi / steps_per_period).
        n_steps, steps_per_period : int
            Steps to take; steps per excitation period 2 pi / omega of each point.
        out : ndarray (n_records, 48, P)
            Records: the state after every ``record_every``-th global step goes to ``out[rec0 + k]``
            (while there is room).
        rec0, record_every : int
        diverged_at : ndarray (P,) int64
            -1 for a live point; set to the step at which a state component left [-limit, limit]
            (checked every period and at the end); points already >= 0 are not advanced.
        psi0 : float
            Phase at step 0.
        limit : float
            Divergence bound of every state component.
        n_threads : int
            OpenMP threads; <= 0 uses OpenMP's default (``OMP_NUM_THREADS`` or all cores).
        """
        if not isinstance(y, np.ndarray) or y.ndim != 2:
            raise ValueError(f"y must be a (48, P) float64 array; got {getattr(y, 'shape', type(y).__name__)}")
        P = y.shape[1]
        y = _inout("y", y, (NS, P), np.float64)
        if not isinstance(out, np.ndarray) or out.ndim != 3:
            raise ValueError(f"out must be an (n_records, 48, {P}) float64 array; got "
                             f"{getattr(out, 'shape', type(out).__name__)}")
        out = _inout("out", out, (out.shape[0], NS, P), np.float64)
        diverged_at = _inout("diverged_at", diverged_at, (P,), np.int64)
        for name, v in (("steps_per_period", steps_per_period), ("record_every", record_every)):
            if int(v) < 1:
                raise ValueError(f"{name} = {v!r} is out of range; valid: an integer >= 1")
        if int(rec0) < 0:
            raise ValueError(f"rec0 = {rec0!r} is out of range; valid: an integer >= 0")
        prm, keep = self._params(arrays, P)
        dbl = ctypes.POINTER(ctypes.c_double)
        status = self._run(ctypes.byref(prm), y.ctypes.data_as(dbl), int(step0), int(n_steps),
                           int(steps_per_period), float(psi0), int(record_every), out.ctypes.data_as(dbl),
                           out.shape[0], int(rec0), diverged_at.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)),
                           float(limit), int(n_threads))
        del keep
        if status != 0:
            raise MemoryError("the C yardstick could not allocate its block storage")

    def rhs(self, arrays, psi: float, y) -> np.ndarray:
        """dy/dtau of all points at excitation phase ``psi``, as ``TrainBatch.rhs``.

        ``arrays``: the packed arrays (:func:`yardstick.pack.pack`); ``y`` (48, P) in the yardstick's
        DOF order. Returns an array of shape (48, P) in the same order.
        """
        y = np.ascontiguousarray(y, dtype=np.float64)
        if y.ndim != 2 or y.shape[0] != NS:
            raise ValueError(f"y has shape {y.shape}; valid: (48, P)")
        prm, keep = self._params(arrays, y.shape[1])
        dy = np.empty_like(y)
        dbl = ctypes.POINTER(ctypes.c_double)
        status = self._rhs(ctypes.byref(prm), float(psi), y.ctypes.data_as(dbl), dy.ctypes.data_as(dbl))
        del keep
        if status != 0:
            raise MemoryError("the C yardstick could not allocate its block storage")
        return dy
