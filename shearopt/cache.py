"""A small on-disk cache for study scripts: results keyed by a hash of their inputs."""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ._atomic import atomic_write_text

__all__ = ["input_key", "cached_json"]

log = logging.getLogger("shearopt")


def input_key(inputs: dict[str, Any]) -> str:
    """sha256 (16 hex digits) of the JSON of the inputs (sorted keys)."""
    blob = json.dumps(inputs, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def _canonical(inputs: Any) -> str:
    return json.dumps(inputs, sort_keys=True, default=float)


def cached_json(
    cache_dir: str | os.PathLike[str], name: str, inputs: dict[str, Any], compute: Callable[[], Any]
) -> Any:
    """Return the cached JSON result for these inputs, computing and storing it if absent.

    The file is written atomically (:mod:`shearopt._atomic`: a temporary file unique to
    the writer, then a rename), so concurrent runs never read or leave a half-written
    entry. An entry that cannot be read, or that holds other inputs, is computed again
    and replaced (with a warning), never returned."""
    d = Path(cache_dir)
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"{name}-{input_key(inputs)}.json"
    if path.exists():
        try:
            entry = json.loads(path.read_text())
            if _canonical(entry["inputs"]) == _canonical(inputs):
                return entry["result"]
            why = "it holds other inputs"
        except (OSError, ValueError, KeyError, TypeError) as exc:
            why = f"it cannot be read ({exc.__class__.__name__}: {exc})"
        log.warning("cache entry %s is computed again: %s", path, why)
    result = compute()
    atomic_write_text(
        path, json.dumps({"inputs": inputs, "result": result}, indent=1, default=float)
    )
    return result
