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


# -- coordinates, attributes and array metadata: checked against the inputs on open ------


@pytest.fixture(scope="module")
def base_store(tmp_path_factory):
    store = tmp_path_factory.mktemp("base") / "base.zarr"
    stability_map(ArmParams.paper(), store=store, **KW)
    return store


def _copy(base: Path, tmp_path: Path) -> Path:
    import shutil

    store = tmp_path / "s.zarr"
    shutil.copytree(base, store)
    return store


def _edit_json(file: Path, edit) -> None:
    meta = json.loads(file.read_text())
    edit(meta)
    file.write_text(json.dumps(meta))


def _resume(store: Path, monkeypatch):
    counter = _Counter(grid.compute_chunk)
    monkeypatch.setattr(grid, "compute_chunk", counter)
    ds = stability_map(ArmParams.paper(), store=store, **KW)
    return ds, counter.calls


def _assert_true_map(ds, fresh):
    """Axes and attributes as the call's inputs give them (not as read from any store)."""
    for dim in ("k", "k1", "k2"):
        np.testing.assert_array_equal(ds[dim].values, AXES[dim])
        assert ds[dim].dtype == np.float64
    assert ds.attrs["n_modes"] == KW["n_modes"]
    assert ds.attrs["check_modes"] == 2 * KW["n_modes"]
    assert json.loads(ds.attrs["params"]) == ArmParams.paper().to_dict()
    for v in VARS:
        assert ds[v].dtype == fresh[v].dtype
        assert ds[v].attrs.get("units") == grid.UNITS[v]
    _same(ds, fresh)


def _coordinate_chunk(store: Path, dim: str) -> Path:
    (file,) = [p for p in (store / dim / "c").rglob("*") if p.is_file()]
    return file


def _double_k(store: Path) -> None:
    import zarr

    k = zarr.open_group(str(store), mode="r+")["k"]
    k[:] = 2 * np.asarray(k[:])


def _flip_coordinate_byte(store: Path) -> None:
    file = _coordinate_chunk(store, "k")
    b = bytearray(file.read_bytes())
    b[len(b) // 2] ^= 0xFF
    file.write_bytes(bytes(b))


def _delete_coordinate_chunk(store: Path) -> None:
    _coordinate_chunk(store, "k1").unlink()


def _coordinate_as_float32(store: Path) -> None:
    _edit_json(store / "k2" / "zarr.json", lambda m: m.update(data_type="float32"))


def _n_modes(store: Path) -> None:
    _edit_json(store / "zarr.json", lambda m: m["attributes"].update(n_modes=7))


def _params(store: Path) -> None:
    def edit(m):
        p = json.loads(m["attributes"]["params"])
        p["alpha"] = 2 * p["alpha"]
        m["attributes"]["params"] = json.dumps(p)

    _edit_json(store / "zarr.json", edit)


def _scale_factor(store: Path) -> None:  # xarray would multiply rate by 2 on read
    _edit_json(store / "rate" / "zarr.json", lambda m: m["attributes"].update(scale_factor=2.0))


@pytest.mark.parametrize(
    "damage, node",
    [
        (_double_k, "k"),
        (_flip_coordinate_byte, "k"),
        (_delete_coordinate_chunk, "k1"),
        (_coordinate_as_float32, "k2"),
        (_n_modes, "zarr.json"),
        (_params, "zarr.json"),
        (_scale_factor, "rate"),
    ],
    ids=["double k", "flip k byte", "delete k1 chunk", "k2 float32", "n_modes", "params", "scale"],
)
def test_damaged_coordinate_or_attribute_is_repaired(
    base_store, tmp_path, fresh, monkeypatch, damage, node
):
    """The review's probes: each returned the edited axis or attribute with exit 0.
    Now the store is rewritten from the sweep's inputs, the repair names the file, no
    chunk is computed again, and the next open finds nothing to repair."""
    store = _copy(base_store, tmp_path)
    damage(store)
    ds, calls = _resume(store, monkeypatch)
    _assert_true_map(ds, fresh)
    assert calls == 0
    repairs = json.loads(ds.attrs["store_repairs"])
    assert [r["file"] for r in repairs] == [str(store / node)]
    again, calls = _resume(store, monkeypatch)
    assert json.loads(again.attrs["store_repairs"]) == [] and calls == 0
    _assert_true_map(again, fresh)


@pytest.mark.parametrize("edit", ["float32", "dimension_names", "deleted"])
def test_edited_variable_layout_is_recreated_and_recomputed_once(
    base_store, tmp_path, fresh, monkeypatch, edit
):
    """A variable's dtype edited to float32 used to recompute every chunk on every resume
    and return float32; now the array is recreated as float64, every chunk is computed
    once, and the next resume computes nothing."""
    store = _copy(base_store, tmp_path)
    meta = store / "rate" / "zarr.json"
    if edit == "float32":
        _edit_json(meta, lambda m: m.update(data_type="float32"))
    elif edit == "dimension_names":
        _edit_json(meta, lambda m: m.update(dimension_names=["k1", "k", "k2"]))
    else:
        meta.unlink()
    n_chunks = len(_chunk_files(base_store, "rate"))
    ds, calls = _resume(store, monkeypatch)
    assert calls == n_chunks
    _assert_true_map(ds, fresh)
    assert [r["file"] for r in json.loads(ds.attrs["store_repairs"])] == [str(store / "rate")]
    again, calls = _resume(store, monkeypatch)
    assert calls == 0 and json.loads(again.attrs["store_repairs"]) == []
    _assert_true_map(again, fresh)


@pytest.mark.parametrize("field", ["version", "key"])
def test_edited_identity_is_refused_naming_the_file(base_store, tmp_path, field):
    store = _copy(base_store, tmp_path)
    ident = store / "shearopt" / "zarr.json"
    _edit_json(ident, lambda m: m["attributes"].update({field: "1"}))
    with pytest.raises(StoreError, match=str(ident)):
        stability_map(ArmParams.paper(), store=store, **KW)


def test_unreadable_identity_is_refused_naming_the_file(base_store, tmp_path):
    store = _copy(base_store, tmp_path)
    ident = store / "shearopt" / "zarr.json"
    ident.write_text(ident.read_text()[:15])
    with pytest.raises(StoreError, match=str(ident)):
        stability_map(ArmParams.paper(), store=store, **KW)


def test_finished_netcdf_store_is_repaired_before_it_is_written(tmp_path, fresh, monkeypatch):
    """A '.nc' store: the netCDF written from a damaged sidecar has the true axis."""
    import xarray as xr

    path = tmp_path / "m.nc"
    stability_map(ArmParams.paper(), store=path, **KW)
    _double_k(Path(str(path) + ".parts.zarr"))
    stability_map(ArmParams.paper(), store=path, **KW)
    back = xr.load_dataset(path)
    np.testing.assert_array_equal(back.k.values, AXES["k"])
    _same(back, fresh)
