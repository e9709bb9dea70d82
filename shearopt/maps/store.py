"""A resumable, verifiable store for a map: a zarr group in xarray's layout.

Layout: the map's variables as zarr arrays with the map's dimensions (so
``xarray.open_zarr(path)`` reads it), chunked exactly as the sweep computes
(one map chunk = one zarr chunk of every variable), plus a subgroup
``shearopt/`` holding, per chunk, the sha256 digest of the bytes written and the
sweep's identity (hash of every input and the store version).

Integrity, as a user would hit it:

* **Write order**: a chunk's data first, its digest last. A chunk without a digest,
  or whose data no longer hashes to it (a deleted, truncated or altered chunk file
  of any variable), is computed again on the next run, and the run says which
  chunks and why (``repairs``). A digest array that cannot be read counts as "not
  done" for that chunk. Top-level metadata that cannot be read stops the run with
  a message naming the file.
* **Creation is atomic**: the empty store is built in a temporary directory next
  to the target and renamed into place, so a kill during creation leaves no
  half-made store (only a stale temporary directory, removed by the next run).
* **Concurrent writers**: before computing a chunk a writer takes an exclusive,
  non-blocking ``flock`` on ``shearopt/claims/<chunk>`` and re-checks its digest;
  the kernel drops the lock when the holder dies, so a killed writer's chunks are
  taken over. Two writers never compute the same chunk and never crash on each
  other; a writer that finds a chunk held waits for its digest.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import logging
import os
import shutil
import time
import uuid
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["MapStore", "store_paths", "StoreError"]

log = logging.getLogger("shearopt")

#: version of the store layout (part of the sweep identity)
STORE_VERSION = "2"


class StoreError(ValueError):
    """A store that cannot be used (damaged metadata, another sweep, bad path)."""


def store_paths(path: str | os.PathLike[str]) -> tuple[Path, Path | None]:
    """(zarr directory, netCDF file or None) for a user's ``store`` argument."""
    p = Path(path)
    if p.suffix == ".zarr":
        return p, None
    if p.suffix == ".nc":
        return Path(str(p) + ".parts.zarr"), p
    raise StoreError(
        f"store must end in '.zarr' (a zarr directory) or '.nc' (netCDF, written when the "
        f"map is complete), got {str(path)!r}"
    )


