"""The worst case of a fixed design over a scenario box: one entry point,
:func:`worst_case`, and one result, :class:`WorstCase`.

A design (gains, shear filter, sampled reference) is fixed; the box {field: (lo, hi)}
of ArmParams changes is searched for the scenario that maximizes a true metric:

* ``'tip_settling'``: tip settling time [s] (python-control's definition, T/16 grid);
* ``'tip_overshoot'``: tip overshoot relative to the move [%];
* ``'peak_voltage'``: the largest commanded |V| [V];
* ``'spectral_radius'``: of the one-period map of the simulated loop [-].

The search is built to find narrow pockets (a settling time that jumps from 0.31 s to
1.01 s within 0.17 % of damping, issue 25), not to sample:

1. a space-filling start: a scrambled Sobol sample of the box (``n_start`` points)
   plus its center and corners;
2. faces: a Sobol sample on every face of the box (the metric changes fastest at an
   edge: the low-damping end), ``n_face`` points each;
3. lines: a fine scan along every axis through each of the worst few points so far
   (``n_line`` points an axis), which crosses a pocket that is narrow in one
   direction;
4. local maximization from the worst few distinct points: a batched compass (pattern)
   search with shrinking steps down to ``min_step`` of the box's width, derivative
   free because the settling time is piecewise constant in the output grid (it ranks
   by the settling time interpolated between output times, so that a plateau still
   points uphill).

Every evaluation is a simulation of the sampled loop with the scenario's own held
plant, many scenarios per recursion (one batched matrix product per period), equal to
:class:`~shearopt.design.batched.BatchedLoop` scenario by scenario
(``tests/test_worstcase.py``). The worst point is then re-evaluated in the 2N-mode
model, and both values are reported.

What the result is: the worst value *found* with ``evaluations`` evaluations, a lower
bound on the true supremum over the box, never a proof. The stability part of a
certificate is stated the same way (the largest radius at the points evaluated).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..params import ArmParams, Gains
from ..sampled import held_loop_matrices
from .batched import IDENTITY_FILTER, BatchedLoop, step_metrics
from .spec import DesignSpec

__all__ = ["worst_case", "WorstCase", "Candidate", "evaluate_scenarios", "METRICS"]

Array = NDArray[Any]

METRICS = {
    "tip_settling": "tip_settling_s",
    "tip_overshoot": "tip_overshoot_pct",
    "peak_voltage": "peak_voltage_V",
    "spectral_radius": "spectral_radius",
}


@dataclass(frozen=True)
class Candidate:
    """A fixed design of the digital loop: what :func:`worst_case` searches over.

    Parameters
    ----------
    params : ArmParams
        The nominal arm (the box's changes apply to it; the saturation is off).
    gains : Gains
        (k [V m^2], k1 [V/m], k2 [V/(m s)]).
    reference : array
        r_j at t_j = j T, held after its end. [m]
    sample_time : float
        T. [s]
    target : float
        The move. [m]
    spec : DesignSpec
        The settling band and the horizon t_final. [-, s]
    n_modes : int
        Modes of the design model. [-]
    filter : array (5,), optional
        (b0, b1, b2, a1, a2) of the shear filter.
    """

    params: ArmParams
    gains: Gains
    reference: Array
    sample_time: float
    target: float
    spec: DesignSpec
    n_modes: int = 12
    filter: Array | None = None

    @classmethod
    def of(cls, design: Any) -> Candidate:
        """A Candidate, or a :class:`~shearopt.design.result.MotionDesign` as one."""
        if isinstance(design, Candidate):
            return design
        needed = ("params", "gains", "reference", "sample_time", "target", "spec", "n_modes")
        if not all(hasattr(design, a) for a in needed):
            raise TypeError(
                f"design must be a Candidate or a MotionDesign, got {type(design).__name__}"
            )
        sf = getattr(design, "shear_filter", None)
        return cls(
            design.params,
            Gains.of(design.gains),
            np.asarray(design.reference, dtype=float),
            float(design.sample_time),
            float(design.target),
            design.spec,
            int(design.n_modes),
            None if sf is None else np.asarray(sf.coefficients, dtype=float),
        )


@dataclass(frozen=True)
class WorstCase:
    """The worst value of a metric found over a box.

    Attributes
    ----------
    metric : str
        One of :data:`METRICS`.
    value : float
        The worst value found, in the design model (n_modes). [the metric's unit]
    point : dict
        The scenario where it occurs (ArmParams changes). [the fields' units]
    value_2N : float
        The same metric at ``point`` in the 2N-mode model. [the metric's unit]
    evaluations : int
        Scenarios simulated by the search (the 2N re-evaluation not counted). [-]
    method : str
        How it was found (the stages and their sizes).
    n_modes : int
        Modes of the design model. [-]
    top : tuple of (dict, float)
        The worst few distinct points found and their values (design model).
    radius_max : float
        The largest spectral radius over every point evaluated (design model). [-]
    stages : dict
        The worst value after each stage (start, faces, lines, local). [the metric's unit]
    """

    metric: str
    value: float
    point: dict[str, float]
    value_2N: float
    evaluations: int
    method: str
    n_modes: int
    top: tuple[tuple[dict[str, float], float], ...] = ()
    radius_max: float = float("nan")
    stages: dict[str, float] = field(default_factory=dict)

    @property
    def converged_value(self) -> float:
        """The reported number: the larger of the design-model and 2N-mode values."""
        return float(max(self.value, self.value_2N))

    def to_dict(self) -> dict[str, Any]:
        return {
            "metric": self.metric,
            "value": self.value,
            "value_2N": self.value_2N,
            "point": dict(self.point),
            "evaluations": self.evaluations,
            "method": self.method,
            "n_modes": self.n_modes,
            "top": [{"point": dict(p), "value": v} for p, v in self.top],
            "radius_max": self.radius_max,
            "stages": dict(self.stages),
        }


# -- evaluation -------------------------------------------------------------------------


def _check_box(box: Any) -> tuple[list[str], Array, Array]:
    if not isinstance(box, dict) or not box:
        raise ValueError(f"box must be a non-empty dict {{field: (lo, hi)}}, got {box!r}")
    names = list(box)
    lo, hi = [], []
    for name, b in box.items():
        if name not in ArmParams.__dataclass_fields__:
            raise ValueError(f"box: {name!r} is not an ArmParams field")
        try:
            a, c = (float(v) for v in b)
        except (TypeError, ValueError):
            raise ValueError(
                f"box: {name} must be (lo, hi) [the field's unit], got {b!r}"
            ) from None
        if not (np.isfinite(a) and np.isfinite(c) and a <= c):
            raise ValueError(f"box: {name} must be (lo, hi) with lo <= hi, got {b!r}")
        lo.append(a)
        hi.append(c)
    return names, np.array(lo), np.array(hi)


def evaluate_scenarios(
    cand: Candidate,
    scenarios: list[dict[str, float]],
    n_modes: int | None = None,
    t_final: float | None = None,
    simulate: bool = True,
) -> dict[str, Array]:
    """True metrics of one design in many scenarios, simulated together (one batched
    product per period for every scenario of the same state size and delay), with the
    recursion of :class:`~shearopt.design.batched.BatchedLoop`.

    Returns arrays (S,): 'tip_settling_s', 'tip_settling_cont_s' (interpolated between
    output times, for ranking), 'tip_overshoot_pct', 'cart_overshoot_pct',
    'cart_settling_s', 'peak_voltage_V', 'residual_tip_vibration_m' (max |tip - x| over
    the second half of the horizon), 'spectral_radius', 'tip_settled' and 'diverged'. A diverging or
    unstable scenario gets inf settling, overshoot and peak voltage. [SI]"""
    n = (cand.n_modes if cand is not None else 0) if n_modes is None else int(n_modes)
    tf = (cand.spec.t_final if t_final is None else float(t_final)) + 1.0
    base = cand.params.replace(voltage_limit=None)
    loops = [BatchedLoop(base.replace(**s), cand.sample_time, n) for s in scenarios]
    S = len(loops)
    out: dict[str, Array] = {
        k: np.full(S, np.inf)
        for k in (
            "tip_settling_s",
            "tip_settling_cont_s",
            "tip_overshoot_pct",
            "cart_overshoot_pct",
            "cart_settling_s",
            "peak_voltage_V",
            "residual_tip_vibration_m",
        )
    }
    out["spectral_radius"] = np.zeros(S)
    out["tip_settled"] = np.zeros(S, dtype=bool)
    out["diverged"] = np.zeros(S, dtype=bool)
    g = np.array([cand.gains.as_array()])
    flt = None if cand.filter is None else np.asarray(cand.filter, float)[None]
    for i, bl in enumerate(loops):
        mats = held_loop_matrices(bl.hp, cand.sample_time, bl.params.input_delay, g, flt)
        out["spectral_radius"][i] = float(np.abs(np.linalg.eigvals(mats[0])).max())
    if not simulate:  # the spectral radius only
        return out
    groups: dict[tuple[int, int, bool], list[int]] = {}
    for i, bl in enumerate(loops):
        groups.setdefault((bl.hp.F.shape[0], bl.m_delay, bl.f_delay == 0.0), []).append(i)
    for (_, _, batchable), idx in groups.items():
        if batchable:
            res = _simulate_group(cand, [loops[i] for i in idx], tf)
        else:  # a fractional computation delay: scenario by scenario
            parts = [bl.simulate(g, cand.reference, tf, flt) for bl in (loops[i] for i in idx)]
            res = {
                "t": parts[0]["t"],
                "tip": np.concatenate([p["tip"] for p in parts]),
                "x": np.concatenate([p["x"] for p in parts]),
                "voltage": np.concatenate([p["voltage"] for p in parts]),
                "diverged": np.concatenate([p["diverged"] for p in parts]),
            }
        _fill(out, np.asarray(idx), res, cand)
    unstable = out["spectral_radius"] > 1.0
    for k in ("tip_settling_s", "tip_settling_cont_s"):
        out[k] = np.where(unstable, np.inf, out[k])
    out["tip_settled"] &= ~unstable
    return out


def _fill(out: dict[str, Array], idx: Array, res: dict[str, Array], cand: Candidate) -> None:
    band = cand.spec.band
    div = np.asarray(res["diverged"], bool)
    with np.errstate(invalid="ignore"):
        tip = step_metrics(res["t"], np.nan_to_num(res["tip"], nan=np.inf), cand.target, band)
        cart = step_metrics(res["t"], np.nan_to_num(res["x"], nan=np.inf), cand.target, band)
    out["tip_settling_s"][idx] = np.where(div, np.inf, tip["settling_s"])
    out["tip_settling_cont_s"][idx] = np.where(div, np.inf, tip["settling_cont_s"])
    out["tip_overshoot_pct"][idx] = np.where(div, np.inf, tip["overshoot_pct"])
    out["cart_overshoot_pct"][idx] = np.where(div, np.inf, cart["overshoot_pct"])
    with np.errstate(invalid="ignore"):
        peak = np.abs(res["voltage"]).max(axis=1)
    out["peak_voltage_V"][idx] = np.where(div | ~np.isfinite(peak), np.inf, peak)
    out["cart_settling_s"][idx] = np.where(div, np.inf, cart["settling_s"])
    half = res["t"] >= res["t"][-1] / 2
    with np.errstate(invalid="ignore"):
        defl = np.abs(res["tip"][:, half] - res["x"][:, half]).max(axis=1)
    out["residual_tip_vibration_m"][idx] = np.where(div | ~np.isfinite(defl), np.inf, defl)
    out["tip_settled"][idx] = tip["settled"] & ~div
    out["diverged"][idx] = div


def _simulate_group(cand: Candidate, loops: list[BatchedLoop], tf: float) -> dict[str, Array]:
    """The recursion of BatchedLoop.simulate (no fractional delay, no saturation) with
    one candidate per scenario and the scenarios as the batch dimension."""
    T = cand.sample_time
    S = len(loops)
    n = loops[0].hp.F.shape[0]
    ns = loops[0].n_sub
    m = loops[0].m_delay
    W_xi = np.stack([bl.W_xi for bl in loops])  # (S, n, n + 2 ns)
    W_v = np.stack([bl.W_v for bl in loops])
    W_b = np.stack([bl.W_bump for bl in loops])
    cy = np.stack([np.column_stack([bl.hp.Cy[2], bl.hp.Cy[1]]) for bl in loops])  # (S, n, 2)
    c = np.array([bl.params.servo_gain for bl in loops])
    n_s = int(np.floor(tf / T + 1e-9))
    ref = np.asarray(cand.reference, dtype=float).reshape(-1)
    r = ref[np.minimum(np.arange(n_s + 1), ref.size - 1)]
    ff = ((r[1:] - r[:-1]) / T)[None, :] / c[:, None]  # (S, n_s)
    k, k1, k2 = cand.gains.as_array()
    b0, b1, b2, a1, a2 = IDENTITY_FILTER if cand.filter is None else cand.filter
    use_filter = cand.filter is not None
    xi = np.zeros((S, n))
    s1 = s2 = f1 = f2 = np.zeros(S)
    buf = np.zeros((S, m + 2))
    tip = np.empty((S, n_s, ns))
    xx = np.empty((S, n_s, ns))
    volts = np.empty((S, n_s))
    bound = 1e3 * (np.abs(r).max() + cand.params.length)
    diverged = np.zeros(S, dtype=bool)
    with np.errstate(over="ignore", invalid="ignore"):
        for j in range(n_s):
            err = xi[:, 0] - r[j]
            sig_i = np.matmul(xi[:, None, :], cy)[:, 0]
            sig = sig_i[:, 0]
            if use_filter:
                sf = b0 * sig + b1 * s1 + b2 * s2 - a1 * f1 - a2 * f2
                s2, s1, f2, f1 = s1, sig, f1, sf
            else:
                sf = sig
            v = ff[:, j] - k1 * err - k2 * sig_i[:, 1] - k * sf
            volts[:, j] = v
            if m == 0:
                v_new = v
            else:
                buf = np.concatenate([v[:, None], buf[:, :-1]], axis=1)
                v_new = buf[:, m]
            o = (
                np.matmul(xi[:, None, :], W_xi)[:, 0]
                + v_new[:, None] * W_v
                + (T * err)[:, None] * W_b
            )
            tip[:, j] = o[:, n : n + ns]
            xx[:, j] = o[:, n + ns :]
            xi = o[:, :n]
            if j % 8 == 7:
                bad = ~(np.abs(xi).max(axis=1) <= bound)
                if np.any(bad):
                    diverged |= bad
                    xi[bad] = 0.0
    t = (np.arange(n_s)[:, None] * T + T / ns * np.arange(1, ns + 1)[None, :]).ravel()
    t = np.concatenate([[0.0], t])
    z = np.zeros((S, 1))
    tip_all = np.concatenate([z, tip.reshape(S, -1)], axis=1)
    x_all = np.concatenate([z, xx.reshape(S, -1)], axis=1)
    with np.errstate(invalid="ignore"):
        diverged |= ~np.all(np.abs(tip_all) <= bound, axis=1)
        diverged |= ~np.all(np.abs(x_all) <= bound, axis=1)
    return {"t": t, "tip": tip_all, "x": x_all, "voltage": volts, "diverged": diverged}


# -- search -----------------------------------------------------------------------------


class _Search:
    """Evaluations in the unit cube, memoized, counted, batched."""

    def __init__(
        self,
        cand: Candidate,
        names: list[str],
        lo: Array,
        hi: Array,
        metric: str,
        n_modes: int,
        t_final: float | None,
        evaluate: Any = None,
    ) -> None:
        self.evaluate = evaluate
        self.cand, self.names, self.lo, self.hi = cand, names, lo, hi
        self.key = METRICS[metric]
        self.rank_key = "tip_settling_cont_s" if metric == "tip_settling" else self.key
        self.n_modes, self.t_final = n_modes, t_final
        self.grid = 1024  # points on a 2^-10 lattice of the box (exact values there)
        self.memo: dict[tuple[float, ...], tuple[float, float, float]] = {}
        self.evaluations = 0

    def point(self, u: Array) -> dict[str, float]:
        u = np.round(np.clip(u, 0.0, 1.0) * self.grid) / self.grid
        x = self.lo + u * (self.hi - self.lo)
        return {n: float(v) for n, v in zip(self.names, x)}

    def __call__(self, us: Array) -> tuple[Array, Array]:
        """(value, rank) of the points us (P, d) in the unit cube."""
        us = np.round(np.clip(np.atleast_2d(us), 0.0, 1.0) * self.grid) / self.grid
        keys = [tuple(np.round(u, 12)) for u in us]
        todo = [i for i, kk in enumerate(keys) if kk not in self.memo]
        todo = list({keys[i]: i for i in todo}.values())
        if todo and self.evaluate is not None:  # a given metric: (value, rank) arrays
            v, r = self.evaluate([self.point(us[i]) for i in todo])
            self.evaluations += len(todo)
            for j, i in enumerate(todo):
                self.memo[keys[i]] = (float(v[j]), float(r[j]), float("nan"))
            todo = []
        if todo:
            res = evaluate_scenarios(
                self.cand,
                [self.point(us[i]) for i in todo],
                self.n_modes,
                self.t_final,
                simulate=self.key != "spectral_radius",
            )
            self.evaluations += len(todo)
            for j, i in enumerate(todo):
                self.memo[keys[i]] = (
                    float(res[self.key][j]),
                    float(res[self.rank_key][j]),
                    float(res["spectral_radius"][j]),
                )
        val = np.array([self.memo[kk][0] for kk in keys])
        rank = np.array([self.memo[kk][1] for kk in keys])
        return val, rank

    def best(self, k: int, sep: float = 0.05) -> list[tuple[Array, float, float]]:
        """The k worst distinct points so far (at least ``sep`` apart in the cube's
        max norm), as (u, value, rank)."""
        items = sorted(self.memo.items(), key=lambda kv: (-kv[1][1], -kv[1][0]))
        out: list[tuple[Array, float, float]] = []
        for kk, (v, r, _) in items:
            u = np.array(kk)
            if all(np.max(np.abs(u - o[0])) >= sep for o in out):
                out.append((u, v, r))
            if len(out) == k:
                break
        return out

    def worst_value(self) -> float:
        return max(v[0] for v in self.memo.values())


def _sobol(d: int, n: int, seed: int) -> Array:
    from scipy.stats import qmc

    if n <= 0 or d == 0:
        return np.zeros((0, d))
    m = int(np.ceil(np.log2(max(n, 2))))
    return np.asarray(qmc.Sobol(d, scramble=True, seed=seed).random_base2(m))[:n]


def _coarse(u: Array, levels: int = 32) -> Array:
    return np.round(u * levels) / levels


def _local(
    search: _Search, starts: list[Array], step0: float, min_step: float, max_iter: int
) -> None:
    """A batched compass search from every start at once: the 2d probes of every start
    in one evaluation, a move to the best uphill probe (by rank), otherwise the step
    halves; a start stops below ``min_step``."""
    d = starts[0].size if starts else 0
    cur = [u.copy() for u in starts]
    steps = [step0] * len(cur)
    dirs = np.vstack([np.eye(d), -np.eye(d)])
    for _ in range(max_iter):
        live = [i for i, s in enumerate(steps) if s >= min_step]
        if not live:
            return
        probes = np.vstack([np.clip(cur[i] + steps[i] * dirs, 0.0, 1.0) for i in live])
        _, rank = search(probes)
        _, here = search(np.vstack([cur[i] for i in live]))
        for j, i in enumerate(live):
            rr = rank[j * 2 * d : (j + 1) * 2 * d]
            b = int(np.argmax(rr))
            if rr[b] > here[j] + 1e-12:
                cur[i] = probes[j * 2 * d + b]
            else:
                steps[i] *= 0.5


def worst_case(
    design: Any,
    box: dict[str, Any],
    metric: str = "tip_settling",
    n_modes: int | None = None,
    seed: int = 0,
    n_start: int = 128,
    n_face: int = 8,
    n_line: int = 33,
    n_local: int = 3,
    min_step: float = 1e-3,
    max_iter: int = 30,
    t_final: float | None = None,
    extra: list[dict[str, float]] | None = None,
    evaluate: Any = None,
) -> WorstCase:
    """The worst value of ``metric`` that a global search finds over ``box`` for a
    fixed design (see the module docstring for the stages).

    Parameters
    ----------
    design : Candidate or MotionDesign
    box : dict {field: (lo, hi)}
        ArmParams changes. [the fields' units]
    metric : {'tip_settling', 'tip_overshoot', 'peak_voltage', 'spectral_radius'}
    n_modes : int, optional
        Modes of the search model (default: the design's). [-]
    seed : int
        Of the scrambled Sobol samples. [-]
    n_start : int
        Space-filling start (a power of two is balanced). [-]
    n_face : int
        Points on each of the 2d faces. [-]
    n_line : int
        Points of each axis scan through each of the worst ``n_local`` points. [-]
    n_local : int
        Starts of the local maximization (the worst distinct points). [-]
    min_step : float
        Smallest local step, relative to the box's width. [-]
    max_iter : int
        Iterations of the local search. [-]
    t_final : float, optional
        Horizon minus 1 s (default: the design's spec.t_final). [s]
    extra : list of dict, optional
        Points to evaluate too (e.g. a previous worst case). [the fields' units]
    evaluate : callable, optional
        Another metric: ``evaluate(points) -> (values, ranks)`` for a list of scenario
        dicts (``design`` is then unused and may be None; ``value_2N`` is NaN).
    """
    from .. import _validate as check

    if evaluate is not None and not callable(evaluate):
        raise TypeError(f"evaluate must be callable, got {type(evaluate).__name__}")
    cand = Candidate.of(design) if evaluate is None else None
    if metric not in METRICS:
        raise ValueError(f"metric must be one of {sorted(METRICS)}, got {metric!r}")
    names, lo, hi = _check_box(box)
    n = (
        (cand.n_modes if cand is not None else 0)
        if n_modes is None
        else check.integer("n_modes", n_modes, lo=2, hi=64)
    )
    seed = check.integer("seed", seed, lo=0)
    n_start = check.integer("n_start", n_start, lo=0, hi=100_000)
    n_face = check.integer("n_face", n_face, lo=0, hi=100_000)
    n_line = check.integer("n_line", n_line, lo=0, hi=10_000)
    n_local = check.integer("n_local", n_local, lo=0, hi=100)
    min_step = check.real("min_step", min_step, "-", lo=0.0, lo_open=True, hi=1.0)
    max_iter = check.integer("max_iter", max_iter, lo=0, hi=10_000)
    d = len(names)
    search = _Search(cand, names, lo, hi, metric, n, t_final, evaluate)  # type: ignore[arg-type]
    stages: dict[str, float] = {}
    # 1. space-filling start: center, corners, Sobol
    start = [np.full(d, 0.5), *map(np.array, itertools.product((0.0, 1.0), repeat=d))]
    # the start and the faces on a 1/32 lattice: the modes of a payload are computed once
    # per distinct value (28 ms), the simulations of its scenarios together; the lines
    # and the local search refine to 2^-10 of the box
    pts = np.vstack([np.array(start, float), _coarse(_sobol(d, n_start, seed))])
    if extra:
        width = np.where(hi > lo, hi - lo, 1.0)
        pts = np.vstack(
            [pts, *[((np.array([s[k] for k in names]) - lo) / width)[None] for s in extra]]
        )
    search(pts)
    stages["start"] = search.worst_value()
    # 2. faces: a Sobol sample on each face (one coordinate at its bound)
    if n_face and d > 1:
        face = []
        for i in range(d):
            fs = _coarse(_sobol(d - 1, n_face, seed + 1 + i))
            for b in (0.0, 1.0):
                u = np.insert(fs, i, b, axis=1)
                face.append(u)
        search(np.vstack(face))
    stages["faces"] = search.worst_value()
    # 3. lines: axis scans through the worst few points
    if n_line:
        grid = np.linspace(0.0, 1.0, n_line)
        lines = []
        for u, _, _ in search.best(n_local):
            for i in range(d):
                ln = np.repeat(u[None], n_line, axis=0)
                ln[:, i] = grid
                lines.append(ln)
        if lines:
            search(np.vstack(lines))
    stages["lines"] = search.worst_value()
    # 4. local maximization from the worst distinct points
    if n_local and max_iter:
        starts = [u for u, _, _ in search.best(n_local)]
        _local(search, starts, 0.5 / max(n_line - 1, 2), min_step, max_iter)
    stages["local"] = search.worst_value()
    top = search.best(max(n_local, 1), sep=0.02)
    u_w = top[0][0]
    val_w = float(search.memo[tuple(np.round(u_w, 12))][0])
    point = search.point(u_w)
    if cand is None:
        v2 = float("nan")
    else:
        two = evaluate_scenarios(
            cand, [point], 2 * n, t_final, simulate=metric != "spectral_radius"
        )
        v2 = float(two[METRICS[metric]][0])
    radius_max = max((v[2] for v in search.memo.values()), default=float("nan"))
    method = (
        f"Sobol start {len(pts)} (center, corners, {n_start} scrambled, seed {seed}); "
        f"{n_face} on each of {2 * d} faces; {n_line}-point axis scans through the worst "
        f"{n_local}; compass search from the worst {n_local} to a step of {min_step:g} of the "
        f"box; {n} modes, 2N = {2 * n} at the worst point"
    )
    return WorstCase(
        metric,
        val_w,
        point,
        v2,
        search.evaluations,
        method,
        n,
        tuple((search.point(u), float(v)) for u, v, _ in top),
        float(radius_max),
        stages,
    )
