"""Figures. The only module that imports matplotlib (lazily, Agg backend when headless)."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["plot_map_slice", "plot_responses", "plot_xy", "save"]


def _plt() -> Any:
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        try:
            matplotlib.use("Agg")
        except Exception:  # pragma: no cover - interactive sessions keep theirs
            pass
    import matplotlib.pyplot as plt

    return plt


def save(fig: Any, path: Any, dpi: int = 120) -> None:
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    _plt().close(fig)


def plot_map_slice(
    ds: Any,
    x: str = "k",
    y: str = "k1",
    var: str = "rate",
    boundary: Any = None,
    title: str | None = None,
    ax: Any = None,
) -> Any:
    """A 2-D slice of a stability map: decay rate (or any variable) as colour, the
    unstable region hatched grey, the paper's bounds (17)-(18) as contours (computed
    and quoted lambda1) and, if given, the exact boundary of the PDE on top."""
    plt = _plt()
    other = [d for d in ds[var].dims if d not in (x, y)]
    sl = ds.isel({d: 0 for d in other})
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.4, 4.8))
    else:
        fig = ax.figure
    xv, yv = sl[x].values, sl[y].values
    z = sl[var].transpose(y, x).values
    stable = sl["stable"].transpose(y, x).values
    shown = np.where(stable, z, np.nan)
    finite = shown[np.isfinite(shown)]
    if var == "rate":
        vmin = float(np.percentile(finite, 2)) if finite.size else -1.0
        pc = ax.pcolormesh(xv, yv, shown, shading="nearest", cmap="viridis_r", vmin=vmin, vmax=0.0)
    else:
        pc = ax.pcolormesh(xv, yv, shown, shading="nearest", cmap="viridis")
    ax.pcolormesh(
        xv, yv, np.where(stable, np.nan, 1.0), shading="nearest", cmap="Greys", vmin=0, vmax=2
    )
    cb = fig.colorbar(pc, ax=ax)
    unit = ds[var].attrs.get("units", "")
    cb.set_label(f"{var} [{unit}] (stable points; grey: unstable)")
    handles = []
    from matplotlib.lines import Line2D

    for name, color, style in (
        ("bounds_computed", "tab:red", "-"),
        ("bounds_quoted", "tab:orange", "--"),
    ):
        if name in sl and x in sl[name].dims and y in sl[name].dims:
            b = sl[name].isel({d: 0 for d in sl[name].dims if d not in (x, y)}).transpose(y, x)
            vals = b.values.astype(float)
            if 0 < vals.sum() < vals.size:
                ax.contour(
                    xv, yv, vals, levels=[0.5], colors=color, linestyles=style, linewidths=1.5
                )
            handles.append(
                Line2D([], [], color=color, ls=style, label=f"(17)-(18), {name[7:]} $\\lambda_1$")
            )
    if boundary is not None:
        a, b = (boundary.a, boundary.b) if boundary.axes == (x, y) else (boundary.b, boundary.a)
        ax.plot(a, b, ".", ms=1.5, color="black")
        xr_, yr_ = (xv.min(), xv.max()), (yv.min(), yv.max())
        for name, val in boundary.lines:
            if name == x:
                ax.axvline(val, color="black", lw=1.2)
            elif name == y:
                ax.axhline(val, color="black", lw=1.2)
        for ca, cb_, c0, _w in boundary.general_lines:
            if boundary.axes != (x, y):
                ca, cb_ = cb_, ca
            if abs(cb_) > 1e-12:
                xs = np.linspace(*xr_, 200)
                ax.plot(xs, (c0 - ca * xs) / cb_, color="black", lw=1.2)
            elif abs(ca) > 0:
                ax.axvline(c0 / ca, color="black", lw=1.2)
        ax.set_xlim(*xr_)
        ax.set_ylim(*yr_)
        handles.append(Line2D([], [], color="black", label="exact PDE boundary"))
    ax.set_xlabel(f"{x} [{ds[x].attrs.get('units', '')}]")
    ax.set_ylabel(f"{y} [{ds[y].attrs.get('units', '')}]")
    fixed = ", ".join(f"{d}={float(sl[d].values):g}" for d in other)
    ax.set_title(title or f"{ds.attrs.get('loop', '')} loop, N={ds.attrs.get('n_modes')}; {fixed}")
    if handles:
        ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.8)
    return fig


def plot_responses(series: list[dict[str, Any]], ylabel: str, title: str, ax: Any = None) -> Any:
    """Time series: each item has t, y, label and optional style."""
    plt = _plt()
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.4, 3.6))
    else:
        fig = ax.figure
    for s in series:
        ax.plot(
            s["t"],
            s["y"],
            s.get("style", "-"),
            label=s.get("label"),
            lw=s.get("lw", 1.2),
            color=s.get("color"),
        )
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    if any(s.get("label") for s in series):
        ax.legend(fontsize=8)
    return fig


def plot_xy(series: list[dict[str, Any]], title: str, ax: Any = None) -> Any:
    """End-effector traces in the X-Y plane, in mm."""
    plt = _plt()
    if ax is None:
        fig, ax = plt.subplots(figsize=(5.0, 5.0))
    else:
        fig = ax.figure
    for s in series:
        ax.plot(
            1e3 * np.asarray(s["x"]),
            1e3 * np.asarray(s["y"]),
            s.get("style", "-"),
            label=s.get("label"),
            lw=s.get("lw", 1.0),
            color=s.get("color"),
            ms=s.get("ms", 3),
        )
    ax.set_xlabel("X [mm]")
    ax.set_ylabel("Y [mm]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig
