"""Exact stability boundary of a 2-D slice.

python benchmarks/bench_boundary.py
"""

import sys
import time

from shearopt import ArmParams
from shearopt.boundary import stability_boundary


def main() -> int:
    p = ArmParams.paper()
    for fixed, axes in (({"k2": 0.5}, ("k", "k1")), ({"k1": 79.2}, ("k", "k2"))):
        t = time.perf_counter()
        stability_boundary(p, fixed, axes, omega_max=2e4, n_omega=20000)
        print(
            f"stability_boundary {axes} at {fixed}, 20000 frequencies: {time.perf_counter() - t:.2f} s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
