"""High-frequency asymptotics of the closed-loop arm PDE (independent oracle).

Derived from ``tests/oracle/PDE_SPEC.md`` only; see ``tests/oracle/ASYMPTOTICS.md`` for the
derivations.  Pure numpy.  Nothing here imports ``shearopt``.

Notation (all SI, rho A = 1): a = alpha, l = length, c = servo_gain, k, k1, k2, tau = motor_lag,
eps = gauge_spacing, m = payload_ratio * l (tip mass), d = viscous_damping, eta = kelvin_voigt.
Beam: beta^4 = -(s^2 + d s) / (a (1 + eta s)).  Characteristic function (exact)

    F(s) = P(s) Delta0(beta) + Q(s) N(beta),
    P = Pd(s) + c e^{-s tau_d} (k1 s + k2),   Q = c k s G(s) e^{-s tau_d},
    Delta0 = 1 + ch co + m beta (sh co - ch si)            (ch = cosh(beta l), co = cos(beta l) ...)
    N = Delta0 * S[Phi],  Phi the beam shape with Phi(0) = 1.

Chain index convention: the n-th chain eigenvalue (upper half plane) is the one whose beta is close
to ``beta0 = (n pi + theta0) / l``; ``theta0`` is returned by :func:`chain_real_part_limit`.  For
the gauges the phase is not constant; the root is the one continued from ``n pi + Re z`` with z
the leading-order phase.  Use :func:`chain_root` to get the predicted eigenvalue itself (then match
computed eigenvalues by imaginary part, which is safer than matching indices).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "DEFAULTS",
    "normalize",
    "chain_real_part_limit",
    "predicted_re",
    "chain_root",
    "kv_real_chain",
    "fast_real_roots",
    "sector_function",
    "loop_gain",
    "high_frequency_loop_gain",
    "exponentially_stable_hf",
    "delay_robust",
    "delayed_chain_re",
    "delay_log_chain_re",
    "char_function_scaled",
]

DEFAULTS = dict(
    alpha=78.91,
    length=0.6,
    servo_gain=0.0925,
    k=0.85,
    k1=79.2,
    k2=0.5,
    sensor="point",
    gauge_spacing=0.01,
    controller="shear",
    motor="velocity",
    motor_lag=0.0,
    payload_ratio=0.0,
    viscous_damping=0.0,
    kelvin_voigt=0.0,
)

SQ2 = math.sqrt(2.0)


# ----------------------------------------------------------------------------------------------
# configuration helpers
# ----------------------------------------------------------------------------------------------
def normalize(config: dict) -> dict:
    """Fill defaults and add derived entries ('drive' in {'ideal','lag','torque'}, 'kind', 'm')."""
    c = dict(DEFAULTS)
    c.update(config or {})
    motor = c["motor"]
    tau = float(c["motor_lag"])
    if motor == "torque":
        if tau <= 0:
            raise ValueError("torque drive needs motor_lag > 0")
        drive = "torque"
    elif motor == "velocity":
        drive = "lag" if tau > 0 else "ideal"
    else:
        raise ValueError(f"unknown motor {motor!r}")
    ctrl = c["controller"]
    if ctrl not in ("shear", "strain", "shear_rate"):
        raise ValueError(f"unknown controller {ctrl!r}")
    if c["sensor"] not in ("point", "gauges"):
        raise ValueError(f"unknown sensor {c['sensor']!r}")
    if ctrl == "strain":
        kind = "strain"
    else:
        kind = c["sensor"]  # 'point' | 'gauges'
    c["drive"] = drive
    c["kind"] = kind
    c["rate"] = ctrl == "shear_rate"
    c["m"] = float(c["payload_ratio"]) * float(c["length"])
    return c


def _P_Q(c: dict, s, tau_d: float = 0.0):
    tau = c["motor_lag"]
    cc = c["servo_gain"]
    if c["drive"] == "torque":
        Pd = tau * s**3
    else:
        Pd = (tau * s + 1.0) * s * s
    G = s if c["rate"] else 1.0
    ed = np.exp(-s * tau_d) if tau_d else 1.0
    return Pd + cc * ed * (c["k1"] * s + c["k2"]), cc * ed * c["k"] * s * G


# ----------------------------------------------------------------------------------------------
# exact characteristic function (scaled), exact loop gain
# ----------------------------------------------------------------------------------------------
def _beta_std(c: dict, s):
    a, d, eta = c["alpha"], c["viscous_damping"], c["kelvin_voigt"]
    z = -(s * s + d * s) / (a * (1 + eta * s))
    b = complex(z) ** 0.25
    for _ in range(4):
        ang = math.atan2(b.imag, b.real)
        if -math.pi / 4 < ang <= math.pi / 4:
            break
        b = b * (-1j if ang > 0 else 1j)
    return b


def _beam_parts(c: dict, s):
    """(Delta0, N) scaled by 1/(e^{beta l} e^{|Im beta| l}); also returns log-scale and phase."""
    l = c["length"]
    m = c["m"]
    b = _beta_std(c, s)
    bl = b * l
    g = np.exp(-bl)
    M = abs(bl.imag)
    p = np.exp(1j * bl - M)
    q = np.exp(-1j * bl - M)
    gm = g * math.exp(-M)
    ch, sh = (1 + g * g) / 2, (1 - g * g) / 2
    co, si = (p + q) / 2, (p - q) / 2j
    D = gm + ch * co + m * b * (sh * co - ch * si)
    if c["kind"] == "strain":
        N = b**2 * (sh * si + m * b * (sh * co + ch * si))
    elif c["kind"] == "point":
        N = -(b**3) * (ch * si + sh * co + 2 * m * b * ch * co)
    else:
        eps = c["gauge_spacing"]
        X1 = co * ch + sh * si + gm + 2 * m * b * co * sh
        X2 = ch * si + sh * co + 2 * m * b * ch * co

        def W(r):
            x1mx2 = g * g * np.exp(b * r) * (co - si - 2 * m * b * co) + gm * np.exp(b * r)
            hyp = 0.25 * (x1mx2 + np.exp(-b * r) * (X1 + X2))
            cr, sr = np.cos(b * r), np.sin(b * r)
            return hyp + 0.5 * (X1 * cr - X2 * sr) - D * cr

        N = b**2 * (W(eps) - W(0.0)) / eps
    return D, N, bl.real + M, bl.imag


def char_function_scaled(config: dict, s, tau_d: float = 0.0):
    """Exact F(s) = Ft * exp(logscale + 1j*phase); returns (Ft, logscale, phase)."""
    c = normalize(config)
    D, N, lr, ph = _beam_parts(c, s)
    P, Q = _P_Q(c, s, tau_d)
    return P * D + Q * N, lr, ph


def loop_gain(config: dict, s) -> complex:
    """Exact L(s) with X = -L(s) e^{-s tau_d} X (loop broken at the delayed voltage)."""
    c = normalize(config)
    D, N, _, _ = _beam_parts(c, s)
    P, Q = _P_Q(c, s, 0.0)
    if c["drive"] == "torque":
        Pd = c["motor_lag"] * s**3
    else:
        Pd = (c["motor_lag"] * s + 1.0) * s * s
    return (P - Pd + Q * N / D) / Pd


# ----------------------------------------------------------------------------------------------
# reduced chain equation (drops only terms e^{-beta l} smaller)
# ----------------------------------------------------------------------------------------------
def _s_of_beta(c: dict, b):
    a, d, eta = c["alpha"], c["viscous_damping"], c["kelvin_voigt"]
    B = d + a * eta * b**4
    C = a * b**4
    disc = np.sqrt(B * B - 4 * C + 0j)
    r1, r2 = (-B + disc) / 2, (-B - disc) / 2
    return np.where(np.imag(r1) >= np.imag(r2), r1, r2)


def _chain_coeffs(c: dict, b, s, tau_d: float = 0.0):
    """A(b), B(b) with the reduced chain equation A cos(b l) + B sin(b l) = 0."""
    m = c["m"]
    P, Q = _P_Q(c, s, tau_d)
    if c["kind"] == "point":
        A = P * (1 + m * b) - Q * b**3 * (1 + 2 * m * b)
        B = -P * m * b - Q * b**3
    elif c["kind"] == "strain":
        A = P * (1 + m * b) + Q * m * b**3
        B = -P * m * b + Q * b**2 * (1 + m * b)
    else:
        e = c["gauge_spacing"]
        ce, se, ee = np.cos(b * e), np.sin(b * e), np.exp(-b * e)
        g1 = ee + ce - se - 2
        g2 = ce - 1
        A = P * (1 + m * b) + Q * b**2 / e * (0.5 * (1 + 2 * m * b) * g1 - (1 + m * b) * g2)
        B = -P * m * b + Q * b**2 / e * (0.5 * g1 + m * b * g2)
    return A, B


def _reduced(c, b, tau_d=0.0, s_fun=None):
    s = _s_of_beta(c, b) if s_fun is None else s_fun(b)
    A, B = _chain_coeffs(c, b, s, tau_d)
    bl = b * c["length"]
    return A * np.cos(bl) + B * np.sin(bl)


def _secant(f, x0, rel=1e-7, tol=1e-15, maxit=200):
    x = complex(x0)
    x1 = x * (1 + rel) + rel
    f0, f1 = f(x), f(x1)
    for _ in range(maxit):
        if f1 == f0:
            break
        x2 = x1 - f1 * (x1 - x) / (f1 - f0)
        x, f0 = x1, f1
        x1, f1 = x2, f(x2)
        if abs(x1 - x) <= tol * abs(x1):
            break
    return x1


def _theta0(c: dict):
    """Leading phase of the chain in beta l (None for gauges / KV)."""
    drive, kind, m = c["drive"], c["kind"], c["m"]
    if kind == "strain":
        kap = math.sqrt(c["alpha"]) / (c["servo_gain"] * c["k"])
        return complex(np.arctan(-1j * kap))
    if kind == "gauges":
        return None
    sensor_dominates = drive == "ideal" or c["rate"]
    if sensor_dominates:
        return -math.pi / 4 if m == 0 else math.pi / 2  # sensor zeros
    return math.pi / 2 if m == 0 else math.pi / 4  # open-loop (clamped-free[-mass]) modes


def _gauge_T(c: dict, theta):
    """Leading-order tan(beta l) = T(beta eps) for the gauges (m = 0), ideal/lag/torque drives."""
    a, cc, k, e = c["alpha"], c["servo_gain"], c["k"], c["gauge_spacing"]
    ee, ce, se = np.exp(-theta), np.cos(theta), np.sin(theta)
    g1 = ee + ce - se - 2
    g2 = ce - 1
    # leading P / b^4 and Q b^2 / (e b^4) for s = i sqrt(a) b^2
    K = cc * k * math.sqrt(a) / e
    if c["drive"] == "ideal" and not c["rate"]:
        Ph, Qh = -a, 1j * K
    else:
        # lag / torque drives: P ~ tau s^3 dominates -> open-loop modes; handled by reduced solver
        return None
    A = Ph + Qh * (0.5 * g1 - g2)
    B = Qh * 0.5 * g1
    return -A / B


def chain_root(config: dict, n: int, tau_d: float = 0.0) -> complex:
    """n-th chain eigenvalue from the reduced equation (error ~ e^{-beta l}); eta must be 0."""
    c = normalize(config)
    if c["kelvin_voigt"] > 0:
        raise ValueError("Kelvin-Voigt: the chain is real, use kv_real_chain")
    l = c["length"]
    th = _theta0(c)
    if th is None:  # gauges: fixed point of the leading-order law first
        z = 0.0
        for _ in range(60):
            b = (n * math.pi + z) / l
            T = _gauge_T(c, b * c["gauge_spacing"])
            if T is None:
                z = math.pi / 2
                break
            z_new = np.arctan(T)
            z_new = z_new + math.pi * round((np.real(z) - np.real(z_new)) / math.pi)
            if abs(z_new - z) < 1e-14:
                z = z_new
                break
            z = z_new
        b0 = (n * math.pi + z) / l
    else:
        b0 = (n * math.pi + th) / l
    b = _secant(lambda x: _reduced(c, x, tau_d), b0)
    return complex(_s_of_beta(c, b))


def _series_re(c: dict, n: int):
    """Two-/three-term expansions (x = 1/beta0); None where no series is available."""
    a, l, cc, k, k1 = c["alpha"], c["length"], c["servo_gain"], c["k"], c["k1"]
    tau, m, d = c["motor_lag"], c["m"], c["viscous_damping"]
    ck = cc * k
    drive, kind, rate = c["drive"], c["kind"], c["rate"]
    th = _theta0(c)
    if kind == "strain":
        if m != 0:
            return None
        z0 = th
        return -(2 * math.sqrt(a) / l**2) * (n * math.pi + z0.real) * z0.imag - d / 2
    if kind != "point" or th is None:
        return None
    x = l / (n * math.pi + th)
    if drive == "ideal" and not rate:
        if m == 0:
            return (
                -a / (ck * l)
                - d / 2
                + a**2 / (6 * ck**3 * l) * x**2
                + (
                    -(a**2) / (2 * ck**3 * l**2)
                    - a * k1 / (cc * k**2 * l)
                    + a * d / (2 * ck**2 * l)
                )
                * x**3
            )
        if d == 0:
            return (
                -a / (ck * l)
                + (a**2 / (6 * ck**3 * l) + a / (2 * ck * l**2 * m)) * x**2
                + (
                    -(a**2) / (2 * ck**3 * l**2)
                    - a / (2 * ck * l**2 * m**2)
                    - a * k1 / (cc * k**2 * l)
                )
                * x**3
            )
        return None
    if rate and m == 0:  # torque or lag drive with shear_rate: ideal law with ck -> ck / tau
        r = (
            -a * tau / (ck * l)
            - d / 2
            + a**2 * tau**3 / (6 * ck**3 * l) * x**2
            + (-(a**2) * tau**3 / (2 * ck**3 * l**2) + a * d * tau**2 / (2 * ck**2 * l)) * x**3
        )
        if drive == "lag":
            r -= a * tau / (ck**2 * l) * x**3
        return r
    if rate:
        return None
    if drive == "lag":
        if m == 0 or d == 0:
            return (
                -d / 2
                + (2 * ck / (a * l * tau)) * (d - 1 / tau) * x**2
                + (4 * ck**2 / (a**2 * l * tau**2)) * (1 / tau - d) * x**3
            )
        return None
    if drive == "torque" and m == 0:
        return (
            -d / 2 + 2 * ck * d / (a * l * tau) * x**2 - 4 * ck**2 * d / (a**2 * l * tau**2) * x**3
        )
    return None


def predicted_re(config: dict, n: int, method: str = "auto") -> float:
    """Predicted Re(lambda_n).

    method='series': closed-form expansion (constant + x^2 + x^3 terms, x = 1/beta0), or for
    the strain controller the linear-in-n law, or for the gauges the leading-order law
    tan(beta l) = T(beta eps); method='reduced': root of the reduced equation (error e^{-beta l});
    'auto': series if available, else reduced.  Kelvin-Voigt: far real chain (see kv_real_chain).
    """
    c = normalize(config)
    if c["kelvin_voigt"] > 0:
        return float(kv_real_chain(c, n, "far", method=method))
    if method in ("auto", "series"):
        if c["kind"] == "gauges" and c["drive"] == "ideal" and not c["rate"] and c["m"] == 0:
            b = _gauge_leading_beta(c, n)
            return float(-2 * math.sqrt(c["alpha"]) * b.real * b.imag - c["viscous_damping"] / 2)
        r = _series_re(c, n)
        if r is not None:
            return float(r)
        if method == "series":
            raise ValueError("no closed-form series for this configuration")
    return float(chain_root(c, n).real)


def _gauge_leading_beta(c: dict, n: int) -> complex:
    l, e = c["length"], c["gauge_spacing"]
    z = complex(np.arctan(_gauge_T(c, (n * math.pi) * e / l)))
    for _ in range(200):
        b = (n * math.pi + z) / l
        z_new = complex(np.arctan(_gauge_T(c, b * e)))
        z_new += math.pi * round((z.real - z_new.real) / math.pi)
        if abs(z_new - z) < 1e-15:
            z = z_new
            break
        z = z_new
    return (n * math.pi + z) / l


def _gauge_coefficient(c: dict, theta: float) -> float:
    """C(theta) with Re lambda ~ C omega^{1/2}; theta = Re(beta) eps mod 2 pi, e^{-theta} -> 0."""
    a, l, e = c["alpha"], c["length"], c["gauge_spacing"]
    K = c["servo_gain"] * c["k"] * math.sqrt(a) / e
    # z solves z = arctan T(theta + i eps Im z / l), T without the e^{-theta} term
    z = 0j
    for _ in range(200):
        th = theta + 1j * e * z.imag / l
        ce, se = np.cos(th), np.sin(th)
        T = (2 * a + 1j * K * (ce + se)) / (1j * K * (ce - se - 2))
        z_new = complex(np.arctan(T))
        if abs(z_new - z) < 1e-15:
            z = z_new
            break
        z = z_new
    return -2 * a**0.25 * z.imag / l


# ----------------------------------------------------------------------------------------------
# A: law of the chain
# ----------------------------------------------------------------------------------------------
def chain_real_part_limit(config: dict) -> dict:
    """Law of Re(lambda_n), n -> infinity.

    Returns dict(form, constant, exponent, variable, theta0, exponentially_stable_chain, law).
    form in {'constant', 'power', 'plus_infinity', 'minus_infinity'}; 'power' means
    Re ~ constant * omega^exponent -> 0; '*_infinity' means Re ~ constant * omega^exponent (or
    * n^exponent when variable == 'n').  For the gauges the coefficient oscillates with
    beta_n eps: 'constant' is None and 'constant_range' = (min, max) of C(theta).
    """
    c = normalize(config)
    a, l, cc, k = c["alpha"], c["length"], c["servo_gain"], c["k"]
    tau, m, d, eta = c["motor_lag"], c["m"], c["viscous_damping"], c["kelvin_voigt"]
    ck = cc * k
    drive, kind, rate = c["drive"], c["kind"], c["rate"]
    out = dict(variable="omega", theta0=_theta0(c) if eta == 0 else None)
    if eta > 0:
        out.update(
            form="minus_infinity",
            constant=-a * eta * (math.pi / l) ** 4,
            exponent=4,
            variable="n",
            accumulation=-1.0 / eta,
            law="real chain s_n ~ -a eta beta_n^4 + 1/eta - d, beta_n l ~ n pi + theta;"
            " second real chain -> -1/eta; finitely many complex modes",
        )
        out["exponentially_stable_chain"] = True
        return out
    if k == 0:
        raise ValueError("k = 0: open loop")
    if kind == "point":
        if drive == "ideal" or rate:
            teff = tau if rate else 1.0
            C = -a * teff / (ck * l) - d / 2
            out.update(
                form="constant",
                constant=C,
                exponent=0,
                law="Re -> -alpha*teff/(c k l) - d/2 (teff = tau for shear_rate, 1 ideal)",
            )
        elif drive == "lag":
            if d > 0:
                out.update(
                    form="constant",
                    constant=-d / 2,
                    exponent=0,
                    law="Re -> -d/2 + 2ck(d - 1/tau) x^2/(alpha l tau), x^2 ~ sqrt(a)/w",
                )
            else:
                out.update(
                    form="power",
                    constant=-2 * ck / (tau**2 * math.sqrt(a) * l),
                    exponent=-1,
                    law="Re ~ -2 c k / (tau^2 sqrt(alpha) l omega)",
                )
        else:  # torque, shear
            if d > 0:
                out.update(form="constant", constant=-d / 2, exponent=0, law="Re -> -d/2")
            else:
                out.update(
                    form="constant",
                    constant=0.0,
                    exponent=0,
                    exact=(c["k1"] == 0 and c["k2"] == 0),
                    law="Re = 0 exactly for k1 = k2 = 0 (conservative); else o(omega^-2)",
                )
    elif kind == "strain":
        if m != 0:
            out.update(form=None, constant=None, exponent=None, law="not derived (m > 0)")
            out["exponentially_stable_chain"] = None
            return out
        if drive != "ideal" or rate:
            out.update(form=None, constant=None, exponent=None, law="not derived")
            out["exponentially_stable_chain"] = None
            return out
        z0 = _theta0(c)
        C = -2 * a**0.25 * z0.imag / l
        out.update(
            form="plus_infinity" if C > 0 else "minus_infinity",
            constant=C,
            exponent=0.5,
            law="Re ~ -(2 alpha^{1/4} Im z0 / l) omega^{1/2} - d/2, tan z0 = -i sqrt(a)/(c k)",
        )
    else:  # gauges
        if drive != "ideal" or rate or m != 0:
            out.update(
                form=None, constant=None, exponent=None, law="use chain_root (reduced equation)"
            )
            out["exponentially_stable_chain"] = None
            return out
        th = np.linspace(0, 2 * math.pi, 721)
        Cs = np.array([_gauge_coefficient(c, t) for t in th])
        lo, hi = float(Cs.min()), float(Cs.max())
        out.update(
            form="minus_infinity" if hi < 0 else ("plus_infinity" if lo > 0 else None),
            constant=None,
            constant_range=(lo, hi),
            exponent=0.5,
            coefficient=lambda t, _c=c: _gauge_coefficient(_c, t),
            law="Re ~ C(beta_n eps) omega^{1/2} - d/2, C periodic (2 pi) in beta eps",
        )
    form, C = out["form"], out.get("constant")
    if form == "constant":
        stable = C < 0
    elif form == "power":
        stable = False
    elif form == "minus_infinity":
        stable = True
    else:
        stable = False
    out["exponentially_stable_chain"] = stable
    return out


# ----------------------------------------------------------------------------------------------
# Kelvin-Voigt real chains
# ----------------------------------------------------------------------------------------------
def _kv_s(c, b, which):
    a, d, eta = c["alpha"], c["viscous_damping"], c["kelvin_voigt"]
    B = d + a * eta * b**4
    C = a * b**4
    disc = math.sqrt(B * B - 4 * C)
    return (-B - disc) / 2 if which == "far" else 2 * C / (-B - disc)


def kv_real_chain(config: dict, n: int, which: str = "far", method: str = "reduced") -> float:
    """Real eigenvalues of the Kelvin-Voigt loop: 'far' (-> -inf) or 'near' (-> -1/eta).

    method='series': s from the exact quadratic a(1 + eta s) b0^4 + s^2 + d s = 0 at the leading
    phase b0 l = n pi + theta (large root ~ -a eta b0^4 + 1/eta - d for 'far', small root
    ~ -1/eta - (1 - d eta)/(a eta^3 b0^4) for 'near'); for the far chain of the point sensor
    (m = 0) b0 gets the one-step correction -arctan(q/(1-q))/l, q = Q b0^3 / P.
    """
    c = normalize(config)
    l, m = c["length"], c["m"]
    if which == "far":
        th = math.pi / 2 if m == 0 else math.pi / 4
    else:
        if c["kind"] == "point":
            th = -math.pi / 4 if m == 0 else math.pi / 2
        elif c["kind"] == "strain":
            th = 0.0 if m == 0 else None
        else:
            th = None
    if method == "series" and th is not None:
        b0 = (n * math.pi + th) / l
        if which == "far" and c["kind"] == "point" and m == 0:
            # one-step phase correction: cot(beta l) = q/(1-q), q = Q beta^3 / P at beta0
            P, Q = _P_Q(c, _kv_s(c, b0, "far"))
            q = Q * b0**3 / P
            b0 = b0 - math.atan(q / (1 - q)) / l
        return _kv_s(c, b0, which)

    def f(b):
        b = float(b)
        A, B = _chain_coeffs(c, b, _kv_s(c, b, which))
        return float(np.real(A * math.cos(b * l) + B * math.sin(b * l)))

    base = n * math.pi / l
    if th is None:
        lo, hi = base - math.pi / (2 * l), base + math.pi / (2 * l)
        grid = np.linspace(lo, hi, 401)
    else:
        grid = np.linspace(base + (th - math.pi / 2) / l, base + (th + math.pi / 2) / l, 401)
    vals = np.array([f(b) for b in grid])
    idx = np.nonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0)[0]
    if len(idx) == 0:
        raise RuntimeError("no bracket")
    ctr = (n * math.pi + (th if th is not None else 0.0)) / l
    i = idx[np.argmin(np.abs(grid[idx] - ctr))]
    x0, x1 = grid[i], grid[i + 1]
    f0 = vals[i]
    for _ in range(200):
        xm = 0.5 * (x0 + x1)
        fm = f(xm)
        if np.sign(fm) == np.sign(f0):
            x0, f0 = xm, fm
        else:
            x1 = xm
        if x1 - x0 < 1e-15 * abs(xm):
            break
    return _kv_s(c, 0.5 * (x0 + x1), which)


# ----------------------------------------------------------------------------------------------
# B: far real roots (sector around the real axis)
# ----------------------------------------------------------------------------------------------
def sector_function(config: dict, s: float, terms: bool = False):
    """Leading-exponential characteristic function on the real axis where beta^4 < 0.

    f(s) = P(s) D + Q(s) n(rho), beta = rho e^{i pi/4}, rho = |beta^4|^{1/4}:
    D = 1 + sqrt2 m rho, n_point = sqrt2 rho^3 + 2 m rho^4, n_strain = -rho^2 - sqrt2 m rho^3,
    n_gauges = (beta^2/eps) [ (1+i+2 m beta)(e^{-beta eps}+cos beta eps-sin beta eps-2)/2
                               - (1 + sqrt2 m rho)(cos beta eps - 1) ]   (real; evaluated in the
    cancellation-free form with E1 = e^{i beta eps}, E2 = e^{-beta eps}:
    (1+i+2 m beta)(E2 + (1+i) E1/2 - 2)/2 - (1 + sqrt2 m rho)(E1/2 - 1)).
    Returns f (or the list of individual terms if terms=True).
    """
    c = normalize(config)
    a, d, eta, m = c["alpha"], c["viscous_damping"], c["kelvin_voigt"], c["m"]
    z = -(s * s + d * s) / (a * (1 + eta * s))
    if z >= 0:
        raise ValueError("not in the sector (beta^4 >= 0)")
    rho = (-z) ** 0.25
    b = rho * np.exp(1j * math.pi / 4)
    D = 1 + SQ2 * m * rho
    if c["kind"] == "point":
        nn = SQ2 * rho**3 + 2 * m * rho**4
    elif c["kind"] == "strain":
        nn = -(rho**2) - SQ2 * m * rho**3
    else:
        e = c["gauge_spacing"]
        be = b * e
        E1, E2 = np.exp(1j * be), np.exp(-be)  # both decay; the growing e^{-i b e} cancels
        val = (b**2 / e) * (
            0.5 * (1 + 1j + 2 * m * b) * (E2 + 0.5 * (1 + 1j) * E1 - 2) - D * (0.5 * E1 - 1)
        )
        nn = float(np.real(val))
    tau, cc, k = c["motor_lag"], c["servo_gain"], c["k"]
    G = s if c["rate"] else 1.0
    Pd = tau * s**3 if c["drive"] == "torque" else (tau * s + 1) * s * s
    t = [Pd * D, cc * c["k1"] * s * D, cc * c["k2"] * D, cc * k * s * G * nn]
    return t if terms else sum(t)


def fast_real_roots(config: dict, omega_max: float = 0.0, rho_l_min: float = 3.0) -> dict:
    """Far real roots and the bound R.

    'roots': real zeros of the sector function with rho l >= rho_l_min (asymptotically exact,
    relative error O(e^{-sqrt2 rho l})); 'leading': closed-form leading locations;
    'R_sector': for |s| >= R_sector (in the sector |arg(+-s)| <= pi/4) the dominant term of the
    sector function is at least twice the sum of the others: no eigenvalues there;
    'R': bound for the strip |Im s| <= omega_max (max of R_sector, omega_max and the chain's |Re|
    for |Im| <= omega_max); 'R_negative' is inf for Kelvin-Voigt (real chain to -inf).
    """
    c = normalize(config)
    a, l, cc, k = c["alpha"], c["length"], c["servo_gain"], c["k"]
    tau, eta, d = c["motor_lag"], c["kelvin_voigt"], c["viscous_damping"]
    ck = cc * k
    # lower limit of validity: rho l >= rho_l_min  <=>  |s| >~ sqrt(a) (rho_l_min/l)^2
    smin = math.sqrt(a) * (rho_l_min / l) ** 2
    roots = []
    for sign in (-1.0, 1.0):
        hi = 1e12 if eta == 0 else 1e12
        if sign < 0 and eta > 0:
            hi = (1 / eta) * (1 - 1e-12)
        if sign < 0:
            lo = max(smin, 1.0001 * d)
        else:
            lo = smin
        if hi <= lo:
            continue
        grid = np.geomspace(lo, hi, 6000)
        vals = []
        for g in grid:
            vals.append(sector_function(c, sign * g))
        vals = np.sign(np.array(vals))
        for i in np.nonzero(vals[:-1] * vals[1:] < 0)[0]:
            x0, x1 = grid[i], grid[i + 1]
            f0 = sector_function(c, sign * x0)
            for _ in range(200):
                xm = 0.5 * (x0 + x1)
                fm = sector_function(c, sign * xm)
                if np.sign(fm) == np.sign(f0):
                    x0, f0 = xm, fm
                else:
                    x1 = xm
                if x1 - x0 < 1e-14 * xm:
                    break
            roots.append(float(sign * 0.5 * (x0 + x1)))
    roots.sort()
    leading = []
    if c["kind"] == "point" and c["drive"] == "ideal" and not c["rate"]:
        sig = a**1.5 / (2 * ck**2)
        if eta > 0:  # sigma^{1/2} (1 - eta sigma)^{-3/4} = a^{3/4} / (sqrt2 |c k|)
            lo_, hi_ = 0.0, 1 / eta
            for _ in range(200):
                mid = 0.5 * (lo_ + hi_)
                if math.sqrt(mid) * (1 - eta * mid) ** -0.75 < a**0.75 / (SQ2 * abs(ck)):
                    lo_ = mid
                else:
                    hi_ = mid
            sig = 0.5 * (lo_ + hi_)
        leading.append(-sig if k > 0 else sig)
    if c["drive"] == "lag" and c["kind"] == "point" and not c["rate"]:
        bb = SQ2 * ck / a**0.75
        t = (-bb + math.sqrt(bb * bb + 4 * tau)) / (2 * tau)
        leading.append(-t * t)
    if (
        c["kind"] == "gauges"
        and c["drive"] == "ideal"
        and not c["rate"]
        and c["m"] == 0
        and eta == 0
    ):
        leading += _gauge_leading_fast_roots(c)
    # R_sector: beyond R_sector the sector function stays a fixed fraction away from zero,
    # |f| >= g_inf/2 * sum|terms|, g_inf = lim |f|/sum|terms| (1 when one term dominates).
    Rs = 0.0
    for sign in (-1.0, 1.0):
        top = (1 / eta) * (1 - 1e-9) if (sign < 0 and eta > 0) else 1e14
        grid = np.geomspace(max(smin, 1.0001 * d if sign < 0 else smin), top, 3000)
        gs = []
        for g in grid:
            t = np.array(sector_function(c, sign * g, terms=True))
            gs.append(abs(t.sum()) / np.abs(t).sum())
        gs = np.array(gs)
        if sign < 0 and eta > 0:
            g_inf = 1.0  # the k-term dominates as s -> -1/eta (rho -> inf)
        else:
            g_inf = gs[-1]
        bad = np.nonzero(gs < g_inf / 2)[0]
        if len(bad):
            Rs = max(Rs, grid[min(bad[-1] + 1, len(grid) - 1)])
    if roots:
        Rs = max(Rs, 1.5 * max(abs(r) for r in roots))
    Rs = max(Rs, smin)
    out = dict(roots=roots, leading=[float(x) for x in leading], R_sector=float(Rs))
    lim = chain_real_part_limit(c) if eta == 0 else None
    chain_bound = 0.0
    if lim is not None and omega_max > 0:
        if lim["form"] in ("constant", "power"):
            chain_bound = abs(lim["constant"]) * (1.5 if lim["form"] == "constant" else 0.0)
        elif lim["exponent"] == 0.5:
            C = lim["constant"]
            if C is None:
                C = max(abs(v) for v in lim["constant_range"])
            chain_bound = 1.5 * abs(C) * math.sqrt(omega_max) + abs(d)
    R = float(max(Rs, omega_max, chain_bound))
    out["R"] = R
    out["R_positive"] = R
    out["R_negative"] = math.inf if eta > 0 else R
    return out


def _gauge_leading_fast_roots(c):
    """Leading order (k1 = k2 = 0): K' h(u) = 1, K' = c k/(eps sqrt a), u = rho eps/sqrt2,
    h(u) = 1 - e^{-u}(cos u - sin u); s = -sign(k) * 2 sqrt(a) u^2 / eps^2."""
    a, e = c["alpha"], c["gauge_spacing"]
    Kp = abs(c["servo_gain"] * c["k"]) / (e * math.sqrt(a))
    u = np.linspace(1e-6, 40, 400001)
    h = 1 - np.exp(-u) * (np.cos(u) - np.sin(u))
    g = Kp * h - 1
    idx = np.nonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0)[0]
    out = []
    for i in idx:
        u0 = u[i] - g[i] * (u[i + 1] - u[i]) / (g[i + 1] - g[i])
        out.append(-math.copysign(1.0, c["k"]) * 2 * math.sqrt(a) * u0**2 / e**2)
    return out


# ----------------------------------------------------------------------------------------------
# C: delays
# ----------------------------------------------------------------------------------------------
def high_frequency_loop_gain(config: dict) -> float:
    """limsup_{omega -> inf} |L(i omega)| (math.inf allowed)."""
    c = normalize(config)
    a, l, cc, k = c["alpha"], c["length"], c["servo_gain"], c["k"]
    tau, d, eta = c["motor_lag"], c["viscous_damping"], c["kelvin_voigt"]
    if k == 0:
        return 0.0
    if eta > 0:
        return 0.0
    if d == 0:
        return math.inf  # open-loop beam poles on the imaginary axis
    if c["drive"] in ("lag", "torque") and c["kind"] == "point" and not c["rate"]:
        return 4 * abs(cc * k) / (tau * math.sqrt(a) * l * d)
    return math.inf


def exponentially_stable_hf(config: dict) -> bool:
    """High-frequency verdict: chain and far real roots (the finitely many low-frequency
    eigenvalues are not examined here)."""
    c = normalize(config)
    lim = chain_real_part_limit(c)
    if not lim["exponentially_stable_chain"]:
        return False
    fr = fast_real_roots(c)
    return all(r < 0 for r in fr["roots"])


def delay_robust(config: dict, assume_stable_at_zero_delay: bool = True) -> bool | None:
    """Does exponential stability survive every sufficiently small input delay?

    None when the loop is not exponentially stable at tau_d = 0 (high-frequency verdict) or the
    gain is exactly 1.  Low-frequency eigenvalues are assumed stable unless
    assume_stable_at_zero_delay is False (then None is returned for undecided cases).
    """
    c = normalize(config)
    if not exponentially_stable_hf(c):
        return None
    if not assume_stable_at_zero_delay:
        return None
    g = high_frequency_loop_gain(c)
    if g < 1:
        return True
    if g > 1:
        return False
    return None


def delayed_chain_re(config: dict, n: int, tau_d: float) -> float:
    """Lag/torque drive, point shear (m = 0): Re of the n-th chain root with a small delay,
    Re ~ -d/2 + (2ck/(tau sqrt(a) l)) sin(omega_n tau_d) (first order in the residue)."""
    c = normalize(config)
    if c["drive"] not in ("lag", "torque") or c["kind"] != "point" or c["rate"]:
        raise ValueError("only for lag/torque drive with point shear")
    a, l, cc, k, tau = c["alpha"], c["length"], c["servo_gain"], c["k"], c["motor_lag"]
    b0 = (n * math.pi + _theta0(c)) / l
    w = math.sqrt(a) * b0**2
    A = 2 * cc * k / (tau * math.sqrt(a) * l)
    return -c["viscous_damping"] / 2 + A * math.sin((w + A) * tau_d)


def delay_log_chain_re(config: dict, tau_d: float, omega: float) -> float:
    """Unbounded-gain loops: a delayed root near frequency omega has Re ~ ln|L(i omega)|/tau_d
    (on the frequencies where arg(-L) - omega tau_d = 0 mod 2 pi)."""
    return math.log(abs(loop_gain(config, 1j * omega))) / tau_d
