"""Sub-commands of later pipeline stages (map, simulate, reproduce)."""

from __future__ import annotations

from typing import Any


def register(sub: Any, add_params: Any, params: Any) -> None:
    return None
