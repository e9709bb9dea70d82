"""Input delay in the continuous loop: spectra, delay margins and the small-delay question.

The whole voltage arrives tau_d late, x' = A0 x + b V(t - tau_d), V = K(g) C x
(the input realization of :meth:`ModalModel.input_realization`), and the exact
characteristic equation is 1 + e^{-s tau_d} L(s) = 0 with the loop gain

    L(s) = c ((k1 s + k2) + k s G~(s) Z(s)) / Pd(s),

Z the arm's signal response to the cart (exact: :func:`~shearopt.spectrum.
characteristic.sensor_response`; modal: the modal sum).

* **Modal spectrum with delay** (:func:`modal_delay_spectrum`): pseudospectral
  discretization of the infinitesimal generator of the delay equation (Breda,
  Maset and Vermiglio, SIAM J. Sci. Comput. 27(2), 2005; the method of
  DDE-BIFTOOL and TDS-CONTROL). Only the scalar voltage has a history, so the
  history is one function on [-tau_d, 0], discretized at M + 1 Chebyshev points:
  the generator matrix has n + M rows, exact for the ODE part. Every eigenvalue
  is polished by Newton steps on the modal characteristic function with the
  delay (``ModalModel.loop_function``), kept when two Chebyshev resolutions agree,
  and resolved by the drift ratio against 2N modes.
* **Delay margin** (:func:`delay_margin`): the smallest delay that destabilizes an
  exponentially stable loop. Roots cross the imaginary axis at s = i omega with
  |L(i omega)| = 1 and e^{-i omega tau} L(i omega) = -1, so
  tau* = min over the crossing frequencies of arg(-1 / L(i omega)) / omega (mod 2 pi
  / omega), the crossing frequencies found on a frequency grid that resolves the
  resonances and refined by bisection on |L| - 1 (exact L: no truncation).
  tau* = 0 when the loop is not robust to small delays or not exponentially
  stable at tau_d = 0.
* **Small delays** (:func:`small_delay_analysis`): robust iff exponentially stable
  at tau_d = 0 and limsup |L(i omega)| < 1 (Logemann, Rebarber and Weiss, SIAM J.
  Control Optim. 34(2), 1996; Datko, Lagnese and Polis, SIAM J. Control Optim.
  24(1), 1986), confirmed by tracking the roots as tau_d -> 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from . import _validate as check
from .maps import stability_map
from .model import ModalModel, modal_damping
from .params import ArmParams, Gains
from .resources import check_memory, check_work
from .spectrum.discrete import cheb_generator, modal_delay_spectrum, modal_spectrum
from .spectrum.exact import exact_spectrum
from .spectrum.loop_gain import _pd, _signal_response, high_frequency_gain, loop_gain

__all__ = [
    "modal_delay_spectrum",
    "loop_gain",
    "high_frequency_gain",
    "delay_margin",
    "DelayMargin",
    "delay_margin_map",
    "small_delay_analysis",
    "cheb_generator",
]

Array = NDArray[Any]


def _frequency_grid(params: ArmParams, omega_max: float) -> Array:
    """Log grid fine enough for the resonances: ratio 1 + b_n/(8 omega_n), at least 1e-3."""

    om1 = math.sqrt(params.alpha) * (1.875 / params.length) ** 2
    lo = 1e-3 * om1
    zeta = max(float(modal_damping(params, np.array([om1]))[0]) / (2 * om1), 1e-4)
    ratio = 1.0 + min(max(zeta / 8.0, 2e-5), 1e-3)
    n = int(math.ceil(math.log(omega_max / lo) / math.log(ratio))) + 1
    return np.geomspace(lo, omega_max, min(n, 400_000))


@dataclass(frozen=True)
class DelayMargin:
    """The smallest destabilizing input delay of one gain point.

    Attributes
    ----------
    margin : float
        tau* (0 when the loop is not robust to small delays or not exponentially
        stable without delay; inf when no crossing exists). [s]
    crossing_frequency : float
        omega at which the first root reaches the imaginary axis. [rad s^-1]
    crossings : list of (omega, tau)
        Every crossing frequency with its smallest delay. [rad/s, s]
    reason : str
    """

    margin: float
    crossing_frequency: float
    crossings: list[tuple[float, float]] = field(default_factory=list)
    reason: str = ""


_EPS = float(np.finfo(float).eps)


def _crossings(params: ArmParams, gains: Gains, w: Array, lw: Array) -> list[tuple[float, float]]:
    mag = np.abs(lw) - 1.0
    idx = np.flatnonzero(np.sign(mag[1:]) != np.sign(mag[:-1]))
    out = []

    def excess(x: float) -> float:  # |L(i omega)| - 1 at omega = e^x, smooth in x
        return float(np.abs(loop_gain(params, gains, np.array([1j * math.exp(x)])))[0] - 1.0)

    for i in idx:
        # Brent's method in ln omega to 1e-14 relative (about 8 evaluations of L where
        # the former 50-step bisection took 50)
        xa, xb = math.log(w[i]), math.log(w[i + 1])
        if excess(xa) * excess(xb) < 0:
            wc = math.exp(brentq(excess, xa, xb, xtol=1e-14, rtol=4 * _EPS))
        else:  # |L| = 1 at a grid point (to round-off): that point is the crossing
            wc = float(w[i] if abs(mag[i]) <= abs(mag[i + 1]) else w[i + 1])
        lc = complex(loop_gain(params, gains, np.array([1j * wc]))[0])
        # e^{-i w tau} L = -1  <=>  w tau = arg(-L) (mod 2 pi): the phase margin over w
        phi = float(np.angle(-lc)) % (2 * np.pi)
        out.append((wc, phi / wc))
    return out


def delay_margin(
    params: ArmParams,
    gains: Gains,
    omega_max: float = 1e6,
    stable: bool | None = None,
) -> DelayMargin:
    """tau*(k, k1, k2): the smallest input delay that destabilizes the loop.

    Parameters
    ----------
    params : ArmParams
        The arm and loop (``input_delay`` is ignored: the margin is measured from 0).
    gains : Gains
        The gains.
    omega_max : float
        Highest crossing frequency searched (beyond it the high-frequency law of |L|
        decides robustness). [rad s^-1]
    stable : bool, optional
        Exponential stability at tau_d = 0 if already known (else computed).

    Examples
    --------
    >>> p = ArmParams.paper().replace(motor_lag=0.002, viscous_damping=40.0)
    >>> dm = delay_margin(p, Gains.paper_set_point(), omega_max=1e5)
    >>> bool(0 < dm.margin < 0.5)
    True
    """
    omega_max = check.real("omega_max", omega_max, "rad s^-1", lo=0.0, lo_open=True)
    params = check.instance("params", params, ArmParams)
    stable = None if stable is None else check.boolean("stable", stable)
    gains = Gains.of(gains)
    p0 = params.replace(input_delay=0.0, voltage_limit=None)
    verdict = "not exponentially stable"
    if stable is None:
        verdict = _verdict_at_zero(p0, gains)
        stable = verdict == "exponentially stable"
    if not stable:
        return DelayMargin(0.0, float("nan"), [], f"{verdict} without delay")
    robust, why = _robust(p0, gains)
    if not robust:
        return DelayMargin(0.0, float("inf"), [], why)
    w = _frequency_grid(p0, omega_max)
    lw = loop_gain(p0, gains, 1j * w)
    cr = _crossings(p0, gains, w, lw)
    if not cr:
        return DelayMargin(float("inf"), float("nan"), [], "no crossing: |L(i omega)| < 1")
    wc, tc = min(cr, key=lambda c: c[1])
    return DelayMargin(float(tc), float(wc), [(float(a), float(b)) for a, b in cr], "")


def _verdict_at_zero(p0: ArmParams, gains: Gains) -> str:
    """The verdict of the loop without delay ('undecided' possible for a modal one)."""
    if p0.damping_ratio == 0:
        return str(exact_spectrum(p0, gains, omega_max=3000.0).verdict)
    return str(modal_spectrum(ModalModel(p0, 24), gains).verdict)


def _stable_at_zero(p0: ArmParams, gains: Gains) -> bool:
    return _verdict_at_zero(p0, gains) == "exponentially stable"


def _robust(p0: ArmParams, gains: Gains) -> tuple[bool, str]:
    """The Logemann-Rebarber-Weiss test on the high-frequency loop gain."""
    hf = high_frequency_gain(p0, gains)
    if hf["limsup"] < 1.0:
        return True, ""
    return False, (
        f"not robust to small delays: limsup |L(i omega)| = {hf['limsup']:.3g} >= 1 "
        "(Logemann-Rebarber-Weiss)"
    )


def _check_map_size(
    params: ArmParams, n_k: int, n_points: int, n_freq: int, n_stable: int | None
) -> None:
    """Refuse a delay-margin map beyond the memory or work budget, before Z is computed.

    Measured (tracemalloc and wall time, 6 x 6 grids, 2-core reference machine): the
    frequency work arrays peak at 600-650 B per frequency (at most 400 000 of them);
    the map holds two float64 results and a verdict per point (17 B); a stable,
    delay-robust point costs 320-400 ns per frequency (LAG_VISC of tests/test_delay.py,
    14 000-16 000 frequencies, 5 ms a point) and 1.1 us with Kelvin-Voigt damping (the
    report's arm, 30 000 frequencies, 32 ms), the others nothing. The estimate takes
    300 ns per frequency for every point the verdicts call stable (all of them when
    ``stable`` is not given; the stability map's own guards then apply too), plus the
    delay-robustness test of each value of k (high_frequency_gain: 3 ms with the exact
    Z of an undamped arm, 0.13 s with the modal sum of a modally damped one)."""

    grid = f"a {n_points}-point delay-margin map (axes k, k1, k2)"
    check_memory(17.0 * n_points + 650.0 * n_freq, grid, "use fewer values on the axes k, k1, k2")
    n_eval = n_points if n_stable is None else n_stable
    per_k = 3e-3 if params.damping_ratio == 0 else 0.12
    check_work(
        300e-9 * n_freq * n_eval + per_k * n_k,
        f"{grid} with {n_eval} stable points to search and {n_freq} frequencies "
        "(set by omega_max [rad/s])",
        "use fewer values on the axes k, k1, k2 [V m^2, V m^-1, V m^-1 s^-1] or a lower "
        "omega_max [rad/s]",
    )


def delay_margin_map(
    params: ArmParams,
    k: Any,
    k1: Any,
    k2: Any,
    omega_max: float = 1e6,
    stable: Any = None,
) -> Any:
    """tau* over a grid of gains (xarray Dataset ``delay_margin`` [s] and
    ``crossing_frequency`` [rad/s]). Z(i omega) is computed once on the frequency grid;
    each point is a cheap linear combination of it. ``stable`` may give the
    exponential-stability verdicts at tau_d = 0 (e.g. a stability_map's ``stable``)."""
    import xarray as xr

    if not isinstance(params, ArmParams):
        raise ValueError("params must be an ArmParams")
    ks = check.axis("k", k, "V m^2")
    k1s = check.axis("k1", k1, "V m^-1")
    k2s = check.axis("k2", k2, "V m^-1 s^-1")
    omega_max = check.real("omega_max", omega_max, "rad s^-1", lo=0.0, lo_open=True)
    shape = (ks.size, k1s.size, k2s.size)
    n_points = ks.size * k1s.size * k2s.size
    if stable is not None:
        stable = np.asarray(stable)
        if stable.size != n_points:
            raise ValueError(
                f"stable must hold one verdict per grid point ({n_points} = "
                f"{ks.size} x {k1s.size} x {k2s.size}), got {stable.size}"
            )
        stable = stable.astype(bool).reshape(shape)
    p0 = params.replace(input_delay=0.0, voltage_limit=None)
    w = _frequency_grid(p0, omega_max)
    _check_map_size(p0, ks.size, n_points, w.size, None if stable is None else int(stable.sum()))
    if stable is None:  # (before Z: the map's own guards refuse a grid too large)
        stable = stability_map(
            p0, k=ks, k1=k1s, k2=k2s, progress=False, executor="serial"
        ).stable.values
    stable = np.asarray(stable, dtype=bool).reshape(shape)
    s = 1j * w
    z = _signal_response(p0, s)
    gs = s * s if p0.controller == "shear_rate" else s
    pd = _pd(p0, s)
    c = p0.servo_gain
    margin = np.full(shape, np.nan)
    freq = np.full(shape, np.nan)
    robust_k = {float(kk): _robust(p0, Gains(float(kk), 1.0, 1.0))[0] for kk in ks}
    for i, kk in enumerate(ks):
        for j, a1 in enumerate(k1s):
            for m, a2 in enumerate(k2s):
                if not stable[i, j, m]:
                    margin[i, j, m] = 0.0
                    continue
                if not robust_k[float(kk)]:
                    margin[i, j, m] = 0.0
                    continue
                g = Gains(float(kk), float(a1), float(a2))
                lw = c * ((a1 * s + a2) + kk * gs * z) / pd
                cr = _crossings(p0, g, w, lw)
                if cr:
                    wc, tc = min(cr, key=lambda q: q[1])
                    margin[i, j, m], freq[i, j, m] = tc, wc
                else:
                    margin[i, j, m] = np.inf
    ds = xr.Dataset(
        {
            "delay_margin": (("k", "k1", "k2"), margin),
            "crossing_frequency": (("k", "k1", "k2"), freq),
        },
        coords={"k": ks, "k1": k1s, "k2": k2s},
    )
    ds.delay_margin.attrs["units"] = "s"
    ds.crossing_frequency.attrs["units"] = "rad s^-1"
    ds.attrs["method"] = (
        "exact crossing frequencies |L(i omega)| = 1 of the loop gain (characteristic function), "
        "tau* = min arg(-L)/omega; 0 where not exponentially stable or not delay-robust"
    )
    return ds


# ---------------------------------------------------------------------- small delays
def _max_re_with_delay(params: ArmParams, gains: Gains, tau: float) -> tuple[float, complex]:
    """The largest real part over the spectrum with input delay tau, in a window that
    reaches 30 / tau (where delay-driven roots appear), and its root. [s^-1]"""
    p = params.replace(input_delay=float(tau))
    omega = min(max(30.0 / tau, 3000.0), 4e5)
    if p.damping_ratio == 0:
        # The largest real part needs only the roots right of some line: a window that
        # stops at Re s = -50 1/s is counted by the argument principle like the full
        # one, at a tenth of the cost. If it holds no root, the full window decides.
        # (Kelvin-Voigt: stay right of -1/eta, where the default window ends anyway)
        edge = -50.0 if p.kelvin_voigt <= 0 else max(-50.0, -0.999 / p.kelvin_voigt)
        sp = exact_spectrum(p, gains, omega_max=omega, real_min=edge, tail=False)
        if not np.any(np.abs(sp.values) > 1e-8):
            sp = exact_spectrum(p, gains, omega_max=omega, tail=False)
    else:
        n = int(min(120, max(24, math.sqrt(omega / math.sqrt(p.alpha)) * p.length / math.pi + 4)))
        sp = modal_delay_spectrum(ModalModel(p, n), gains)
    v = sp.values[sp.resolved] if sp.method != "exact" else sp.values
    v = v[np.abs(v) > 1e-8]
    i = int(np.argmax(v.real))
    return float(v.real[i]), complex(v[i])


def small_delay_analysis(
    params: ArmParams, gains: Gains, taus: Any = (1e-3, 3e-4, 1e-4)
) -> dict[str, Any]:
    """Does stability survive every sufficiently small delay? The LRW criterion on the
    high-frequency loop gain, and the roots tracked as tau_d -> 0."""
    gains = Gains.of(gains)
    p0 = params.replace(input_delay=0.0, voltage_limit=None)
    stable0 = _stable_at_zero(p0, gains)
    hf = high_frequency_gain(p0, gains)
    track: list[dict[str, Any]] = []
    for tau in taus:
        re, root = _max_re_with_delay(p0, gains, float(tau))
        track.append({"tau": float(tau), "max_re": re, "root": [root.real, root.imag]})
    robust = bool(stable0 and hf["limsup"] < 1.0)
    confirmed = (
        all(t["max_re"] < 0 for t in track) if robust else any(t["max_re"] > 0 for t in track)
    )
    return {
        "stable_without_delay": stable0,
        "loop_gain_limsup": hf["limsup"],
        "loop_gain_trend": hf["trend"],
        "robust": robust,
        "confirmed_by_root_tracking": bool(confirmed),
        "tracking": track,
    }
