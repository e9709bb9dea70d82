"""
Shear feedback damps the arm
============================

A 0.1 m set-point move of the cart, with the PI law alone (k = 0) and with shear
feedback at the paper's gain (:func:`shearopt.simulate`). The paper's Figs. 6-8
(``paper_figs/``) are the full runs of the experiment.
"""

import dataclasses

import matplotlib.pyplot as plt

import shearopt as so

p = so.ArmParams.paper()
g = so.Gains.paper_set_point()
runs = {
    "PI only (k = 0)": so.simulate(p, dataclasses.replace(g, k=0.0), t_final=2.0, n_modes=6),
    f"shear feedback (k = {g.k})": so.simulate(p, g, t_final=2.0, n_modes=6),
}

fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(6.4, 5.0))
for label, r in runs.items():
    top.plot(r.t, r.x, label=label)
    bottom.plot(r.t, r.deflection * 1e3, label=label)
    print(f"{label}: peak tip deflection {abs(r.deflection).max() * 1e3:.2f} mm")
top.set_ylabel("cart x [m]")
bottom.set_ylabel("tip deflection [mm]")
bottom.set_xlabel("t [s]")
top.legend()
fig.tight_layout()
