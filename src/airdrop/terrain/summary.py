"""What ``airdrop terrain inspect`` prints and plots: extent, resolution, elevation range and
slope statistics of a :class:`~airdrop.terrain.surface.Terrain`, and a two-panel figure
(elevation with hillshade, slope) in the local frame, east to the right and north up (as
:mod:`airdrop.plotting` and the cost-map figures)."""

from __future__ import annotations

import numpy as np

#: Most cells whose slope the statistics take (a stride over larger grids).
MAX_SLOPE_CELLS = 1_000_000
#: Slope thresholds whose exceedance the summary reports [deg].
SLOPE_THRESHOLDS_DEG = (5.0, 15.0, 30.0)
_PLOT_NODES = 600


def cell_slopes(terrain) -> np.ndarray:
    """Slopes [deg] at the centres of the grid's cells (between four pixel centres), at most
    :data:`MAX_SLOPE_CELLS` of them (an even stride), cells touching no-data left out."""
    z = terrain.elevation_grid_m
    x, y = terrain.pixel_centres_local()
    step = max(1, int(np.ceil(np.sqrt(z.size / MAX_SLOPE_CELLS))))
    xc = 0.25 * (x[:-1, :-1] + x[1:, :-1] + x[:-1, 1:] + x[1:, 1:])[::step, ::step]
    yc = 0.25 * (y[:-1, :-1] + y[1:, :-1] + y[:-1, 1:] + y[1:, 1:])[::step, ::step]
    ok = np.isfinite(z[:-1, :-1] + z[1:, :-1] + z[:-1, 1:] + z[1:, 1:])[::step, ::step]
    return terrain.slope_deg(xc[ok], yc[ok])


def describe(terrain) -> list[tuple[str, str]]:
    """``(quantity, value)`` rows: the source, grid, frame, extent, elevations and slopes."""
    src = terrain.source
    if terrain.is_flat:
        return [("kind", "flat"), ("elevation", f"{terrain.flat_elevation_m:g} m above sea "
                                                 "level"), ("slope", "0 deg everywhere")]
    rows = [("file", str(src.get("file"))), ("kind", src["kind"])]
    if src["kind"] == "raster":
        rows += [("driver / CRS", f"{src['driver']} / {src['crs']}")]
    else:
        rows += [("variable / projection", f"{src['variable']} / MAP_PROJ {src['map_proj']} "
                                           f"({src['proj4']})"),
                 ("grid fit to XLAT/XLONG", f"largest miss {src['grid_fit_max_m']:.2f} m")]
    nr, nc = src["shape"]
    z = terrain.elevation_grid_m
    finite = z[np.isfinite(z)]
    x0, x1, y0, y1 = terrain.extent_m()
    lon, lat = terrain.geo.to_lonlat(*terrain.geo.coords(
        np.array([0, nc - 1, 0, nc - 1], float), np.array([0, 0, nr - 1, nr - 1], float)))
    s = cell_slopes(terrain)
    sr, sc = terrain.spacing_m()
    rows += [
        ("grid", f"{nr} rows x {nc} columns, pixel centres {sr:.1f} m apart row to row, "
                 f"{sc:.1f} m column to column"),
        ("frame origin", f"latitude {terrain.origin[0]:.6f}, longitude {terrain.origin[1]:.6f} "
                         "deg (x north, y east)"),
        ("extent (local)", f"x {x0:.0f} to {x1:.0f} m, y {y0:.0f} to {y1:.0f} m "
                           f"({(x1 - x0) / 1e3:.2f} km x {(y1 - y0) / 1e3:.2f} km)"),
        ("extent (lon/lat)", f"lon {np.min(lon):.5f} to {np.max(lon):.5f}, lat "
                             f"{np.min(lat):.5f} to {np.max(lat):.5f} deg (pixel centres)"),
        ("elevation", f"{finite.min():.1f} to {finite.max():.1f} m above sea level (mean "
                      f"{finite.mean():.1f}, relief {finite.max() - finite.min():.1f} m)"),
        ("no-data pixels", f"{src['nodata_pixels']} of {z.size}"),
        *([("sea surface", f"{src['sea_surface_pixels']} pixels below sea level set to 0 m")]
          if "sea_surface_pixels" in src else []),
        ("slope", f"median {np.median(s):.2f}, 90 % {np.percentile(s, 90):.2f}, max "
                  f"{s.max():.2f} deg over {s.size} cells"),
        ("steeper than", ", ".join(f"{t:g} deg: {100 * np.mean(s > t):.1f} %"
                                   for t in SLOPE_THRESHOLDS_DEG)),
    ]
    return rows


def plot_terrain(terrain, path, title: str | None = None):
    """Write the elevation (with hillshade) and slope panels to ``path`` (.png, atomically).

    Returns
    -------
    pathlib.Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import LightSource, Normalize

    from ..io import atomic_path

    x0, x1, y0, y1 = terrain.extent_m()
    res = max(terrain.resolution_m(), max(x1 - x0, y1 - y0) / _PLOT_NODES)
    xs = np.arange(x0, x1 + 1e-9, res)
    ys = np.arange(y0, y1 + 1e-9, res)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    z = terrain.elevation_m(X, Y)
    s = terrain.slope_deg(X, Y)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.2), constrained_layout=True)
    ext = (ys[0], ys[-1], xs[0], xs[-1])
    # LightSource takes row 0 as the top (north) of the picture: shade the north-up array
    norm = Normalize(float(np.nanmin(z)), float(np.nanmax(z)))
    shade = LightSource(azdeg=315, altdeg=45).shade(z[::-1], cmap=plt.get_cmap("terrain"),
                                                    norm=norm, vert_exag=1.0, dx=res, dy=res,
                                                    blend_mode="overlay")
    axes[0].imshow(shade, extent=ext, origin="upper", aspect="equal")
    fig.colorbar(ScalarMappable(norm, "terrain"), ax=axes[0],
                 label="elevation [m above sea level]")
    cs = axes[0].contour(Y, X, z, levels=10, colors="k", linewidths=0.4)
    axes[0].clabel(cs, fontsize=6, fmt="%.0f")
    im2 = axes[1].imshow(s, extent=ext, origin="lower", cmap="magma_r", aspect="equal")
    fig.colorbar(im2, ax=axes[1], label="slope [deg]")
    for ax, name in zip(axes, ("elevation", "slope")):
        ax.plot(0, 0, "w+", ms=10, mew=2)
        ax.set_xlabel("east y [m]")
        ax.set_ylabel("north x [m]")
        ax.set_title(name)
    fig.suptitle(title or f"terrain {terrain.source.get('file', '')}: "
                 f"{np.nanmin(z):.0f}-{np.nanmax(z):.0f} m, {res:.0f} m grid")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    from pathlib import Path

    return Path(path)
