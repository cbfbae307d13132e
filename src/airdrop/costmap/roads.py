"""The road-network cost components of thesis Chapter 4, "Scenario Computation".

* :func:`distance_matrix`: ``M_ij = min_k D_k,ij``, the exact distance from every cell centre to
  the nearest road polyline (first equation of the section; Fig. 4.12);
* :func:`road_cost`: ``R = 1 / M^p`` (p = 0.1) saturated at 0.95 and normalized (Figs.
  4.13-4.14);
* :func:`road_network_image`: roads rasterized on a finer image, then widened and connected by
  morphology (Figs. 4.15-4.16);
* :func:`geodesic_distance`: quasi-Euclidean distance along the network from the impact point
  (``bwdistgeodesic``, Fig. 4.17), here :class:`skimage.graph.MCP_Geometric`;
* :func:`geodesic_cost`: ``G = 1 / G_dist^p``, NaN -> 0, Inf -> 1, normalized over the network
  and resampled to the cost grid (Fig. 4.18).

Arrays are (nx, ny) on a :class:`~airdrop.costmap.grid.Grid` (``i`` north, ``j`` east).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .grid import Grid


def distance_matrix(lines_xy, grid: Grid) -> np.ndarray:
    """Exact distance [m] from every cell centre to the nearest polyline.

    Parameters
    ----------
    lines_xy : sequence of (n_k, 2) arrays
        Road polylines ``[x_north, y_east]`` [m].
    grid : Grid

    Returns
    -------
    M : ndarray, shape (nx, ny)
        ``M_ij = min_k D_k,ij`` [m]; ``inf`` when there are no roads.

    Notes
    -----
    Exact point-to-segment distances (:func:`airdrop.core.polyline_distance.grid_segment_distance`,
    a numba kernel that prunes segments per tile of cells with a bounding-box bound).
    """
    from ..core.polyline_distance import grid_segment_distance

    segs = [np.hstack([c[:-1], c[1:]]) for c in (np.asarray(c, float) for c in lines_xy)
            if len(c) >= 2]
    if not segs:
        return np.full(grid.shape, np.inf)
    return grid_segment_distance(grid.x, grid.y, np.ascontiguousarray(np.vstack(segs)), 16)


def road_cost(M, exponent: float = 0.1, saturation: float = 0.95, inside=None) -> np.ndarray:
    """Road cost ``R = min(1 / M^p, s)``, normalized to [0, 1] over ``inside``.

    Parameters
    ----------
    M : ndarray
        Distances to the nearest road [m] (:func:`distance_matrix`).
    exponent : float
        ``p`` (thesis 0.1: "a gentler gradient").
    saturation : float
        Cap on ``1 / M^p`` before normalizing (thesis 0.95, which with ``p = 0.1`` caps every
        cell within ``0.95^-10 = 1.67 m`` of a road: it removes the spike at ``M -> 0``).
    inside : bool ndarray, optional
        Cells over which the min/max normalization runs (the road-network region); others
        get 0.

    Returns
    -------
    R : ndarray in [0, 1]; 1 on the roads, decreasing with distance.
    """
    M = np.asarray(M, float)
    inside = np.ones(M.shape, bool) if inside is None else inside
    with np.errstate(divide="ignore"):
        raw = np.minimum(np.where(M > 0, M, 0.0) ** -exponent, saturation)
    raw[np.isnan(raw)] = 0.0
    out = np.zeros(M.shape)
    if not inside.any():
        return out
    lo, hi = raw[inside].min(), raw[inside].max()
    out[inside] = (raw[inside] - lo) / (hi - lo) if hi > lo else 1.0
    return out


@dataclass(frozen=True)
class NetworkImage:
    """The widened road network on a fine image: ``upsample`` pixels per cell side.

    ``mask[a, b]`` is pixel ``(a, b)`` (``a`` north, ``b`` east), centred at ``(xf[a], yf[b])``;
    pixel ``(i * k + k // 2, j * k + k // 2)`` sits on cell ``(i, j)``'s centre (``k`` odd).
    """

    mask: np.ndarray
    xf: np.ndarray
    yf: np.ndarray
    px: float
    py: float
    upsample: int


def road_network_image(lines_xy, grid: Grid, upsample: int = 3, width_m: float | None = None,
                       inside_fine=None) -> NetworkImage:
    """Rasterize the roads on a fine image and widen them (thesis Figs. 4.15-4.16).

    The polylines are sampled every half pixel and burnt in (Fig. 4.15a), dilated by one pixel
    to join diagonal neighbours (4.15b; implied by the next step when ``width_m`` is at least
    1.5 pixels) and widened to ``width_m`` on both sides by an isotropic (Euclidean) dilation
    (4.15c-d: MATLAB's ``thicken`` + ``dilate``).

    Parameters
    ----------
    lines_xy : sequence of (n, 2) arrays [m]
    grid : Grid
    upsample : int
        Odd number of pixels per cell side.
    width_m : float, optional
        Half-width of the widened roads [m]; default one cell (``max(dx, dy)``).
    inside_fine : bool ndarray, optional
        Pixel mask restricting the network (the road-network region), shape
        ``(nx * upsample, ny * upsample)``.
    """
    from skimage.morphology import dilation, isotropic_dilation

    k = int(upsample)
    nx, ny = grid.shape[0] * k, grid.shape[1] * k
    px, py = grid.dx / k, grid.dy / k
    xf = grid.x_min + (np.arange(nx) + 0.5) * px
    yf = grid.y_min + (np.arange(ny) + 0.5) * py
    img = np.zeros((nx, ny), bool)
    step = 0.5 * min(px, py)
    for c in lines_xy:
        c = np.asarray(c, float)
        seg = np.diff(c, axis=0)
        n = np.maximum(np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / step).astype(int), 1)
        t = np.concatenate([np.arange(m) / m for m in n])
        s = np.repeat(np.arange(len(seg)), n)
        p = c[s] + t[:, None] * seg[s]
        p = np.vstack([p, c[-1:]])
        a = np.floor((p[:, 0] - grid.x_min) / px).astype(int)
        b = np.floor((p[:, 1] - grid.y_min) / py).astype(int)
        ok = (a >= 0) & (a < nx) & (b >= 0) & (b < ny)
        img[a[ok], b[ok]] = True
    width = max(grid.dx, grid.dy) if width_m is None else float(width_m)
    pmin = min(px, py)
    radius = width / pmin
    if radius < np.sqrt(2.0):
        # too thin to join diagonal neighbours on its own: the one-pixel dilation first
        img = dilation(img, np.ones((3, 3), bool))
    # isotropic (Euclidean) dilation, in pixel units of the finer axis
    img = isotropic_dilation(img, radius, spacing=(px / pmin, py / pmin))
    if inside_fine is not None:
        img &= inside_fine
    return NetworkImage(img, xf, yf, px, py, k)


def geodesic_distance(net: NetworkImage, start_xy) -> np.ndarray:
    """Quasi-Euclidean distance [m] along the network from ``start_xy`` to every pixel.

    8-connected moves of length ``px``, ``py`` and ``hypot(px, py)`` through network pixels
    only (:class:`skimage.graph.MCP_Geometric` with unit cost per metre); pixels off the
    network are NaN, network pixels not connected to the start ``inf`` (MATLAB's
    ``bwdistgeodesic`` conventions).

    Raises
    ------
    InputError
        Field ``costmap.roads.impact_point`` when the start is outside the image or off the
        widened network.
    """
    from skimage.graph import MCP_Geometric

    a = int(np.floor((start_xy[0] - (net.xf[0] - 0.5 * net.px)) / net.px))
    b = int(np.floor((start_xy[1] - (net.yf[0] - 0.5 * net.py)) / net.py))
    nx, ny = net.mask.shape
    if not (0 <= a < nx and 0 <= b < ny):
        raise InputError("costmap.roads.impact_point", [round(float(v), 1) for v in start_xy],
                         "must lie inside the grid (x north, y east [m])")
    k = net.upsample
    # seed on the centre pixel of the impact point's cell when it is on the network, so the
    # cell holding the impact point gets G = 1 exactly
    ca, cb = (a // k) * k + k // 2, (b // k) * k + k // 2
    if net.mask[ca, cb]:
        a, b = ca, cb
    if not net.mask[a, b]:
        raise InputError("costmap.roads.impact_point", [round(float(v), 1) for v in start_xy],
                         "must lie on the road network (within roads.width_m of a selected "
                         "road inside the region)")
    costs = np.where(net.mask, 1.0, np.inf)
    mcp = MCP_Geometric(costs, sampling=(net.px, net.py))
    dist, _ = mcp.find_costs([(a, b)])
    dist = np.asarray(dist, float)
    dist[~net.mask] = np.nan
    return dist


def geodesic_cost(G_dist, net: NetworkImage, exponent: float = 0.1) -> np.ndarray:
    """Geodesic cost on the cost grid from :func:`geodesic_distance` on the fine image.

    ``G = 1 / G_dist^p`` with ``G_dist`` in pixels (the image units of the thesis), where
    NaN (off the network) -> 0, Inf (the start, ``1/0``) -> 1 and ``G_dist < 1`` pixel -> 1;
    unreachable pixels (``G_dist = inf``) get 0.  ``G`` is normalized to [0, 1] over the
    reachable network and sampled at the pixel on each cell centre.

    Returns
    -------
    G : ndarray, shape (nx, ny) in [0, 1]; 1 in the impact point's cell.
    """
    d = np.asarray(G_dist, float) / min(net.px, net.py)
    on = np.isfinite(d)
    g = np.zeros(d.shape)
    with np.errstate(divide="ignore"):
        g[on] = np.minimum(np.maximum(d[on], 0.0) ** -exponent, 1.0)
    if on.any():
        lo, hi = g[on].min(), g[on].max()
        g[on] = (g[on] - lo) / (hi - lo) if hi > lo else 1.0
    k = net.upsample
    return np.ascontiguousarray(g[k // 2::k, k // 2::k])
