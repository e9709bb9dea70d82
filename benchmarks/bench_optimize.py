"""One gains-only design (nominal scenario, N = 12, grid 5, 3 starts).

python benchmarks/bench_optimize.py
"""

import sys
import time

from shearopt.optimize import DEFAULT_PARAMS, optimize_gains


def main() -> int:
    t = time.perf_counter()
    d = optimize_gains(DEFAULT_PARAMS, n_modes=12)
    dt = time.perf_counter() - t
    print(
        f"optimize_gains (1 scenario, N = 12): {dt:.1f} s -> {d.gains}, tip settling "
        f"{d.tip_settling:.3f} s, certified {all(c['certified'] for c in d.certificate)}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