def _digest(data: dict[str, NDArray[Any]], names: list[str]) -> NDArray[Any]:
    h = hashlib.sha256()
    for name in names:
        arr = np.ascontiguousarray(data[name])
        h.update(name.encode())
        h.update(arr.dtype.str.encode())
        h.update(arr.tobytes())
    return np.frombuffer(h.digest(), dtype=np.uint8)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class MapStore:
    """The zarr store of one sweep (see the module docstring).

    Parameters
    ----------
    path : path
        The zarr directory.
    key : str
        Identity of the sweep (hash of its inputs).
    coords : dict
        Dimension name -> coordinate values, in dimension order.
    variables : dict
        name -> (dtype, fill value).
    chunks : tuple
        Chunk shape along the dimensions.
    attrs : dict
        Dataset attributes (JSON-serialisable).
    """

    def __init__(
        self,
        path: Path,
        key: str,
        coords: dict[str, NDArray[Any]],
        variables: dict[str, tuple[str, Any]],
        chunks: tuple[int, ...],
        attrs: dict[str, Any],
        units: dict[str, str],
    ) -> None:
        self.path = Path(path)
        self.key = key
        self.dims = list(coords)
        self.names = list(variables)
        self.chunks = chunks
        self.shape = tuple(len(v) for v in coords.values())
        self.grid = tuple(-(-s // c) for s, c in zip(self.shape, chunks))
        self.n_chunks = int(np.prod(self.grid))
        self.repairs: list[dict[str, Any]] = []
        self._locks: dict[int, int] = {}
        if not self.path.exists():
            self._create(coords, variables, attrs, units)
        self._open()

    # -- creation ---------------------------------------------------------------------
    def _create(
        self,
        coords: dict[str, NDArray[Any]],
        variables: dict[str, tuple[str, Any]],
        attrs: dict[str, Any],
        units: dict[str, str],
    ) -> None:
        import zarr

        parent = self.path.parent
        parent.mkdir(parents=True, exist_ok=True)
        for stale in parent.glob(f".{self.path.name}.creating-*"):
            try:
                pid = int(stale.name.rsplit("-", 2)[-2])
            except (ValueError, IndexError):
                continue
            if not _pid_alive(pid):
                shutil.rmtree(stale, ignore_errors=True)
        tmp = parent / f".{self.path.name}.creating-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        g = zarr.open_group(str(tmp), mode="w")
        for dim, values in coords.items():
            arr = g.create_array(dim, shape=(len(values),), dtype="f8", dimension_names=[dim])
            arr[:] = np.asarray(values, dtype=float)
            arr.attrs["units"] = units.get(dim, "")
        for name, (dtype, fill) in variables.items():
            arr = g.create_array(
                name,
                shape=self.shape,
                chunks=self.chunks,
                dtype=dtype,
                fill_value=fill,
                dimension_names=self.dims,
            )
            arr.attrs["units"] = units.get(name, "")
        sub = g.create_group("shearopt")
        sub.create_array(
            "digest", shape=(self.n_chunks, 32), chunks=(1, 32), dtype="u1", fill_value=0
        )
        sub.attrs["key"] = self.key
        sub.attrs["version"] = STORE_VERSION
        sub.attrs["chunks"] = list(self.chunks)
        g.attrs.update(attrs)
        (tmp / "shearopt" / "claims").mkdir()
        try:
            os.rename(tmp, self.path)  # atomic: the store appears complete or not at all
        except OSError:
            shutil.rmtree(tmp, ignore_errors=True)  # another writer created it first
            if not self.path.exists():
                raise

    def _open(self) -> None:
        import zarr

        try:
            self.group = zarr.open_group(str(self.path), mode="r+")
            meta = self.group["shearopt"]
            key = meta.attrs.get("key")
            chunks = tuple(meta.attrs.get("chunks", ()))  # type: ignore[arg-type]
            self.arrays: dict[str, Any] = {n: self.group[n] for n in self.names}
            self.digests: Any = meta["digest"]  # type: ignore[index]
        except (KeyError, ValueError, OSError, json.JSONDecodeError) as exc:
            raise StoreError(
                f"store {self.path} is damaged or not a shearopt map store ({exc.__class__.__name__}"
                f": {exc}); its metadata (zarr.json files) cannot be read: remove it or use a "
                "new path"
            ) from None
        if key != self.key or chunks != tuple(self.chunks):
            raise StoreError(
                f"store {self.path} holds a different sweep (inputs differ); use a new path"
            )
        (self.path / "shearopt" / "claims").mkdir(exist_ok=True)

    # -- chunks -----------------------------------------------------------------------
    def region(self, i: int) -> tuple[slice, ...]:
        idx = np.unravel_index(i, self.grid)
        return tuple(
            slice(int(j) * c, min((int(j) + 1) * c, s))
            for j, c, s in zip(idx, self.chunks, self.shape)
        )

    def _read_digest(self, i: int) -> NDArray[Any] | None:
        try:
            d = np.asarray(self.digests[i])
        except Exception:  # noqa: BLE001 - a damaged digest chunk means "not done"
            return None
        return None if not d.any() else d

    def read_chunk(self, i: int) -> dict[str, NDArray[Any]] | None:
        reg = self.region(i)
        try:
            return {n: np.asarray(self.arrays[n][reg]) for n in self.names}
        except Exception:  # noqa: BLE001 - corrupted chunk files: recompute
            return None

    def verify(self, i: int) -> tuple[bool, str]:
        """(done and intact, reason if not)."""
        d = self._read_digest(i)
        if d is None:
            return False, "not computed"
        data = self.read_chunk(i)
        if data is None:
            return False, "a chunk file of its data cannot be read"
        if not np.array_equal(_digest(data, self.names), d):
            return False, "its data does not match the digest written with it"
        return True, ""

    def scan(self) -> NDArray[Any]:
        """Done-and-intact flag of every chunk; damaged ones are logged in ``repairs``."""
        done = np.zeros(self.n_chunks, dtype=bool)
        for i in range(self.n_chunks):
            ok, why = self.verify(i)
            done[i] = ok
            if not ok and why != "not computed":
                self.repairs.append({"chunk": i, "region": str(self.region(i)), "reason": why})
                log.warning("store %s: chunk %d will be recomputed: %s", self.path, i, why)
        return done

    def write(self, i: int, data: dict[str, NDArray[Any]]) -> None:
        reg = self.region(i)
        shape = tuple(r.stop - r.start for r in reg)
        data = {n: np.asarray(data[n]).reshape(shape) for n in self.names}
        for n in self.names:
            self.arrays[n][reg] = data[n]
        self.digests[i] = _digest(data, self.names)  # last: the chunk counts as done

    # -- claims (one writer per chunk) ------------------------------------------------
    def claim(self, i: int) -> bool:
        """Take the exclusive lock of chunk i without waiting; False if held elsewhere."""
        if i in self._locks:
            return True
        path = self.path / "shearopt" / "claims" / str(i)
        fd = os.open(str(path), os.O_CREAT | os.O_RDWR, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            return False
        self._locks[i] = fd
        return True

    def release(self, i: int) -> None:
        fd = self._locks.pop(i, None)
        if fd is not None:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)

    def release_all(self) -> None:
        for i in list(self._locks):
            self.release(i)

    def wait_for(self, pending: set[int], poll: float = 0.2) -> None:
        """Wait until every chunk in ``pending`` (held by other writers) has a digest, or
        its holder died (then it is returned to the caller unclaimed, in ``pending``)."""
        while pending:
            for i in list(pending):
                if self._read_digest(i) is not None:
                    pending.discard(i)
                elif self.claim(i):  # the holder died: ours now
                    self.release(i)
                    return
            if pending:
                time.sleep(poll)
