"""The map store under kills, damage and concurrent writers (shearopt.maps.store): the
final map is bit-identical to an uninterrupted run, or the run stops with a message
naming the damaged file."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import shearopt.maps.grid as grid
from shearopt import ArmParams
from shearopt.maps import StoreError, stability_map
from shearopt.maps.store import MapStore

AXES = dict(
    k=np.linspace(-0.5, 3.0, 6), k1=np.array([0.0, 10.0, 79.2, 300.0]), k2=np.array([0.0, 0.5])
)
KW = dict(n_modes=6, chunk_size=5, progress=False, executor="serial", **AXES)
VARS = ("rate", "decay_rate", "stable", "converged", "zeta_min", "omega_least", "reason")


@pytest.fixture(scope="module")
def fresh():
    return stability_map(ArmParams.paper(), **KW)


def _same(a, b):
    for v in VARS:
        np.testing.assert_array_equal(a[v].values, b[v].values)


def _chunk_files(store: Path, var: str) -> list[Path]:
    return sorted(p for p in (store / var / "c").rglob("*") if p.is_file())


class _Counter:
    def __init__(self, real):
        self.real, self.calls = real, 0

    def __call__(self, cfg, gains):
        self.calls += 1
        return self.real(cfg, gains)


@pytest.mark.slow
def test_interrupted_sweep_resumes_bit_identical(tmp_path, fresh, monkeypatch):
    store = tmp_path / "sweep.zarr"
    real = grid.compute_chunk
    calls = {"n": 0}

    def dies_on_fifth(cfg, gains):
        calls["n"] += 1
        if calls["n"] == 5:
            raise KeyboardInterrupt  # Ctrl-C during chunk 5
        return real(cfg, gains)

    monkeypatch.setattr(grid, "compute_chunk", dies_on_fifth)
    with pytest.raises(KeyboardInterrupt):
        stability_map(ArmParams.paper(), store=store, **KW)
    counter = _Counter(real)
    monkeypatch.setattr(grid, "compute_chunk", counter)
    resumed = stability_map(ArmParams.paper(), store=store, **KW)
    n_chunks = len(_chunk_files(store, "rate"))  # one file per chunk
    assert counter.calls == n_chunks - 4  # only the missing chunks ran
    _same(resumed, fresh)
    again = _Counter(real)
    monkeypatch.setattr(grid, "compute_chunk", again)
    stability_map(ArmParams.paper(), store=store, **KW)
    assert again.calls == 0


@pytest.mark.slow
def test_chunk_without_digest_is_recomputed(tmp_path, fresh, monkeypatch):
    """Death between a chunk's data (garbage here) and its digest: not trusted."""
    store = tmp_path / "s.zarr"
    real_write = MapStore.write
    calls = {"n": 0}

    def dying_write(self, i, data):
        calls["n"] += 1
        if calls["n"] == 3:
            reg = self.region(i)
            for name in self.names:
                self.arrays[name][reg] = np.zeros_like(np.asarray(self.arrays[name][reg])) + 7
            raise KeyboardInterrupt
        real_write(self, i, data)

    monkeypatch.setattr(MapStore, "write", dying_write)
    with pytest.raises(KeyboardInterrupt):
        stability_map(ArmParams.paper(), store=store, **KW)
    monkeypatch.setattr(MapStore, "write", real_write)
    _same(stability_map(ArmParams.paper(), store=store, **KW), fresh)


