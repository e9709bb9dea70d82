"""The labelled exact stable map of a 2-D slice against the dense eigensolver floor and
per-point exact spectra, side by side in one run.

    python benchmarks/bench_labelled.py [--n 1000]

Prints points/s of: exact_stable_map on an n x n (k, k1) slice (k2 = 0.5); dense
np.linalg.eigvals on prebuilt N = 12 closed-loop matrices (the floor of any modal map);
per-point exact_spectrum (what the labelled map replaces); and the ratios. The map and
the floor are timed warm, best of 3 (benchmarks/_timing.py).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from _timing import best

from shearopt import ArmParams, Gains, exact_spectrum
from shearopt.maps.labelled import exact_stable_map
from shearopt.model import ModalModel


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000)
    ns = ap.parse_args(argv)
    p = ArmParams.paper()
    k = np.linspace(-1.0, 3.0, ns.n)
    k1 = np.linspace(-50.0, 400.0, ns.n)
    ds = exact_stable_map(p, k, k1, 0.5)  # the first call also pays imports and caches
    t_lab = best(lambda: exact_stable_map(p, k, k1, 0.5))
    n_pts = k.size * k1.size
    m0, mg, mq = ModalModel(p, 12, residual=True).gain_polynomial()
    g = np.stack(np.meshgrid(k[::10], k1[::10], [0.5], indexing="ij"), -1).reshape(-1, 3)[:5000]
    mats = m0[None] + np.einsum("pi,ijk->pjk", g, mg) + np.einsum("pi,pj,ijkl->pkl", g, g, mq)
    t_floor = best(lambda: np.linalg.eigvals(mats)) / g.shape[0]
    t = time.perf_counter()
    for gi in g[:5]:
        exact_spectrum(p, Gains(*map(float, gi)))
    t_exact = (time.perf_counter() - t) / 5
    print(
        f"{ns.n} x {ns.n} slice, {ds.attrs['regions']} regions, {ds.attrs['exact_spectra']} exact spectra"
    )
    print(f"  exact_stable_map            {n_pts / t_lab:12.0f} points/s  ({t_lab:.2f} s)")
    print(f"  dense eigvals, N = 12 floor {1 / t_floor:12.0f} points/s")
    print(f"  exact_spectrum per point    {1 / t_exact:12.1f} points/s")
    print(
        f"  labelled / dense floor = {n_pts / t_lab * t_floor:.1f}x; "
        f"labelled / per-point exact = {n_pts / t_lab * t_exact:.0f}x"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
