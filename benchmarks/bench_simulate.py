"""The paper's 6 s circle, both axes, N = 16, digital loop at 8 ms: time after set-up,
against scipy solve_ivp on the same continuous closed loop.

    python benchmarks/bench_simulate.py
"""

import sys
import time

import numpy as np
from _timing import best
from scipy.integrate import solve_ivp

from shearopt import ArmParams, Gains, ModalModel
from shearopt.references import Circle
from shearopt.sampled import held_plant
from shearopt.simulation import simulate, simulate_xy


def main() -> int:
    p = ArmParams.paper().replace(sensor="gauges", damping_ratio=0.01)
    g = Gains.paper_circle()
    t_setup = time.perf_counter()
    hp = held_plant(p, 16)
    rx, ry = Circle(axis="x"), Circle(axis="y")
    simulate_xy(p, g, rx, ry, 6.0, sample_time=0.008, plant=hp, dt=0.008)
    t_setup = time.perf_counter() - t_setup
    t_samples = best(
        lambda: simulate_xy(p, g, rx, ry, 6.0, sample_time=0.008, plant=hp, dt=0.008), repeat=7
    )
    t_fine = best(
        lambda: simulate_xy(p, g, rx, ry, 6.0, sample_time=0.008, plant=hp, dt=0.001), repeat=7
    )
    # continuous loop: shearopt's exact FOH stepping vs scipy solve_ivp on the same A, B
    m = ModalModel(p, 16)
    lin = m.linearize(g)
    t_cont = best(lambda: [simulate(p, g, r, 6.0, model=m, dt=1e-3) for r in (rx, ry)], repeat=3)

    def ivp():
        for r in (rx, ry):

            def f(t, z, r=r):
                u = np.array(r(np.array([t])))[:, 0]
                return lin.A @ z + lin.B @ u

            solve_ivp(
                f,
                (0, 6.0),
                np.zeros(m.n_states),
                method="Radau",
                jac=lambda t, z: lin.A,
                rtol=1e-8,
                atol=1e-12,
                t_eval=np.linspace(0, 6, 6001),
            )

    t_ivp = best(ivp, repeat=1)
    print(f"set-up (model, held plant, sub-steps): {1e3 * t_setup:.1f} ms")
    print(f"circle, 2 axes, 8 ms digital loop, outputs at the samples: {1e3 * t_samples:.2f} ms")
    print(f"the same with outputs every 1 ms: {1e3 * t_fine:.2f} ms")
    print(f"continuous loop, 2 axes, exact FOH on a 1 ms grid: {1e3 * t_cont:.1f} ms")
    print(
        f"scipy solve_ivp (Radau with the exact Jacobian, rtol 1e-8) on the same continuous loop: {1e3 * t_ivp:.1f} ms "
        f"(ratio {t_ivp / t_cont:.1f}x; against the sampled run {t_ivp / t_samples:.0f}x)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
