"""Gains-only designs: one scenario, and the robust three-scenario design of
``studies/optimize_gains.py`` (nominal, payload 0.2, damping 0.75 %, tip overshoot 5 %,
3 s horizon), N = 12, grid 5, 3 starts, each timed once.

python benchmarks/bench_optimize.py
"""

import sys
import time

from shearopt.design import DesignSpec
from shearopt.optimize import DEFAULT_PARAMS, optimize_gains

THREE = [{}, {"payload_ratio": 0.2}, {"damping_ratio": 0.0075}]


def _run(label: str, scenarios: list | None, spec: DesignSpec | None = None) -> None:
    t = time.perf_counter()
    d = optimize_gains(DEFAULT_PARAMS, n_modes=12, scenarios=scenarios, spec=spec)
    dt = time.perf_counter() - t
    print(
        f"optimize_gains ({label}, N = 12): {dt:.1f} s -> {d.gains}, worst tip settling "
        f"{d.tip_settling:.4f} s, certified {all(c['certified'] for c in d.certificate)}"
    )


def main() -> int:
    _run("1 scenario", None)
    _run("3 scenarios", THREE, DesignSpec(tip_overshoot=0.05, t_final=3.0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
