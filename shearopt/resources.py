"""Memory budget: estimate before a large allocation, refuse clearly beyond the budget.

The budget is half of the machine's physical memory unless the environment
variable ``SHEAROPT_MEMORY_BUDGET`` says otherwise (bytes, or with a suffix:
``'4G'``, ``'512M'``). Estimates are made where the size is decided (number of
modes, mesh size, simulation length, map axes), so a user who asks for
``n_modes=100000`` gets one line naming the parameter instead of a machine that
swaps for minutes.
"""

from __future__ import annotations

import os

__all__ = ["memory_budget", "check_memory", "MemoryBudgetError"]


class MemoryBudgetError(ValueError):
    """An operation would exceed the memory budget."""


def _parse(text: str) -> int:
    t = text.strip().upper().removesuffix("B")
    mult = {"K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
    if t and t[-1] in mult:
        return int(float(t[:-1]) * mult[t[-1]])
    return int(float(t))


def memory_budget() -> int:
    """Bytes one operation may allocate. [B]"""
    env = os.environ.get("SHEAROPT_MEMORY_BUDGET")
    if env:
        try:
            return max(1, _parse(env))
        except ValueError:
            raise ValueError(
                f"SHEAROPT_MEMORY_BUDGET must be a number of bytes (e.g. '4G'), got {env!r}"
            ) from None
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - exotic systems
        total = 8 * 2**30
    return int(total // 2)


def _fmt(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if n < 1024 or unit == "TiB":
            return f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} TiB"  # pragma: no cover


def check_memory(nbytes: float, what: str, hint: str) -> None:
    """Raise MemoryBudgetError if ``nbytes`` exceeds the budget; ``what`` names the
    operation and ``hint`` the parameter to change (with its unit)."""
    budget = memory_budget()
    if nbytes > budget:
        raise MemoryBudgetError(
            f"{what} would need about {_fmt(nbytes)}, more than the memory budget of "
            f"{_fmt(budget)}: {hint} (or raise SHEAROPT_MEMORY_BUDGET)"
        )
