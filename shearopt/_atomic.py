"""Atomic file writes: a reader sees the old file or the new one, never a half-written one.

The failure this prevents: two runs writing the same output (four ``shearopt map``
runs sharing one ``--out``, a study run twice at once, a kill during a write) leave
a file that is neither run's result (netCDF/HDF5 and PNG writers write in place, in
pieces), while every run exits 0.

Every write goes to a temporary sibling with a name unique to the writer
(``.<name>.<pid>-<random>.tmp<suffix>``, same directory, so the rename never crosses
a file system; same suffix, so writers that infer the format from it, such as
matplotlib's ``savefig``, still do), is flushed to disk (``fsync``), and is then
``os.replace``'d onto the target, which is atomic on POSIX. Of concurrent writers
the last rename wins, whole. On any exception the temporary file is removed and
the target is untouched. A process killed with SIGKILL mid-write leaves only its
hidden temporary file, never a damaged target.
"""

from __future__ import annotations

import contextlib
import os
import uuid
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_path", "atomic_write_bytes", "atomic_write_text"]


def _fsync_path(path: Path) -> None:
    """fsync a file (or a directory's entry table); a file system that cannot is skipped."""
    try:
        fd = os.open(str(path), os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:  # e.g. a directory on a file system without directory fsync
        pass
    finally:
        os.close(fd)


def _temporary_sibling(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:12]}.tmp{path.suffix}")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], fsync: bool = True) -> Iterator[Path]:
    """A temporary sibling path to write; renamed onto ``path`` when the block succeeds.

    Parameters
    ----------
    path : path
        The target file. Its directory must exist.
    fsync : bool
        Flush the written file and the directory to disk before and after the rename. [-]

    Yields
    ------
    Path
        Where to write (it does not exist yet; same directory and suffix as ``path``).
        If the block raises, or leaves nothing there, the target is untouched.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(d / "a.txt") as tmp:
    ...     _ = tmp.write_text("done")
    >>> (d / "a.txt").read_text(), sorted(p.name for p in d.iterdir())
    ('done', ['a.txt'])
    """
    target = Path(path)
    if not target.parent.is_dir():
        raise FileNotFoundError(f"directory of {str(target)!r} does not exist")
    tmp = _temporary_sibling(target)
    try:
        yield tmp
        if not tmp.exists():
            raise FileNotFoundError(f"nothing was written to the temporary file {tmp}")
        if fsync:
            _fsync_path(tmp)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    if fsync:
        _fsync_path(target.parent)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes, fsync: bool = True) -> None:
    """Write ``data`` to ``path`` atomically (see the module docstring)."""
    with atomic_path(path, fsync=fsync) as tmp, open(tmp, "xb") as f:
        f.write(data)


def atomic_write_text(
    path: str | os.PathLike[str], text: str, encoding: str = "utf-8", fsync: bool = True
) -> None:
    """Write ``text`` to ``path`` atomically (see the module docstring), in ``encoding``."""
    atomic_write_bytes(path, text.encode(encoding), fsync=fsync)
