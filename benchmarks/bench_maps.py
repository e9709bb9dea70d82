"""Map throughput: stability_map against the LAPACK floor and a python-control loop,
and a dask LocalCluster with 2 workers against 1 worker.

    python benchmarks/bench_maps.py [--points 100000] [--no-dask]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from _timing import best, control_poles_rate

from shearopt import ArmParams
from shearopt.maps import stability_map
from shearopt.model import ModalModel


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--no-dask", action="store_true")
    ns = ap.parse_args(argv)
    p = ArmParams.paper()
    n_modes = 12
    k = np.linspace(0.01, 5, 100)
    k1 = np.linspace(10, 300, 40)
    k2 = np.array([0.5])
    npts = k.size * k1.size
    # the model is built once per process (cached); time the sweep itself, best of 3
    stability_map(p, k=k[:2], k1=k1, k2=k2, n_modes=n_modes, executor="serial", progress=False)
    t_map = best(
        lambda: stability_map(
            p, k=k, k1=k1, k2=k2, n_modes=n_modes, executor="serial", progress=False
        )
    )
    # (a) the floor: eigvals alone on a prebuilt stack of the same matrices
    m0, mg, mq = ModalModel(p, n_modes, residual=True).gain_polynomial()
    G = np.stack(np.meshgrid(k, k1, k2, indexing="ij"), -1).reshape(-1, 3)
    mats = m0[None] + np.einsum("pi,ijk->pjk", G, mg) + np.einsum("pi,pj,ijkl->pkl", G, G, mq)
    t_floor = best(lambda: np.linalg.eigvals(mats))
    rows = [
        ("stability_map (serial, 1 core)", npts / t_map),
        ("np.linalg.eigvals on prebuilt stack", npts / t_floor),
    ]
    try:
        import control

        t_ctrl = 1.0 / control_poles_rate(mats, 500)
        rows.append(("python-control ss(...).poles(), prebuilt A", 1 / t_ctrl))
        # what a user would otherwise write: build the model at each point, then poles()
        from shearopt import Gains

        mdl = ModalModel(p, n_modes)
        t = time.perf_counter()
        for gk, gk1, gk2 in G[:500]:
            lin = mdl.linearize(Gains(float(gk), float(gk1), float(gk2)))
            control.ss(lin.A, lin.B, lin.C, lin.D).poles()
        rows.append(("linearize + python-control poles() loop", 500 / (time.perf_counter() - t)))
    except ImportError:
        t_ctrl = None
    print(f"N = {n_modes} ({mats.shape[1]} states), {npts} points")
    for name, rate in rows:
        print(f"  {name:42s} {rate:10.0f} points/s")
    print(f"  map / floor = {rows[0][1] / rows[1][1]:.2f}")
    if t_ctrl is not None:
        print(f"  map / python-control (prebuilt A) = {rows[0][1] / rows[2][1]:.1f}x")
        print(f"  map / python-control (per-point model) = {rows[0][1] / rows[3][1]:.1f}x")
    if not ns.no_dask:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            print("dask.distributed not installed; skipped")
            return 0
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
                stability_map(
                    p, k=kk[:4], k1=k1, k2=k2, n_modes=n_modes, executor=ex, progress=False
                )
                t = time.perf_counter()
                stability_map(
                    p,
                    k=kk,
                    k1=k1,
                    k2=k2,
                    n_modes=n_modes,
                    executor=ex,
                    progress=False,
                    chunk_size=4096,
                )
                res[workers] = time.perf_counter() - t
        n = kk.size * k1.size
        print(
            f"LocalCluster on {n} points: 1 worker {res[1]:.1f} s, 2 workers {res[2]:.1f} s, "
            f"speed-up {res[1] / res[2]:.2f}x"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
