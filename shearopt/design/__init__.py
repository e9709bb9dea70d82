"""Motion design: the specification (``spec``), true metrics (``metrics``), stability
certificates (``certificate``), gain optimization (``gains``) and convex reference
shaping (``shaping``)."""

from .certificate import certify
from .gains import GainDesign, optimize_gains
from .metrics import design_metrics
from .shaping import shape_reference
from .spec import DEFAULT_PARAMS, DesignSpec

__all__ = [
    "DesignSpec",
    "DEFAULT_PARAMS",
    "design_metrics",
    "certify",
    "GainDesign",
    "optimize_gains",
    "shape_reference",
]
