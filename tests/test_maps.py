"""Stability maps: agreement with single-point analyses, resumable stores, executors."""

import concurrent.futures as cf

import numpy as np
import pytest

from shearopt import ArmParams, Gains, ModalModel
from shearopt.maps import _Store, stability_map
from shearopt.sampled import sampled_loop


@pytest.fixture(scope="module")
def small_axes():
    return dict(
        k=np.linspace(-0.5, 3.0, 6), k1=np.array([0.0, 10.0, 79.2, 300.0]), k2=np.array([0.0, 0.5])
    )


def test_continuous_points_equal_single_point_analysis(small_axes):
    p = ArmParams.paper()
    ds = stability_map(p, n_modes=8, executor="serial", progress=False, chunk_size=7, **small_axes)
    m = ModalModel(p, 8)
    for k in small_axes["k"][::2]:
        for k1 in small_axes["k1"]:
            for k2 in small_axes["k2"]:
                ab = m.linearize(Gains(k, k1, k2)).spectral_abscissa()
                got = float(ds.rate.sel(k=k, k1=k1, k2=k2))
                assert got == pytest.approx(ab, rel=1e-7, abs=1e-9)


def test_sampled_points_equal_single_point_analysis(small_axes):
    p = ArmParams.paper().replace(damping_ratio=0.01)
    ds = stability_map(
        p, n_modes=8, sample_time=0.008, executor="serial", progress=False, **small_axes
    )
    lp = sampled_loop(p, 0.008, 8)
    for k in small_axes["k"]:
        rho = lp.spectral_radius(Gains(k, 79.2, 0.5))
        assert float(ds.rate.sel(k=k, k1=79.2, k2=0.5)) == pytest.approx(
            np.log(rho) / 0.008, rel=1e-9
        )
        assert bool(ds.stable.sel(k=k, k1=79.2, k2=0.5)) == (rho < 1)


def test_slow_pi_pole_classified_stable():
    """The paper's gains have a real pole at about -k2/k1 = -0.0063 1/s next to modes at
    1e4 rad/s; its value must match the exact spectrum of the PDE."""
    from shearopt import exact_spectrum

    p = ArmParams.paper()
    ds = stability_map(
        p, k=[0.85], k1=[79.2], k2=[0.5], n_modes=16, executor="serial", progress=False
    )
    exact = exact_spectrum(p, Gains(0.85, 79.2, 0.5), omega_max=600.0).abscissa
    assert bool(ds.stable.item())
    assert float(ds.rate.item()) == pytest.approx(exact, rel=1e-7)
    assert exact == pytest.approx(-0.5 / 79.2, rel=0.01)  # the PI pole near -k2/k1


def test_extra_axes_and_bounds_flags():
    p = ArmParams.paper()
    ds = stability_map(
        p,
        k=[0.85],
        k1=[79.2],
        k2=[0.5, 2000.0],
        sample_time=[0.004, 0.008],
        damping_ratio=[0.0, 0.01],
        n_modes=6,
        executor="serial",
        progress=False,
    )
    assert dict(ds.sizes) == {"k": 1, "k1": 1, "k2": 2, "sample_time": 2, "damping_ratio": 2}
    assert bool(ds.bounds_quoted.sel(k2=0.5).item()) and not bool(
        ds.bounds_quoted.sel(k2=2000.0).item()
    )
    assert bool(ds.bounds_computed.sel(k2=2000.0).item())
    # undamped sampled loops are never stable (see studies/sampled_critical_gain.py)
    assert not ds.stable.sel(damping_ratio=0.0).any()


@pytest.mark.parametrize(
    "kw,word",
    [
        ({"k": []}, "k"),
        ({"k1": [np.nan]}, "k1"),
        ({"sample_time": 0.0}, "sample_time"),
        ({"sample_time": [-1.0]}, "sample_time"),
        ({"n_modes": 0}, "n_modes"),
        ({"damping_ratio": [1.5]}, "damping_ratio"),
    ],
)
def test_bad_input(kw, word):
    with pytest.raises(ValueError, match=word):
        stability_map(ArmParams.paper(), progress=False, **kw)


class _CountingExecutor(cf.Executor):
    """Runs tasks inline and counts them."""

    def __init__(self):
        self.calls = 0

    def submit(self, fn, *args, **kwargs):
        self.calls += 1
        f = cf.Future()
        f.set_result(fn(*args, **kwargs))
        return f


