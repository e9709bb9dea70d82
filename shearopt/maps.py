"""Stability and spectrum maps over the gains (k, k1, k2), continuous or sampled.

:func:`stability_map` evaluates the modal model (or its exact ZOH sampled-data
loop) on a grid, in chunks, each chunk one batched ``numpy.linalg.eigvals``
call on a stack of closed-loop matrices built from the gain polynomial
A(g) = A0 + sum g_i A1_i + sum g_i g_j A2_ij (affine for a sampled or lagged loop,
quadratic for the continuous ideal servo). Chunks run on any
``concurrent.futures.Executor`` (local processes by default; a dask
``Client.get_executor()`` works the same) and can be kept in a zarr store so
that an interrupted sweep resumes where it stopped.

Reading the result: ``rate`` is the spectral abscissa [1/s] of the
continuous loop, or ln(spectral radius)/T for a sampled loop, so both read
as the slowest decay rate. ``stable`` is ``rate < -tol`` with
tol = 1e-14 max|lambda| (continuous) or 1e-12 / T (sampled): the backward
error of the eigensolver on the balanced matrices is about 1e-16 ||A||, far
below the slowest physical pole, the PI pole near -k2/k1 (-0.0063 1/s at
the paper's gains), which the test suite checks against the exact spectrum.
The states are scaled (q by omega, lengths by l) before the eigenvalue
solve so the modes at 1e4 rad/s and that slow pole share one matrix well.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import hashlib
import json
import os
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from .bounds import bounds_hold
from .model import ModalModel
from .modes import first_eigenvalue
from .params import PAPER_LAMBDA1, ArmParams
from .sampled import sampled_loop

__all__ = ["stability_map", "map_point", "MapConfig"]

VERSION = "1"


@dataclasses.dataclass(frozen=True)
class MapConfig:
    """What is held fixed over one block of the map (hashable; cached per worker)."""

    params: ArmParams
    n_modes: int
    residual: bool
    sample_time: float | None
    delay: bool


@lru_cache(maxsize=32)
def _gain_polynomial(
    cfg: MapConfig,
) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any], NDArray[Any]]:
    """(M0, M1, M2, scale): A(g) = M0 + sum g_i M1[i] + sum g_i g_j M2[i, j] (scaled), and
    the diagonal similarity scaling."""
    p = cfg.params.replace(voltage_limit=None)
    model = ModalModel(p, cfg.n_modes, residual=cfg.residual)
    if cfg.sample_time is None:
        m0, mg, mq = model.gain_polynomial()
        names = model.state_names
    else:
        loop = sampled_loop(p, cfg.sample_time, model=model, delay=cfg.delay)
        m0, mg = loop.affine()
        mq = np.zeros((3, 3) + m0.shape)
        names = loop.state_names
    # Diagonal scaling: lengths by l, the integral by l s, modal q by omega (so that the
    # modal blocks read [0, omega; -omega, ...]).
    om = model.coef.omega
    d = np.ones(m0.shape[0])
    for i, name in enumerate(names):
        if name.startswith("q"):  # q1..qN, qr: scale by the mode's frequency
            d[i] = 1.0 / (om[int(name[1:]) - 1] if name[1:].isdigit() else om[-1])
    m0s = m0 * d[None, :] / d[:, None]
    mgs = mg * d[None, None, :] / d[None, :, None]
    mqs = mq * d[None, None, None, :] / d[None, None, :, None]
    return m0s, mgs, mqs, d


def _eig_summary(ev: NDArray[Any], sample_time: float | None) -> tuple[NDArray[Any], ...]:
    """rate, stable, zeta_min, omega_least from a stack of eigenvalues (n_pts, n)."""
    if sample_time is None:
        lam = ev
        rate = lam.real.max(axis=1)
        tol = 1e-14 * np.abs(lam).max(axis=1)
    else:
        mag = np.abs(ev)
        rho = mag.max(axis=1)
        with np.errstate(divide="ignore"):
            rate = np.log(rho) / sample_time
            lam = np.log(np.where(mag == 0, 1e-300, ev).astype(complex)) / sample_time
        tol = np.full(rate.shape, 1e-12 / sample_time)
    osc = lam.imag > 1e-9 * np.maximum(np.abs(lam), 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(osc, -lam.real / np.abs(lam), np.inf)
    i = np.argmin(zeta, axis=1)
    rows = np.arange(ev.shape[0])
    zmin = zeta[rows, i]
    wl = np.where(np.isfinite(zmin), np.abs(lam[rows, i].imag), np.nan)
    zmin = np.where(np.isfinite(zmin), zmin, np.nan)
    return rate, rate < -tol, zmin, wl


def _compute_chunk(cfg: MapConfig, gains: NDArray[Any]) -> dict[str, NDArray[Any]]:
    """Evaluate one chunk: gains has shape (n_pts, 3)."""
    m0, mg, mq, _ = _gain_polynomial(cfg)
    n = m0.shape[0]
    # matmul (BLAS) rather than einsum: A = M0 + G M1 + (G x G) M2, flattened.
    flat = gains @ mg.reshape(3, n * n)
    if np.any(mq):
        pairs = (gains[:, :, None] * gains[:, None, :]).reshape(-1, 9)
        flat += pairs @ mq.reshape(9, n * n)
    mats = (flat + m0.reshape(1, n * n)).reshape(-1, n, n)
    ev = np.linalg.eigvals(mats)
    rate, stable, zmin, wl = _eig_summary(ev, cfg.sample_time)
    return {"rate": rate, "stable": stable, "zeta_min": zmin, "omega_least": wl}


def map_point(
    params: ArmParams,
    gains: Any,
    sample_time: float | None = None,
    n_modes: int = 16,
    residual: bool = True,
    delay: bool = False,
) -> dict[str, float]:
    """One map point, computed the same way as the map (for spot checks)."""
    cfg = MapConfig(params, n_modes, residual, sample_time, delay)
    g = np.asarray(gains.as_array() if hasattr(gains, "as_array") else gains, dtype=float)
    out = _compute_chunk(cfg, g[None, :])
    return {k: float(v[0]) for k, v in out.items()}


def _axis(name: str, values: Any, unit: str, positive: bool = False) -> NDArray[Any]:
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array [{unit}]")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite [{unit}]")
    if positive and np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0 [{unit}]")
    return arr


def _hash(payload: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()


class _Store:
    """A zarr group holding the flattened results and one done-flag per chunk.

    A chunk's data is written first, its flag last, so a chunk that was being
    written when the process died has no flag and is computed again."""

    def __init__(self, path: str | os.PathLike[str], key: str, n: int, chunk: int) -> None:
        import zarr

        self.path = Path(path)
        zpath = self.path if self.path.suffix == ".zarr" else Path(str(self.path) + ".parts.zarr")
        self.group = zarr.open_group(str(zpath), mode="a")
        n_chunks = -(-n // chunk)
        if "done" in self.group:
            if self.group.attrs.get("key") != key:
                raise ValueError(
                    f"store {zpath} holds a different sweep (inputs differ); use a new path"
                )
        else:
            self.group.attrs["key"] = key
            for name, dtype, fill in (
                ("rate", "f8", np.nan),
                ("zeta_min", "f8", np.nan),
                ("omega_least", "f8", np.nan),
                ("stable", "bool", False),
            ):
                self.group.create_array(
                    name, shape=(n,), chunks=(chunk,), dtype=dtype, fill_value=fill
                )
            self.group.create_array(
                "done", shape=(n_chunks,), chunks=(1,), dtype="bool", fill_value=False
            )
        self.chunk = chunk

    def _array(self, name: str) -> Any:
        return self.group[name]

    def done(self) -> NDArray[Any]:
        return np.asarray(self._array("done")[:])

    def write(self, i: int, data: dict[str, NDArray[Any]]) -> None:
        lo = i * self.chunk
        for name, values in data.items():
            self._array(name)[lo : lo + values.size] = values
        self._array("done")[i] = True  # last: a chunk without its flag is recomputed

    def read(self) -> dict[str, NDArray[Any]]:
        names = ("rate", "stable", "zeta_min", "omega_least")
        return {n: np.asarray(self._array(n)[:]) for n in names}


def stability_map(
    params: ArmParams,
    k: Any = (0.85,),
    k1: Any = (79.2,),
    k2: Any = (0.5,),
    sample_time: Any = None,
    damping_ratio: Any = None,
    n_modes: int = 16,
    residual: bool = True,
    delay: bool = False,
    executor: cf.Executor | str | None = None,
    store: str | os.PathLike[str] | None = None,
    progress: bool = True,
    chunk_size: int = 2048,
) -> xr.Dataset:
    """Stability, decay rate and least-damped mode over a grid of gains.

    Parameters
    ----------
    params : ArmParams
        Arm and loop.
    k, k1, k2 : array_like
        Gain axes (scalars are length-1 axes). [V m^2], [V/m], [V/(m s)]
    sample_time : float or array, optional
        None for the continuous loop; a value or an axis of sampling periods
        (exact ZOH with the experiment's timing). [s]
    damping_ratio : float or array, optional
        A value or an axis of modal damping ratios; default params'. [-]
    n_modes : int
        Retained modes N. [-]
    residual : bool
        Residual mode on. [-]
    delay : bool
        One-sample computation delay (sampled maps only). [-]
    executor : Executor, 'serial' or None
        Where chunks run. None: a local process pool when there is more than
        one chunk, else in-process. Any ``concurrent.futures.Executor`` works,
        e.g. ``dask.distributed.Client.get_executor()``.
    store : path, optional
        A ``.zarr`` directory (or a ``.nc`` path, which gets a ``.parts.zarr``
        sidecar and is written when complete): finished chunks are kept there
        and a repeated call computes only the missing ones.
    progress : bool
        Show a tqdm progress bar. [-]
    chunk_size : int
        Points per chunk. [-]

    Returns
    -------
    xarray.Dataset
        Dims (k, k1, k2[, sample_time][, damping_ratio]); variables ``rate``
        [1/s], ``stable``, ``zeta_min`` [-], ``omega_least`` [rad/s],
        ``bounds_computed`` and ``bounds_quoted`` (conditions (17)-(18)).
    """
    if isinstance(n_modes, bool) or int(n_modes) != n_modes or n_modes < 1:
        raise ValueError(f"n_modes must be an integer >= 1 [-], got {n_modes!r}")
    ks = _axis("k", k, "V m^2")
    k1s = _axis("k1", k1, "V m^-1")
    k2s = _axis("k2", k2, "V m^-1 s^-1")
    dims: list[tuple[str, NDArray[Any]]] = [("k", ks), ("k1", k1s), ("k2", k2s)]
    t_axis = None if sample_time is None else _axis("sample_time", sample_time, "s", positive=True)
    z_axis = None if damping_ratio is None else _axis("damping_ratio", damping_ratio, "-")
    if z_axis is not None and (np.any(z_axis < 0) or np.any(z_axis >= 1)):
        raise ValueError("damping_ratio must lie in [0, 1) [-]")
    if delay and t_axis is None:
        raise ValueError("delay needs a sample_time [s]")
    extra_scalar = {}
    if t_axis is not None:
        if np.ndim(sample_time) == 0:
            extra_scalar["sample_time"] = float(t_axis[0])
        else:
            dims.append(("sample_time", t_axis))
    if z_axis is not None:
        if np.ndim(damping_ratio) == 0:
            extra_scalar["damping_ratio"] = float(z_axis[0])
        else:
            dims.append(("damping_ratio", z_axis))
    if chunk_size < 1:
        raise ValueError("chunk_size must be >= 1 [-]")

    # Blocks: one per (sample_time, damping_ratio) value; gains flattened within.
    t_vals = [None] if t_axis is None else list(t_axis)
    z_vals = [params.damping_ratio] if z_axis is None else list(z_axis)
    gk, gk1, gk2 = np.meshgrid(ks, k1s, k2s, indexing="ij")
    gains = np.stack([gk.ravel(), gk1.ravel(), gk2.ravel()], axis=1)
    n_g = gains.shape[0]
    tasks: list[tuple[MapConfig, int, int]] = []  # (config, gains lo, hi)
    for t in t_vals:
        for z in z_vals:
            cfg = MapConfig(
                params.replace(damping_ratio=float(z)),
                int(n_modes),
                bool(residual),
                None if t is None else float(t),
                bool(delay),
            )
            for lo in range(0, n_g, chunk_size):
                tasks.append((cfg, lo, min(lo + chunk_size, n_g)))

    # Flattened layout: block-major, each block padded to a multiple of chunk_size.
    per_block = -(-n_g // chunk_size) * chunk_size
    n_flat = per_block * len(t_vals) * len(z_vals)
    key = _hash(
        {
            "v": VERSION,
            "params": dataclasses.asdict(params),
            "k": ks.tolist(),
            "k1": k1s.tolist(),
            "k2": k2s.tolist(),
            "t": None if t_axis is None else t_axis.tolist(),
            "z": None if z_axis is None else z_axis.tolist(),
            "n": int(n_modes),
            "res": bool(residual),
            "delay": bool(delay),
            "chunk": int(chunk_size),
        }
    )
    st = _Store(store, key, n_flat, chunk_size) if store is not None else None
    results: dict[str, NDArray[Any]] = {
        "rate": np.full(n_flat, np.nan),
        "stable": np.zeros(n_flat, bool),
        "zeta_min": np.full(n_flat, np.nan),
        "omega_least": np.full(n_flat, np.nan),
    }
    done = np.zeros(len(tasks), bool)
    if st is not None:
        done = st.done()
        if np.any(done):
            results = st.read()
    todo = [i for i in range(len(tasks)) if not done[i]]

    bar = None
    if progress and todo:
        from tqdm.auto import tqdm

        bar = tqdm(
            total=len(tasks),
            initial=len(tasks) - len(todo),
            desc="stability_map",
            unit="chunk",
            leave=False,
        )

    def _store_result(i: int, out: dict[str, NDArray[Any]]) -> None:
        lo = i * chunk_size
        for name, values in out.items():
            results[name][lo : lo + values.size] = values
        if st is not None:
            st.write(i, out)
        if bar is not None:
            bar.update(1)

    own_pool = None
    ex: cf.Executor | None
    if executor == "serial" or (executor is None and len(todo) <= 1):
        ex = None
    elif executor is None:
        import multiprocessing as mp

        own_pool = cf.ProcessPoolExecutor(
            max_workers=os.cpu_count() or 1, mp_context=mp.get_context("spawn")
        )
        ex = own_pool
    elif isinstance(executor, cf.Executor):
        ex = executor
    else:
        raise ValueError("executor must be a concurrent.futures.Executor, 'serial' or None")
    try:
        if ex is None:
            for i in todo:
                cfg, lo, hi = tasks[i]
                _store_result(i, _compute_chunk(cfg, gains[lo:hi]))
        else:
            futs = {
                ex.submit(_compute_chunk, tasks[i][0], gains[tasks[i][1] : tasks[i][2]]): i
                for i in todo
            }
            for fut in cf.as_completed(futs):
                _store_result(futs[fut], fut.result())
    finally:
        if own_pool is not None:
            own_pool.shutdown(cancel_futures=True)
        if bar is not None:
            bar.close()

    # Unflatten: block-major (t, z), then gains (k, k1, k2).
    shape_g = (ks.size, k1s.size, k2s.size)
    data_vars: dict[str, Any] = {}
    dim_names = [d for d, _ in dims]
    for name, values in results.items():
        blocks = values.reshape(len(t_vals), len(z_vals), per_block)[:, :, :n_g]
        arr = blocks.reshape(len(t_vals), len(z_vals), *shape_g)
        arr = np.moveaxis(arr, (0, 1), (3, 4))  # (k, k1, k2, t, z)
        sel: list[Any] = [slice(None)] * 3
        sel.append(slice(None) if "sample_time" in dim_names else 0)
        sel.append(slice(None) if "damping_ratio" in dim_names else 0)
        data_vars[name] = (dim_names, arr[tuple(sel)])
    lam1 = first_eigenvalue(params)
    data_vars["bounds_computed"] = (["k", "k1", "k2"], bounds_hold(params, gk, gk1, gk2, lam1))
    data_vars["bounds_quoted"] = (
        ["k", "k1", "k2"],
        bounds_hold(params, gk, gk1, gk2, PAPER_LAMBDA1),
    )
    ds = xr.Dataset(data_vars, coords=dict(dims))
    units = {
        "k": "V m^2",
        "k1": "V m^-1",
        "k2": "V m^-1 s^-1",
        "sample_time": "s",
        "damping_ratio": "-",
        "rate": "s^-1",
        "zeta_min": "-",
        "omega_least": "rad s^-1",
    }
    for name, unit in units.items():
        if name in ds.variables:
            ds[name].attrs["units"] = unit
    ds.attrs.update(
        {
            "title": "shearopt stability map",
            "loop": "continuous" if t_axis is None else "sampled (ZOH, measure at t_j, hold V)",
            "n_modes": int(n_modes),
            "residual": int(residual),
            "delay": int(delay),
            "params": json.dumps(dataclasses.asdict(params)),
            "lambda1_computed": lam1,
            "lambda1_quoted": PAPER_LAMBDA1,
            "stability_tolerance": "rate < -1e-14 max|lambda| (continuous), ln(rho) < -1e-12 (sampled)",
            **{f"fixed_{k_}": v for k_, v in extra_scalar.items()},
        }
    )
    if store is not None and Path(store).suffix == ".nc":
        ds.to_netcdf(store)
    return ds
