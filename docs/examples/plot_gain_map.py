"""
A stability map over (k, k1)
============================

The closed loop's least damping ratio over a grid of the shear gain k and the
proportional gain k1 at k2 = 0.5, with the paper's bounds (17)-(18) drawn as curves
(:func:`shearopt.stability_map`, :func:`shearopt.plotting.plot_map_slice`). This is the
quick setting of ``studies/gain_map.py`` on a coarser grid and N = 6 modes; the study
adds the exact PDE boundary and the sampled 8 ms loop.
"""

import numpy as np

import shearopt as so
from shearopt.plotting import plot_map_slice

p = so.ArmParams.paper()
ds = so.stability_map(
    params=p,
    k=np.linspace(-0.5, 20.0, 15),
    k1=np.linspace(0.0, 0.08, 15),
    k2=0.5,
    n_modes=6,
    executor="serial",
    progress=False,
)
print(f"{int(ds.stable.sum())} of {ds.stable.size} points exponentially stable")
fig = plot_map_slice(ds, "k", "k1", var="zeta_min")
