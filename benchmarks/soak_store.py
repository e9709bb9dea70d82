"""Soak test of the resumable map store: a long sweep under repeated random SIGKILLs.

    python benchmarks/soak_store.py [--kills 10] [--points 3000] [--chunk 100] [--seed 0]

Runs the same stability_map twice: once uninterrupted, once in a subprocess that is
killed (SIGKILL to its process group, workers included) at a random moment, restarted,
killed again, ... until it finishes. Reports the chunks finished before each kill, how
many were lost (started but not saved) and whether the final map is bit-identical to
the uninterrupted one, variable by variable (NaN equal to NaN). Exit 1 if it is not.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

RUN = """
import sys, numpy as np
from shearopt import ArmParams
from shearopt.maps import stability_map
n = int(sys.argv[2]); chunk = int(sys.argv[3])
k = np.linspace(0.05, 4.0, max(2, n // 40)); k1 = np.linspace(10.0, 300.0, 40)
stability_map(ArmParams.paper().replace(damping_ratio=0.01), k=k, k1=k1, k2=[0.5],
              sample_time=0.008, n_modes=8, store=sys.argv[1], chunk_size=chunk,
              executor=sys.argv[4] if len(sys.argv) > 4 else None, progress=False)
"""


def _session(sid: int) -> list[int]:
    """PIDs still alive in session ``sid`` (the killed run and anything it started)."""
    out = subprocess.run(["ps", "-eo", "pid=,sid="], capture_output=True, text=True).stdout
    return [
        int(a) for a, b in (ln.split() for ln in out.splitlines() if ln.strip()) if int(b) == sid
    ]


def _chunks(path: Path) -> int:
    import zarr

    return int(zarr.open_group(str(path), mode="r")["shearopt"]["digest"].shape[0])  # type: ignore[index]


def _done(path: Path) -> int:
    import zarr

    try:
        g = zarr.open_group(str(path), mode="r")
        d = np.asarray(g["shearopt"]["digest"][:])  # type: ignore[index]
        return int(np.count_nonzero(d.any(axis=1)))
    except Exception:  # noqa: BLE001 - not created yet
        return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--kills", type=int, default=10)
    ap.add_argument("--points", type=int, default=3000)
    ap.add_argument("--chunk", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--executor", default=None, help="None (process pool) or 'serial'")
    ap.add_argument(
        "--kill-group",
        action="store_true",
        help="kill the whole process group (default: only the parent: its workers must die on their own)",
    )
    ns = ap.parse_args(argv)
    rng = np.random.default_rng(ns.seed)
    import xarray as xr

    with tempfile.TemporaryDirectory() as tmp:
        ref, soak = Path(tmp) / "ref.zarr", Path(tmp) / "soak.zarr"
        args = [str(ns.points), str(ns.chunk)] + ([ns.executor] if ns.executor else [])
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", RUN, str(ref), *args], check=True)
        t_ref = time.perf_counter() - t
        log = []
        leaked: list[int] = []
        gone_after: list[float] = []
        for kill in range(ns.kills + 1):
            before = _done(soak)
            proc = subprocess.Popen(
                [sys.executable, "-c", RUN, str(soak), *args], start_new_session=True
            )
            if kill < ns.kills:
                time.sleep(float(rng.uniform(0.1, 1.0)) * t_ref / 2)
                if proc.poll() is None:
                    (os.killpg if ns.kill_group else os.kill)(proc.pid, signal.SIGKILL)
                proc.wait()
                t_kill = time.time()
                while _session(proc.pid) and time.time() < t_kill + 10.0:
                    time.sleep(0.05)  # the workers' parent-death watchdog polls
                gone_after.append(time.time() - t_kill)
                leaked += _session(proc.pid)
            else:
                proc.wait()
                if proc.returncode != 0:
                    print(f"the final run failed with exit code {proc.returncode}")
                    return 1
            log.append((kill, before, _done(soak), proc.returncode))
        a = xr.open_zarr(ref, consolidated=False).load()
        b = xr.open_zarr(soak, consolidated=False).load()
        n_chunks = _chunks(soak)
        same = {
            v: bool(np.array_equal(a[v].values, b[v].values, equal_nan=a[v].dtype.kind == "f"))
            for v in a.data_vars
        }

    print(f"map of ~{ns.points} points in chunks of {ns.chunk}; uninterrupted run {t_ref:.1f} s")
    for kill, before, after, rc in log:
        what = "finished" if kill == ns.kills else f"killed (exit {rc})"
        print(f"  run {kill + 1}: chunks done {before} -> {after}, {what}")
    print(
        f"  {ns.kills} SIGKILLs to the {'process group' if ns.kill_group else 'parent only'}; "
        f"{n_chunks} chunks; processes alive 10 s after a kill: {len(leaked)}; the killed "
        f"session was empty after at most {max(gone_after, default=0.0):.2f} s"
    )
    print(f"  bit-identical to the uninterrupted run: {all(same.values())} {same}")
    return 0 if all(same.values()) and not leaked else 1


if __name__ == "__main__":
    sys.exit(main())
