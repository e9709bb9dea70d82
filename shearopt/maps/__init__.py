"""Stability maps over the gains: the grid and its store (``grid``, ``store``), one
chunk's numerics (``kernel``), and the exact labelled maps of 2-D slices
(``labelled``)."""

from .grid import stability_map
from .kernel import REASONS, MapConfig, compute_chunk, map_point
from .labelled import exact_stable_map
from .store import MapStore, StoreError

__all__ = [
    "stability_map",
    "exact_stable_map",
    "map_point",
    "MapConfig",
    "compute_chunk",
    "REASONS",
    "MapStore",
    "StoreError",
]
