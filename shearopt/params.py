"""Physical parameters of the arm and its drive, and the controller gains.

Everything is in SI units. The arm obeys (paper eq. 1)

    w_tt + alpha w'''' = -x_tt  on (0, length),
    w = w' = 0 at the root, w'' = w''' = 0 at the tip (or the tip-mass
    condition when ``payload_ratio > 0``),

where ``w`` is the deflection relative to the cart and ``x`` the cart
position. The velocity servo makes ``x_t = servo_gain * V`` and the control
law (15)/(19) is

    V = xd_t / servo_gain - k1 (x - xd) - k2 int(x - xd) - k s,

with ``s`` the sensed signal: the root shear w'''(t, 0) in SI units [m^-2]
for the paper's controller, so that the effective velocity gain of (16) is
``servo_gain * k`` [m^3 s^-1].
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

__all__ = ["ArmParams", "Gains", "PAPER_LAMBDA1"]

#: The first eigenvalue of alpha d^4/dx^4 quoted in the paper below (18). [rad^2 s^-2]
PAPER_LAMBDA1 = 246.74

SENSORS = ("point", "gauges")
CONTROLLERS = ("shear", "strain", "shear_rate")
MOTORS = ("velocity", "torque")


def _check_positive(name: str, value: float, unit: str, allow_zero: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a real number [{unit}], got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite [{unit}], got {value!r}")
    if allow_zero and value < 0:
        raise ValueError(f"{name} must be >= 0 [{unit}], got {value!r}")
    if not allow_zero and value <= 0:
        raise ValueError(f"{name} must be > 0 [{unit}], got {value!r}")


@dataclass(frozen=True)
class ArmParams:
    """The arm, its drive and its sensor; frozen, validated on creation.

    Vary it with :func:`dataclasses.replace` (or :meth:`replace`).

    Parameters
    ----------
    alpha : float
        Bending stiffness over mass per length, EI/(rho A). [N m^3 kg^-1]
    length : float
        Arm length l, root (cart) to tip. [m]
    servo_gain : float
        Cart velocity per volt of the velocity-reference drive, c = p/k_f.
        With ``motor='torque'`` the cart acceleration is
        ``servo_gain / motor_lag`` per volt. [m s^-1 V^-1]
    gauge_spacing : float
        Distance epsilon between the two strain-gauge stations used by
        ``sensor='gauges'``. [m]
    sample_time : float
        Sampling period of the digital controller in the experiment; used by
        the sampled-data analyses when they are asked for the experiment's
        rate. [s]
    sensor : {'point', 'gauges'}
        How the shear signal is measured: 'point' is w'''(t, 0) exactly,
        'gauges' is the finite difference (w''(t, eps) - w''(t, 0)) / eps of
        the experiment. [-]
    controller : {'shear', 'strain', 'shear_rate'}
        The feedback signal multiplied by k: the shear s (paper (15)), the
        root strain signal w''(t, 0) (the introduction's strain feedback; k
        then in [V m]), or the shear rate s_t (the closing remark on
        torque-type drives; k then in [V m^2 s]). [-]
    motor : {'velocity', 'torque'}
        'velocity': the speed-reference drive of the paper, ideal
        (x_t = c V) when ``motor_lag == 0`` and first order
        (motor_lag x_tt + x_t = c V) otherwise. 'torque': a torque-type drive,
        motor_lag x_tt = c V (acceleration proportional to voltage); it needs
        ``motor_lag > 0``. [-]
    motor_lag : float
        Time constant of the drive. 0 is the ideal servo. [s]
    damping_ratio : float
        Modal viscous damping ratio applied to every mode of the relative
        deflection (0 is the paper's undamped arm). [-]
    payload_ratio : float
        Tip mass over beam mass, m_tip / (rho A l). [-]
    voltage_limit : float or None
        Saturation of the drive's reference voltage, |V| <= voltage_limit;
        None means no limit. [V]

    Examples
    --------
    >>> p = ArmParams.paper()
    >>> p.length, p.servo_gain
    (0.6, 0.0925)
    >>> p.replace(damping_ratio=0.01).damping_ratio
    0.01
    """

    alpha: float = 78.91
    length: float = 0.6
    servo_gain: float = 0.0925
    gauge_spacing: float = 0.010
    sample_time: float = 0.008
    sensor: str = "point"
    controller: str = "shear"
    motor: str = "velocity"
    motor_lag: float = 0.0
    damping_ratio: float = 0.0
    payload_ratio: float = 0.0
    voltage_limit: float | None = None

    def __post_init__(self) -> None:
        _check_positive("alpha", self.alpha, "N m^3 kg^-1")
        _check_positive("length", self.length, "m")
        _check_positive("servo_gain", self.servo_gain, "m s^-1 V^-1")
        _check_positive("gauge_spacing", self.gauge_spacing, "m")
        if self.gauge_spacing >= self.length:
            raise ValueError(
                f"gauge_spacing must be < length [m], got {self.gauge_spacing!r} >= {self.length!r}"
            )
        _check_positive("sample_time", self.sample_time, "s")
        _check_positive("motor_lag", self.motor_lag, "s", allow_zero=True)
        _check_positive("damping_ratio", self.damping_ratio, "-", allow_zero=True)
        if self.damping_ratio >= 1:
            raise ValueError(f"damping_ratio must be < 1 [-], got {self.damping_ratio!r}")
        _check_positive("payload_ratio", self.payload_ratio, "-", allow_zero=True)
        if self.voltage_limit is not None:
            _check_positive("voltage_limit", self.voltage_limit, "V")
        if self.sensor not in SENSORS:
            raise ValueError(f"sensor must be one of {SENSORS} [-], got {self.sensor!r}")
        if self.controller not in CONTROLLERS:
            raise ValueError(
                f"controller must be one of {CONTROLLERS} [-], got {self.controller!r}"
            )
        if self.motor not in MOTORS:
            raise ValueError(f"motor must be one of {MOTORS} [-], got {self.motor!r}")
        if self.motor == "torque" and self.motor_lag == 0:
            raise ValueError("motor_lag must be > 0 [s] with motor='torque'")
        if self.controller == "shear_rate" and self.motor == "velocity" and self.motor_lag == 0:
            raise ValueError(
                "controller='shear_rate' needs motor_lag > 0 [s] or motor='torque': with an "
                "ideal velocity servo the shear rate feeds the cart acceleration straight "
                "back into itself (an algebraic loop whose gain grows without bound in N)"
            )

    @classmethod
    def paper(cls) -> ArmParams:
        """The experiment's values (Section III) with the paper's idealisation."""
        return cls()

    def replace(self, **changes: object) -> ArmParams:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]

    @property
    def mass_length(self) -> float:
        """Beam length plus the tip mass as an equivalent length, l (1 + payload_ratio). [m]"""
        return self.length * (1.0 + self.payload_ratio)

    @property
    def ideal_servo(self) -> bool:
        """True for the paper's ideal velocity servo x_t = c V."""
        return self.motor == "velocity" and self.motor_lag == 0

    def to_dict(self) -> dict[str, object]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Gains:
    """Controller gains of the law (15)/(19), frozen and validated.

    Parameters
    ----------
    k : float
        Gain on the sensed signal; with the shear controller it multiplies
        w'''(t, 0) in SI units, so the effective velocity gain is
        ``servo_gain * k``. [V m^2]
    k1 : float
        Proportional position gain. [V m^-1]
    k2 : float
        Integral position gain. [V m^-1 s^-1]

    Examples
    --------
    >>> Gains.paper_set_point()
    Gains(k=0.85, k1=79.2, k2=0.5)
    """

    k: float
    k1: float = 0.0
    k2: float = 0.0

    def __post_init__(self) -> None:
        for name, unit in (("k", "V m^2"), ("k1", "V m^-1"), ("k2", "V m^-1 s^-1")):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{name} must be a real number [{unit}], got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"{name} must be finite [{unit}], got {value!r}")

    @classmethod
    def paper_set_point(cls) -> Gains:
        """The set-point experiment's gains: k = 0.85, k1 = 79.2, k2 = 0.5."""
        return cls(k=0.85, k1=79.2, k2=0.5)

    @classmethod
    def paper_circle(cls) -> Gains:
        """The circle experiment's gains: k = 0.34, k1 = 79.2, k2 = 0.5."""
        return cls(k=0.34, k1=79.2, k2=0.5)

    def as_array(self) -> list[float]:
        return [float(self.k), float(self.k1), float(self.k2)]

    def replace(self, **changes: float) -> Gains:
        return dataclasses.replace(self, **changes)
