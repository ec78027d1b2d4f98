"""The HDF5 result store of a clearance sweep: streamed by chunks, resumable.

Layout (DESIGN.md "Public file formats": one dataset per quantity, configurations along
axis 0):

* ``name`` ``(n,)`` fixed-length ASCII configuration names; ``indices`` ``(n, n_stations)``
  catalog index per station;
* ``found``, ``converged``, ``speed``, ``eas``, ``density``, ``frequency_hz``, ``k``,
  ``margin``, ``g_envelope``, ``unstable_start`` ``(n, n_conditions)``
  (:data:`~jaxelastic.sweep.engine.QUANTITIES`);
* ``g_curve``, ``f_curve`` ``(n, n_conditions, n_points, n_modes)``: the V-g-f data;
* ``chunk_done`` ``(n_chunks,)``: 1 once a chunk's rows are written and flushed;
* attributes: ``chunk_size``, ``fingerprint`` (SHA-256 of every input of the sweep, its
  flutter method among them), ``method`` (the sweep's flutter method,
  :data:`~jaxelastic.sweep.engine.METHODS`), ``conditions`` (JSON), ``stations``, ``version``.

Crash safety. Every dataset is contiguous and allocated when the store is created, so writing
a chunk changes raw data only, never the file's metadata; a chunk's rows are written and
flushed before its ``chunk_done`` flag is set and flushed. A run killed at any instant leaves a
readable file whose flagged chunks are complete; ``--resume`` recomputes the unflagged ones.
With the same chunking each chunk is the same computation (same shapes, same compiled code),
so a resumed store is bitwise identical to an uninterrupted one.
"""

from __future__ import annotations

import hashlib
import json
import os
from typing import Any, Mapping, Sequence

import h5py
import numpy as np

from jaxelastic.system import InputError

VERSION = 2  # 2: unstable_start added, onsets by the per-branch rule (engine.first_rise)
CURVES = ("g_curve", "f_curve")


def fingerprint(*parts: Any) -> str:
    """SHA-256 of arrays, strings and numbers (the identity of a sweep's inputs)."""
    h = hashlib.sha256()
    for p in parts:
        a = np.ascontiguousarray(np.asarray(p))
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes() if a.dtype != object else repr(a.tolist()).encode())
    return h.hexdigest()


def _early(f: h5py.File, name: str, shape: tuple, dtype: Any) -> None:
    dcpl = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
    dcpl.set_alloc_time(h5py.h5d.ALLOC_TIME_EARLY)
    fill = None if np.dtype(dtype).kind == "S" else 0
    f.create_dataset(name, shape=shape, dtype=dtype, dcpl=dcpl, fillvalue=fill)


