"""Gain design (0.1.0 path): the code lives in :mod:`shearopt.design`."""

from __future__ import annotations

from .design import (
    DEFAULT_PARAMS,
    DesignSpec,
    GainDesign,
    certify,
    design_metrics,
    optimize_gains,
    shape_reference,
)

__all__ = [
    "DesignSpec",
    "GainDesign",
    "optimize_gains",
    "certify",
    "shape_reference",
    "design_metrics",
    "DEFAULT_PARAMS",
]
