"""Stability map over (k, k1) at k2 = 0.5: continuous (with the exact PDE boundary and
the paper's bounds) and sampled at 8 ms with 1 % modal damping.

    python studies/gain_map.py [--quick] [--out results]
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from shearopt import ArmParams
from shearopt._atomic import atomic_path
from shearopt.boundary import stability_boundary
from shearopt.cache import input_key
from shearopt.maps import stability_map


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="results")
    ap.add_argument("--n-modes", type=int, default=16)
    ns = ap.parse_args(argv)
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    n = 21 if ns.quick else 81
    p = ArmParams.paper()
    k = np.linspace(-0.5, 20.0, n)
    k1 = np.linspace(0.0, 0.004 * 20.0, n)  # around the exact line k1 = c l k2 k / alpha
    k1_wide = np.linspace(0.0, 3000.0, n)
    runs = {
        "continuous_fine": dict(params=p, k=k, k1=k1, k2=0.5),
        "continuous_wide": dict(params=p, k=k, k1=k1_wide, k2=0.5),
        "sampled_8ms_zeta1pc": dict(
            params=p.replace(damping_ratio=0.01),
            k=np.linspace(0, 3, n),
            k1=np.linspace(0, 400, n),
            k2=0.5,
            sample_time=0.008,
        ),
    }
    from shearopt.plotting import plot_map_slice, save

    bd = stability_boundary(p, {"k2": 0.5}, ("k", "k1"), omega_max=5e3, n_omega=4000)
    for name, kw in runs.items():
        key = input_key(
            {
                "name": name,
                "n": n,
                "N": ns.n_modes,
                **{
                    a: np.asarray(v).tolist() if not isinstance(v, ArmParams) else repr(v)
                    for a, v in kw.items()
                },
            }
        )
        path = out / f"map_{name}_{key}.nc"
        if path.exists():
            ds = xr.load_dataset(path)
        else:
            ds = stability_map(
                n_modes=ns.n_modes,
                progress=not ns.quick,
                executor="serial" if ns.quick else None,
                **kw,
            )  # type: ignore[arg-type]
            with atomic_path(path) as tmp:
                ds.to_netcdf(tmp)
        fig = plot_map_slice(
            ds, "k", "k1", var="zeta_min", boundary=bd if "continuous" in name else None
        )
        save(fig, out / f"map_{name}.png")
        print(f"{name}: {int(ds.stable.sum())} of {ds.stable.size} points stable -> {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
