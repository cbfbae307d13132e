"""The reproduction's own figures (the campaign, phi_d and altitude-downrange figures come from
:mod:`airdrop.plotting`).  Maps put east across and north up, as everywhere in the package."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..io import atomic_path  # noqa: E402


def save(fig: Figure, path, dpi: int = 110):
    """Write ``fig`` to ``path`` (PNG) atomically and return the path."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    return path


def _outline(ax, rect, **kw):
    x0, x1, y0, y1 = rect
    ax.plot([y0, y1, y1, y0, y0], [x0, x0, x1, x1, x0], **kw)


def _map_axes(ax, title):
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal")


def backprop_figure(ground_xy, ground_mass, slices, altitude_m, drops_xy, impacts_xy, *,
                    exclusion=None, title="") -> Figure:
    """Thesis Fig. 5.1 / 5.2: desired marginal at the ground (binned ground samples), the
    back-propagated marginal phi_xy at ``altitude_m``, a histogram of the drop points drawn from
    it and a histogram of their impacts."""
    fig = Figure(figsize=(10.5, 9.0), layout="constrained")
    axes = fig.subplots(2, 2)
    lo = np.minimum(np.percentile(ground_xy, 0.1, axis=0), np.percentile(impacts_xy, 0.1, axis=0))
    hi = np.maximum(np.percentile(ground_xy, 99.9, axis=0),
                    np.percentile(impacts_xy, 99.9, axis=0))
    xe, ye = np.linspace(lo[0], hi[0], 61), np.linspace(lo[1], hi[1], 61)
    h, _, _ = np.histogram2d(ground_xy[:, 0], ground_xy[:, 1], bins=(xe, ye), weights=ground_mass)
    area = np.outer(np.diff(xe), np.diff(ye))
    m = axes[0, 0].pcolormesh(ye, xe, h / area, shading="flat", cmap="viridis")
    fig.colorbar(m, ax=axes[0, 0], label="phi_xy [m-2]")
    _map_axes(axes[0, 0], "desired marginal density at z = 0 m (binned samples)")
    lv = slices.level(altitude_m)
    m = axes[0, 1].pcolormesh(slices.y_edges_m[lv], slices.x_edges_m[lv], slices.density[lv],
                              shading="flat", cmap="viridis")
    fig.colorbar(m, ax=axes[0, 1], label="phi_xy [m-2]")
    _map_axes(axes[0, 1], f"back-propagated marginal at z = {slices.altitude_m[lv]:.0f} m")
    for ax, xy, what in ((axes[1, 0], drops_xy, "drop points sampled from it"),
                         (axes[1, 1], impacts_xy, "impacts of those drops")):
        a = ax.hist2d(xy[:, 1], xy[:, 0], bins=60, cmap="magma")
        fig.colorbar(a[3], ax=ax, label="count")
        _map_axes(ax, f"{len(xy):,} {what}")
    if exclusion is not None:
        for ax in (axes[0, 0], axes[1, 1]):
            _outline(ax, exclusion, color="r", lw=1.2)
    fig.suptitle(title)
    return fig


def trade_study_figure(rows) -> Figure:
    """Thesis Fig. 5.6: 50 % (solid) and 90 % (dashed) CEP against the slice spacing Delta r,
    one colour per N; ``rows`` are dicts with ``n``, ``dr_m``, ``cep50_m``, ``cep90_m``."""
    fig = Figure(figsize=(7.0, 4.8), layout="constrained")
    ax = fig.subplots()
    ns = sorted({r["n"] for r in rows})
    colors = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.85, max(len(ns), 1)))
    for n, c in zip(ns, colors):
        rs = sorted((r for r in rows if r["n"] == n), key=lambda r: r["dr_m"])
        dr = [r["dr_m"] for r in rs]
        ax.plot(dr, [r["cep50_m"] for r in rs], "o-", color=c, label=f"N = {n:,}: 50 %")
        ax.plot(dr, [r["cep90_m"] for r in rs], "s--", color=c, label=f"N = {n:,}: 90 %")
    ax.set_xscale("log", base=2)
    ax.set_xticks(sorted({r["dr_m"] for r in rows}))
    ax.get_xaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax.set_xlabel("slice spacing Delta r [m]")
    ax.set_ylabel("target-centred CEP [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("CEP of the optimized policy vs Delta r and N (Fig. 5.6 setup)")
    return fig


def wind_geometry_figure(wind, exclusion, target_xy, line_of_control, release_box) -> Figure:
    """Thesis Fig. 5.7: wind magnitude against altitude (left); exclusion rectangle, target,
    release box and nominal line of control (right)."""
    fig = Figure(figsize=(11.0, 5.0), layout="constrained")
    a1, a2 = fig.subplots(1, 2, width_ratios=(1, 1.6))
    h = np.linspace(0.0, 4000.0, 401)
    v = wind.velocity(np.zeros(h.size), np.zeros(h.size), h)
    a1.plot(np.hypot(v[:, 0], v[:, 1]), h, "k-", label="speed")
    a1.plot(v[:, 0], h, "b--", lw=0.8, label="north")
    a1.plot(v[:, 1], h, "g--", lw=0.8, label="east")
    a1.set_xlabel("wind [m s-1]")
    a1.set_ylabel("altitude above ground [m]")
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3)
    a1.set_title("wind stick (bundled P-3 dropsonde)", fontsize=9)
    _outline(a2, exclusion, color="r", lw=1.5, label="exclusion region")
    _outline(a2, release_box, color="0.4", lw=1.0, ls=":", label="release box (500 m x 500 m)")
    xy, z = line_of_control.impact_xy_m, line_of_control.transition_altitude_m
    a2.plot(xy[:, 1], xy[:, 0], "b-", lw=2, label="line of control (from the box centre)")
    for k in (0, -1):
        a2.annotate(f"z_t = {z[k]:.0f} m", (xy[k, 1], xy[k, 0]), fontsize=8,
                    textcoords="offset points", xytext=(0, 8), ha="center")
    a2.plot(target_xy[1], target_xy[0], "r*", ms=12, mec="k", label="target")
    _map_axes(a2, "exclusion geometry and line of control (Cases 5-8)")
    a2.legend(fontsize=8, loc="best")
    return fig
