"""The resumable, self-verifying Zarr store of a parameter map.

Layout (Zarr format 3, see ``docs/distributed.md``)::

    map.zarr/
      zarr.json               group: format, fingerprint, spec, code tables (+ consolidated metadata)
      x, y, helix, bearing    coordinates (x and y carry the parameter's name and unit; helix and bearing
                              the element names of the train)
      period, regime, ...     outputs, shape (ny, nx), (ny, nx, n_helix) or (ny, nx, n_bearing), dimension
                              names y, x and helix or bearing (see evaluate.map_outputs)
      _status/done            (nby, nbx) bool: one flag per work block, set last
      _status/checksum        (nby, nbx, n_outputs, 32) uint8: SHA-256 of each output's block

The grid is cut into rectangular blocks of at most ``spec["chunk"]`` points (see
:func:`block_shape`); one block is one task and exactly one Zarr chunk of every output.
A finished block is written in the order data, checksums, done flag, so an interruption
at any moment leaves either a finished block or one that is recomputed. Every read and
every resume verifies each finished block against its checksums: a damaged, truncated or
missing chunk is recomputed on resume and reported on read, never trusted.

The store is created complete under a temporary name and renamed into place, so a
half-created store never appears under the final name. Its attributes hold the map's
specification and fingerprint: a store made for another configuration, grid, chunking or
settings is refused, never overwritten or mixed. ``xarray.open_zarr`` opens the store as a
labelled dataset (without the verification of :meth:`MapStore.to_dataset`).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import warnings
from pathlib import Path

import numpy as np
import xarray as xr
import zarr

from ..errors import HerringboneError
from .evaluate import CONTACT_CODES, REGIME_CODES, map_outputs

__all__ = ["MapStoreError", "MapStore", "fingerprint", "block_shape", "block_slices", "block_points", "FORMAT"]

log = logging.getLogger(__name__)

FORMAT = "herringbone-map/3"
_STATUS = "_status"
#: Outputs with a trailing dimension of helices.
_PER_HELIX = ("contact", "rms_mesh_force", "mean_mesh_force")


class MapStoreError(HerringboneError):
    """A map store that cannot be used (another specification, damaged, or not a map store)."""


def fingerprint(spec: dict) -> str:
    """SHA-256 of the canonical JSON of a map specification."""
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()


def block_shape(nx: int, ny: int, chunk: int) -> tuple[int, int]:
    """``(cy, cx)``: the rows and columns of one work block of at most ``chunk`` points.

    A block is a run of whole rows when ``chunk >= nx``, else a part of one row; the
    blocks of a dimension are made as equal as possible (100 points in chunks of 64 give
    two blocks of 50, not 64 + 36).
    """
    if chunk >= nx:
        cy = min(ny, chunk // nx)
        return -(-ny // -(-ny // cy)), nx
    return 1, -(-nx // -(-nx // chunk))


def block_slices(nx: int, ny: int, chunk: int, chunk_id: int) -> tuple[slice, slice]:
    """(rows, columns) of work block ``chunk_id`` of an ``ny`` x ``nx`` grid (blocks numbered row by row)."""
    cy, cx = block_shape(nx, ny, chunk)
    by, bx = divmod(int(chunk_id), -(-nx // cx))
    return slice(by * cy, min((by + 1) * cy, ny)), slice(bx * cx, min((bx + 1) * cx, nx))


def block_points(nx: int, ny: int, chunk: int, chunk_id: int) -> np.ndarray:
    """Flat point indices iy * nx + ix of work block ``chunk_id``, row by row."""
    sy, sx = block_slices(nx, ny, chunk, chunk_id)
    iy, ix = np.meshgrid(np.arange(sy.start, sy.stop), np.arange(sx.start, sx.stop), indexing="ij")
    return (iy * nx + ix).ravel()


def _digest(values: np.ndarray, dtype) -> bytes:
    """SHA-256 of the little-endian bytes of ``values`` as ``dtype`` (C order)."""
    a = np.ascontiguousarray(np.asarray(values).astype(np.dtype(dtype).newbyteorder("<"), copy=False))
    return hashlib.sha256(a.tobytes()).digest()


class MapStore:
    """Zarr store of one map: outputs on the (y, x) grid, per-block checksums and done flags."""

    def __init__(self, path: Path, group, spec: dict):
        self.path, self.group, self.spec = Path(path), group, spec
        self.nx, self.ny = int(spec["nx"]), int(spec["ny"])
        self.n_points = self.nx * self.ny
        self.block = block_shape(self.nx, self.ny, int(spec["chunk"]))
        self.nby, self.nbx = -(-self.ny // self.block[0]), -(-self.nx // self.block[1])
        self.n_chunks = self.nby * self.nbx
        self.helices, self.bearings = list(spec["helices"]), list(spec["bearings"])
        #: Output name -> (trailing shape, dtype, long name, units), for this train's elements.
        self.outputs = map_outputs(len(self.helices), len(self.bearings))
        #: Finished blocks found damaged by the last :meth:`pending` (recomputed by the run).
        self.repaired: list[int] = []

    # ------------------------------------------------------------ open
    @classmethod
    def open(cls, path: str | Path, spec: dict) -> "MapStore":
        """Open the store at ``path`` for ``spec``, creating it if absent.

        Raises
        ------
        MapStoreError
            If the path holds a store for another specification, or something that is not a
            complete herringbone map store, or it cannot be created.
        """
        path = Path(path)
        if path.exists() or path.is_symlink():
            return cls.read(path, spec)
        tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
        shutil.rmtree(tmp, ignore_errors=True)
        try:
            cls._create(tmp, spec)
            os.rename(tmp, path)  # the store appears complete or not at all
        except OSError as e:
            shutil.rmtree(tmp, ignore_errors=True)
            if path.is_dir():  # created meanwhile by another run: use it if it is this map's
                return cls.read(path, spec)
            raise MapStoreError(f"--output '{path}': the store cannot be created ({e.strerror or e})") from None
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return cls(path, _open_group(path, "r+"), spec)

    @classmethod
    def read(cls, path: str | Path, spec: dict | None = None, mode: str = "r+") -> "MapStore":
        """Open an existing store; with ``spec``, refuse a store of another specification."""
        path = Path(path)
        if not path.is_dir():
            raise MapStoreError(f"'{path}' exists and is not a folder, so it is not a map store; "
                                "remove it or choose another output path")
        try:
            group = _open_group(path, mode)
            attrs = dict(group.attrs)
        except Exception as err:  # noqa: BLE001 - any failure to read means damaged
            raise MapStoreError(f"'{path}' exists but is not a readable Zarr store ({err}); "
                                "remove it or choose another output path") from None
        fmt = attrs.get("format")
        if fmt != FORMAT:
            what = ("made by an older herringbone" if str(fmt).startswith("herringbone-map/")
                    else "not a herringbone map store")
            raise MapStoreError(f"'{path}' is {what} (format {fmt!r}, this version reads {FORMAT!r}); "
                                "remove it or choose another output path")
        if spec is not None and attrs.get("fingerprint") != fingerprint(spec):
            old = attrs.get("spec", {})
            diff = sorted(k for k in set(old) | set(spec) if old.get(k) != spec.get(k))
            raise MapStoreError(f"'{path}' holds a map of another specification (differs in: {', '.join(diff)}); "
                                "it is not overwritten or mixed: remove it or choose another output path")
        stored = attrs.get("spec")
        if not isinstance(stored, dict) or attrs.get("fingerprint") != fingerprint(stored):
            raise MapStoreError(f"'{path}' is damaged: its specification does not match its fingerprint; "
                                "remove it to start over")
        store = cls(path, group, stored)
        store._check_arrays()
        return store

    @classmethod
    def _create(cls, path: Path, spec: dict) -> None:
        group = zarr.open_group(str(path), mode="w")
        store = cls(path, group, spec)
        cy, cx = store.block
        for axis, n in (("x", store.nx), ("y", store.ny)):
            param = spec["axes"][axis]
            arr = group.create_array(axis, shape=(n,), chunks=(n,), dtype="float64", dimension_names=(axis,))
            lo, hi = spec[f"{axis}_range"]
            arr[:] = np.linspace(lo, hi, n)
            arr.attrs.update({"long_name": param["label"], "units": param["unit"] or "1",
                              "parameter": param["parameter"], "config_paths": ", ".join(param["paths"])})
        for dim, names in (("helix", store.helices), ("bearing", store.bearings)):
            arr = group.create_array(dim, shape=(len(names),), chunks=(max(len(names), 1),), dtype=str,
                                     dimension_names=(dim,))
            if names:
                arr[:] = np.array(names, dtype=object)
            arr.attrs.update({"long_name": f"{dim} (element name)"})
        for name, (shape, dtype, long_name, units) in store.outputs.items():
            fill = -1 if np.dtype(dtype).kind == "i" else np.nan
            trailing = () if not shape else (("helix",) if name in _PER_HELIX else ("bearing",))
            arr = group.create_array(name, shape=(store.ny, store.nx) + shape, chunks=(cy, cx) + shape, dtype=dtype,
                                     fill_value=fill, dimension_names=("y", "x") + trailing)
            arr.attrs.update({"long_name": long_name, "units": units})
        status = group.create_group(_STATUS)
        status.create_array("done", shape=(store.nby, store.nbx), chunks=(1, 1), dtype="bool", fill_value=False)
        n_out = len(store.outputs)
        status.create_array("checksum", shape=(store.nby, store.nbx, n_out, 32), chunks=(1, 1, n_out, 32),
                            dtype="uint8", fill_value=0)
        group.attrs.update({"format": FORMAT, "fingerprint": fingerprint(spec), "spec": spec,
                            "title": f"herringbone regime map: {spec['x_param']} x {spec['y_param']}",
                            "regime_codes": json.dumps(REGIME_CODES), "contact_codes": json.dumps(CONTACT_CODES),
                            "checksum_outputs": list(store.outputs)})
        with warnings.catch_warnings():  # consolidated metadata is not yet in the Zarr 3 spec; xarray uses it
            warnings.simplefilter("ignore")
            zarr.consolidate_metadata(str(path))

    def _check_arrays(self) -> None:
        try:
            names = set(self.group.array_keys())
            status = set(self.group[_STATUS].array_keys()) if _STATUS in self.group else set()
        except Exception as err:  # noqa: BLE001
            raise MapStoreError(f"'{self.path}' is damaged: cannot list its arrays ({err}); remove it to start over"
                                ) from None
        missing = sorted(set(self.outputs) - names) + sorted(f"{_STATUS}/{n}" for n in {"done", "checksum"} - status)
        if missing:
            raise MapStoreError(f"'{self.path}' is damaged: arrays missing ({', '.join(missing)}); "
                                "remove it to start over")
        for name, (shape, _, _, _) in self.outputs.items():
            if self.group[name].shape != (self.ny, self.nx) + shape:
                raise MapStoreError(f"'{self.path}' is damaged: array '{name}' has shape {self.group[name].shape}")
        if self.group[f"{_STATUS}/done"].shape != (self.nby, self.nbx):
            raise MapStoreError(f"'{self.path}' is damaged: '{_STATUS}/done' has shape "
                                f"{self.group[f'{_STATUS}/done'].shape}")

    # ------------------------------------------------------------ blocks
    def block_slices(self, chunk_id: int) -> tuple[slice, slice]:
        """(rows, columns) of block ``chunk_id`` (blocks numbered row by row)."""
        return block_slices(self.nx, self.ny, int(self.spec["chunk"]), chunk_id)

    def chunk_indices(self, chunk_id: int) -> np.ndarray:
        """Flat point indices iy * nx + ix of block ``chunk_id``, row by row."""
        return block_points(self.nx, self.ny, int(self.spec["chunk"]), chunk_id)

    def describe(self, chunk_id: int) -> str:
        """'chunk 3 (rows y 2-3, columns x 0-5)'."""
        sy, sx = self.block_slices(chunk_id)
        return f"chunk {chunk_id} (y rows {sy.start}-{sy.stop - 1}, x columns {sx.start}-{sx.stop - 1})"

    def done_flags(self) -> np.ndarray:
        """Done flag of every block, flat (n_chunks,); an unreadable flag counts as not done."""
        arr = self.group[f"{_STATUS}/done"]
        try:
            return np.asarray(arr[:], dtype=bool).ravel()
        except Exception:  # noqa: BLE001 - find the unreadable flags one by one
            flags = np.zeros(self.n_chunks, dtype=bool)
            for c in range(self.n_chunks):
                try:
                    flags[c] = bool(arr[divmod(c, self.nbx)])
                except Exception:  # noqa: BLE001
                    log.warning("'%s': the done flag of %s is unreadable: the block is recomputed",
                                self.path, self.describe(c))
            return flags

    def _status_index(self, chunk_id: int) -> tuple[slice, slice]:
        by, bx = divmod(int(chunk_id), self.nbx)
        return slice(by, by + 1), slice(bx, bx + 1)

    def _read_blocks(self, name: str, chunks, index=None) -> tuple[dict[int, np.ndarray], dict[int, str]]:
        """Values of ``name`` per block (``index(chunk_id)``, default the block's grid slices), and the blocks
        that cannot be read with the reason."""
        arr = self.group[name]
        index = index or self.block_slices
        values, bad = {}, {}
        try:
            whole = np.asarray(arr[:])
            for c in chunks:
                values[c] = whole[index(c)]
            return values, bad
        except Exception:  # noqa: BLE001 - read block by block to find the damaged ones
            pass
        for c in chunks:
            try:
                values[c] = np.asarray(arr[index(c)])
            except Exception as err:  # noqa: BLE001
                bad[c] = f"{name}: unreadable ({type(err).__name__})"
        return values, bad

    def verify(self, done: np.ndarray | None = None) -> tuple[dict[str, np.ndarray], dict[int, str]]:
        """Check every finished block against its checksums.

        Returns
        -------
        data : dict
            Name -> the output array read from the store, shape (ny, nx, ...).
        damaged : dict
            Block id -> what is wrong, for finished blocks whose data are damaged, truncated
            or missing (or whose checksums are).
        """
        done = self.done_flags() if done is None else done
        finished = [int(c) for c in np.flatnonzero(done)]
        damaged: dict[int, list[str]] = {}
        sums, bad = self._read_blocks(f"{_STATUS}/checksum", finished, self._status_index)
        for c, why in bad.items():
            damaged.setdefault(c, []).append("checksums " + why.split(": ", 1)[1])
        data = {}
        for k, (name, (shape, dtype, _, _)) in enumerate(self.outputs.items()):
            fill = -1 if np.dtype(dtype).kind == "i" else np.nan
            full = np.full((self.ny, self.nx) + shape, fill, dtype=dtype)
            values, bad = self._read_blocks(name, finished)
            for c, why in bad.items():
                damaged.setdefault(c, []).append(why)
            for c, v in values.items():
                full[self.block_slices(c)] = v
                if c in sums and _digest(v, dtype) != bytes(np.asarray(sums[c][0, 0, k], dtype=np.uint8)):
                    damaged.setdefault(c, []).append(f"{name}: checksum mismatch")
            data[name] = full
        return data, {c: "; ".join(v) for c, v in sorted(damaged.items())}

    def pending(self) -> list[int]:
        """Blocks to compute: not finished, or finished but damaged (those are logged as a warning)."""
        done = self.done_flags()
        _, damaged = self.verify(done)
        for c, why in damaged.items():
            log.warning("'%s': %s is damaged (%s): it is recomputed", self.path, self.describe(c), why)
        self.repaired = sorted(damaged)
        return sorted(set(np.flatnonzero(~done).tolist()) | set(damaged))

    def write(self, chunk_id: int, results: dict[str, np.ndarray]) -> None:
        """Write one finished block (``results[name]`` of leading length = its points, row by row), then its
        checksums, then mark it done."""
        sy, sx = self.block_slices(chunk_id)
        by, bx = divmod(int(chunk_id), self.nbx)
        sums = np.zeros((len(self.outputs), 32), dtype=np.uint8)
        self.group[f"{_STATUS}/done"][by, bx] = False  # a block being rewritten is not finished
        for k, (name, (shape, dtype, _, _)) in enumerate(self.outputs.items()):
            v = np.asarray(results[name], dtype=dtype).reshape((sy.stop - sy.start, sx.stop - sx.start) + shape)
            self.group[name][sy, sx] = v
            sums[k] = np.frombuffer(_digest(v, dtype), dtype=np.uint8)
        self.group[f"{_STATUS}/checksum"][by, bx] = sums
        self.group[f"{_STATUS}/done"][by, bx] = True

    # ------------------------------------------------------------ read
    def to_dataset(self) -> xr.Dataset:
        """The map as a labelled dataset with dims (y, x) (and helix, bearing: the element names), verified.

        Points of unfinished blocks hold the fill value (NaN, or -1 for integer outputs).

        Raises
        ------
        MapStoreError
            If a finished block is damaged (names the blocks; running the map again repairs them).
        """
        done = self.done_flags()
        data, damaged = self.verify(done)
        if damaged:
            listed = "; ".join(f"{self.describe(c)}: {why}" for c, why in list(damaged.items())[:8])
            more = f" and {len(damaged) - 8} more" if len(damaged) > 8 else ""
            raise MapStoreError(f"'{self.path}' is damaged: {len(damaged)} finished chunk(s) fail verification "
                                f"({listed}{more}); run the same map command again to recompute them")
        variables = {}
        for name in self.outputs:
            arr = self.group[name]
            variables[name] = (tuple(arr.metadata.dimension_names), data[name], dict(arr.attrs))
        coords = {}
        for name in ("x", "y", "helix", "bearing"):
            arr = self.group[name]
            coords[name] = (tuple(arr.metadata.dimension_names), np.asarray(arr[:]), dict(arr.attrs))
        coords["helix"] = ("helix", np.array(self.helices, dtype=str), coords["helix"][2])
        coords["bearing"] = ("bearing", np.array(self.bearings, dtype=str), coords["bearing"][2])
        attrs = dict(self.group.attrs)
        attrs = {"title": attrs.get("title", ""), "spec": json.dumps(self.spec), "fingerprint": attrs["fingerprint"],
                 "format": FORMAT, "chunks_done": int(done.sum()), "chunks_total": int(done.size),
                 "complete": int(done.all()), "regime_codes": attrs["regime_codes"],
                 "contact_codes": attrs["contact_codes"]}
        return xr.Dataset(variables, coords=coords, attrs=attrs)


def _open_group(path: Path, mode: str):
    """The store's root group from its own metadata files (never the consolidated copy, which could hide a loss)."""
    return zarr.open_group(str(path), mode=mode, use_consolidated=False)