@pytest.mark.slow
@pytest.mark.parametrize("damage", ["delete", "flip", "truncate", "digest"])
def test_damaged_chunk_is_recomputed_and_reported(tmp_path, fresh, damage):
    store = tmp_path / "d.zarr"
    stability_map(ArmParams.paper(), store=store, **KW)
    if damage == "digest":
        target = sorted(p for p in (store / "shearopt" / "digest" / "c").rglob("*") if p.is_file())[
            2
        ]
    else:
        target = _chunk_files(store, "stable" if damage == "delete" else "rate")[2]
    if damage == "delete":
        target.unlink()
    elif damage == "flip":
        b = bytearray(target.read_bytes())
        b[len(b) // 2] ^= 0xFF
        target.write_bytes(bytes(b))
    else:
        target.write_bytes(target.read_bytes()[: max(1, target.stat().st_size // 2)])
    counter = _Counter(grid.compute_chunk)
    orig = grid.compute_chunk
    grid.compute_chunk = counter
    try:
        again = stability_map(ArmParams.paper(), store=store, **KW)
    finally:
        grid.compute_chunk = orig
    assert counter.calls == 1
    _same(again, fresh)
    repairs = json.loads(again.attrs["store_repairs"])
    if damage != "digest":  # an unreadable digest is "not done", not damage of the data
        assert len(repairs) == 1 and "chunk" in repairs[0]


@pytest.mark.slow
def test_damaged_metadata_names_the_store(tmp_path):
    store = tmp_path / "m.zarr"
    stability_map(ArmParams.paper(), store=store, **KW)
    meta = store / "zarr.json"
    meta.write_text(meta.read_text()[:20])
    with pytest.raises(StoreError, match=str(store)):
        stability_map(ArmParams.paper(), store=store, **KW)


@pytest.mark.slow
def test_kill_during_creation_leaves_nothing_half_made(tmp_path, fresh, monkeypatch):
    store = tmp_path / "c.zarr"
    real_rename = os.rename

    def killed(src, dst):
        raise KeyboardInterrupt  # the process dies before the store is renamed into place

    monkeypatch.setattr(os, "rename", killed)
    with pytest.raises(KeyboardInterrupt):
        stability_map(ArmParams.paper(), store=store, **KW)
    monkeypatch.setattr(os, "rename", real_rename)
    assert not store.exists()
    # a stale temporary directory of a dead process is cleaned away on the next run
    stale = tmp_path / ".c.zarr.creating-999999-deadbeef"
    stale.mkdir()
    _same(stability_map(ArmParams.paper(), store=store, **KW), fresh)
    assert not stale.exists()


@pytest.mark.slow
def test_store_refuses_other_inputs(tmp_path):
    store = tmp_path / "s.zarr"
    stability_map(ArmParams.paper(), store=store, **KW)
    with pytest.raises(ValueError, match="different sweep"):
        stability_map(ArmParams.paper(), store=store, **{**KW, "n_modes": 5})


@pytest.mark.slow
def test_netcdf_store(tmp_path, fresh):
    import xarray as xr

    path = tmp_path / "m.nc"
    ds = stability_map(ArmParams.paper(), store=path, **KW)
    back = xr.load_dataset(path)
    _same(back, ds)
    _same(ds, fresh)


@pytest.mark.slow
def test_store_is_an_xarray_dataset(tmp_path, fresh):
    import xarray as xr

    store = tmp_path / "x.zarr"
    stability_map(ArmParams.paper(), store=store, **KW)
    _same(xr.open_zarr(store, consolidated=False).load(), fresh)


_WRITER = textwrap.dedent(
    """
    import sys, os, numpy as np
    import shearopt.maps.grid as grid
    from shearopt import ArmParams
    from shearopt.maps import stability_map
    log = sys.argv[2]
    real = grid.compute_chunk
    def logged(cfg, gains):
        with open(log, "a") as f:
            f.write(f"{gains[0, 0]!r},{gains[0, 1]!r},{gains[0, 2]!r},{len(gains)}\\n")
        return real(cfg, gains)
    grid.compute_chunk = logged
    if __name__ == "__main__":
        ds = stability_map(ArmParams.paper(), k=np.linspace(-0.5, 3, 12), k1=np.linspace(0, 300, 10),
                           k2=[0.0, 0.5], n_modes=6, chunk_size=5, progress=False,
                           executor="serial", store=sys.argv[1])
        print(float(np.nansum(ds.decay_rate.values)))
    """
)


@pytest.mark.slow
def test_two_writers_on_one_new_store(tmp_path):
    """Two processes started together on a new store: neither crashes, no chunk is
    computed twice, and both return the same map."""
    script = tmp_path / "writer.py"
    script.write_text(_WRITER)
    store = tmp_path / "shared.zarr"
    logs = [tmp_path / "a.log", tmp_path / "b.log"]
    procs = [
        subprocess.Popen(
            [sys.executable, str(script), str(store), str(log)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for log in logs
    ]
    outs = [p.communicate(timeout=120) for p in procs]
    for p, (_out, err) in zip(procs, outs):
        assert p.returncode == 0, err
    assert outs[0][0] == outs[1][0]
    lines = [ln for log in logs if log.exists() for ln in log.read_text().splitlines()]
    assert len(lines) == len(set(lines))  # no chunk computed twice
    n_chunks = len(_chunk_files(store, "rate"))
    assert len(lines) == n_chunks
