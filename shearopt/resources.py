"""Memory and work budgets: estimate before a large allocation or a long run, refuse
clearly beyond the budget.

Memory. The budget is half of the machine's physical memory unless the environment
variable ``SHEAROPT_MEMORY_BUDGET`` says otherwise (bytes, or with a binary suffix:
``'4G'``, ``'512M'``; a positive finite number, else one ValueError naming the
variable). Estimates are made where the size is decided (number of modes, mesh size,
simulation length, map axes, frequency samples), so a user who asks for
``n_modes=100000`` gets one line naming the parameter instead of a machine that swaps
for minutes.

Work. An operation whose run time grows with an argument (the eigenvalues of
``exact_spectrum`` with ``omega_max``, the points of an in-memory map, the CasADi
build of ``ModalModel`` with ``n_modes``) estimates its run time in seconds before it
starts, from costs per unit measured on the reference machine (2 cores, the CI
machine; each caller states its measurement in a comment), and is refused beyond the
work budget: :data:`DEFAULT_WORK_BUDGET` = 60 s unless ``SHEAROPT_WORK_BUDGET`` says
otherwise (seconds, or with a suffix ``'s'``, ``'min'``, ``'h'``). The estimates are
formulas of the arguments, not timings, so the same call is refused or accepted on
every machine. Work that is resumable (a map written to a store) is not bounded.

Examples
--------
>>> import os
>>> os.environ["SHEAROPT_WORK_BUDGET"] = "2min"
>>> work_budget()
120.0
>>> del os.environ["SHEAROPT_WORK_BUDGET"]
"""

from __future__ import annotations

import math
import os

__all__ = [
    "memory_budget",
    "check_memory",
    "MemoryBudgetError",
    "work_budget",
    "check_work",
    "WorkBudgetError",
    "DEFAULT_WORK_BUDGET",
]

#: Seconds one operation may run (estimated) unless SHEAROPT_WORK_BUDGET says
#: otherwise. [s]
DEFAULT_WORK_BUDGET = 60.0


class MemoryBudgetError(ValueError):
    """An operation would exceed the memory budget."""


class WorkBudgetError(ValueError):
    """An operation would run longer than the work budget."""


def _parse(
    name: str,
    text: str,
    units: dict[str, float],
    shown: str,
    unit: str,
    lo: float,
    hi: float,
    span: str,
) -> float:
    """A finite number in [lo, hi] with an optional suffix from ``units``
    (case-insensitive), else one ValueError naming the variable (negative, zero, NaN,
    inf, an overflow such as '1e400' and garbage alike)."""
    t = text.strip().lower()
    mult = 1.0
    for suffix in sorted(units, key=len, reverse=True):
        if suffix and t.endswith(suffix):
            t, mult = t[: -len(suffix)].strip(), units[suffix]
            break
    try:
        value = float(t) * mult
    except (ValueError, OverflowError):
        value = math.nan
    if not (math.isfinite(value) and lo <= value <= hi):
        raise ValueError(
            f"{name} must be a finite number from {span} [{unit}], "
            f"optionally with a suffix {shown}, got {text!r}"
        )
    return value


_BYTES = {"": 1.0, "b": 1.0, "k": 2.0**10, "m": 2.0**20, "g": 2.0**30, "t": 2.0**40}
_BYTES.update({f"{s}b": v for s, v in list(_BYTES.items()) if s not in ("", "b")})
_BYTES.update({f"{s}ib": v for s, v in list(_BYTES.items()) if len(s) == 1 and s != "b"})
_SECONDS = {"": 1.0, "s": 1.0, "min": 60.0, "h": 3600.0}


def memory_budget() -> int:
    """Bytes one operation may allocate. [B]"""
    env = os.environ.get("SHEAROPT_MEMORY_BUDGET")
    if env is not None and env.strip():
        shown = "K, M, G or T (powers of 1024; e.g. '4G')"
        return int(
            _parse("SHEAROPT_MEMORY_BUDGET", env, _BYTES, shown, "B", 1.0, 2.0**60, "1 to 2^60")
        )
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - exotic systems
        total = 8 * 2**30
    return int(total // 2)


def work_budget() -> float:
    """Seconds one operation may run, estimated on the reference machine. [s]"""
    env = os.environ.get("SHEAROPT_WORK_BUDGET")
    if env is not None and env.strip():
        shown = "s, min or h (e.g. '10min')"
        return _parse("SHEAROPT_WORK_BUDGET", env, _SECONDS, shown, "s", 1e-3, 1e9, "0.001 to 1e9")
    return DEFAULT_WORK_BUDGET


def _fmt(n: float) -> str:
    if not math.isfinite(n):
        return "an unbounded amount"
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if n < 1024 or unit == "TiB":
            return f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} TiB"  # pragma: no cover


def _fmt_time(t: float) -> str:
    if not math.isfinite(t):
        return "unbounded time"
    if t < 120:
        return f"{t:.3g} s"
    if t < 7200:
        return f"{t / 60:.3g} min"
    if t < 2 * 86400:
        return f"{t / 3600:.3g} h"
    return f"{t / 86400:.3g} days"


def check_memory(nbytes: float, what: str, hint: str) -> None:
    """Raise MemoryBudgetError if ``nbytes`` exceeds the budget; ``what`` names the
    operation and ``hint`` the parameter to change (with its unit). An estimate that
    is not a finite number (an overflow) is beyond any budget."""
    budget = memory_budget()
    nb = float(nbytes)
    if not (nb <= budget):  # NaN and inf are refused too
        raise MemoryBudgetError(
            f"{what} would need about {_fmt(nb)}, more than the memory budget of "
            f"{_fmt(budget)}: {hint} (or raise SHEAROPT_MEMORY_BUDGET)"
        )


def check_work(seconds: float, what: str, hint: str) -> None:
    """Raise WorkBudgetError if the estimated run time ``seconds`` exceeds the work
    budget; ``what`` names the operation and the count it implies, ``hint`` the
    parameter to change (with its unit). [s]"""
    budget = work_budget()
    t = float(seconds)
    if not (t <= budget):
        raise WorkBudgetError(
            f"{what} would take about {_fmt_time(t)} (estimated), more than the work budget "
            f"of {_fmt_time(budget)}: {hint} (or raise SHEAROPT_WORK_BUDGET [s])"
        )
