"""How each stage's cost grows: map points/s against N (with the fitted exponent),
exact_spectrum time against omega_max, gains-design time against the number of
scenarios, and the peak memory of a map streamed through the store against its size.

    python benchmarks/bench_growth.py [--quick] [--map-sizes 10000,30000,100000]
    python benchmarks/bench_growth.py --mem-only --map-sizes 100000,1000000,10000000 \
        --mem-modes 4 --mem-kernel structured --mem-workers 2

Each memory point runs in a fresh subprocess (peak RSS from getrusage), the map written
to a zarr store chunk by chunk: a bounded, streamed sweep shows a flat peak.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from _timing import best

MEM = """
import resource, sys, time, numpy as np
from shearopt import ArmParams
from shearopt.maps import stability_map
n = int(sys.argv[2]); nk1 = 100; n_modes = int(sys.argv[3]); kernel = sys.argv[4]
workers = int(sys.argv[5])
t = time.perf_counter()
ds = stability_map(ArmParams.paper(), k=np.linspace(0.05, 5, n // nk1),
                   k1=np.linspace(10, 400, nk1), k2=[0.5], n_modes=n_modes, store=sys.argv[1],
                   kernel=kernel, executor="serial" if workers == 1 else None, progress=False)
dt = time.perf_counter() - t
lazy = not ds.decay_rate.variable._in_memory
share = float(ds.stable.mean())  # one variable read from the store when the result is lazy
rs = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
rc = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
print(int(not lazy), share, rs, rc, dt)
"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--map-sizes", default="10000,30000,100000")
    ap.add_argument("--mem-modes", type=int, default=8, help="N of the memory runs")
    ap.add_argument("--mem-kernel", default="dense", choices=("dense", "structured"))
    ap.add_argument("--mem-workers", type=int, default=1, help="1: serial; else a pool")
    ap.add_argument("--mem-only", action="store_true", help="only the memory runs")
    ap.add_argument(
        "--mem-budget",
        default=None,
        help="SHEAROPT_MEMORY_BUDGET of the memory runs (e.g. 1G): a result larger than a "
        "quarter of it stays in the store, opened lazily",
    )
    ns = ap.parse_args(argv)
    if not ns.mem_only:
        _growth(ns)
    _memory(ns)
    return 0


def _growth(ns: argparse.Namespace) -> None:
    """(1)-(3): map kernel against N, exact_spectrum against omega_max, gains design
    against the number of scenarios."""
    from shearopt import ArmParams, Gains, exact_spectrum
    from shearopt.design.gains import optimize_gains
    from shearopt.design.spec import DEFAULT_PARAMS
    from shearopt.maps import MapConfig, compute_chunk

    p = ArmParams.paper()
    # (1) map kernel against N (one chunk of 400 points, 20 distinct k)
    g = np.stack(
        np.meshgrid(np.linspace(0.1, 3, 20), np.linspace(10, 300, 20), [0.5], indexing="ij"), -1
    ).reshape(-1, 3)
    ns_ = (8, 12, 16, 24, 32) if ns.quick else (8, 12, 16, 24, 32, 48, 64)
    rates = []
    for n in ns_:
        cfg = MapConfig(p, n, True, None, False)
        compute_chunk(cfg, g[:4])  # build and cache the model
        t = best(lambda cfg=cfg: compute_chunk(cfg, g), 2)
        rates.append(g.shape[0] / t)
        print(f"map kernel, N = {n:3d}: {rates[-1]:8.0f} points/s")
    slope = np.polyfit(np.log(ns_), np.log(1.0 / np.array(rates)), 1)[0]
    print(f"  time per point grows like N^{slope:.2f}")
    # (2) exact spectrum against omega_max
    gg = Gains.paper_set_point()
    oms = (1e3, 1e4, 3e4) if ns.quick else (1e3, 3e3, 1e4, 3e4, 1e5)
    ts = []
    for om in oms:
        ts.append(best(lambda om=om: exact_spectrum(p, gg, omega_max=om), 2))
        print(f"exact_spectrum, omega_max = {om:8.0f} rad/s: {ts[-1]:.3f} s")
    print(f"  time grows like omega_max^{np.polyfit(np.log(oms), np.log(ts), 1)[0]:.2f}")
    # (3) gains design against the number of scenarios
    scen_all = [
        {},
        {"payload_ratio": 0.1},
        {"damping_ratio": 0.015},
        {"payload_ratio": 0.05, "damping_ratio": 0.012},
    ]
    for m in (1, 2, 4) if not ns.quick else (1, 2):
        t = time.perf_counter()
        try:
            d = optimize_gains(DEFAULT_PARAMS, scenarios=scen_all[:m], grid=5, iterations=15)
            what = f"{d.tip_settling:.3f} s settling"
        except RuntimeError as exc:
            what = f"infeasible ({str(exc)[:40]}...)"
        print(f"optimize_gains, {m} scenario(s): {time.perf_counter() - t:.1f} s ({what})")


def _memory(ns: argparse.Namespace) -> None:
    """(4) peak memory of a streamed map against its size (fresh subprocess each)."""
    sizes = [int(s) for s in ns.map_sizes.split(",")] if not ns.quick else [2000, 8000]
    print(
        f"memory runs: N = {ns.mem_modes}, kernel {ns.mem_kernel}, "
        f"{'serial' if ns.mem_workers == 1 else f'{ns.mem_workers} workers'}"
    )
    env = dict(os.environ)
    if ns.mem_budget:
        env["SHEAROPT_MEMORY_BUDGET"] = ns.mem_budget
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            out = subprocess.run(
                [
                    sys.executable,
                    "-c",
                    MEM,
                    f"{tmp}/m{n}.zarr",
                    str(n),
                    str(ns.mem_modes),
                    ns.mem_kernel,
                    str(ns.mem_workers),
                ],
                capture_output=True,
                text=True,
                check=True,
                env=env,
            )
            mem, share, rs, rc, dt = (float(x) for x in out.stdout.split()[-5:])
            print(
                f"map of {n:9d} points through the store: peak RSS {rs:7.0f} MB "
                f"(largest worker {rc:6.0f} MB), {dt:7.1f} s, {n / dt:8.0f} points/s; "
                f"result {'loaded' if mem else 'lazy (in the store)'}, stable share {share:.3f}"
            )


if __name__ == "__main__":
    sys.exit(main())
