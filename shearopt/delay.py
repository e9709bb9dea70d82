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
from .model import ModalModel
from .params import ArmParams, Gains

__all__ = [
    "modal_delay_spectrum",
    "loop_gain",
    "delay_margin",
    "DelayMargin",
    "delay_margin_map",
    "small_delay_analysis",
    "cheb_generator",
]

Array = NDArray[Any]


def _cheb(m: int) -> tuple[Array, Array]:
    """Chebyshev points x_j = cos(j pi / m) on [-1, 1] (x_0 = 1) and the differentiation
    matrix (Trefethen, Spectral Methods in MATLAB, 2000, cheb.m)."""
    j = np.arange(m + 1)
    x = np.cos(np.pi * j / m)
    c = np.where((j == 0) | (j == m), 2.0, 1.0) * (-1.0) ** j
    dx = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (dx + np.eye(m + 1))
    D -= np.diag(D.sum(axis=1))
    return x, D


def cheb_generator(A0: Array, b: Array, kc: Array, tau: float, m: int) -> Array:
    """The (n + m) x (n + m) pseudospectral generator of x' = A0 x + b v(t - tau),
    v = kc . x: the history w(theta) = v(t + theta) at theta_j = tau (x_j - 1) / 2,
    j = 1..m (w(0) = kc . x is algebraic)."""
    n = A0.shape[0]
    _, D = _cheb(m)
    D = D * (2.0 / tau)  # d/dtheta on [-tau, 0]
    G = np.zeros((n + m, n + m))
    G[:n, :n] = A0
    G[:n, n + m - 1] = b  # v(t - tau) = w(theta_m)
    G[n:, :n] = np.outer(D[1:, 0], kc)
    G[n:, n:] = D[1:, 1:]
    return G


