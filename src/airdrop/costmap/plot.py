"""Figures of cost maps, like thesis Figs. 4.12-4.21.

Map panels put east on the horizontal axis and north on the vertical one (x north, y east [m],
as in :mod:`airdrop.plotting`).  Figures showing OpenStreetMap data carry the credit
"© OpenStreetMap contributors (ODbL)".
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..errors import InputError  # noqa: E402
from ..io import atomic_path  # noqa: E402
from .mapdata import OSM_CREDIT  # noqa: E402

_ZONE_COLOURS = {"high": "red", "medium": "gold", "low": "green", "exclusion": "black"}
_LAYER_TITLES = {"distance_m": "minimum distance to a road M [m] (Fig. 4.12)",
                 "road_cost": "road cost R (Fig. 4.13)",
                 "geodesic_distance_m": "geodesic distance from A along the roads [m] "
                                        "(Fig. 4.17)",
                 "geodesic_cost": "geodesic cost G (Fig. 4.18)",
                 "combined": "J = alpha R^gamma + beta G^delta, before the masks",
                 "cost": "final cost map (Fig. 4.20)"}


def _outline(ax, ring_xy, colour, label=None, lw=1.4, ls="-"):
    r = np.vstack([ring_xy, ring_xy[:1]])
    ax.plot(r[:, 1], r[:, 0], color=colour, lw=lw, ls=ls, label=label)


def _overlay(ax, costmap, map_data, roads_alpha=0.35):
    from .compute import to_local

    spec = costmap.spec
    if map_data is not None:
        keep = set(spec.roads.highways) if spec.mode == "roads" else None
        for r in map_data.roads:
            on = keep is None or r.highway in keep
            ax.plot(r.xy[:, 1], r.xy[:, 0], color="white" if on else "0.7",
                    lw=0.9 if on else 0.4, alpha=roads_alpha if on else 0.4)
        seen = set()
        for i, z in enumerate(spec.zones):
            label = None if z.level in seen else f"{z.level} zone"
            seen.add(z.level)
            _outline(ax, to_local(spec, map_data, z.polygon, f"zones[{i}]"),
                     _ZONE_COLOURS[z.level], label)
        for i, z in enumerate(spec.constant):
            _outline(ax, to_local(spec, map_data, z.polygon, f"constant[{i}]"), "red",
                     "constant probability" if i == 0 else None, lw=1.8)
        for i, z in enumerate(spec.exclusions):
            _outline(ax, to_local(spec, map_data, z.polygon, f"exclusions[{i}]"), "black",
                     "exclusion" if i == 0 else None, lw=1.8)
        if spec.mode == "roads" and spec.roads.region is not None:
            _outline(ax, to_local(spec, map_data, spec.roads.region, "roads.region"), "lime",
                     "road-network region", ls="--")
    if costmap.impact_xy is not None:
        ax.plot(costmap.impact_xy[1], costmap.impact_xy[0], "o", ms=8, mfc="magenta",
                mec="black", label="desired impact point A")


def costmap_figure(costmap, map_data=None, layer: str = "cost", title: str | None = None):
    """A :class:`matplotlib.figure.Figure` of one layer (``"cost"`` or a key of
    ``costmap.layers``) with roads, zones, regions and the impact point."""
    from matplotlib.figure import Figure

    if layer == "cost":
        data = costmap.values
    elif layer in costmap.layers and np.asarray(costmap.layers[layer]).dtype != bool:
        data = costmap.layers[layer]
    else:
        have = ["cost"] + [k for k, v in costmap.layers.items()
                           if np.asarray(v).dtype != bool]
        raise InputError("layer", layer, f"must be one of {have}")
    x0, x1, y0, y1 = costmap.extent
    fig = Figure(figsize=(7.0, 6.0))
    ax = fig.add_subplot()
    im = ax.imshow(data, origin="lower", extent=(y0, y1, x0, x1), cmap="viridis",
                   interpolation="nearest", aspect="equal")
    fig.colorbar(im, ax=ax, shrink=0.85, label=_LAYER_TITLES.get(layer, layer).split(" (")[0])
    _overlay(ax, costmap, map_data)
    ax.set_xlim(y0, y1)
    ax.set_ylim(x0, x1)
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    lat, lon = costmap.origin
    ax.set_title(title or f"{_LAYER_TITLES.get(layer, layer)}\norigin {lat:.5f} N, "
                 f"{lon:.5f} E, {costmap.spec.mode} mode", fontsize=9)
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    if map_data is not None and map_data.osm:
        fig.text(0.99, 0.005, OSM_CREDIT, ha="right", va="bottom", fontsize=7, color="0.25")
    fig.tight_layout()
    return fig


def plot_costmap(costmap, path, map_data=None, layer: str = "cost", title: str | None = None):
    """Write a PNG of the cost map (or one of its layers) to ``path`` atomically.

    Parameters
    ----------
    costmap : CostMap
    path : path
        Target ``.png``.
    map_data : MapData, optional
        Roads to draw over the map (and the shapes of the spec); OpenStreetMap data gets the
        ODbL credit on the figure.
    layer : str
        ``"cost"`` (Fig. 4.20) or ``"distance_m"`` (4.12), ``"road_cost"`` (4.13),
        ``"geodesic_cost"`` (4.18), ``"combined"``.

    Returns
    -------
    Path of the written file.
    """
    from pathlib import Path

    path = Path(path)
    if path.suffix.lower() != ".png":
        raise InputError("--plot", str(path), "must end in .png")
    fig = costmap_figure(costmap, map_data, layer, title)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
    return path


def plot_costmap_panels(costmap, path, map_data=None):
    """One PNG with M, R, the geodesic distance, G and the final cost side by side (Figs.
    4.12, 4.13, 4.17, 4.18, 4.20) and an oblique 3-D view of the final cost (Fig. 4.21)."""
    from pathlib import Path

    from matplotlib.figure import Figure

    path = Path(path)
    if path.suffix.lower() != ".png":
        raise InputError("--plot", str(path), "must end in .png")
    names = [k for k in ("distance_m", "road_cost", "geodesic_distance_m", "geodesic_cost")
             if k in costmap.layers]
    names.append("cost")
    n = len(names) + 1
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig = Figure(figsize=(4.6 * cols, 4.2 * rows))
    x0, x1, y0, y1 = costmap.extent
    for k, name in enumerate(names):
        ax = fig.add_subplot(rows, cols, k + 1)
        data = costmap.values if name == "cost" else costmap.layers[name]
        im = ax.imshow(data, origin="lower", extent=(y0, y1, x0, x1), cmap="viridis",
                       interpolation="nearest")
        fig.colorbar(im, ax=ax, shrink=0.7)
        _overlay(ax, costmap, map_data, roads_alpha=0.25)
        ax.set_xlim(y0, y1)
        ax.set_ylim(x0, x1)
        ax.set_title(_LAYER_TITLES[name], fontsize=8)
        ax.set_xlabel("east y [m]", fontsize=8)
        ax.set_ylabel("north x [m]", fontsize=8)
    ax = fig.add_subplot(rows, cols, n, projection="3d")
    step = max(1, max(costmap.values.shape) // 100)
    Y, X = np.meshgrid(costmap.y[::step], costmap.x[::step])
    ax.plot_surface(Y, X, costmap.values[::step, ::step], cmap="viridis", linewidth=0)
    ax.set_title("final cost, oblique view (Fig. 4.21)", fontsize=8)
    ax.set_xlabel("east y [m]", fontsize=7)
    ax.set_ylabel("north x [m]", fontsize=7)
    if map_data is not None and map_data.osm:
        fig.text(0.995, 0.005, OSM_CREDIT, ha="right", va="bottom", fontsize=7, color="0.25")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
