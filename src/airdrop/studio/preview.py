"""``POST /api/preview``: a ``[costmap]`` table from the page -> the cost map as an overlay.

The map file is parsed once (:func:`airdrop.costmap.load_map` caches it) and the cost map is
computed by :func:`airdrop.costmap.compute_costmap`, the same function the CLI and the planner
use, so the preview is the cost map that will be saved and flown.
"""

from __future__ import annotations

import base64
import hashlib
import time

import numpy as np

from ..costmap import compute_costmap, parse_costmap
from ..costmap.geo import LocalFrame
from .maps import COMPUTE_LOCK, MapStore
from .png import colour, encode_png


def overlay_bounds(cm) -> dict:
    """West, south, east and north edges [deg] of the cost map's grid (its frame is the
    tangent plane at the origin, aligned with north: the corners map to longitude/latitude)."""
    x0, x1, y0, y1 = cm.extent
    lon, lat = LocalFrame(cm.origin).to_lonlat([x0, x1, x0, x1], [y0, y1, y1, y0])
    return {"west": float(np.mean(lon[[0, 3]])), "east": float(np.mean(lon[[1, 2]])),
            "south": float(np.mean(lat[[0, 2]])), "north": float(np.mean(lat[[1, 3]]))}


def render_preview(data: dict, maps: MapStore) -> dict:
    """Compute the cost map of ``data`` (a ``[costmap]`` dict) and encode it for the page.

    Returns
    -------
    dict
        ``png`` (base64 RGBA, north up, cells of value 0 transparent), ``bounds`` (deg),
        ``shape`` [nx, ny], ``extent_m`` [x_min, x_max, y_min, y_max], ``min``/``max``,
        ``hash`` (SHA-1 of the values), ``impact_xy_m``, ``origin`` and ``seconds`` (server
        time).
    """
    t0 = time.perf_counter()
    spec = parse_costmap(data)
    path = maps.path(spec.map)          # builtin or inside the working folder, never outside
    spec = spec.model_copy(update={"map": str(path)})
    with COMPUTE_LOCK:
        cm = compute_costmap(spec, maps.workdir)
    values = np.asarray(cm.values, float)
    png = encode_png(colour(values[::-1, :]))  # row 0 of the image = the northernmost cells
    return {"png": base64.b64encode(png).decode("ascii"), "bounds": overlay_bounds(cm),
            "shape": list(values.shape), "extent_m": [float(v) for v in cm.extent],
            "min": float(values.min()), "max": float(values.max()),
            "hash": hashlib.sha1(np.ascontiguousarray(values).tobytes()).hexdigest(),
            "impact_xy_m": None if cm.impact_xy is None else [float(v) for v in cm.impact_xy],
            "origin": list(cm.origin), "seconds": time.perf_counter() - t0}