def modal_delay_spectrum(
    model: ModalModel, gains: Gains, drift_tol: float = 1e-6, m: int | None = None
) -> Any:
    """The closed-loop spectrum of the modal model with the input delay, as a Spectrum
    (method 'modal'; see the module docstring)."""
    from .spectrum.discrete import discrete_spectrum, pde_tail, refine_roots

    p = model.params
    tau = p.input_delay
    gains = Gains.of(gains)
    A0, b, C, _ = model.input_realization()
    kc = -np.array([gains.k1, gains.k2, gains.k]) @ C
    om_top = (
        float(model.coef.omega[-2]) if model.coef.omega.size > 1 else float(model.coef.omega[0])
    )
    m = m or int(min(400, max(24, math.ceil(2.0 * om_top * tau) + 16)))

    def roots(mm: int, mdl: ModalModel, a0: Array, bb: Array, kk: Array) -> Array:
        ev = np.linalg.eigvals(cheb_generator(a0, bb, kk, tau, mm))
        ev = ev[np.isfinite(ev)]
        pol, last = refine_roots(lambda s: mdl.loop_function(s, gains), ev)
        return np.asarray(pol[np.isfinite(last)])

    v = _unique(roots(m, model, A0, b, kc))
    v2 = _unique(roots(m + m // 2 + 8, model, A0, b, kc))
    # keep the values two Chebyshev resolutions agree on
    keep = np.array([np.min(np.abs(v2 - x)) <= 1e-9 * max(abs(x), 1.0) for x in v]) if v.size else v
    v = v[keep.astype(bool)] if v.size else v
    fine = model.second_resolution()
    A2, b2, C2, _ = fine.input_realization()
    kc2 = -np.array([gains.k1, gains.k2, gains.k]) @ C2
    w = _unique(roots(m, fine, A2, b2, kc2))
    tail = pde_tail(p, gains, max(3, model.n_modes // 2))
    return discrete_spectrum(
        v,
        w,
        "modal",
        None,
        None,
        0.0,
        tail,
        drift_tol,
        {
            "n_modes": model.n_modes,
            "second_n_modes": fine.n_modes,
            "chebyshev_points": m,
            "delay_method": "pseudospectral infinitesimal generator (Breda-Maset-Vermiglio)",
        },
    )


def _unique(v: Array, tol: float = 1e-9) -> Array:
    out: list[complex] = []
    for z in sorted(v, key=lambda z: (abs(z), z.imag)):
        if all(abs(z - o) > tol * max(abs(z), 1.0) for o in out):
            out.append(complex(z))
    return np.array(out, dtype=complex)


# ---------------------------------------------------------------------------- loop gain
def _signal_response(params: ArmParams, s: Array, n_modes: int | None = None) -> Array:
    """Z(s): exact when the arm has an exact characteristic function (no modal damping),
    else the modal sum (residual form) with enough modes to pass twice the largest
    |s| evaluated (``n_modes`` overrides)."""
    if params.damping_ratio == 0:
        from .spectrum.characteristic import Loop, sensor_response

        return np.asarray(sensor_response(Loop.of(params, Gains(1.0, 0.0, 0.0)), s))
    from .model import _coefficients, modal_damping
    from .modes import cantilever_modes

    s = np.asarray(s, dtype=complex)
    if n_modes is None:
        top = float(np.abs(s).max(initial=1.0))
        n_modes = int(math.sqrt(2 * top / math.sqrt(params.alpha)) * params.length / math.pi) + 8
    n_modes = min(max(n_modes, 16), 50_000)
    modes = cantilever_modes(params, n_modes, residual=True)
    cf = _coefficients(params, modes)
    row = cf.strain if params.controller == "strain" else cf.sensor
    weight, om = row * cf.gamma, cf.omega
    b = modal_damping(params, om)
    out = np.empty(s.shape, dtype=complex)
    flat, res = s.ravel(), out.ravel()
    for i in range(0, flat.size, 256):  # bounded memory: 256 frequencies at a time
        ss = flat[i : i + 256, None]
        rig = ss * ss + params.viscous_damping * ss
        res[i : i + 256] = -np.sum(weight * rig / (ss * ss + b * ss + om**2), -1)
    return out


def _pd(params: ArmParams, s: Array) -> Array:
    if params.drive == "ideal":
        return s * s
    if params.drive == "lag":
        return (params.motor_lag * s + 1.0) * s * s
    return params.motor_lag * s**3


def loop_gain(params: ArmParams, gains: Gains, s: Any, z: Array | None = None) -> Array:
    """L(s) = c ((k1 s + k2) + k s G~ Z(s)) / Pd(s) (the loop broken at the delayed
    voltage; G~ = s for the shear rate, else 1). [-]"""
    s = np.asarray(s, dtype=complex)
    gains = Gains.of(gains)
    z = _signal_response(params, s) if z is None else z
    gs = s * s if params.controller == "shear_rate" else s
    return np.asarray(
        params.servo_gain * ((gains.k1 * s + gains.k2) + gains.k * gs * z) / _pd(params, s)
    )


def _frequency_grid(params: ArmParams, omega_max: float) -> Array:
    """Log grid fine enough for the resonances: ratio 1 + b_n/(8 omega_n), at least 1e-3."""
    from .model import modal_damping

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
        from .spectrum.exact import exact_spectrum

        return str(exact_spectrum(p0, gains, omega_max=3000.0).verdict)
    return str(ModalModel(p0, 24).spectrum(gains).verdict)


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


def high_frequency_gain(params: ArmParams, gains: Gains) -> dict[str, Any]:
    """limsup_{omega -> inf} |L(i omega)|, from |L| at its resonance peaks.

    The peaks of |L(i omega)| sit at the clamped arm's modes omega_n (the poles of Z),
    with half-width b_n / 2 (b_n the modal damping coefficient); |L| is evaluated on a
    window of +-4 b_n around each omega_n for mode indices from 5 to 2e4 (up to
    ~1e10 rad/s for the paper's arm), so no peak is missed however narrow. The
    envelope's limit is read from its last decade: it grows (limsup = inf), decays
    (0), or levels off (its last value). Undamped arms put the poles on the imaginary
    axis: limsup = inf."""
    from .model import modal_damping
    from .modes import cantilever_roots

    params = check.instance("params", params, ArmParams)
    p0 = params.replace(input_delay=0.0, voltage_limit=None)
    gains = Gains.of(gains)
    n_top = 20000 if p0.damping_ratio == 0 else 3000  # the modal sum costs O(n) per point
    ns = np.unique(np.round(np.geomspace(5, n_top, 60)).astype(int))
    bl = cantilever_roots(int(ns[-1]), p0.payload_ratio)[ns - 1]
    om = math.sqrt(p0.alpha) * (bl / p0.length) ** 2
    b = modal_damping(p0, om)
    offs = np.linspace(-4.0, 4.0, 33)
    w = om[:, None] + np.maximum(b, 1e-9 * om)[:, None] * offs[None, :]
    w = np.where(w > 0, w, om[:, None])
    env = np.abs(loop_gain(p0, gains, 1j * w)).max(axis=1)
    undamped = not p0.damped and gains.k != 0
    last = om >= om[-1] / 10
    with np.errstate(divide="ignore"):
        trend = float(np.polyfit(np.log(om[last]), np.log(np.maximum(env[last], 1e-300)), 1)[0])
    if undamped or trend > 0.05:
        limsup = float("inf")
    elif trend < -0.3:
        limsup = 0.0  # the envelope decays like a power of omega
    else:
        # levels off or decays too slowly to extrapolate: the largest peak of the last
        # decade evaluated (conservative: a loop above 1 there is destabilised by
        # delays of order 1 / omega_top)
        limsup = float(env[last].max())
    return {
        "limsup": limsup,
        "trend": trend,
        "peaks": [(float(a), float(e)) for a, e in zip(om, env)],
        "undamped": undamped,
        "max_peak": float(env.max()),
        "evaluated_up_to": float(om[-1]),
    }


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
    from .resources import check_memory, check_work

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
        from .maps import stability_map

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
        from .spectrum.exact import exact_spectrum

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
