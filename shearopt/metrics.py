"""Response metrics: step metrics with python-control's ``step_info`` definitions,
residual vibration and tracking error."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _validate as check

__all__ = ["step_info", "residual_vibration", "tracking_error"]


def step_info(
    t: Any,
    y: Any,
    final: float | None = None,
    settling_threshold: float = 0.02,
    rise_limits: tuple[float, float] = (0.1, 0.9),
) -> dict[str, float]:
    """Step-response metrics of a sampled signal, defined as python-control's
    ``step_info`` defines them (v0.10): RiseTime between the first samples at
    rise_limits of the final value; SettlingTime at the first sample after the last
    one outside the +-settling_threshold band relative to the final value;
    Overshoot and Undershoot in percent; Peak |y| and PeakTime; SettlingMin/Max
    after the rise. Times [s], values in the signal's unit.

    Parameters
    ----------
    t : array
        Times, 1-D, finite and strictly increasing. [s]
    y : array
        Signal, real, the same length as t (NaN or inf samples are kept: a diverged
        response reads as not settled).
    final : float, optional
        Final value; default the last sample. Give the model's final value (the
        reference's target, or the DC gain) where it is known: with the last sample a
        response that has not settled reads as settled at its own end value.
    settling_threshold : float
        Relative band, in (0, 1). [-]
    rise_limits : (float, float)
        Fractions of the final value for the rise time, 0 <= lo < hi <= 1. [-]
    """
    t, y = _signal(t, y, "y", min_size=2)
    final = check.optional_real("final", final, "signal unit")
    if final == 0.0:
        raise ValueError("final must be nonzero [signal unit]: the step metrics are relative to it")
    settling_threshold = check.real(
        "settling_threshold", settling_threshold, "-", positive=True, hi=1.0, hi_open=True
    )
    r_lo, r_hi = check.pair("rise_limits", rise_limits, "-", lo=0.0, hi=1.0)
    inf = float(y[-1] if final is None else final)
    nan = float("nan")
    out = dict.fromkeys(
        (
            "RiseTime",
            "SettlingTime",
            "SettlingMin",
            "SettlingMax",
            "Overshoot",
            "Undershoot",
            "Peak",
            "PeakTime",
            "SteadyStateValue",
        ),
        nan,
    )
    if not np.isfinite(inf) or inf == 0:
        return out
    sgn = np.sign(inf)
    lo = np.nonzero(sgn * (y - r_lo * inf) >= 0)[0]
    hi = np.nonzero(sgn * (y - r_hi * inf) >= 0)[0]
    if lo.size and hi.size:
        out["RiseTime"] = float(t[hi[0]] - t[lo[0]])
        out["SettlingMin"] = float(min(y[hi[0] :].min(), inf))
        out["SettlingMax"] = float(max(y[hi[0] :].max(), inf))
    outside = np.nonzero(np.abs(y / inf - 1) >= settling_threshold)[0]
    settled = 0 if outside.size == 0 else outside[-1] + 1
    if settled < t.size:
        out["SettlingTime"] = float(t[settled])
    dy = float((sgn * y).max()) - abs(inf)  # beyond the final value, in its direction
    out["Overshoot"] = float(100.0 * dy / abs(inf)) if dy > 0 else 0.0
    y_us = y[(sgn * y).argmin()]
    out["Undershoot"] = float(-100.0 * y_us / inf) if sgn * y_us < 0 else 0.0
    ip = int(np.abs(y).argmax())
    out["Peak"] = float(abs(y[ip]))
    out["PeakTime"] = float(t[ip])
    out["SteadyStateValue"] = inf
    # settled by the horizon: inside the band over the last 10 % of the window at least
    # (with final=None the last sample is always "inside"; a still-moving response is not)
    tail = t >= t[0] + 0.9 * (t[-1] - t[0])
    out["Settled"] = bool(
        np.isfinite(out["SettlingTime"]) and np.all(np.abs(y[tail] / inf - 1) < settling_threshold)
    ) and bool(outside.size == 0 or t[outside[-1]] < t[0] + 0.9 * (t[-1] - t[0]))
    return out


def _signal(t: Any, y: Any, name: str, min_size: int = 1) -> tuple[NDArray[Any], NDArray[Any]]:
    """t [s] (1-D, finite, strictly increasing) and the real signal ``name`` beside it."""
    t = check.array("t", t, "s", min_size=min_size, increasing=True)
    y = check.array(name, y, "signal unit", finite=False)
    if y.shape != t.shape:
        raise ValueError(f"{name} must have the shape of t {t.shape} [s], got {y.shape}")
    return t, y


def residual_vibration(t: Any, deflection: Any, after: float) -> dict[str, float]:
    """Max and RMS of |w(t, l)| for t >= after. [m]"""
    t, d = _signal(t, deflection, "deflection")
    after = check.real("after", after, "s")
    m = t >= after
    if not np.any(m):
        raise ValueError(f"after={after!r} [s] lies beyond the response")
    return {"max": float(np.abs(d[m]).max()), "rms": float(np.sqrt(np.mean(d[m] ** 2)))}


def tracking_error(t: Any, y: Any, yd: Any, after: float = 0.0) -> dict[str, float]:
    """RMS and max of y - yd for t >= after. [signal unit]"""
    t, y = _signal(t, y, "y")
    _, yd = _signal(t, yd, "yd")
    after = check.real("after", after, "s")
    m = t >= after
    if not np.any(m):
        raise ValueError(f"after={after!r} [s] lies beyond the response")
    e = y - yd
    return {"rms": float(np.sqrt(np.mean(e[m] ** 2))), "max": float(np.abs(e[m]).max())}
