"""A resumable, verifiable store for a map: a zarr group in xarray's layout.

Layout: the map's variables as zarr arrays with the map's dimensions (so
``xarray.open_zarr(path)`` reads it), chunked exactly as the sweep computes
(one map chunk = one zarr chunk of every variable), plus a subgroup
``shearopt/`` holding, per chunk, the sha256 digest of the bytes written and the
sweep's identity (hash of every input, the store layout version, the chunk shape).

Integrity, as a user would hit it:

* **Write order**: a chunk's data first, its digest last. A chunk without a digest,
  or whose data no longer hashes to it (a deleted, truncated or altered chunk file
  of any variable), is computed again on the next run, and the run says which
  chunks and why (``repairs``). A digest array that cannot be read counts as "not
  done" for that chunk.
* **Everything else is checked on every open** (a resume, and the read of a finished
  store): the coordinates, the dataset attributes, each array's metadata (dtype,
  shape, chunks, fill value, dimension names, attributes) are functions of the
  sweep's inputs, and the store's identity is a hash of those inputs, so each is
  compared with what the inputs give, value for value (a stronger check than a
  digest written beside it, which an edit could rewrite too). What differs is
  repaired from the inputs and reported in ``repairs`` with the file it concerns:
  a coordinate array is rewritten; the dataset's or an array's attributes are
  rewritten (an added ``scale_factor`` or ``_FillValue`` would make xarray return
  other numbers); a variable whose dtype, shape, chunks, fill value or dimension
  names differ is recreated and all chunks are computed again, once. Metadata that
  cannot be read at the top (``zarr.json``, ``shearopt/zarr.json``), an identity
  of another sweep or another layout version stop the run with a message naming
  the file. Nothing edited in a store is returned as it is.
* **Creation is atomic**: the empty store is built in a temporary directory next
  to the target and renamed into place, so a kill during creation leaves no
  half-made store (only a stale temporary directory, removed by the next run).
* **Concurrent writers**: before computing a chunk a writer takes an exclusive,
  non-blocking ``flock`` on ``shearopt/claims/<chunk>`` and re-checks its digest;
  the kernel drops the lock when the holder dies, so a killed writer's chunks are
  taken over. Two writers never compute the same chunk and never crash on each
  other; a writer that finds a chunk held waits for its digest. The checks and
  repairs of an open run under an exclusive lock on ``shearopt/claims/.meta``, so
  two writers opening a damaged store repair it once.

Layout version 2 (0.2.0 onwards) is unchanged by these checks; a store written
before them is opened and checked the same way.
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


def _short(value: Any, width: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= width else text[: width - 3] + "..."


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
        self.chunks = tuple(int(c) for c in chunks)
        self.shape = tuple(len(v) for v in coords.values())
        self.grid = tuple(-(-s // c) for s, c in zip(self.shape, self.chunks))
        self.n_chunks = int(np.prod(self.grid))
        self.coords = {d: np.asarray(v, dtype=float) for d, v in coords.items()}
        self.variables = dict(variables)
        # what the store's attributes read back as (JSON round trip)
        self.attrs: dict[str, Any] = json.loads(json.dumps(attrs))
        self.units = {n: units.get(n, "") for n in [*self.dims, *self.names]}
        self.repairs: list[dict[str, Any]] = []
        self._locks: dict[int, int] = {}
        if not self.path.exists():
            self._create()
        self._open()

    # -- creation ---------------------------------------------------------------------
    def _create_coord(self, g: Any, dim: str) -> None:
        arr = g.create_array(dim, shape=(len(self.coords[dim]),), dtype="f8", dimension_names=[dim])
        arr[:] = self.coords[dim]
        arr.attrs["units"] = self.units[dim]

    def _create_variable(self, g: Any, name: str) -> None:
        dtype, fill = self.variables[name]
        arr = g.create_array(
            name,
            shape=self.shape,
            chunks=self.chunks,
            dtype=dtype,
            fill_value=fill,
            dimension_names=self.dims,
        )
        arr.attrs["units"] = self.units[name]

    def _create_digest(self, sub: Any) -> None:
        sub.create_array(
            "digest", shape=(self.n_chunks, 32), chunks=(1, 32), dtype="u1", fill_value=0
        )

    def _create(self) -> None:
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
        for dim in self.dims:
            self._create_coord(g, dim)
        for name in self.names:
            self._create_variable(g, name)
        sub = g.create_group("shearopt")
        self._create_digest(sub)
        sub.attrs["key"] = self.key
        sub.attrs["version"] = STORE_VERSION
        sub.attrs["chunks"] = list(self.chunks)
        g.attrs.update(self.attrs)
        (tmp / "shearopt" / "claims").mkdir()
        try:
            os.rename(tmp, self.path)  # atomic: the store appears complete or not at all
        except OSError:
            shutil.rmtree(tmp, ignore_errors=True)  # another writer created it first
            if not self.path.exists():
                raise

    # -- opening: identity, then every piece of metadata against the inputs -----------
    def _open(self) -> None:
        import zarr

        top, ident = self.path / "zarr.json", self.path / "shearopt" / "zarr.json"
        try:
            self.group = zarr.open_group(str(self.path), mode="r+")
        except (KeyError, ValueError, OSError, TypeError) as exc:
            raise self._unreadable(top, exc) from None
        try:
            meta = self.group["shearopt"]
            key = meta.attrs.get("key")
            version = meta.attrs.get("version")
            chunks = tuple(meta.attrs.get("chunks", ()))  # type: ignore[arg-type]
        except (KeyError, ValueError, OSError, TypeError) as exc:
            raise self._unreadable(ident, exc) from None
        if version != STORE_VERSION:
            raise StoreError(
                f"store {self.path}: {ident} says store layout version {version!r}, this "
                f"shearopt reads version {STORE_VERSION!r}; remove the store or use a new path"
            )
        if key != self.key or chunks != self.chunks:
            raise StoreError(
                f"store {self.path} holds a different sweep (the identity in {ident} is not "
                "the hash of this call's inputs); use a new path"
            )
        claims = self.path / "shearopt" / "claims"
        claims.mkdir(exist_ok=True)
        fd = os.open(str(claims / ".meta"), os.O_CREAT | os.O_RDWR, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)  # one writer checks and repairs at a time
            self._check_and_repair()
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
        self.arrays: dict[str, Any] = {n: self.group[n] for n in self.names}
        self.digests: Any = self.group["shearopt"]["digest"]  # type: ignore[index]

    def _unreadable(self, file: Path, exc: BaseException) -> StoreError:
        return StoreError(
            f"store {self.path} is damaged or not a shearopt map store: its metadata {file} "
            f"cannot be read ({exc.__class__.__name__}: {exc}); remove the store or use a "
            "new path"
        )

    def _repaired(self, node: str, reason: str) -> None:
        file = str(self.path / node)
        self.repairs.append({"file": file, "reason": reason})
        log.warning("store %s: repaired %s: %s", self.path, file, reason)

    def _node(self, name: str) -> Any:
        import zarr

        node = self.group[name]
        if not isinstance(node, zarr.Array):
            raise TypeError(f"{name} is a group, not an array")
        return node

    def _structure_problem(
        self,
        arr: Any,
        shape: tuple[int, ...],
        dtype: Any,
        dims: list[str] | None,
        chunks: tuple[int, ...] | None = None,
        fill: Any = None,
    ) -> str | None:
        want = np.dtype(dtype)
        if arr.dtype != want:
            return f"dtype {arr.dtype}, the sweep writes {want}"
        if tuple(arr.shape) != shape:
            return f"shape {tuple(arr.shape)}, the sweep's is {shape}"
        if chunks is not None and tuple(arr.chunks) != chunks:
            return f"chunks {tuple(arr.chunks)}, the sweep's are {chunks}"
        if dims is not None and list(arr.metadata.dimension_names or ()) != dims:
            return f"dimension names {arr.metadata.dimension_names}, the sweep's are {dims}"
        if fill is not None:
            have, fill_ = np.asarray(arr.fill_value), np.asarray(fill, dtype=want)
            same = np.array_equal(have, fill_, equal_nan=want.kind in "fc")
            if not same:
                return f"fill value {have!r}, the sweep's is {fill_!r}"
        return None

    def _attrs_problem(self, have: dict[str, Any], want: dict[str, Any]) -> str | None:
        diff = sorted(set(have) ^ set(want)) + sorted(
            n for n in set(have) & set(want) if have[n] != want[n]
        )
        if not diff:
            return None
        return "attributes differ from the sweep's: " + ", ".join(
            f"{n}={_short(have.get(n, '<missing>'))} (the sweep's: {_short(want.get(n, '<none>'))})"
            for n in diff
        )

    def _check_and_repair(self) -> None:
        """Compare identity, coordinates, attributes and array metadata with the inputs;
        repair what differs (module docstring)."""
        sub = self.group["shearopt"]
        recompute_all = False
        # the digest array
        try:
            problem = self._structure_problem(
                self._node("shearopt/digest"), (self.n_chunks, 32), "u1", None, (1, 32), 0
            )
        except Exception as exc:  # noqa: BLE001 - any unreadable metadata is repaired
            problem = f"cannot be read ({exc.__class__.__name__}: {exc})"
        if problem is not None:
            shutil.rmtree(self.path / "shearopt" / "digest", ignore_errors=True)
            self._create_digest(sub)
            self._repaired(
                "shearopt/digest", f"{problem}; recreated, every chunk is computed again"
            )
        # coordinates: rewritten from the sweep's axes
        for dim in self.dims:
            want = self.coords[dim]
            try:
                arr = self._node(dim)
                problem = self._structure_problem(arr, want.shape, "f8", [dim])
                if problem is None:
                    problem = self._attrs_problem(dict(arr.attrs), {"units": self.units[dim]})
                if problem is None and not np.array_equal(np.asarray(arr[:]), want):
                    problem = "its values are not the sweep's axis"
            except Exception as exc:  # noqa: BLE001 - unreadable metadata or chunk
                problem = f"cannot be read ({exc.__class__.__name__}: {exc})"
            if problem is not None:
                shutil.rmtree(self.path / dim, ignore_errors=True)
                self._create_coord(self.group, dim)
                self._repaired(dim, f"coordinate {dim}: {problem}; rewritten from the inputs")
        # variables: recreated (and every chunk computed again) if their layout differs
        for name in self.names:
            dtype, fill = self.variables[name]
            try:
                arr = self._node(name)
                problem = self._structure_problem(
                    arr, self.shape, dtype, self.dims, self.chunks, fill
                )
            except Exception as exc:  # noqa: BLE001 - unreadable metadata
                arr, problem = None, f"cannot be read ({exc.__class__.__name__}: {exc})"
            if problem is not None:
                shutil.rmtree(self.path / name, ignore_errors=True)
                self._create_variable(self.group, name)
                recompute_all = True
                self._repaired(
                    name, f"variable {name}: {problem}; recreated, every chunk is computed again"
                )
                continue
            problem = self._attrs_problem(dict(arr.attrs), {"units": self.units[name]})
            if problem is not None:
                arr.attrs.put({"units": self.units[name]})
                self._repaired(name, f"variable {name}: {problem}; rewritten")
        if recompute_all:
            shutil.rmtree(self.path / "shearopt" / "digest", ignore_errors=True)
            self._create_digest(sub)
        # the dataset's attributes
        problem = self._attrs_problem(dict(self.group.attrs), self.attrs)
        if problem is not None:
            self.group.attrs.put(self.attrs)
            self._repaired("zarr.json", f"{problem}; rewritten from the inputs")

    def confirm(self, ds: Any) -> None:
        """Refuse a dataset read from this store whose coordinates, dtypes or attributes
        are not the sweep's (the store changed after it was checked)."""
        for dim, want in self.coords.items():
            if not np.array_equal(np.asarray(ds[dim].values), want):
                raise StoreError(
                    f"store {self.path}: coordinate {dim} ({self.path / dim}) changed while "
                    "the map was read; run again"
                )
        for name, (dtype, _) in self.variables.items():
            if ds[name].dtype != np.dtype(dtype):
                raise StoreError(
                    f"store {self.path}: variable {name} ({self.path / name}) was read as "
                    f"{ds[name].dtype}, not {np.dtype(dtype)}; run again"
                )
        have = {k_: v for k_, v in ds.attrs.items() if k_ != "store_repairs"}
        problem = self._attrs_problem(have, self.attrs)
        if problem is not None:
            raise StoreError(
                f"store {self.path}: {self.path / 'zarr.json'} changed while the map was read "
                f"({problem}); run again"
            )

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
