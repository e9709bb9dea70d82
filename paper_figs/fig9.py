"""Fig. 9 of Luo, Kitamura and Guo in simulation; see shearopt.figures.fig9.

python paper_figs/fig9.py [--out DIR]
"""

import sys

from shearopt.figures import script_main


def main(argv=None) -> int:
    return script_main("fig9", argv)


if __name__ == "__main__":
    sys.exit(main())
