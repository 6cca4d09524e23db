"""A content-addressed cache of a study's computations, so that rerunning a study recomputes only what changed.

Each cached computation (a bifurcation sweep, a batch of responses, ...) is keyed by the SHA-256 of everything
it depends on: a name, its inputs (configurations as their TOML text, settings, parameter values; anything
JSON can hold, numbers as their exact ``repr``) and the source of the herringbone package that computes it
(every ``.py`` file under ``src/herringbone``, so a code change recomputes everything). Results are stored as
netCDF in ``OUT/.cache/<name>-<key>/`` with a manifest that records each file's SHA-256; a file whose checksum
does not match, or a manifest that is missing or unreadable, is a miss (the computation runs again and the
entry is rewritten), so nothing damaged is ever trusted. Entries are written to a temporary folder and renamed
into place, so an interrupted run leaves either a whole entry or none.
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import os
import shutil
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

__all__ = ["StudyCache", "code_digest", "input_digest"]

log = logging.getLogger(__name__)

MANIFEST = "manifest.json"


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """SHA-256 of the herringbone package's Python sources (paths and contents, in sorted order)."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def _canonical(value: Any) -> Any:
    """JSON-ready form of ``value``: floats as exact reprs, arrays as lists, records as their dicts or TOML."""
    import numpy as np

    if isinstance(value, bool) or value is None or isinstance(value, (str, int)):
        return value
    if isinstance(value, float):
        return {"float": repr(value)}
    if isinstance(value, np.generic):
        return _canonical(value.item())
    if isinstance(value, np.ndarray):
        return {"array": [_canonical(v) for v in value.tolist()], "dtype": str(value.dtype), "shape": value.shape}
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    if hasattr(value, "to_toml"):  # a RunConfig
        return {"config": value.to_toml(comments=False)}
    if hasattr(value, "model_dump"):  # a pydantic configuration record
        return {type(value).__name__: _canonical(value.model_dump())}
    if hasattr(value, "__dataclass_fields__"):
        return {type(value).__name__: _canonical({k: getattr(value, k) for k in value.__dataclass_fields__})}
    raise TypeError(f"cannot key a study computation on a {type(value).__name__}")


def input_digest(name: str, inputs: dict) -> str:
    """SHA-256 of a computation's name, its inputs and the package's source (:func:`code_digest`)."""
    text = json.dumps({"name": name, "inputs": _canonical(inputs), "code": code_digest()}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class StudyCache:
    """The cache of one study's output folder (``out/.cache``).

    Parameters
    ----------
    out : Path
        The study's output folder.
    enabled : bool
        False: every computation runs and nothing is stored (``--no-cache``).
    """

    def __init__(self, out: str | Path, *, enabled: bool = True):
        self.root = Path(out) / ".cache"
        self.enabled = enabled
        self.hits: list[str] = []
        self.misses: list[str] = []

    def results(self, name: str, inputs: dict, compute: Callable[[], Sequence], result_type) -> list:
        """The results of ``compute()`` (a sequence of Results objects of ``result_type``), from the cache when
        an intact entry for ``name`` and ``inputs`` exists, else computed and stored."""
        return self.batch([(name, inputs)], lambda todo: [list(compute())], result_type)[0]

    def result(self, name: str, inputs: dict, compute: Callable[[], Any], result_type):
        """One Results object: :meth:`results` of a single computation."""
        return self.results(name, inputs, lambda: [compute()], result_type)[0]

    def batch(self, items: Sequence[tuple[str, dict]], compute: Callable[[list[int]], Sequence[Sequence]],
              result_type) -> list[list]:
        """The results of several computations ``items`` ((name, inputs) each, each cached under its own entry):
        those without an intact entry are computed together by ``compute(todo)`` (their indices in ``items``; it
        returns one sequence of Results objects per index) and stored. One list of results per item."""
        out: list = [None] * len(items)
        keys = [input_digest(name, inputs) for name, inputs in items] if self.enabled else [None] * len(items)
        for i, ((name, _), key) in enumerate(zip(items, keys)):
            if key is None:
                continue
            entry = self.root / f"{name}-{key[:24]}"
            out[i] = self._load(entry, key, result_type)
            if out[i] is not None:
                self.hits.append(name)
                log.info("study cache: %s reused (%s)", name, entry.name)
        todo = [i for i, r in enumerate(out) if r is None]
        if not todo:
            return out
        for i, results in zip(todo, compute(todo)):
            out[i] = results = list(results)
            if keys[i] is None:
                continue
            name = items[i][0]
            self.misses.append(name)
            if not any(int(r.dataset.attrs.get("partial", 0)) for r in results):  # an interrupted one is never stored
                self._store(self.root / f"{name}-{keys[i][:24]}", keys[i], results)
        return out

    def _load(self, entry: Path, key: str, result_type) -> list | None:
        try:
            manifest = json.loads((entry / MANIFEST).read_text(encoding="utf-8"))
            if manifest.get("key") != key:
                return None
            files = manifest["files"]
            for f in files:
                if _sha256(entry / f["name"]) != f["sha256"]:
                    log.warning("study cache: %s/%s is damaged (checksum); recomputing", entry.name, f["name"])
                    return None
            return [result_type.from_netcdf(entry / f["name"]) for f in files]
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def _store(self, entry: Path, key: str, results: list) -> None:
        tmp = entry.with_name(entry.name + f".tmp{os.getpid()}")
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        files = []
        for i, res in enumerate(results):
            path = res.to_netcdf(tmp / f"{i:04d}.nc")
            files.append({"name": path.name, "sha256": _sha256(path)})
        (tmp / MANIFEST).write_text(json.dumps({"key": key, "files": files}, indent=1), encoding="utf-8")
        shutil.rmtree(entry, ignore_errors=True)
        os.replace(tmp, entry)
        name = entry.name.rsplit("-", 1)[0]
        for old in self.root.glob(f"{name}-*"):  # one entry per computation: the one of the latest inputs
            if old != entry and old.is_dir() and old.name.rsplit("-", 1)[0] == name and ".tmp" not in old.name:
                shutil.rmtree(old, ignore_errors=True)
