"""The root stage of a map chunk: structured Aberth-Ehrlich kernel against batched dense
eigvals and a python-control loop, on the same points, one thread each.

    python benchmarks/bench_kernel.py [--sampled] [--repeat 3] [--backend numpy]

(a) ``np.linalg.eigvals`` on prebuilt stacks of the (scaled) closed-loop matrices;
(b) :func:`shearopt.maps.aberth.structured_roots` from the gains (its seed eigvals,
    checks and any dense fallback included); (c) ``control.ss(A, B, C, D).poles()``
    per point on prebuilt A. Points: a chunk-like grid k x k1 (k1: 40 values, k2 = 0.5),
fewer k values at large N (same spacing). Then the whole chunk (compute_chunk, with
the 2N resolution check and the verdict) with either kernel at N = 12 and 32.
"""

from __future__ import annotations

import argparse

import numpy as np
from _timing import best, control_poles_rate
from threadpoolctl import threadpool_limits

from shearopt import ArmParams
from shearopt.maps.aberth import numba_available, structured_roots
from shearopt.maps.kernel import MapConfig, compute_chunk, prepare

N_VALUES = (8, 12, 16, 32, 64)
N_K = {8: 50, 12: 50, 16: 50, 32: 12, 64: 4}


def _stack(cfg: MapConfig, gains: np.ndarray) -> np.ndarray:
    pr = prepare(cfg)
    n = pr.m0.shape[0]
    flat = gains @ pr.mg.reshape(3, n * n) + pr.m0.reshape(1, n * n)
    if np.any(pr.mq):
        flat += (gains[:, :, None] * gains[:, None, :]).reshape(-1, 9) @ pr.mq.reshape(9, n * n)
    return flat.reshape(-1, n, n)


def _grid(n_k: int) -> np.ndarray:
    k = np.linspace(0.01, 5.0, 50)[:n_k]
    k1 = np.linspace(10.0, 300.0, 40)
    return np.stack(np.meshgrid(k, k1, [0.5], indexing="ij"), -1).reshape(-1, 3)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sampled", action="store_true", help="the 8 ms ZOH loop")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--backend", default="auto", choices=("auto", "numba", "numpy"))
    ap.add_argument("--modes", type=int, nargs="*", default=list(N_VALUES))
    ns = ap.parse_args(argv)
    p = ArmParams.paper().replace(damping_ratio=0.01) if ns.sampled else ArmParams.paper()
    T = 0.008 if ns.sampled else None
    try:
        import control
    except ImportError:
        control = None
        print("(python-control not installed: its rows skipped; pip install 'shearopt[bench]')")
    backend = ns.backend if ns.backend != "auto" else ("numba" if numba_available() else "numpy")
    print(
        f"{'sampled (T = 8 ms)' if ns.sampled else 'continuous'} loop, paper arm, "
        f"structured backend: {backend}, 1 BLAS thread, best of {ns.repeat}"
    )
    hdr = f"{'N':>3} {'n':>4} {'pts':>5} {'dense/s':>9} {'struct/s':>9} {'control/s':>9}"
    print(hdr + f" {'s/dense':>8} {'s/ctrl':>7} {'fallback':>8} {'sweeps':>6}")
    rows = []
    with threadpool_limits(1):
        for N in ns.modes:
            cfg = MapConfig(p, N, True, T, False)
            G = _grid(N_K[N])
            mats = _stack(cfg, G)
            structured_roots(cfg, G[:8], backend=backend)  # compile / load, build the loop
            t_dense = best(lambda m=mats: np.linalg.eigvals(m), ns.repeat)
            t_struct = best(lambda c=cfg, g=G: structured_roots(c, g, backend=backend), ns.repeat)
            sr = structured_roots(cfg, G, backend=backend)
            rate_c = float("nan")
            if control is not None:
                rate_c = control_poles_rate(mats, 100)
            P = G.shape[0]
            r_d, r_s = P / t_dense, P / t_struct
            rows.append((N, r_d, r_s, rate_c))
            print(
                f"{N:3d} {mats.shape[1]:4d} {P:5d} {r_d:9.0f} {r_s:9.0f} {rate_c:9.0f}"
                f" {r_s / r_d:7.1f}x {r_s / rate_c:6.1f}x {int(sr.fallback.sum()):8d}"
                f" {sr.iterations.mean():6.2f}"
            )
        lnn = np.log([r[0] for r in rows])
        for j, name in ((1, "dense eigvals"), (2, "structured"), (3, "python-control")):
            per_pt = -np.log([r[j] for r in rows])
            if np.all(np.isfinite(per_pt)):
                slope = np.polyfit(lnn, per_pt, 1)[0]
                print(
                    f"  time per point ~ N^{slope:.2f}  ({name}, N = {ns.modes[0]}..{ns.modes[-1]})"
                )
        if backend == "numpy":
            return 0
        print("whole chunk (compute_chunk: roots + 2N check + verdict), points/s:")
        for N in (12, 32):
            G = _grid(N_K[N])
            out = []
            for kern in ("dense", "structured"):
                cfg = MapConfig(p, N, True, T, False, kernel=kern)
                compute_chunk(cfg, G[:8])
                out.append(G.shape[0] / best(lambda c=cfg, g=G: compute_chunk(c, g), ns.repeat))
            print(
                f"  N = {N:2d}: dense {out[0]:7.0f}, structured {out[1]:7.0f}"
                f" ({out[1] / out[0]:.2f}x)"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
