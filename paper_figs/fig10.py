"""Fig. 10 of Luo, Kitamura and Guo in simulation; see shearopt.figures.fig10.

python paper_figs/fig10.py [--out DIR]
"""

import sys

from shearopt.figures import script_main


def main(argv=None) -> int:
    return script_main("fig10", argv)


if __name__ == "__main__":
    sys.exit(main())
