"""What a design must meet: the specification and the default scenario.

Assumptions the paper does not give, stated here and in every design's JSON:
voltage_limit 10 V (a typical +-10 V speed-reference input), modal damping 1 %,
the experiment's gauge sensor and 8 ms period, a 2 % settling band, cart
overshoot <= 0.5 %, tip overshoot <= 2 %, spectral radius <= 0.9999 per sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import ArmParams

__all__ = ["DesignSpec", "DEFAULT_PARAMS"]

DEFAULT_PARAMS = ArmParams.paper().replace(sensor="gauges", damping_ratio=0.01, voltage_limit=10.0)


@dataclass(frozen=True)
class DesignSpec:
    """Constraints and settings of a gain design (SI units).

    Attributes
    ----------
    band : float
        Settling band relative to the final value. [-]
    tip_overshoot, cart_overshoot : float
        Largest overshoot allowed, relative. [-]
    voltage_limit : float
        |V| bound. [V]
    rho_max : float
        Largest spectral radius of the sampled loop in every scenario. [-]
    t_final : float
        Horizon of the simulated move. [s]
    k_bounds, k1_bounds, k2_bounds : (float, float)
        Search box. [V m^2], [V/m], [V/(m s)]
    """

    band: float = 0.02
    tip_overshoot: float = 0.02
    cart_overshoot: float = 0.005
    voltage_limit: float = 10.0
    rho_max: float = 0.9999
    t_final: float = 2.0
    k_bounds: tuple[float, float] = (0.0, 2.0)
    k1_bounds: tuple[float, float] = (10.0, 200.0)
    k2_bounds: tuple[float, float] = (0.0, 10.0)

    def __post_init__(self) -> None:
        for name in ("band", "tip_overshoot", "cart_overshoot"):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0 < v < 1):
                raise ValueError(f"{name} must lie in (0, 1) [-], got {v!r}")
        if not (np.isfinite(self.voltage_limit) and self.voltage_limit > 0):
            raise ValueError(f"voltage_limit must be > 0 [V], got {self.voltage_limit!r}")
        if not (0 < self.rho_max < 1):
            raise ValueError(f"rho_max must lie in (0, 1) [-], got {self.rho_max!r}")
        if not (np.isfinite(self.t_final) and self.t_final > 0):
            raise ValueError(f"t_final must be > 0 [s], got {self.t_final!r}")
        for name, unit in (("k_bounds", "V m^2"), ("k1_bounds", "V/m"), ("k2_bounds", "V/(m s)")):
            b = getattr(self, name)
            try:
                lo, hi = (float(v) for v in b)
            except (TypeError, ValueError):
                raise ValueError(f"{name} must be (lo, hi) [{unit}], got {b!r}") from None
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise ValueError(f"{name} must be finite with lo < hi [{unit}], got {b!r}")
            object.__setattr__(self, name, (lo, hi))
