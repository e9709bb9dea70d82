"""The digital controller of the experiment: exact sampled-data closed loop.

Timing (the experiment's): the controller samples x, its integral and the
sensor at t_j, computes V_j, and the drive holds V_j on [t_j, t_j + T)
(zero-order hold). With ``delay=True`` the voltage computed at t_j is
applied one period later (a one-sample computation delay).

The discrete state is xi = [x, I, v, q, dq] at t_j (before the update), with v
the cart velocity. The PI integral is the controller's running sum
I_{j+1} = I_j + T (x_j - xd_j) (forward rectangle, as a C loop computes it).

* Lagged or torque drive: the plant (x, v, q, dq) with input V is discretized
  exactly (matrix exponential of the augmented matrix).
* Ideal velocity servo: x_t = c V_j on each period, so the cart velocity
  jumps at t_j and the arm receives a velocity impulse
  dq -> dq - gamma (c V_j - v_j); between samples the modes ring freely.
  The root shear after such a jump is not square-summable over the modes:
  sampled point-shear values then do not converge as N grows (the study
  ``studies/sampled_critical_gain.py`` measures this). The gauge difference
  and any drive lag regularise it.

The closed loop is xi_{j+1} = (Ad + Bd K(gains) Cy) xi_j, affine in the gains:
K = [-k1, -k2, -k] on the measurements y = [x, I, s]. No matrix exponential of
the gains is needed.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import NDArray
from scipy.optimize import brentq

from .model import ModalModel
from .params import ArmParams, Gains

__all__ = [
    "SampledLoop",
    "sampled_loop",
    "scan_shear_gain",
    "GainScan",
    "HeldPlant",
    "held_plant",
    "critical_damping",
]


@dataclass(frozen=True)
class SampledLoop:
    """Exact ZOH discretization of plant + digital law, affine in the gains.

    Attributes
    ----------
    Ad : ndarray
        Open-loop transition over one period (law off). [-]
    Bd : ndarray
        Effect of the held voltage (column). [state units per V]
    Cy : ndarray
        Measurement rows [x, I, s] (s: the chosen controller signal).
    sample_time : float
        T. [s]
    state_names : tuple
    delay : bool
        A computation delay is built in (buffer states ``V_prev1..``).
    computation_delay : float
        The delay tau_c between sampling and applying a voltage (any multiple or
        fraction of T). Ad, Bd and Cy are already augmented with it, so the closed
        loop is always Ad + Bd K Cy. [s]
    """

    Ad: NDArray[Any]
    Bd: NDArray[Any]
    Cy: NDArray[Any]
    sample_time: float
    state_names: tuple[str, ...]
    delay: bool
    computation_delay: float = 0.0

    def closed_loop(self, gains: Gains | NDArray[Any]) -> NDArray[Any]:
        """A_cl(gains) = Ad + Bd K Cy (with the delay: augmented). [-]"""
        g = np.asarray(gains.as_array() if isinstance(gains, Gains) else gains, dtype=float)
        return self.affine()[0] + np.tensordot(g, self.affine()[1], axes=1)

    def affine(self) -> tuple[NDArray[Any], NDArray[Any]]:
        """(M0, Mg) with A_cl = M0 + sum_i g_i Mg[i], g = (k, k1, k2)."""
        cached = getattr(self, "_affine_cache", None)
        if cached is not None:
            return cached  # type: ignore[no-any-return]
        # K Cy for unit gains: k -> -s row, k1 -> -x row, k2 -> -I row
        rows = [-self.Cy[2], -self.Cy[0], -self.Cy[1]]
        m0 = self.Ad.copy()
        mg = np.stack([np.outer(self.Bd, r) for r in rows])
        out = (m0, mg)
        object.__setattr__(self, "_affine_cache", out)
        return out

    def spectral_radius(self, gains: Gains) -> float:
        return float(np.max(np.abs(np.linalg.eigvals(self.closed_loop(gains)))))


@dataclass(frozen=True)
class HeldPlant:
    """The plant between samples with the voltage V held, and the jump at a sample.

    State xi = [x, I, v, q, dq] (I is the controller's sum: constant between samples).
    Between samples xi_dot = F xi + H V; at a sample where the new V takes effect,
    xi -> J xi + Jv V (the ideal servo's velocity jump and the modal kick it gives;
    identity and zero for a lagged or torque drive).

    Attributes
    ----------
    F, H : ndarray
        Continuous held-input dynamics. [1/s], [state units per V s]
    J, Jv : ndarray
        Jump at the sample instant. [-], [state units per V]
    Cy : ndarray
        Measurement rows [x, I, s] (s: the controller's signal). [SI]
    Cout : dict of ndarray
        Output rows: 'tip', 'deflection', 'shear' (sensor), 'root_strain'. [SI]
    """

    F: NDArray[Any]
    H: NDArray[Any]
    J: NDArray[Any]
    Jv: NDArray[Any]
    Cy: NDArray[Any]
    Cout: dict[str, NDArray[Any]]
    state_names: tuple[str, ...]
    servo_gain: float
    ideal: bool

    def transition(self, tau: float) -> tuple[NDArray[Any], NDArray[Any]]:
        """(A, B) over a full period tau that starts with the jump: xi(t+tau) = A xi + B V."""
        e, g = self.free(tau)
        return e @ self.J, e @ self.Jv + g

    def substeps(self, delta: float, n_sub: int) -> tuple[NDArray[Any], NDArray[Any]]:
        """(E, G) stacks with xi(t + i delta) = E[i-1] xi + G[i-1] V, i = 1..n_sub, cached."""
        cache = self.__dict__.setdefault("_sub_cache", {})
        key = (float(delta), int(n_sub))
        if key not in cache:
            e_d, g_d = self.free(delta)
            nx = e_d.shape[0]
            E = np.empty((n_sub, nx, nx))
            G = np.empty((n_sub, nx))
            ei, gi = np.eye(nx), np.zeros(nx)
            for i in range(n_sub):
                ei, gi = e_d @ ei, e_d @ gi + g_d
                E[i], G[i] = ei, gi
            cache[key] = (E, G)
        return cache[key]  # type: ignore[no-any-return]

    def free(self, tau: float) -> tuple[NDArray[Any], NDArray[Any]]:
        """(e^{F tau}, int_0^tau e^{F s} ds H): evolution with V held, no jump."""
        n = self.F.shape[0]
        big = np.zeros((n + 1, n + 1))
        big[:n, :n] = self.F * tau
        big[:n, n] = self.H * tau
        ex = scipy.linalg.expm(big)
        return ex[:n, :n], ex[:n, n]


def held_plant(
    params: ArmParams, n_modes: int = 16, residual: bool = True, model: ModalModel | None = None
) -> HeldPlant:
    """Build the held-input plant of the modal model (see :class:`HeldPlant`)."""
    p = params.replace(voltage_limit=None)
    m = model if model is not None else ModalModel(p, n_modes=n_modes, residual=residual)
    lin = m.linearize(Gains(0.0, 0.0, 0.0))
    A0, B = lin.A, lin.B
    c = p.servo_gain
    names = list(m.state_names)
    mm = m.coef.omega.size
    cf = m.coef
    if p.ideal_servo:
        # model layout [x, I, q, dq] -> [x, I, v, q, dq]; v held; acc = 0 between samples
        n = 3 + 2 * mm
        F = np.zeros((n, n))
        F[0, 2] = 1.0
        F[3:, 3:] = A0[2:, 2:]  # free modal ring (zero gains, zero acceleration)
        H = np.zeros(n)
        gam = -B[2 + mm :, 2]  # the cart acceleration enters dq as -gamma (B[:, xd_tt])
        J = np.eye(n)
        J[2, 2] = 0.0
        J[3 + mm :, 2] = gam  # dq - gamma (c V - v)
        Jv = np.zeros(n)
        Jv[2] = c
        Jv[3 + mm :] = -gam * c
        state_names = ("x", "I", "v", *names[2:])
    else:
        # model layout [x, I, v, q, dq]; V = xd_t / c at zero gains, so dF/dV = c B[:, xd_t]
        n = len(names)
        F = A0.copy()
        F[1, :] = 0.0  # the integral is the controller's sum, updated at samples
        H = c * B[:, 1]
        H[1] = 0.0
        J = np.eye(n)
        Jv = np.zeros(n)
        state_names = tuple(names)
    Cy = np.zeros((3, n))
    Cy[0, 0] = 1.0
    Cy[1, 1] = 1.0
    sig = cf.strain if p.controller == "strain" else cf.sensor
    if p.controller == "shear_rate":
        Cy[2, 3 + mm :] = sig
    else:
        Cy[2, 3 : 3 + mm] = sig
    cout = {}
    for name, row in (("deflection", cf.tip), ("shear", cf.sensor), ("root_strain", cf.strain)):
        r = np.zeros(n)
        r[3 : 3 + mm] = row
        cout[name] = r
    tip = cout["deflection"].copy()
    tip[0] = 1.0
    cout["tip"] = tip
    return HeldPlant(F, H, J, Jv, Cy, cout, state_names, c, p.ideal_servo)


def split_delay(tau: float, T: float) -> tuple[int, float]:
    """tau = (m + f) T with m an integer and f in [0, 1) (to round-off). [-]"""
    q = tau / T
    m = int(np.floor(q + 1e-9))
    f = q - m
    if f < 1e-9:
        f = 0.0
    return m, float(f)


def sampled_loop(
    params: ArmParams,
    sample_time: float | None = None,
    n_modes: int = 16,
    residual: bool = True,
    delay: bool = False,
    model: ModalModel | None = None,
    plant: HeldPlant | None = None,
) -> SampledLoop:
    """Build the exact sampled-data loop of the modal model (or of any held plant).

    Timing: the controller samples at t_j and the voltage it computes takes effect
    tau_c later (``params.input_delay``, or one period with ``delay=True``), then holds
    until the next one takes effect. With tau_c = (m + f) T the plant sees V_{j-m-1}
    on [t_j, t_j + f T) and V_{j-m} on [t_j + f T, t_{j+1}); the last m + 1 (or m)
    voltages are states of the loop (``V_prev1..``).

    Parameters
    ----------
    params : ArmParams
        Arm and loop; voltage_limit is ignored (the loop is linear).
    sample_time : float, optional
        T > 0; default ``params.sample_time``. [s]
    n_modes : int
        Retained modes N. [-]
    residual : bool
        Include the residual mode. [-]
    delay : bool
        A one-sample computation delay (the same as ``input_delay = T``). [-]
    model : ModalModel, optional
        Reuse a built model with the same params (voltage_limit=None).
    plant : HeldPlant, optional
        Close the loop around this plant instead (e.g. ``shearopt.fem.fem_held_plant``).
    """
    T = params.sample_time if sample_time is None else sample_time
    if isinstance(T, bool) or not np.isfinite(T) or T <= 0:
        raise ValueError(f"sample_time must be finite and > 0 [s], got {sample_time!r}")
    T = float(T)
    if model is None and plant is None:
        # the same loop is asked for again and again (a scan, then its radius; one N in
        # several studies): built once per process, its arrays read-only
        return _sampled_loop_cached(
            params.replace(voltage_limit=None), T, int(n_modes), bool(residual), bool(delay)
        )
    return _build_sampled_loop(params, T, n_modes, residual, delay, model, plant)


@lru_cache(maxsize=16)
def _sampled_loop_cached(
    params: ArmParams, T: float, n_modes: int, residual: bool, delay: bool
) -> SampledLoop:
    lp = _build_sampled_loop(params, T, n_modes, residual, delay, None, None)
    for a in (lp.Ad, lp.Bd, lp.Cy):
        a.setflags(write=False)
    return lp


def _build_sampled_loop(
    params: ArmParams,
    T: float,
    n_modes: int,
    residual: bool,
    delay: bool,
    model: ModalModel | None,
    plant: HeldPlant | None,
) -> SampledLoop:
    if delay and params.input_delay > 0:
        raise ValueError("give the computation delay once: delay=True or params.input_delay [s]")
    tau = T if delay else float(params.input_delay)
    m, f = split_delay(tau, T)
    if m > 1000:
        raise ValueError(f"input_delay = {tau:g} s is more than 1000 sampling periods [s]")
    hp = plant if plant is not None else held_plant(params, n_modes, residual, model)
    n = hp.F.shape[0]
    if f == 0.0:
        a1, b_new = hp.transition(T)
        b_old = np.zeros(n)
    else:
        e1, g1 = hp.free(f * T)
        e2, g2 = hp.free((1.0 - f) * T)
        a1 = e2 @ hp.J @ e1
        b_old = e2 @ hp.J @ g1
        b_new = e2 @ hp.Jv + g2
    a1 = a1.copy()
    a1[1, 0] += T  # the controller's running sum I <- I + T x (before the update of x)
    nb = m + (1 if f > 0 else 0)  # buffered past voltages V_{j-1} .. V_{j-nb}
    Ad = np.zeros((n + nb, n + nb))
    Bd = np.zeros(n + nb)
    Ad[:n, :n] = a1
    if m == 0:
        Bd[:n] = b_new  # V_j itself acts (after f T) in this period
    else:
        Ad[:n, n + m - 1] = b_new  # V_{j-m}
    if f > 0:
        Ad[:n, n + m] += b_old  # V_{j-m-1} on the first part of the period
    if nb:
        Bd[n] = 1.0  # the buffer takes V_j ...
        for i in range(1, nb):
            Ad[n + i, n + i - 1] = 1.0  # ... and shifts
    Cy = np.zeros((3, n + nb))
    Cy[:, :n] = hp.Cy
    names = (*hp.state_names, *[f"V_prev{i + 1}" for i in range(nb)])
    return SampledLoop(Ad, Bd, Cy, T, names, bool(tau > 0), tau)


@dataclass(frozen=True)
class GainScan:
    """Stability of the sampled loop along k at fixed PI gains.

    Attributes
    ----------
    k : ndarray
        Scanned shear gains. [V m^2]
    spectral_radius : ndarray
        rho(A_cl) at each k. [-]
    intervals : list of (float, float)
        Maximal stable intervals of k (edges refined by bisection). [V m^2]
    """

    k: NDArray[Any]
    spectral_radius: NDArray[Any]
    intervals: list[tuple[float, float]]

    @property
    def critical_gain(self) -> float | None:
        """k*: the upper edge of the stable interval that contains the smallest scanned
        k > 0, or None when the loop is unstable there. [V m^2]"""
        if not self.intervals:
            return None
        lo, hi = self.intervals[0]
        return hi if lo <= self.k[self.k > 0][0] else None

    @property
    def stable_at(self) -> NDArray[Any]:
        return self.spectral_radius < 1.0


def scan_shear_gain(
    params: ArmParams,
    k1: float = 79.2,
    k2: float = 0.5,
    sample_time: float | None = None,
    n_modes: int = 16,
    k_max: float = 10.0,
    n_grid: int = 401,
    residual: bool = True,
    delay: bool = False,
    loop: SampledLoop | None = None,
) -> GainScan:
    """Scan k in [0, k_max] for the sampled loop and refine the stability edges.

    Parameters
    ----------
    params : ArmParams
        Arm and loop.
    k1, k2 : float
        PI gains. [V/m], [V/(m s)]
    sample_time : float, optional
        T; default params.sample_time. [s]
    n_modes : int
        Retained modes N. [-]
    k_max : float
        Largest k scanned. [V m^2]
    n_grid : int
        Grid points (then Brent's method on rho - 1 per edge, to 1e-12). [-]
    """
    if not (np.isfinite(k_max) and k_max > 0):
        raise ValueError(f"k_max must be finite and > 0 [V m^2], got {k_max!r}")
    lp = loop or sampled_loop(params, sample_time, n_modes, residual=residual, delay=delay)
    m0, mg = lp.affine()
    ks = np.linspace(0.0, k_max, int(n_grid))
    mats = m0[None] + ks[:, None, None] * mg[0] + k1 * mg[1] + k2 * mg[2]
    rho = np.abs(np.linalg.eigvals(mats)).max(axis=1)

    def excess(k: float) -> float:
        # rho(k) - 1: continuous in k (the largest modulus of the eigenvalues)
        a = m0 + k * mg[0] + k1 * mg[1] + k2 * mg[2]
        return float(np.abs(np.linalg.eigvals(a)).max()) - 1.0

    stable = rho < 1.0
    edges = []
    for i in np.flatnonzero(stable[1:] != stable[:-1]):
        # Brent's method on the bracketed sign change of rho - 1 (10-15 spectra where a
        # bisection to the same 1e-12 V m^2 takes 40); a bracket whose ends re-evaluate
        # to one sign (rho = 1 to round-off at a grid point) keeps that grid point
        a, b = float(ks[i]), float(ks[i + 1])
        fa, fb = excess(a), excess(b)
        if fa * fb < 0:
            edges.append(float(brentq(excess, a, b, xtol=1e-12, rtol=1e-14)))
        else:
            edges.append(a if abs(fa) <= abs(fb) else b)
    intervals = []
    start = ks[0] if stable[0] else None
    for e in edges:
        if start is None:
            start = e
        else:
            intervals.append((float(start), float(e)))
            start = None
    if start is not None:
        intervals.append((float(start), float(ks[-1])))
    return GainScan(ks, rho, intervals)


def critical_damping(
    params: ArmParams,
    gains: Gains,
    sample_time: float | None = None,
    n_modes: int = 16,
    zeta_max: float = 0.2,
    tol: float = 1e-6,
) -> float | None:
    """Smallest modal damping ratio for which the sampled loop is stable (bisection;
    assumes stability is monotone in the damping, which the scans support). None if
    it is unstable even at ``zeta_max``. [-]

    (A bisection, not Brent's method: rho(zeta) - 1 is flat on the stable side, where
    the slow PI root holds rho at 1 - 5e-5, and Brent took 45 spectra where this takes 34.)"""

    def stable(z: float) -> bool:
        lp = sampled_loop(params.replace(damping_ratio=z), sample_time, n_modes)
        return lp.spectral_radius(gains) < 1.0

    if not stable(zeta_max):
        return None
    lo, hi = 0.0, zeta_max
    if stable(lo):
        return 0.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if stable(mid):
            hi = mid
        else:
            lo = mid
    return hi
