"""The small-delay question (issue 11): the rightmost root of the exact delayed PDE loop
as the input delay tau_d -> 0, for a loop that is not delay-robust (the paper's ideal
servo) and one that is (Kelvin-Voigt damping eta = 1e-4 s), at the paper's gains.

    python studies/small_delay.py [--quick] [--out results/small_delay]

Writes small_delay.md (the table: tau_d, max Re, the root) and root_paths.png (Re and
Im of the rightmost root against tau_d, log-log; the fragile loop's root runs to
Re -> +infinity along a chain at |Im| ~ 1/tau_d, the robust loop's stays at the PI root).
Each root is cached under OUT/cache as soon as it is found.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from shearopt import ArmParams, Gains
from shearopt._atomic import atomic_write_text
from shearopt.cache import cached_json
from shearopt.delay import _max_re_with_delay, high_frequency_gain
from shearopt.plotting import _plt, save


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="results/small_delay")
    ns = ap.parse_args(argv)
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    g = Gains.paper_set_point()
    cases = {
        "ideal servo": ArmParams.paper(),
        "Kelvin-Voigt 1e-4 s": ArmParams.paper().replace(kelvin_voigt=1e-4),
    }
    taus = np.geomspace(1e-3, 1e-4, 3 if ns.quick else 5)
    rows, paths = [], {}
    for name, p in cases.items():
        hf = high_frequency_gain(p, g)
        pts = []
        for tau in taus:

            def root(p: ArmParams = p, tau: float = float(tau)) -> list[float] | str:
                try:
                    re, z = _max_re_with_delay(p, g, tau)
                except RuntimeError as exc:  # the exact count did not close: say so
                    return str(exc)
                return [re, z.real, z.imag]

            r = cached_json(out / "cache", "root", {"case": name, "tau": float(tau), "v": 1}, root)
            if isinstance(r, str):
                rows.append(f"| {name} | {tau:.3g} | - | {r} | {hf['limsup']:.4g} |")
                pts.append([np.nan, np.nan, np.nan])
                continue
            pts.append(r)
            rows.append(
                f"| {name} | {tau:.3g} | {r[0]:.6g} | {r[1]:.6g} {r[2]:+.6g}j | {hf['limsup']:.4g} |"
            )
        paths[name] = np.array(pts)
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for name, a in paths.items():
        re = a[:, 0]
        if np.any(re > 0):
            axes[0].loglog(taus[re > 0], re[re > 0], "o-", label=f"{name}: max Re > 0")
        if np.any(re <= 0):
            axes[0].loglog(taus[re <= 0], -re[re <= 0], "s--", label=f"{name}: -max Re (stable)")
        osc = np.abs(a[:, 2]) > 0
        if np.any(osc):  # a real rightmost root (the PI root) has no frequency to draw
            axes[1].loglog(taus[osc], np.abs(a[osc, 2]), "o-", label=name)
    axes[0].set_xlabel("input delay tau_d [s]")
    axes[0].set_ylabel("|max Re lambda| [1/s]")
    axes[1].set_xlabel("input delay tau_d [s]")
    axes[1].set_ylabel("|Im| of the rightmost root [rad/s]")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(
        "Rightmost root of the exact delayed PDE loop as tau_d -> 0 (k = 0.85, k1 = 79.2, k2 = 0.5)",
        fontsize=9,
    )
    save(fig, out / "root_paths.png")
    lines = [
        "# Small delays (studies/small_delay.py" + (" --quick" if ns.quick else "") + ")",
        "",
        "| loop | tau_d [s] | max Re [1/s] | rightmost root [1/s] | limsup loop gain |",
        "|---|---|---|---|---|",
        *rows,
        "",
        "A loop whose high-frequency loop gain exceeds 1 is destabilised by every small delay "
        "(Logemann, Rebarber and Weiss 1996): its rightmost root moves right as tau_d -> 0.",
    ]
    atomic_write_text(out / "small_delay.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
