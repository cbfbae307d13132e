"""Figures: trajectory (altitude vs downrange, ground track) and impact dispersion."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .io import atomic_path  # noqa: E402

def _save(fig, target, dpi=120):
    """Lay out, write the PNG atomically and close the figure."""
    fig.tight_layout()
    with atomic_path(target) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
    return target


PHASE_STYLE = {0: ("drogue", "tab:blue"), 1: ("main inflating", "tab:orange"),
               2: ("main", "tab:green")}


def plot_trajectory(history, target, run: int = 0, title: str | None = None):
    """Altitude vs downrange distance and ground track of one drop, by phase, saved to PNG."""
    h = history.isel(run=run)
    ok = np.isfinite(h.time_s.values)
    x, y = h.x_m.values[ok], h.y_m.values[ok]
    alt, ph = h.altitude_m.values[ok], h.phase.values[ok]
    downrange = np.hypot(x - x[0], y - y[0])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for code, (label, color) in PHASE_STYLE.items():
        sel = ph == code
        if sel.any():
            a1.plot(downrange[sel], alt[sel], ".", ms=2, color=color, label=label)
            a2.plot(y[sel], x[sel], ".", ms=2, color=color, label=label)
    a1.set_xlabel("downrange distance from release [m]")
    a1.set_ylabel("altitude above ground [m]")
    a1.legend()
    a2.plot(y[0], x[0], "k^", label="release")
    a2.plot(y[-1], x[-1], "rx", ms=9, label="impact")
    a2.set_xlabel("east [m]")
    a2.set_ylabel("north [m]")
    a2.set_aspect("equal", adjustable="datalim")
    a2.legend()
    fig.suptitle(title or "HALO drop")
    return _save(fig, target)


def plot_dispersion(impacts, target, title: str | None = None):
    """Scatter of impact points with the 50 % and 90 % circles about their mean, saved to PNG."""
    x, y = impacts.impact_x_m.values, impacts.impact_y_m.values
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    cx, cy = x.mean(), y.mean()
    r = np.hypot(x - cx, y - cy)
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(y, x, ".", ms=3, alpha=0.6, label=f"{x.size} impacts")
    t = np.linspace(0, 2 * np.pi, 200)
    for q, style in ((50, "-"), (90, "--")):
        rq = np.percentile(r, q)
        ax.plot(cy + rq * np.sin(t), cx + rq * np.cos(t), "k" + style, lw=1,
                label=f"{q} % radius about mean: {rq:.0f} m")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or "impact dispersion")
    return _save(fig, target)


def plot_slices(slices, target, altitudes_m=None, title: str | None = None):
    """x-y marginal slices (thesis Fig. 3.7 / 5.1) at a few altitudes, saved to PNG."""
    if altitudes_m is None:
        a = slices.altitude_m
        altitudes_m = [a[0], a[len(a) // 2], a[-1]]
    n = len(altitudes_m)
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n, 4.2), squeeze=False)
    for ax, alt in zip(axes[0], altitudes_m):
        lv = slices.level(alt)
        xe, ye = slices.x_edges_m[lv], slices.y_edges_m[lv]
        m = ax.pcolormesh(ye, xe, slices.density[lv], shading="flat", cmap="viridis")
        fig.colorbar(m, ax=ax, label="phi_xy [m-2]")
        ax.set_title(f"z = {slices.altitude_m[lv]:.0f} m")
        ax.set_xlabel("east [m]")
        ax.set_ylabel("north [m]")
        ax.set_aspect("equal", adjustable="datalim")
    fig.suptitle(title or f"marginal slices ({slices.attrs.get('estimator', '?')} estimator)")
    return _save(fig, target)