class ResultStore:
    """An open result store (use :meth:`create` or :meth:`open`; a context manager)."""

    def __init__(self, path: str, handle: h5py.File):
        self.path = path
        self.file = handle

    # ------------------------------------------------------------------ creation, opening
    @classmethod
    def create(cls, path: str | os.PathLike, names: Sequence[str], indices: np.ndarray,
               stations: Sequence[str], conditions: Sequence[Mapping[str, Any]],
               quantities: Sequence[str], n_points: int, n_modes: int, chunk_size: int,
               fingerprint: str, method: str | None = None) -> "ResultStore":
        """Create a store for ``len(names)`` configurations (refuses an existing file);
        ``method``, the sweep's flutter method, is kept as an attribute."""
        path = os.fspath(path)
        if os.path.exists(path):
            raise InputError(f"out: {path} exists; resume it or choose another folder")
        if int(chunk_size) != chunk_size or chunk_size < 1:
            raise InputError(f"chunk_size: expected a positive integer, got {chunk_size!r}")
        n, n_c = len(names), len(conditions)
        f = h5py.File(path, "w")
        width = max(len(s) for s in names)
        _early(f, "name", (n,), f"S{width}")
        f["name"][:] = np.array([s.encode("ascii") for s in names])
        _early(f, "indices", indices.shape, np.int64)
        f["indices"][:] = indices
        for q in quantities:
            _early(f, q, (n, n_c), np.float64)
        for q in CURVES:
            _early(f, q, (n, n_c, n_points, n_modes), np.float64)
        _early(f, "chunk_done", (-(-n // int(chunk_size)),), np.uint8)
        f.attrs.update(chunk_size=int(chunk_size), fingerprint=fingerprint, version=VERSION,
                       conditions=json.dumps(list(conditions)), stations=json.dumps(list(stations)),
                       quantities=json.dumps(list(quantities)))
        if method is not None:
            f.attrs["method"] = method
        f.flush()
        return cls(path, f)

    @classmethod
    def open(cls, path: str | os.PathLike, fingerprint: str | None = None,
             chunk_size: int | None = None, method: str | None = None) -> "ResultStore":
        """Open an existing store for resuming; checks it belongs to the same sweep (the
        flutter ``method`` first, for a message that names it, then the fingerprint)."""
        path = os.fspath(path)
        try:
            f = h5py.File(path, "r+")
        except (OSError, FileNotFoundError) as exc:
            raise InputError(f"resume: cannot open the result store {path} ({exc})") from None
        if f.attrs.get("version") != VERSION:
            f.close()
            raise InputError(f"resume: {path} is not a version-{VERSION} sweep store")
        stored = f.attrs.get("method")
        if method is not None and stored is not None and stored != method:
            f.close()
            raise InputError(f"sweep_method: {path} was written by a {stored!r} sweep, not "
                             f"{method!r}; resume it with --sweep-method {stored}")
        if fingerprint is not None and f.attrs["fingerprint"] != fingerprint:
            f.close()
            raise InputError(f"resume: {path} was written by a sweep with other inputs "
                             "(model, catalog, conditions or options differ)")
        if chunk_size is not None and int(f.attrs["chunk_size"]) != int(chunk_size):
            stored = int(f.attrs["chunk_size"])
            f.close()
            raise InputError(f"chunk_size: the store was written in chunks of {stored}, "
                             f"not {chunk_size}; resume with --chunk {stored}")
        return cls(path, f)

    def close(self) -> None:
        self.file.close()

    def __enter__(self) -> "ResultStore":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # ------------------------------------------------------------------ chunks
    @property
    def chunk_size(self) -> int:
        return int(self.file.attrs["chunk_size"])

    @property
    def n_configurations(self) -> int:
        return self.file["name"].shape[0]

    @property
    def n_chunks(self) -> int:
        return self.file["chunk_done"].shape[0]

    def rows(self, chunk: int) -> slice:
        c = self.chunk_size
        return slice(chunk * c, min((chunk + 1) * c, self.n_configurations))

    def missing_chunks(self) -> list[int]:
        return [int(i) for i in np.nonzero(self.file["chunk_done"][:] == 0)[0]]

    def write_chunk(self, chunk: int, results: Mapping[str, np.ndarray]) -> None:
        """Write one chunk's rows (arrays with the chunk's padded length on axis 0), flush,
        then flag the chunk done and flush again (module doc)."""
        rows = self.rows(chunk)
        n = rows.stop - rows.start
        for q in json.loads(self.file.attrs["quantities"]) + list(CURVES):
            self.file[q][rows] = np.asarray(results[q], dtype=np.float64)[:n]
        self.file.flush()
        self.file["chunk_done"][chunk] = 1
        self.file.flush()

    def read(self) -> dict[str, np.ndarray]:
        """Every dataset as an array (names decoded) plus the attributes ``conditions`` and
        ``stations`` (decoded JSON)."""
        out = {k: self.file[k][()] for k in self.file}
        out["name"] = np.array([s.decode("ascii") for s in out["name"]])
        out["conditions"] = json.loads(self.file.attrs["conditions"])
        out["stations"] = json.loads(self.file.attrs["stations"])
        out["chunk_size"] = self.chunk_size
        out["method"] = self.file.attrs.get("method")
        return out
