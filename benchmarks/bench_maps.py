"""Map throughput end to end: ``stability_map`` (each kernel) against the dense floor on
the same points, side by side in one run, and a dask LocalCluster with 2 workers
against 1.

    python benchmarks/bench_maps.py [--modes 12 32] [--side 100] [--sampled] [--no-dask]

Per N, on a side x side grid (k, k1; k2 = 0.5; 10^4 points by default), serial, one
BLAS thread:

* the map, end to end: the N-mode roots, the 2N resolution check, the PDE's tail law
  (its caches emptied before every run, so each run pays for it as a user's first map
  over those gains does) and the verdict, with ``kernel`` 'auto' (the default),
  'dense' and 'structured'; the models are built once before timing (as in a session);
* the dense floor: ``np.linalg.eigvals`` alone on a prebuilt stack of the same points'
  closed-loop matrices (no check, no verdict): what a user's own loop over
  ``numpy.linalg.eigvals`` would cost at the least;
* python-control: ``control.ss(A, B, C, D).poles()`` per point on prebuilt A (500
  points, rate extrapolated), if python-control is installed (``pip install
  'shearopt[bench]'``; the script says when it skips it).

Ratios are rates over the floor's rate (> 1: faster than the floor).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from _timing import best, control_poles_rate
from threadpoolctl import threadpool_limits

from shearopt import ArmParams
from shearopt.maps import stability_map
from shearopt.maps.kernel import MapConfig, prepare


def _clear_tail_caches() -> None:
    from shearopt.maps import kernel

    kernel._TAIL_CACHE.clear()
    kernel._SCREEN_CACHE.clear()
    kernel._tail_sup.cache_clear()


def _floor_stack(cfg: MapConfig, g: np.ndarray) -> np.ndarray:
    pr = prepare(cfg)
    n = pr.m0.shape[0]
    flat = g @ pr.mg.reshape(3, n * n) + pr.m0.reshape(1, n * n)
    if np.any(pr.mq):
        flat += (g[:, :, None] * g[:, None, :]).reshape(-1, 9) @ pr.mq.reshape(9, n * n)
    return flat.reshape(-1, n, n)


def end_to_end(n_modes: int, side: int, sampled: bool, repeat: int = 3) -> list[tuple[str, float]]:
    """(name, points/s) rows for one N."""
    p = ArmParams.paper().replace(damping_ratio=0.01) if sampled else ArmParams.paper()
    T = 0.008 if sampled else None
    k = np.linspace(0.01, 5.0 if not sampled else 1.2, side)
    k1 = np.linspace(10.0, 300.0, side)
    k2 = np.array([0.5])
    npts = k.size * k1.size
    kw = dict(n_modes=n_modes, sample_time=T, executor="serial", progress=False)
    rows = []
    for kern in ("auto", "dense", "structured"):
        # models built, numba loaded, outside the timing; then the whole map, tails fresh
        stability_map(p, k=k[:2] + 100.0, k1=k1[:2], k2=k2, kernel="structured", **kw)

        def run(kern: str = kern) -> None:
            _clear_tail_caches()
            stability_map(p, k=k, k1=k1, k2=k2, kernel=kern, **kw)

        rows.append((f"stability_map(kernel={kern!r})", npts / best(run, repeat)))
    g = np.stack(np.meshgrid(k, k1, k2, indexing="ij"), -1).reshape(-1, 3)
    mats = _floor_stack(MapConfig(p, n_modes, True, T, False), g)
    rows.append(
        (
            "np.linalg.eigvals on the prebuilt stack",
            npts / best(lambda: np.linalg.eigvals(mats), repeat),
        )
    )
    try:
        import control  # noqa: F401

        rows.append(("python-control ss(...).poles(), prebuilt A", control_poles_rate(mats, 500)))
    except ImportError:
        print("  (python-control not installed: its row skipped; pip install 'shearopt[bench]')")
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--modes", type=int, nargs="*", default=[12, 32])
    ap.add_argument("--side", type=int, default=100, help="points per axis (k, k1)")
    ap.add_argument("--sampled", action="store_true", help="the 8 ms ZOH loop (1 % damping)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--points", type=int, default=100_000, help="points of the dask run")
    ns = ap.parse_args(argv)
    loop = "sampled (T = 8 ms, 1 % damping)" if ns.sampled else "continuous"
    print(f"{loop} loop, paper arm, {ns.side} x {ns.side} points, serial, 1 BLAS thread")
    with threadpool_limits(1):
        for n in ns.modes:
            rows = end_to_end(n, ns.side, ns.sampled, ns.repeat)
            floor = dict(rows)["np.linalg.eigvals on the prebuilt stack"]
            print(f"N = {n}")
            for name, rate in rows:
                print(f"  {name:44s} {rate:10.0f} points/s  {rate / floor:6.2f}x the floor")
    if not ns.no_dask:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            print(
                "dask.distributed not installed: the cluster run skipped (pip install 'shearopt[distributed]')"
            )
            return 0
        p = ArmParams.paper()
        k1 = np.linspace(10, 300, 40)
        kk = np.linspace(0.01, 5, int(np.ceil(ns.points / k1.size)))
        res = {}
        for workers in (1, 2):
            with (
                LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
                ) as cl,
                Client(cl) as client,
            ):
                ex = client.get_executor()
                kw = dict(k1=k1, k2=[0.5], n_modes=12, executor=ex, progress=False)
                stability_map(p, k=kk[:4], **kw)
                t = time.perf_counter()
                stability_map(p, k=kk, chunk_size=4096, **kw)
                res[workers] = time.perf_counter() - t
        n = kk.size * k1.size
        print(
            f"LocalCluster on {n} points: 1 worker {res[1]:.1f} s, 2 workers {res[2]:.1f} s, "
            f"speed-up {res[1] / res[2]:.2f}x"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
