"""What one block of a stability map holds fixed (:class:`MapConfig`), its prepared
matrices and loop functions (:func:`prepare`), and the dense eigenvalues of the
N-mode loop (:func:`_eigvals`): the common ground of the two root kernels (dense, in
:mod:`shearopt.maps.kernel`, and structured, :mod:`shearopt.maps.aberth`) and of the
chunk evaluation that uses either."""

from __future__ import annotations

import dataclasses
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _validate as check
from ..model import ModalModel, modal_damping
from ..params import ArmParams
from ..sampled import sampled_loop
from ..structure import ContinuousLoop, SampledLoopFunction

__all__ = ["KERNELS", "AUTO_MIN_POINTS", "MapConfig", "prepare", "resolve_kernel"]

#: root kernels of MapConfig.kernel; "auto" is "structured" where numba is installed
#: (a core dependency: the compiled Aberth-Ehrlich kernel), else "dense"
KERNELS = ("auto", "dense", "structured")


#: 'auto' takes the structured kernel from this many points of a map on: loading the
#: compiled kernel from numba's cache costs about 1 s per process (importing numba),
#: which the kernel's 250-900 us per point saved over dense eigvals (N = 16-32, the
#: docstring of shearopt.maps.grid._estimate) pays back at a few thousand points
AUTO_MIN_POINTS = 2000


def resolve_kernel(kernel: str, n_points: int | None = None) -> str:
    """The root kernel ``kernel`` names. 'auto' -> 'structured' where numba is installed
    (a core dependency; 3-8x the dense floor end to end, ``benchmarks/bench_maps.py``)
    and the map has at least AUTO_MIN_POINTS points (``n_points``; None: any size),
    else 'dense' (the numpy backend of the structured kernel is slower than dense
    eigvals). The rule depends only on the map, so a resumed store resolves it the
    same way."""
    if kernel != "auto":
        return kernel
    if n_points is not None and n_points < AUTO_MIN_POINTS:
        return "dense"
    import importlib.util

    return "structured" if importlib.util.find_spec("numba") is not None else "dense"


@dataclasses.dataclass(frozen=True)
class MapConfig:
    """What is held fixed over one block of the map (hashable; cached per worker)."""

    params: ArmParams
    n_modes: int
    residual: bool
    sample_time: float | None
    delay: bool
    check_modes: int | None = None  # second resolution (default 2 N)
    drift_tol: float = 1e-6
    #: how the N-mode eigenvalues are found: "dense" (batched eigvals of the closed-loop
    #: matrices) or "structured" (Aberth-Ehrlich on the loop function with continuation
    #: over the chunk and a dense fallback per point, :mod:`shearopt.maps.aberth`)
    kernel: str = "dense"

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_modes", check.integer("n_modes", self.n_modes, lo=1, hi=2000))
        object.__setattr__(self, "residual", check.boolean("residual", self.residual))
        object.__setattr__(self, "delay", check.boolean("delay", self.delay))
        if self.sample_time is not None:
            T = check.real("sample_time", self.sample_time, "s", positive=True)
            object.__setattr__(self, "sample_time", T)
        if self.kernel not in KERNELS:
            raise ValueError(
                f"kernel must be one of {', '.join(map(repr, KERNELS))}, got {self.kernel!r}"
            )
        object.__setattr__(self, "kernel", resolve_kernel(self.kernel))

    @property
    def n_check(self) -> int:
        return self.check_modes or 2 * self.n_modes


@dataclasses.dataclass(frozen=True)
class _Prepared:
    m0: NDArray[Any]
    mg: NDArray[Any]
    mq: NDArray[Any]
    fn: Any  # structured secular function, N modes
    fn2: Any  # 2N modes
    omega1: float
    tail_rho: float  # sampled: bound of |z| of the modes beyond N
    tail_rate: float  # sampled: the same as a rate, -b_min / 2 (no underflow of exp) [s^-1]
    poles: NDArray[Any]  # open-loop poles of D_N (modal; sampled: rigid and modal too)
    poles2: NDArray[Any]  # the same of D_2N


@lru_cache(maxsize=32)
def prepare(cfg: MapConfig) -> _Prepared:
    """Gain polynomial (scaled), structured secular functions at N and 2N modes."""
    p = cfg.params.replace(voltage_limit=None)
    model = ModalModel(p, cfg.n_modes, residual=cfg.residual)
    fine = ModalModel(p, cfg.n_check, residual=cfg.residual)
    tail_rho, tail_rate = 1.0, 0.0
    if cfg.sample_time is None:
        m0, mg, mq = model.gain_polynomial()
        names = model.state_names
        fn, fn2 = ContinuousLoop.of(model), ContinuousLoop.of(fine)
    else:
        T = cfg.sample_time
        loop = sampled_loop(p, T, model=model, delay=cfg.delay)
        loop2 = sampled_loop(p, T, model=fine, delay=cfg.delay)
        m0, mg = loop.affine()
        mq = np.zeros((3, 3) + m0.shape)
        names = loop.state_names
        fn = SampledLoopFunction.of(loop.Ad, loop.Bd, loop.Cy, loop.state_names, False)
        fn2 = SampledLoopFunction.of(loop2.Ad, loop2.Bd, loop2.Cy, loop2.state_names, False)
        b = modal_damping(p, fine.coef.omega[cfg.n_modes : cfg.n_check])
        tail_rate = float(-b.min() / 2) if b.size else 0.0
        tail_rho = float(np.exp(T * tail_rate))  # 0 for Kelvin-Voigt-damped modes
    # Diagonal scaling: lengths by l, modal q by omega (blocks read [0, omega; -omega, ...]).
    om = model.coef.omega
    d = np.ones(m0.shape[0])
    for i, name in enumerate(names):
        if name.startswith("q"):
            d[i] = 1.0 / (om[int(name[1:]) - 1] if name[1:].isdigit() else om[-1])
    m0s = m0 * d[None, :] / d[:, None]
    mgs = mg * d[None, None, :] / d[None, :, None]
    mqs = mq * d[None, None, None, :] / d[None, None, :, None]
    return _Prepared(
        m0s, mgs, mqs, fn, fn2, float(om[0]), tail_rho, tail_rate, fn.poles(), fn2.poles()
    )


def _eigvals(cfg: MapConfig, gains: NDArray[Any]) -> tuple[NDArray[Any], NDArray[Any]]:
    """Dense eigenvalues of the N-mode loop at each point; rows that are not finite or
    whose solve fails are returned as NaN with ok = False."""
    pr = prepare(cfg)
    n = pr.m0.shape[0]
    with np.errstate(all="ignore"):
        flat = gains @ pr.mg.reshape(3, n * n)
        if np.any(pr.mq):
            pairs = (gains[:, :, None] * gains[:, None, :]).reshape(-1, 9)
            flat += pairs @ pr.mq.reshape(9, n * n)
        mats = (flat + pr.m0.reshape(1, n * n)).reshape(-1, n, n)
    ok = np.all(np.isfinite(mats.reshape(mats.shape[0], -1)), axis=1)
    ev = np.full((gains.shape[0], n), np.nan + 0j)
    if np.any(ok):
        try:
            ev[ok] = np.linalg.eigvals(mats[ok])
        except np.linalg.LinAlgError:
            for i in np.flatnonzero(ok):
                try:
                    ev[i] = np.linalg.eigvals(mats[i])
                except np.linalg.LinAlgError:
                    ok[i] = False
    ok &= np.all(np.isfinite(ev), axis=1)
    return ev, ok
