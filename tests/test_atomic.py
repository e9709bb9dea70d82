"""Atomic writes (shearopt._atomic) and the outputs that use them: a reader sees an old
file or a new one, whole, whatever the number of concurrent writers; a failed write
leaves the target as it was and no temporary file."""

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from shearopt._atomic import atomic_path, atomic_write_bytes, atomic_write_text
from shearopt.cache import cached_json


def test_write_text_replaces_whole_and_leaves_nothing_else(tmp_path):
    target = tmp_path / "out.json"
    atomic_write_text(target, "old")
    atomic_write_text(target, "new \u2192 utf-8")
    assert target.read_text(encoding="utf-8") == "new \u2192 utf-8"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


def test_failed_write_keeps_the_target_and_removes_the_temporary(tmp_path):
    target = tmp_path / "map.nc"
    target.write_bytes(b"previous run")
    with pytest.raises(RuntimeError, match="writer died"):
        with atomic_path(target) as tmp:
            tmp.write_bytes(b"half a fi")
            raise RuntimeError("writer died")
    assert target.read_bytes() == b"previous run"
    assert [p.name for p in tmp_path.iterdir()] == ["map.nc"]


def test_temporary_path_is_a_sibling_with_the_same_suffix(tmp_path):
    with atomic_path(tmp_path / "fig.png") as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".png" and not tmp.exists()
        tmp.write_bytes(b"x")


def test_a_block_that_writes_nothing_is_an_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothing was written"):
        with atomic_path(tmp_path / "a.txt"):
            pass
    assert not (tmp_path / "a.txt").exists()


def test_missing_directory_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope"):
        atomic_write_bytes(tmp_path / "nope" / "a.bin", b"")


_HAMMER = textwrap.dedent(
    """
    import sys
    import numpy as np
    import xarray as xr
    from shearopt._atomic import atomic_path
    path, seed = sys.argv[1], int(sys.argv[2])
    ds = xr.Dataset({"a": (("x", "y"), np.full((100, 100), float(seed)))})
    for _ in range(10):
        with atomic_path(path) as tmp:
            ds.to_netcdf(tmp)
    """
)


def test_four_processes_writing_one_netcdf(tmp_path):
    """Four processes write the same netCDF file 10 times each (in place this fails: HDF5
    refuses the second writer, or, without its file locks, interleaves them); the file
    is always one writer's whole dataset."""
    import xarray as xr

    script = tmp_path / "hammer.py"
    script.write_text(_HAMMER)
    out = tmp_path / "out"
    out.mkdir()
    target = out / "shared.nc"
    procs = [
        subprocess.Popen(
            [sys.executable, str(script), str(target), str(seed)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for seed in (1, 2, 3, 4)
    ]
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    values = np.unique(xr.load_dataset(target).a.values)
    assert values.size == 1 and values[0] in (1.0, 2.0, 3.0, 4.0)
    assert [p.name for p in out.iterdir()] == ["shared.nc"]


def test_figure_saved_atomically_with_its_format(tmp_path):
    from shearopt.plotting import _plt, save

    plt = _plt()
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    save(fig, tmp_path / "f.png")
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    fig, _ = plt.subplots()
    save(fig, tmp_path / "g.pdf")
    assert (tmp_path / "g.pdf").read_bytes()[:5] == b"%PDF-"
    fig, _ = plt.subplots()
    save(fig, tmp_path / "noext")  # matplotlib's rule: the default format, appended
    assert (tmp_path / "noext.png").read_bytes()[:4] == b"\x89PNG"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.png", "g.pdf", "noext.png"]
    assert not plt.get_fignums()  # every figure closed


def test_damaged_cache_entry_is_computed_again(tmp_path):
    inputs = {"quick": True, "axis": (1.0, 2.0)}
    assert cached_json(tmp_path, "s", inputs, lambda: [1.0]) == [1.0]
    assert cached_json(tmp_path, "s", inputs, lambda: [2.0]) == [1.0]  # a hit
    (entry,) = tmp_path.iterdir()
    entry.write_text(entry.read_text()[:10])  # a half-written entry of an older version
    assert cached_json(tmp_path, "s", inputs, lambda: [3.0]) == [3.0]
    assert json.loads(entry.read_text())["result"] == [3.0]
    assert [p.name for p in tmp_path.iterdir()] == [entry.name]


@pytest.mark.slow
def test_four_map_runs_sharing_one_out(tmp_path):
    """Four ``shearopt map`` runs with one --out all exit 0 and leave a complete map.nc
    (and map.png), nothing else."""
    import xarray as xr

    out = tmp_path / "shared"
    cmd = [
        sys.executable,
        "-m",
        "shearopt",
        "map",
        "--k",
        "0:2:3",
        "--k1",
        "10:100:3",
        "--n-modes",
        "4",
        "--serial",
        "--no-progress",
        "--out",
        str(out),
    ]
    procs = [
        subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for _ in range(4)
    ]
    for p in procs:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
    ds = xr.load_dataset(out / "map.nc")
    assert dict(ds.sizes) == {"k": 3, "k1": 3, "k2": 1}
    np.testing.assert_array_equal(ds.k.values, [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(ds.k1.values, [10.0, 55.0, 100.0])
    for var in ("decay_rate", "stable", "converged", "zeta_min", "reason"):
        assert ds[var].shape == (3, 3, 1)
    assert np.isfinite(ds.decay_rate.values).all()
    assert sorted(p.name for p in out.iterdir()) == ["map.nc", "map.png"]
