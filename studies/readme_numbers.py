"""Measure the numbers the README quotes and write them into it.

    python studies/readme_numbers.py [--readme README.md] [--study results/motion_design]
                                     [--tests] [--dry-run]

Runs ``shearopt reproduce`` (full and --quick, each timed in a fresh process) into a
temporary folder and reads its numbers.json; times the labelled exact map and the
structured map kernel against the dense floor; reads the motion-design study's motion_design.json (runs
``studies/motion_design.py`` first if it is missing: about 15 min on 2 cores); times
``exact_spectrum(omega_max=1e4)``; with --tests, times the README's test command. The
block between the markers ``<!-- numbers:begin -->`` and ``<!-- numbers:end -->`` of the
README is replaced with the result (nothing else is touched); --dry-run prints it.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from shearopt._atomic import atomic_write_text

BEGIN, END = "<!-- numbers:begin -->", "<!-- numbers:end -->"
ROOT = Path(__file__).resolve().parents[1]


def _timed(fn) -> tuple[object, float]:
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def _study(path: Path) -> dict:
    f = path / "motion_design.json"
    if not f.exists():
        spec = importlib.util.spec_from_file_location(
            "motion_design", ROOT / "studies" / "motion_design.py"
        )
        assert spec is not None and spec.loader is not None
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        mod.main(["--out", str(path)])
    return json.loads(f.read_text())


def _best(fn, repeat: int = 3) -> float:
    return min(_timed(fn)[1] for _ in range(repeat))


def _labelled(so) -> tuple[float, float]:
    """Seconds of the labelled exact map of a 10^6-point slice, and the dense floor's
    points/s (batched eigvals of N = 12 closed-loop matrices), both warm."""
    import numpy as np

    from shearopt.maps.labelled import exact_stable_map
    from shearopt.model import ModalModel

    p = so.ArmParams.paper()
    k, k1 = np.linspace(-1.0, 3.0, 1000), np.linspace(-50.0, 400.0, 1000)
    exact_stable_map(p, k, k1, 0.5)
    t = _best(lambda: exact_stable_map(p, k, k1, 0.5))
    m0, mg, mq = ModalModel(p, 12, residual=True).gain_polynomial()
    g = np.stack(np.meshgrid(k[::10], k1[::10], [0.5], indexing="ij"), -1).reshape(-1, 3)[:5000]
    mats = m0[None] + np.einsum("pi,ijk->pjk", g, mg) + np.einsum("pi,pj,ijkl->pkl", g, g, mq)
    return t, g.shape[0] / _best(lambda: np.linalg.eigvals(mats))


def _kernel() -> str:
    """The structured root kernel against dense eigvals on the same 2000 points."""
    import numpy as np

    from shearopt import ArmParams
    from shearopt.maps.aberth import numba_available, structured_roots
    from shearopt.maps.kernel import MapConfig, _eigvals

    if not numba_available():
        return "- Structured map kernel: numba not installed (`pip install numba`)."
    out = []
    for n in (12, 32):
        cfg = MapConfig(ArmParams.paper(), n, True, None, False, kernel="structured")
        g = np.stack(
            np.meshgrid(np.linspace(0.1, 3, 50), np.linspace(10, 300, 40), [0.5], indexing="ij"),
            -1,
        ).reshape(-1, 3)
        structured_roots(cfg, g[:10])
        t_s = _best(lambda cfg=cfg, g=g: structured_roots(cfg, g))
        t_d = _best(lambda cfg=cfg, g=g: _eigvals(cfg, g))
        out.append(f"N = {n}: {t_d / t_s:.1f}x")
    return (
        "- Structured map kernel (Aberth-Ehrlich with continuation, numba) against batched "
        f"dense eigvals on the same 2000 continuous-loop points: {', '.join(out)} "
        "(`python benchmarks/bench_kernel.py` for every N, sampled loops and python-control)."
    )


def _map_end_to_end() -> str:
    """The default map end to end against the dense floor on the same 10^4 points
    (``benchmarks/bench_maps.py``: its function, one BLAS thread)."""
    from threadpoolctl import threadpool_limits

    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        spec = importlib.util.spec_from_file_location(
            "bench_maps", ROOT / "benchmarks" / "bench_maps.py"
        )
        assert spec is not None and spec.loader is not None
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        out = []
        with threadpool_limits(1):
            for n in (12, 32):
                rows = dict(mod.end_to_end(n, 100, False))
                floor = rows["np.linalg.eigvals on the prebuilt stack"]
                auto = rows["stability_map(kernel='auto')"] / floor
                dense = rows["stability_map(kernel='dense')"] / floor
                out.append(f"N = {n}: {auto:.1f}x (`kernel='dense'`: {dense:.2f}x)")
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    return (
        "- `stability_map` end to end (roots, 2N check, tail law, verdict; default kernel) "
        f"against `np.linalg.eigvals` alone on the same 10^4 points' matrices: {', '.join(out)} "
        "(`python benchmarks/bench_maps.py`)."
    )


def measure(study_dir: Path, tests: bool, python: str = sys.executable) -> list[str]:
    import shearopt as so

    def cli(out: Path, *extra: str) -> float:
        # a fresh process, as a user runs it (no imports or caches carried over)
        cmd = [python, "-m", "shearopt", "reproduce", "--out", str(out), "--no-progress"]
        return _timed(lambda: subprocess.run([*cmd, *extra], check=True, capture_output=True))[1]

    with tempfile.TemporaryDirectory() as tmp:
        t_full = cli(Path(tmp) / "full")
        t_quick = cli(Path(tmp) / "quick", "--quick")
        nums = json.loads((Path(tmp) / "full" / "numbers.json").read_text())
    p, g = so.ArmParams.paper(), so.Gains.paper_set_point()
    so.exact_spectrum(p, g, omega_max=1e4)
    t_ex = min(_timed(lambda: so.exact_spectrum(p, g, omega_max=1e4))[1] for _ in range(3))
    sp = so.exact_spectrum(p, g, omega_max=1e4)
    lab, floor = _labelled(so)
    kern = _kernel()
    opt = next(v for k, v in nums.items() if k.startswith("Motion design"))
    delay = next(v for k, v in nums.items() if k.startswith("Input delay"))
    study = _study(study_dir)
    d = study["designs"]
    lines = [
        f"Measured on {os.cpu_count()} cores, Python {platform.python_version()}, shearopt "
        f"{so.__version__}, by `python studies/readme_numbers.py` ({time.strftime('%Y-%m-%d')}).",
        "",
        f"- `shearopt reproduce`: {t_full:.0f} s (full), {t_quick:.0f} s (`--quick`)"
        + (
            " in a fresh venv made by the first set-up command."
            if python != sys.executable
            else " in the development venv."
        ),
        f"- `exact_spectrum(omega_max=1e4)` at the paper's gains: {t_ex:.2f} s; decay rate of the "
        f"PDE loop {sp.decay_rate:.7f} 1/s (the PI root), exponentially stable: "
        f"{sp.exponentially_stable}.",
        f"- Exact stable map of a 1000 x 1000 (k, k1) slice (`exact_stable_map`, warm, best of "
        f"3): {lab:.2f} s, {1e6 / lab / floor:.0f}x the dense-eigvals floor per point "
        f"(N = 12: {floor:.0f} points/s).",
        kern,
        _map_end_to_end(),
        "- Motion design of the 0.1 m move, 8 ms loop, gauges, 1 % damping, |V| <= 10 V "
        "(2 % tip settling; design model N = 12, certified = LMI at N and 2N and the FEM loop):",
        "",
        "  | design | tip settling, N = 12 [s] | at 2N = 24 [s] | in the FEM [s] | converged | certified | design time [s] |",
        "  |---|---|---|---|---|---|---|",
        f"  | paper gains, step | {opt['paper']['tip_settling_s']:.4f} | - | - | - | - | - |",
    ]
    for name in ("gains", "zv", "zvd", "zvdd", "ei", "filter", "shaped"):
        if name in d:
            nom = d[name]["nominal"]
            t_n, t_2n = nom["tip_settling_s"], nom.get("tip_settling_s_2N", float("nan"))
            t_fem = d[name]["fem"][0].get("tip_settling_s", float("nan"))
            # converged: N, 2N and the FEM within 2 % or two 8 ms samples of each other
            tol = max(0.02 * t_n, 0.016)
            conv = abs(t_2n - t_n) <= tol and abs(t_fem - t_n) <= tol
            lines.append(
                f"  | {name} | {t_n:.4f} | {t_2n:.4f} | {t_fem:.4f} | "
                f"{'yes' if conv else '**no**'} | {d[name]['certified']} | {d[name]['seconds']:.1f} |"
            )
    robust = d.get("shaped (robust box)")
    why = study.get("infeasible", {}).get("shaped (robust box)")
    if robust is None and why is not None:
        lines += [
            "",
            "- Robust shaped reference over payload 0-1, damping 0.25-2 %, drive lag 0-5 ms: no "
            "design meets the spec over the box. The worst-case search "
            "(`shearopt.design.worstcase`) finds scenarios it does not meet: "
            f"{why.splitlines()[0][:400]} (0.2.0 claimed 0.230 s over 219 sampled scenarios: "
            "a sampled worst case, withdrawn).",
        ]
    scale = None if robust is None else robust.get("box_scale")
    if robust is not None and scale is not None and scale < 1:
        box = ", ".join(
            f"{k} {lo:.4g}-{hi:.4g}" for k, (lo, hi) in (robust.get("box") or {}).items()
        )
        lines += [
            "",
            "- Robust shaped reference over payload 0-1, damping 0.25-2 %, drive lag 0-5 ms: the "
            "spec is not met over the whole box (the worst-case search finds scenarios it misses); "
            f"bisecting toward the nominal arm, it is met over {100 * scale:.0f} % of it ({box}): "
            f"worst tip settling {robust['worst']['tip_settling_s']:.3f} s found by the search "
            f"(certified: {robust['certified']}; {robust['seconds']:.0f} s). 0.2.0's 0.230 s over "
            "the whole box was a sampled worst case, withdrawn.",
        ]
    elif robust is not None:
        n = robust.get("scenarios_checked", "?")
        lines += [
            "",
            f"- Robust shaped reference over payload 0-1, damping 0.25-2 %, drive lag 0-5 ms: worst "
            f"tip settling {robust['worst']['tip_settling_s']:.3f} s found by the worst-case search "
            f"({n} scenarios checked; certified: {robust['certified']}; {robust['seconds']:.0f} s). "
            "The nominal designs are unstable somewhere in that box.",
        ]
    if robust is not None and (scale is None or scale >= 1):
        trade = {r["design"]: r for r in study["tradeoff"]}
        shapers = {k: v for k, v in trade.items() if k.endswith("(robust gains)")}
        if shapers and "shaped (robust box)" in trade:
            best = min(shapers, key=lambda k: shapers[k]["worst_settling_s"])
            w_best = shapers[best]["worst_settling_s"]
            w_rob = trade["shaped (robust box)"]["worst_settling_s"]
            lines.append(
                f"- On the same robust gains, the best input shaper ({best}) settles in "
                f"{w_best:.3f} s in the worst case of the box (center, corners and random points): "
                f"the robust shaped reference is {w_best / w_rob:.1f}x faster there."
            )
    robust_delay = [k for k, v in delay.items() if isinstance(v, dict) and v.get("robust")]
    fragile = [
        k for k, v in delay.items() if isinstance(v, dict) and "robust" in v and not v["robust"]
    ]
    unst = study.get("unstable_frequency_errors", {})
    for name in ("gains", "filter", "shaped (robust box)"):
        if name in unst:
            v = unst[name]
            lines.append(
                f"- First-mode frequency error (stiffness x (1+e)^2, 41 points from -50 % to +50 %, "
                f"2N-mode verdict), {name}: unstable at {len(v)} of 41"
                + (f", nearest to nominal at e = {min(v, key=abs):+.3f}" if v else "")
                + "."
            )
    lines += [
        f"- Small input delays (paper's gains): destroyed by arbitrarily small delays: "
        f"{'; '.join(fragile)}. Tolerated: {'; '.join(robust_delay)}.",
    ]
    if tests:

        def pytest(*args: str, env: dict[str, str] | None = None) -> float:
            cmd = [sys.executable, "-m", "pytest", "-q", *args]
            return _timed(
                lambda: subprocess.run(
                    cmd, cwd=ROOT, check=True, capture_output=True, env=env or None
                )
            )[1]

        # the whole suite as CI runs it on a fresh checkout: numba's on-disk cache empty,
        # so the structured kernel's one-time compile (8 s) is included
        with tempfile.TemporaryDirectory() as cache:
            t_tests = pytest("-n", "2", env={**os.environ, "NUMBA_CACHE_DIR": cache})
        t_fast = pytest("-m", "not slow")
        lines.append(
            f"- The README's test command (the whole suite, 2 workers, numba compiling its "
            f"kernel afresh as on a new checkout): {t_tests:.0f} s; the inner loop "
            f'`python -m pytest -q -m "not slow"` (serial): {t_fast:.0f} s.'
        )
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--readme", default=str(ROOT / "README.md"))
    ap.add_argument("--study", default=str(ROOT / "results" / "motion_design"))
    ap.add_argument("--tests", action="store_true")
    ap.add_argument(
        "--python",
        default=sys.executable,
        help="the interpreter that runs `shearopt reproduce` (e.g. a fresh venv made by the "
        "README's first command; default: this one)",
    )
    ap.add_argument("--dry-run", action="store_true")
    ns = ap.parse_args(argv)
    block = "\n".join(measure(Path(ns.study), ns.tests, ns.python))
    if ns.dry_run:
        print(block)
        return 0
    readme = Path(ns.readme)
    text = readme.read_text()
    if BEGIN not in text or END not in text:
        print(f"{readme}: no {BEGIN} ... {END} block", file=sys.stderr)
        return 2
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    atomic_write_text(readme, f"{head}{BEGIN}\n{block}\n{END}{tail}")
    print(block)
    return 0


if __name__ == "__main__":
    sys.exit(main())
