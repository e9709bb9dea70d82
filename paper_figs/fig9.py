"""Fig. 9 of Luo, Kitamura and Guo in simulation; see shearopt.figures.fig9.

python paper_figs/fig9.py [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from shearopt.figures import fig9


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="results/paper_figs")
    ns = ap.parse_args(argv)
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    nums = fig9(out)
    print(json.dumps(nums, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
