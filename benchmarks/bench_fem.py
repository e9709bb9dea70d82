"""FEM timings: 64 elements, closed-loop eigenvalues and a 3 s set-point response.

python benchmarks/bench_fem.py
"""

import sys
import time

from shearopt import ArmParams, Gains
from shearopt.fem import FEMModel
from shearopt.references import SetPoint


def main() -> int:
    p, g = ArmParams.paper(), Gains.paper_set_point()
    t0 = time.perf_counter()
    fem = FEMModel(p, 64)
    ev = fem.eigenvalues(g)
    t1 = time.perf_counter()
    fem.simulate(g, SetPoint(0.1), 3.0, dt=1e-3)
    t2 = time.perf_counter()
    print(
        f"FEM 64 elements ({ev.size} states): build + eigenvalues {t1 - t0:.3f} s, "
        f"3 s response (dt = 1 ms) {t2 - t1:.3f} s, total {t2 - t0:.3f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
