"""Foundation timings: exact spectrum, linearize + eigenvalues, against python-control.

python benchmarks/bench_foundation.py
"""

from __future__ import annotations

import sys
import time

import numpy as np

from shearopt import ArmParams, Gains, ModalModel, exact_spectrum


def best(fn, repeat: int = 5, number: int = 1) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t) / number)
    return min(times)


def main() -> int:
    p = ArmParams.paper()
    g = Gains.paper_set_point()
    t_exact = best(lambda: exact_spectrum(p, g, omega_max=1e4), repeat=5)
    m = ModalModel(p, 16)
    rng = np.random.default_rng(0)
    gains = [
        Gains(float(a), float(b), float(c))
        for a, b, c in rng.uniform([0, 10, 0], [5, 300, 5], (200, 3))
    ]
    it = iter(gains * 100)
    t_lin = best(lambda: m.linearize(next(it)).eigenvalues(), repeat=5, number=200)
    rows = [("exact_spectrum(omega_max=1e4)", t_exact), ("linearize + eigenvalues, N=16", t_lin)]
    try:
        import control

        lin = m.linearize(g)
        t_ctrl = best(lambda: control.ss(lin.A, lin.B, lin.C, lin.D).poles(), repeat=5, number=200)
        it2 = iter(gains * 100)
        t_ctrl_full = best(lambda: control.ss(*_abcd(m, next(it2))).poles(), repeat=5, number=200)
        rows += [
            ("python-control ss(A,B,C,D).poles(), prebuilt A", t_ctrl),
            ("linearize + python-control poles()", t_ctrl_full),
        ]
    except ImportError:
        print("(python-control not installed: its rows skipped; pip install 'shearopt[bench]')")
    print(f"{'what':50s} {'time':>12s}")
    for name, t in rows:
        print(f"{name:50s} {1e3 * t:10.3f} ms")
    if len(rows) > 2:
        print(f"ratio python-control path / shearopt path: {rows[3][1] / rows[1][1]:.2f}")
    return 0


def _abcd(m: ModalModel, g: Gains):
    lin = m.linearize(g)
    return lin.A, lin.B, lin.C, lin.D


if __name__ == "__main__":
    sys.exit(main())
