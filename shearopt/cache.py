"""A small on-disk cache for study scripts: results keyed by a hash of their inputs."""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["input_key", "cached_json"]


def input_key(inputs: dict[str, Any]) -> str:
    """sha256 (16 hex digits) of the JSON of the inputs (sorted keys)."""
    blob = json.dumps(inputs, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def cached_json(
    cache_dir: str | os.PathLike[str], name: str, inputs: dict[str, Any], compute: Callable[[], Any]
) -> Any:
    """Return the cached JSON result for these inputs, computing and storing it if absent.
    The file is written atomically (temporary file, then rename)."""
    d = Path(cache_dir)
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"{name}-{input_key(inputs)}.json"
    if path.exists():
        return json.loads(path.read_text())["result"]
    result = compute()
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps({"inputs": inputs, "result": result}, indent=1, default=float))
    os.replace(tmp, path)
    return result
