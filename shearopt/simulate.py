"""Deprecated module path: the simulators live in :mod:`shearopt.simulation`.

0.2.0's ``shearopt/simulate.py`` had the name of its own main function, so once any
code imported the module, ``shearopt.simulate`` (the package attribute) became the
module and ``so.simulate(...)`` raised "'module' object is not callable". The module
is now ``shearopt.simulation``; this path keeps old imports working for one release
with a DeprecationWarning, and the module object is callable (it forwards to
:func:`shearopt.simulation.simulate`), so ``so.simulate(...)`` works whichever was
imported last. It re-exports public names only.
"""

from __future__ import annotations

import sys
import types
import warnings
from typing import Any

from .simulation import Response, ResponseXY, simulate, simulate_xy

__all__ = ["simulate", "simulate_xy", "Response", "ResponseXY"]

warnings.warn(
    "shearopt.simulate is deprecated and will be removed in 0.4: import from "
    "shearopt.simulation (or use shearopt.simulate, the function, from the package)",
    DeprecationWarning,
    stacklevel=2,
)


class _CallableModule(types.ModuleType):
    """This module, callable as :func:`shearopt.simulation.simulate`."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return simulate(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
