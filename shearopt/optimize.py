"""Gain design for the 8 ms digital loop: minimum tip settling time under overshoot,
voltage and stability-margin constraints, in one or several scenarios; a convex
reference shaping on top; an LMI stability certificate.

The sampled loop is xi_{j+1} = (Ad + Bd K(g) Cy) xi_j + reference terms, affine in
the gains g = (k, k1, k2), so the simulation is differentiable in g without a
matrix exponential of the gains (the plant is discretized once, exactly). The
settling time is not smooth; it is handled by an envelope formulation: for a
candidate T_s, IPOPT looks for gains with |tip - xd| <= band for every t >= T_s
(at every sample and half-sample), and T_s is bisected on the sampling grid. The
reported metrics are always the true ones, re-simulated with simulate() on a fine
output grid.

Assumptions the paper does not give, stated here and in every design's JSON:
voltage_limit 10 V (a typical +-10 V speed-reference input), modal damping 1 %,
the experiment's gauge sensor and 8 ms period, a 2 % settling band, cart
overshoot <= 0.5 %, tip overshoot <= 2 %, spectral radius <= 0.9999 per sample.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .params import ArmParams, Gains
from .references import DiscreteReference, SampledReference, SetPoint, as_reference
from .sampled import held_plant, sampled_loop
from .simulate import simulate

__all__ = [
    "DesignSpec",
    "GainDesign",
    "optimize_gains",
    "certify",
    "shape_reference",
    "design_metrics",
    "DEFAULT_PARAMS",
]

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


@dataclass
class GainDesign:
    """A certified design: gains, true metrics per scenario, certificate, solver log."""

    gains: Gains
    scenarios: list[ArmParams]
    sample_time: float
    n_modes: int
    spec: DesignSpec
    reference: dict[str, Any]
    metrics: list[dict[str, Any]]
    certificate: list[dict[str, Any]]
    log: list[dict[str, Any]] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def tip_settling(self) -> float:
        """Worst tip settling time over the scenarios. [s]"""
        return float(max(m["tip_settling_s"] for m in self.metrics))

    def to_json(self) -> str:
        return json.dumps(
            {
                "gains": dataclasses.asdict(self.gains),
                "scenarios": [p.to_dict() for p in self.scenarios],
                "sample_time": self.sample_time,
                "n_modes": self.n_modes,
                "spec": dataclasses.asdict(self.spec),
                "reference": self.reference,
                "metrics": self.metrics,
                "certificate": self.certificate,
                "log": self.log,
                "seconds": self.seconds,
            },
            indent=1,
            default=float,
        )

    @classmethod
    def from_json(cls, text: str) -> GainDesign:
        d = json.loads(text)
        spec = d["spec"]
        for key in ("k_bounds", "k1_bounds", "k2_bounds"):
            spec[key] = tuple(spec[key])
        return cls(
            Gains(**d["gains"]),
            [ArmParams(**p) for p in d["scenarios"]],
            d["sample_time"],
            d["n_modes"],
            DesignSpec(**spec),
            d["reference"],
            d["metrics"],
            d["certificate"],
            d.get("log", []),
            d.get("seconds", 0.0),
        )

    def reference_object(self) -> Any:
        ref = self.reference
        if ref["kind"] == "set_point":
            return SetPoint(ref["value"])
        if ref["kind"] == "discrete":
            return DiscreteReference(ref["sample_time"], np.asarray(ref["x"]))
        return SampledReference(np.asarray(ref["t"]), np.asarray(ref["x"]))

    def resimulate(self, n_modes: int | None = None) -> list[dict[str, Any]]:
        """True metrics of the stored design, recomputed from the JSON contents."""
        return [
            design_metrics(
                p,
                self.gains,
                self.reference_object(),
                self.spec,
                self.sample_time,
                n_modes or self.n_modes,
            )
            for p in self.scenarios
        ]


def design_metrics(
    params: ArmParams,
    gains: Gains,
    reference: Any,
    spec: DesignSpec,
    sample_time: float,
    n_modes: int,
    t_final: float | None = None,
    fem_elements: int | None = None,
) -> dict[str, Any]:
    """True metrics of a gain set in one scenario (simulate on a T/16 grid), in the modal
    model with ``n_modes`` or, with ``fem_elements``, in the Hermite FEM (ideal servo)."""
    tf = (t_final or spec.t_final) + 1.0
    plant = None
    if fem_elements is not None:
        from .fem import FEMModel, fem_held_plant

        plant = fem_held_plant(FEMModel(params, fem_elements))
    r = simulate(
        params,
        gains,
        reference,
        tf,
        sample_time=sample_time,
        n_modes=n_modes,
        dt=sample_time / 16,
        plant=plant,
    )
    final = float(r.xd[-1])
    m = r.metrics(after=tf / 2)
    tip_err = np.abs(r.tip - final)
    outside = np.nonzero(tip_err >= spec.band * abs(final))[0]
    settle = (
        float(r.t[outside[-1] + 1])
        if outside.size and outside[-1] + 1 < r.t.size
        else (0.0 if not outside.size else float("nan"))
    )
    cart_out = np.nonzero(np.abs(r.x - final) >= spec.band * abs(final))[0]
    cart_settle = (
        float(r.t[cart_out[-1] + 1]) if cart_out.size and cart_out[-1] + 1 < r.t.size else 0.0
    )
    rho = sampled_loop(params, sample_time, n_modes, plant=plant).spectral_radius(gains)
    return {
        "tip_settling_s": settle,
        "cart_settling_s": cart_settle,
        "tip_overshoot_pct": float(max(0.0, 100 * (r.tip.max() - final) / final)),
        "cart_overshoot_pct": float(max(0.0, 100 * (r.x.max() - final) / final)),
        "peak_voltage_V": float(np.abs(r.voltage).max()),
        "spectral_radius": rho,
        "residual_tip_vibration_m": m["residual_vibration"]["max"],
    }


def _stable_fine(
    scenarios: list[ArmParams], gains: Gains, T: float, n_modes: int, rho_max: float
) -> bool:
    """Also stable in the finer model (2 N modes): a design that leans on the missing
    modes (they alias at 8 ms) is rejected before it is certified."""
    return all(sampled_loop(p, T, 2 * n_modes).spectral_radius(gains) <= rho_max for p in scenarios)


def _feasible(metrics: list[dict[str, Any]], spec: DesignSpec) -> bool:
    return all(
        m["tip_overshoot_pct"] <= 100 * spec.tip_overshoot + 1e-9
        and m["cart_overshoot_pct"] <= 100 * spec.cart_overshoot + 1e-9
        and m["peak_voltage_V"] <= spec.voltage_limit * (1 + 1e-9)
        and m["spectral_radius"] <= spec.rho_max
        and np.isfinite(m["tip_settling_s"])
        for m in metrics
    )


class _Rollout:
    """CasADi rollout of the sampled loops of all scenarios, differentiable in g."""

    def __init__(
        self, scenarios: list[ArmParams], T: float, n_modes: int, ref: Any, t_final: float
    ) -> None:
        import casadi as ca

        self.ca = ca
        n_steps = int(round(t_final / T))
        tj = np.arange(n_steps) * T
        xd, xd_t, _ = ref(tj)
        self.t = np.concatenate([tj, tj + T / 2])
        self.final = float(ref(np.array([t_final * 10]))[0][0])
        g = ca.MX.sym("g", 3)
        outs = []
        for p in scenarios:
            hp = held_plant(p.replace(voltage_limit=None), n_modes)
            e_T, g_T = hp.free(T)
            subs = [hp.free(T * f) for f in (0.25, 0.5, 0.75)]
            nx = e_T.shape[0]
            xi = ca.SX.sym("xi", nx)
            gs = ca.SX.sym("g", 3)
            r = ca.SX.sym("r", 2)
            cy = ca.DM(hp.Cy)
            meas = ca.mtimes(cy, xi)
            c = p.servo_gain
            volt = r[1] / c - gs[1] * (meas[0] - r[0]) - gs[2] * meas[1] - gs[0] * meas[2]
            post = ca.mtimes(ca.DM(hp.J), xi) + ca.DM(hp.Jv) * volt
            bump = ca.DM.zeros(nx)
            bump[1] = 1.0
            post = post + bump * (T * (meas[0] - r[0]))
            nxt = ca.mtimes(ca.DM(e_T), post) + ca.DM(g_T) * volt
            mids = [ca.mtimes(ca.DM(e), post) + ca.DM(gv) * volt for e, gv in subs]
            ctip = ca.DM(hp.Cout["tip"]).T
            y = ca.vertcat(
                ca.mtimes(ctip, xi),
                *[ca.mtimes(ctip, m) for m in mids],
                xi[0],
                *[m[0] for m in mids],
                volt,
            )
            step = ca.Function("step", [xi, gs, r], [nxt, y])
            roll = step.mapaccum("roll", n_steps)
            rr = ca.DM(np.stack([xd, xd_t]))
            _, ys = roll(ca.DM.zeros(nx), ca.repmat(g, 1, n_steps), rr)
            outs.append(ys)
        self.g = g
        self.outputs = outs  # each 9 x n_steps: tip (4 phases), x (4 phases), V
        self.n_sub = 4
        self.n_steps = n_steps
        self.eval = ca.Function("eval", [g], outs)

    def feasibility(
        self, j_s: int, spec: DesignSpec, g0: NDArray[Any]
    ) -> tuple[NDArray[Any], float, dict[str, Any]]:
        """min sigma s.t. |tip - xd_f| <= band xd_f + sigma for samples j >= j_s (and their
        half-samples), overshoot and voltage bounds: feasible at j_s iff sigma <= 0."""
        ca = self.ca
        sig = ca.MX.sym("sigma")
        x = ca.vertcat(self.g, sig)
        xf = self.final
        cons, lb, ub = [], [], []
        m = self.n_sub
        band = 0.97 * spec.band * xf  # a small margin for what falls between the phases
        for ys in self.outputs:
            tip = ca.horzcat(*[ys[i, :] for i in range(m)])
            cart = ca.horzcat(*[ys[m + i, :] for i in range(m)])
            volt = ys[2 * m, :]
            late = np.zeros(m * self.n_steps, dtype=bool)
            for i in range(m):
                late[i * self.n_steps + j_s : (i + 1) * self.n_steps] = True
            idx = np.flatnonzero(late)
            err = tip[:, idx] - xf
            cons += [ca.vec(err - sig), ca.vec(err + sig)]
            lb += [-np.inf * np.ones(idx.size), -band * np.ones(idx.size)]
            ub += [band * np.ones(idx.size), np.inf * np.ones(idx.size)]
            cons += [ca.vec(tip), ca.vec(cart), ca.vec(volt)]
            nm = m * self.n_steps
            lb += [
                -np.inf * np.ones(nm),
                -np.inf * np.ones(nm),
                -spec.voltage_limit * np.ones(self.n_steps),
            ]
            ub += [
                xf * (1 + 0.97 * spec.tip_overshoot) * np.ones(nm),
                xf * (1 + 0.97 * spec.cart_overshoot) * np.ones(nm),
                spec.voltage_limit * np.ones(self.n_steps),
            ]
        nlp = {"x": x, "f": sig, "g": ca.vertcat(*cons)}
        opts = {
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "print_time": False,
            "ipopt.max_iter": 100,
            "ipopt.tol": 1e-8,
        }
        solver = ca.nlpsol("feas", "ipopt", nlp, opts)
        lbx = [spec.k_bounds[0], spec.k1_bounds[0], spec.k2_bounds[0], -band]
        ubx = [spec.k_bounds[1], spec.k1_bounds[1], spec.k2_bounds[1], 10 * xf]
        res = solver(
            x0=np.append(g0, 0.0), lbx=lbx, ubx=ubx, lbg=np.concatenate(lb), ubg=np.concatenate(ub)
        )
        sol = np.array(res["x"]).ravel()
        stats = solver.stats()
        return (
            sol[:3],
            float(sol[3]),
            {"status": stats["return_status"], "iter": stats["iter_count"]},
        )


def _grid_search(
    scenarios: list[ArmParams], T: float, n_modes: int, ref: Any, spec: DesignSpec, n: int
) -> list[tuple[float, NDArray[Any], list[dict[str, Any]]]]:
    """Coarse global check: true metrics on a grid of gains; feasible points by settling time."""
    out = []
    # interior points of the box (k2 = 0 leaves the integral undriven: rho = 1)
    ks = np.linspace(spec.k_bounds[0], spec.k_bounds[1], n + 2)[1:-1]
    k1s = np.geomspace(spec.k1_bounds[0], spec.k1_bounds[1], n + 2)[1:-1]
    k2s = np.geomspace(max(spec.k2_bounds[0], 0.1), spec.k2_bounds[1], n + 2)[1:-1]
    loops = [sampled_loop(p, T, n_modes) for p in scenarios]
    for k in ks:
        for k1 in k1s:
            for k2 in k2s:
                g = Gains(float(k), float(k1), float(k2))
                if any(lp.spectral_radius(g) > spec.rho_max for lp in loops):
                    continue
                ms = [design_metrics(p, g, ref, spec, T, n_modes) for p in scenarios]
                if _feasible(ms, spec) and _stable_fine(scenarios, g, T, n_modes, spec.rho_max):
                    out.append((max(m["tip_settling_s"] for m in ms), np.array(g.as_array()), ms))
    out.sort(key=lambda item: item[0])
    return out


def optimize_gains(
    params: ArmParams | None = None,
    reference: Any = None,
    spec: DesignSpec | None = None,
    sample_time: float = 0.008,
    n_modes: int = 12,
    scenarios: list[dict[str, Any]] | None = None,
    starts: int = 3,
    grid: int = 5,
    start_gains: Gains | None = None,
    objective: str = "tip_settling",
    constraints: DesignSpec | None = None,
) -> GainDesign:
    """Minimise the worst tip settling time (2 % band) over the scenarios.

    Parameters
    ----------
    params : ArmParams, optional
        Base configuration; default ``DEFAULT_PARAMS`` (gauges, 1 % damping, 10 V).
    reference : optional
        Default SetPoint(0.1). [m]
    spec : DesignSpec, optional
        Constraints (overshoot, voltage, rho_max, horizon, search box).
    sample_time : float
        Controller period T. [s]
    n_modes : int
        Modes of the design model. [-]
    scenarios : list of dict, optional
        Changes to ``params`` for each scenario (e.g. ``{"payload_ratio": 0.5}``);
        default one scenario, params itself.
    starts : int
        IPOPT starts (the best grid points, and the paper's gains). [-]
    grid : int
        Points per gain axis of the coarse global grid. [-]
    start_gains : Gains, optional
        An extra start (default the paper's set-point gains).
    objective : {'tip_settling'}
        What is minimised: the worst 2 % tip settling time over the scenarios.
    constraints : DesignSpec, optional
        The same as ``spec`` (either name may be used).

    Raises
    ------
    RuntimeError
        When no start gives gains that meet every constraint in every scenario.
    """
    t0 = time.perf_counter()
    if objective != "tip_settling":
        raise ValueError(f"objective must be 'tip_settling', got {objective!r}")
    if spec is not None and constraints is not None:
        raise ValueError("give the constraints once: spec or constraints")
    spec = spec or constraints
    base = DEFAULT_PARAMS if params is None else params
    spec = spec or DesignSpec(voltage_limit=base.voltage_limit or 10.0)
    ref = as_reference(SetPoint(0.1) if reference is None else reference)
    if not (np.isfinite(sample_time) and sample_time > 0):
        raise ValueError(f"sample_time must be finite and > 0 [s], got {sample_time!r}")
    scen = [base.replace(**s) for s in (scenarios or [{}])]
    scen = [p.replace(voltage_limit=None) for p in scen]  # the constraint is explicit in the NLP
    log: list[dict[str, Any]] = []
    glob = _grid_search(scen, sample_time, n_modes, ref, spec, grid)
    log.append(
        {
            "stage": "grid",
            "feasible_points": len(glob),
            "best_settling_s": glob[0][0] if glob else None,
        }
    )
    if not glob:
        raise RuntimeError(
            "optimize_gains: no point of the coarse grid meets every constraint in every scenario; "
            "relax the spec (overshoot, rho_max, t_final) or move the search box"
        )
    roll = _Rollout(scen, sample_time, n_modes, ref, spec.t_final)
    T = sample_time
    inits = [g for _, g, _ in glob[: max(1, starts - 1)]]
    inits.append(np.array((start_gains or Gains.paper_set_point()).as_array()))
    best: tuple[float, NDArray[Any], list[dict[str, Any]]] | None = glob[0] if glob else None
    for g0 in inits:
        lo, hi = 0, roll.n_steps - 1
        g_cur = np.array(g0, dtype=float)
        if best is not None:
            hi = min(hi, int(np.ceil(best[0] / T)))
        while hi - lo > 1:
            mid = (lo + hi) // 2
            g_new, sigma, st = roll.feasibility(mid, spec, g_cur)
            ok = sigma <= 0
            ms: list[dict[str, Any]] = []
            if ok:
                gg = Gains(*map(float, g_new))
                ms = [design_metrics(p, gg, ref, spec, T, n_modes) for p in scen]
                ok = _feasible(ms, spec) and _stable_fine(scen, gg, T, n_modes, spec.rho_max)
            log.append(
                {
                    "stage": "bisection",
                    "start": g0.tolist(),
                    "j_s": mid,
                    "sigma": sigma,
                    "gains": g_new.tolist(),
                    "accepted": bool(ok),
                    **st,
                }
            )
            if ok:
                hi = mid
                g_cur = g_new
                worst = max(m["tip_settling_s"] for m in ms)
                if best is None or worst < best[0]:
                    best = (worst, g_new, ms)
            else:
                lo = mid
    if best is None:
        raise RuntimeError(
            "optimize_gains: no gains meet the constraints in every scenario "
            "(spectral radius, overshoot, voltage); relax the spec or the search box"
        )
    gains = Gains(*map(float, best[1]))
    cert = [certify(sampled_loop(p, T, n_modes).closed_loop(gains), spec.rho_max) for p in scen]
    cert += [
        certify(sampled_loop(p, T, 2 * n_modes).closed_loop(gains), spec.rho_max)
        | {"n_modes": 2 * n_modes}
        for p in scen
    ]
    if not all(c["certified"] for c in cert):
        raise RuntimeError(
            f"optimize_gains: the best design {gains} could not be certified: {cert}"
        )
    refd: dict[str, Any] = (
        {"kind": "set_point", "value": float(ref.value)}
        if isinstance(ref, SetPoint)
        else {
            "kind": "sampled",
            "t": list(np.arange(0, spec.t_final + T, T)),
            "x": list(ref(np.arange(0, spec.t_final + T, T))[0]),
        }
    )
    return GainDesign(
        gains, scen, T, n_modes, spec, refd, best[2], cert, log, time.perf_counter() - t0
    )


def certify(a_cl: NDArray[Any], rho: float) -> dict[str, Any]:
    """LMI certificate of |eig(A)| <= rho: find P with P >= I and A' P A <= rho^2 P
    (cvxpy; Clarabel, else SCS), then verify with eigvalsh. The state is scaled first
    (diagonal balancing) so the SDP is well conditioned; P is returned in those units."""
    import cvxpy as cp
    import scipy.linalg

    a = np.asarray(a_cl, dtype=float)
    ab, _ = scipy.linalg.matrix_balance(a, permute=False, separate=True)
    n = ab.shape[0]
    radius = float(np.max(np.abs(np.linalg.eigvals(a))))
    out: dict[str, Any] = {"spectral_radius": radius, "rho": rho, "certified": False}
    if radius >= rho:
        out["reason"] = "spectral radius above rho"
        return out
    P = cp.Variable((n, n), symmetric=True)
    margin = 1e-7
    cons = [P >> np.eye(n), rho**2 * P - ab.T @ P @ ab >> margin * np.eye(n)]
    prob = cp.Problem(cp.Minimize(cp.trace(P) / n), cons)
    solver = "CLARABEL" if "CLARABEL" in cp.installed_solvers() else "SCS"
    try:
        prob.solve(solver=solver)
    except cp.error.SolverError as exc:  # pragma: no cover - solver trouble
        out["reason"] = f"solver error: {exc}"
        return out
    out["solver"], out["status"] = solver, prob.status
    if P.value is None:
        out["reason"] = "no solution"
        return out
    pv = 0.5 * (P.value + P.value.T)
    e1 = float(np.linalg.eigvalsh(pv).min())
    e2 = float(np.linalg.eigvalsh(rho**2 * pv - ab.T @ pv @ ab).min())
    out.update({"min_eig_P": e1, "min_eig_decrease": e2, "certified": bool(e1 > 0 and e2 > 0)})
    if not out["certified"]:
        # fall back: the discrete Lyapunov solution for A / rho, verified the same way
        pl = scipy.linalg.solve_discrete_lyapunov((ab / rho).T, np.eye(n))
        pl = 0.5 * (pl + pl.T)
        e1 = float(np.linalg.eigvalsh(pl).min())
        e2 = float(np.linalg.eigvalsh(rho**2 * pl - ab.T @ pl @ ab).min())
        out.update(
            {
                "lyapunov_min_eig_P": e1,
                "lyapunov_min_eig_decrease": e2,
                "certified": bool(e1 > 0 and e2 > 0),
                "method": "dlyap",
            }
        )
    else:
        out["method"] = "lmi"
    return out


def shape_reference(
    params: ArmParams,
    gains: Gains,
    sample_time: float = 0.008,
    n_modes: int = 12,
    spec: DesignSpec | None = None,
    target: float = 0.1,
    scenarios: list[dict[str, Any]] | None = None,
    horizon: float = 1.0,
) -> dict[str, Any]:
    """Minimum-time tip settling by shaping the sampled reference r_j (cvxpy LP).

    The loop is linear in the reference: the controller gets r_j and the feedforward
    (r_{j+1} - r_j) / T; tip, cart and V are affine maps of r. For a candidate
    settling index, an LP asks for r with |tip - target| <= band target afterwards,
    |V| <= voltage_limit, tip and cart overshoot bounds, and r = target at the end;
    the index is bisected over a ``horizon`` [s] (the reference is held at the target
    over its last tenth). Returns the reference, its settling time and the
    velocity-limited lower bound target / (c V_lim). [m, s]
    """
    import cvxpy as cp

    spec = spec or DesignSpec()
    T = sample_time
    if not (np.isfinite(horizon) and horizon > 0):
        raise ValueError(f"horizon must be > 0 [s], got {horizon!r}")
    n = int(round(horizon / T))
    scen = [params.replace(voltage_limit=None, **s) for s in (scenarios or [{}])]
    maps = []
    for p in scen:
        lp = sampled_loop(p, T, n_modes)
        hp = held_plant(p, n_modes)
        a_cl = lp.closed_loop(gains)
        c = p.servo_gain
        # xi_{j+1} = A xi_j + bq r_j + bv v_j, with V_j = K y_j + v_j / c + k1 r_j
        bq = hp.transition(T)[1] * gains.k1
        bq = bq.copy()
        bq[1] += -T
        bv = hp.transition(T)[1] / c
        kz = -gains.k1 * lp.Cy[0] - gains.k2 * lp.Cy[1] - gains.k * lp.Cy[2]
        ctip = hp.Cout["tip"]
        # tip between samples, t_j + f T: C e_f (J xi + Jv V) + C g_f V, V = kz xi + direct terms
        rows_x, rows_v = [], []
        for f in (0.25, 0.5, 0.75):
            e_f, g_f = hp.free(f * T)
            rows_x.append(ctip @ e_f @ hp.J)
            rows_v.append(ctip @ (e_f @ hp.Jv + g_f))
        n_out = 3 + len(rows_x)
        hr = np.zeros((n_out, n))
        hv = np.zeros((n_out, n))
        xr, xv = bq.copy(), bv.copy()
        for j in range(1, n):
            for h, xx in ((hr, xr), (hv, xv)):
                h[:3, j] = [ctip @ xx, xx[0], kz @ xx]
                h[3:, j] = [(cx + cv * kz) @ xx for cx, cv in zip(rows_x, rows_v)]
            xr, xv = a_cl @ xr, a_cl @ xv
        hr[2, 0] += gains.k1
        hv[2, 0] += 1 / c
        for i, cv in enumerate(rows_v):
            hr[3 + i, 0] += cv * gains.k1
            hv[3 + i, 0] += cv / c
        idx = np.arange(n)
        lag = idx[:, None] - idx[None, :]
        toe = [np.where(lag >= 0, h[..., np.clip(lag, 0, n - 1)], 0.0) for h in (hr, hv)]
        maps.append(toe)
    d = (np.eye(n, k=1) - np.eye(n)) / T
    d[-1, :] = 0.0

    def feasible(js: int) -> tuple[bool, Any]:
        r = cp.Variable(n)
        cons = [r[0] == 0.0, r[-max(1, n // 10) :] == target]
        v = d @ r
        for tr, tv in maps:
            tip = tr[0] @ r + tv[0] @ v
            cart = tr[1] @ r + tv[1] @ v
            volt = tr[2] @ r + tv[2] @ v
            cons += [
                cp.abs(tip[js:] - target) <= 0.9 * spec.band * target,
                tip <= target * (1 + 0.97 * spec.tip_overshoot),
            ]
            for i in range(3, tr.shape[0]):
                between = tr[i] @ r + tv[i] @ v
                cons += [
                    cp.abs(between[js:] - target) <= 0.9 * spec.band * target,
                    between <= target * (1 + 0.97 * spec.tip_overshoot),
                ]
            cons += [cart <= target * (1 + spec.cart_overshoot), cp.abs(volt) <= spec.voltage_limit]
        prob = cp.Problem(cp.Minimize(cp.sum_squares(d @ r) * T * 1e-6), cons)
        try:
            prob.solve(solver="CLARABEL" if "CLARABEL" in cp.installed_solvers() else "SCS")
        except cp.error.SolverError:
            return False, None
        return prob.status in ("optimal", "optimal_inaccurate"), r.value

    lo, hi = 0, n - 1
    ok, best = feasible(hi)
    if not ok:
        raise RuntimeError("shape_reference: infeasible even at the end of the horizon")
    while hi - lo > 1:
        mid = (lo + hi) // 2
        ok, val = feasible(mid)
        if ok:
            hi, best = mid, val
        else:
            lo = mid
    tj = np.arange(n) * T
    c = scen[0].servo_gain
    return {
        "t": tj,
        "x": np.asarray(best),
        "settling_index_time_s": float(tj[hi]),
        "velocity_limited_bound_s": float(target / (c * spec.voltage_limit)),
        "reference": DiscreteReference(T, np.asarray(best)),
    }


def report_section(out: Path, quick: bool) -> Any:
    from .report import Section

    s = Section("Gain optimization for tip settling (the 8 ms loop)")
    spec = DesignSpec()
    n = 8 if quick else 12
    p = DEFAULT_PARAMS
    des = optimize_gains(p, n_modes=n, grid=3 if quick else 5, starts=2 if quick else 3)
    paper = [
        design_metrics(sc, Gains.paper_set_point(), SetPoint(0.1), spec, 0.008, n)
        for sc in des.scenarios
    ]
    shaped = shape_reference(p, des.gains, n_modes=n, spec=spec)
    ref = shaped["reference"]
    shaped_m = [design_metrics(sc, des.gains, ref, spec, 0.008, n) for sc in des.scenarios]
    fine = des.resimulate(n_modes=2 * n)
    rows = []
    for name, g, ms in (
        ("paper gains", Gains.paper_set_point(), paper),
        ("optimized", des.gains, des.metrics),
        (f"optimized, N = {2 * n}", des.gains, fine),
        ("optimized + shaped reference", des.gains, shaped_m),
    ):
        m = ms[0]
        rows.append(
            [
                name,
                f"{g.k:.3f}, {g.k1:.1f}, {g.k2:.2f}",
                f"{m['tip_settling_s']:.3f}",
                f"{m['cart_settling_s']:.3f}",
                f"{m['tip_overshoot_pct']:.2f}",
                f"{m['cart_overshoot_pct']:.2f}",
                f"{m['peak_voltage_V']:.2f}",
                f"{m['spectral_radius']:.6f}",
            ]
        )
    s.tables.append(
        (
            [
                "design",
                "k, k1, k2",
                "tip settling [s]",
                "cart settling [s]",
                "tip overshoot [%]",
                "cart overshoot [%]",
                "peak V [V]",
                "spectral radius",
            ],
            rows,
        )
    )
    s.text.append(
        f"Assumptions (not in the paper): {p.sensor} sensor, {100 * p.damping_ratio:g} % modal damping, "
        f"|V| <= {spec.voltage_limit:g} V, 2 % band, cart overshoot <= {100 * spec.cart_overshoot:g} %, "
        f"tip overshoot <= {100 * spec.tip_overshoot:g} %, spectral radius <= {spec.rho_max}. "
        f"Certificates (LMI, N = {n} and {2 * n}): {[c['certified'] for c in des.certificate]}. "
        f"The velocity-limited minimum move time is {shaped['velocity_limited_bound_s']:.3f} s."
    )
    s.numbers = {
        "design": json.loads(des.to_json()),
        "paper": paper,
        "shaped": shaped_m,
        "shaped_lp_settling_s": shaped["settling_index_time_s"],
    }
    return s