def test_resumable_store_bit_identical(tmp_path, small_axes, monkeypatch):
    import shearopt.maps as maps

    p = ArmParams.paper()
    kw = dict(n_modes=6, chunk_size=5, progress=False, **small_axes)
    fresh = stability_map(p, executor="serial", **kw)
    store = tmp_path / "sweep.zarr"
    real = maps._compute_chunk
    calls = {"n": 0}

    def dies_on_fifth(cfg, gains):
        calls["n"] += 1
        if calls["n"] == 5:
            raise KeyboardInterrupt  # the user pressed Ctrl-C during chunk 5
        return real(cfg, gains)

    monkeypatch.setattr(maps, "_compute_chunk", dies_on_fifth)
    with pytest.raises(KeyboardInterrupt):
        stability_map(p, executor="serial", store=store, **kw)
    monkeypatch.setattr(maps, "_compute_chunk", real)
    n_chunks = -(-fresh.rate.size // 5)
    counter = _CountingExecutor()
    resumed = stability_map(p, executor=counter, store=store, **kw)
    assert counter.calls == n_chunks - 4  # only the missing chunks ran
    for v in ("rate", "stable", "zeta_min", "omega_least"):
        np.testing.assert_array_equal(resumed[v].values, fresh[v].values)
    # a third call computes nothing
    again = _CountingExecutor()
    stability_map(p, executor=again, store=store, **kw)
    assert again.calls == 0


def test_chunk_without_flag_is_recomputed(tmp_path, small_axes, monkeypatch):
    """Death between a chunk's data and its done-flag: the chunk is not trusted."""
    p = ArmParams.paper()
    kw = dict(n_modes=6, chunk_size=5, progress=False, executor="serial", **small_axes)
    fresh = stability_map(p, **kw)
    store = tmp_path / "s.zarr"
    real_write = _Store.write
    calls = {"n": 0}

    def dying_write(self, i, data):
        calls["n"] += 1
        if calls["n"] == 3:
            garbage = {k: np.full_like(v, 7) for k, v in data.items()}
            lo = i * self.chunk
            for name, values in garbage.items():
                self.group[name][lo : lo + values.size] = values
            raise KeyboardInterrupt  # died before the flag
        real_write(self, i, data)

    monkeypatch.setattr(_Store, "write", dying_write)
    with pytest.raises(KeyboardInterrupt):
        stability_map(p, store=store, **kw)
    monkeypatch.setattr(_Store, "write", real_write)
    resumed = stability_map(p, store=store, **kw)
    np.testing.assert_array_equal(resumed.rate.values, fresh.rate.values)


def test_store_refuses_other_inputs(tmp_path, small_axes):
    p = ArmParams.paper()
    store = tmp_path / "s.zarr"
    stability_map(p, n_modes=4, store=store, progress=False, executor="serial", **small_axes)
    with pytest.raises(ValueError, match="different sweep"):
        stability_map(p, n_modes=5, store=store, progress=False, executor="serial", **small_axes)


def test_netcdf_store(tmp_path, small_axes):
    import xarray as xr

    path = tmp_path / "m.nc"
    ds = stability_map(
        ArmParams.paper(), n_modes=4, store=path, progress=False, executor="serial", **small_axes
    )
    back = xr.load_dataset(path)
    np.testing.assert_array_equal(back.rate.values, ds.rate.values)


def test_process_pool_matches_serial(small_axes):
    p = ArmParams.paper()
    kw = dict(n_modes=6, chunk_size=8, progress=False, **small_axes)
    with cf.ProcessPoolExecutor(2) as ex:
        par = stability_map(p, executor=ex, **kw)
    ser = stability_map(p, executor="serial", **kw)
    np.testing.assert_array_equal(par.rate.values, ser.rate.values)


@pytest.mark.distributed
def test_dask_local_cluster(small_axes):
    distributed = pytest.importorskip("distributed")
    p = ArmParams.paper()
    kw = dict(n_modes=6, chunk_size=8, progress=False, **small_axes)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        ds = stability_map(p, executor=client.get_executor(), **kw)
    ser = stability_map(p, executor="serial", **kw)
    np.testing.assert_array_equal(ds.rate.values, ser.rate.values)
