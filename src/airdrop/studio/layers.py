"""A finished study as map layers: GeoJSON in WGS84 longitude/latitude for the page.

:func:`study_layers` turns what :func:`airdrop.study.run_study` computed, in the local frame
(x north, y east [m], :mod:`airdrop.frame`), into one RFC 7946 FeatureCollection placed at the
scenario's ``[site]`` origin with the projection the exported ``impacts.geojson`` uses
(:func:`airdrop.montecarlo.export.local_to_lonlat`).  Every feature has ``properties.layer``:

``release_box``      Polygon: the box the release points are drawn from
``carp``             Point: the computed air release point (when ``release_centre = "carp"``)
``line_of_control``  LineString: nominal impacts for z_t over [z_t,min, z_t,max]
``aim_point``        Point: the target the CEPs are measured about
``impacts``          Point per run and ``policy`` (``properties.run``)
``cep``              Polygon per policy and ``level`` (50, 90): circle of ``radius_m`` about
                     the aim point
``exclusion_hits``   Point per run that landed inside an exclusion zone, per ``policy``
"""

from __future__ import annotations

import numpy as np

from ..montecarlo.export import _ring, local_to_lonlat

#: Vertices of a CEP circle.
CIRCLE_VERTICES = 72
#: Decimal places of the coordinates [deg] (1e-7 deg is about 1 cm).
DIGITS = 7


def _point(xy, origin):
    lon, lat = local_to_lonlat(float(xy[0]), float(xy[1]), *origin)
    return {"type": "Point", "coordinates": [round(float(lon), DIGITS),
                                             round(float(lat), DIGITS)]}


def _polygon(vertices, field, origin):
    return {"type": "Polygon", "coordinates": [_ring(np.asarray(vertices, float), field, origin,
                                                     DIGITS)]}


def _feature(geometry, layer, **props):
    return {"type": "Feature", "geometry": geometry, "properties": {"layer": layer, **props}}


def circle(centre_xy, radius_m: float, n: int = CIRCLE_VERTICES) -> np.ndarray:
    """``n`` vertices (north, east) [m] of a circle in the local frame."""
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([centre_xy[0] + radius_m * np.cos(a),
                            centre_xy[1] + radius_m * np.sin(a)])


def study_layers(study, origin) -> dict:
    """The map layers of a finished :class:`~airdrop.study.MonteCarloStudy`.

    Parameters
    ----------
    study : MonteCarloStudy
    origin : (float, float)
        Latitude and longitude [deg] of the local frame's origin (the scenario's ``[site]``).

    Returns
    -------
    dict
        A GeoJSON FeatureCollection (see the module docstring for the layers).
    """
    origin = (float(origin[0]), float(origin[1]))
    sc = study.scenario
    feats = []
    cx, cy = (float(v) for v in study.release_centre_xy_m)
    hx, hy = (0.5 * float(v) for v in sc.montecarlo.release_area_m)
    if hx > 0 and hy > 0:
        box = [(cx - hx, cy - hy), (cx - hx, cy + hy), (cx + hx, cy + hy), (cx + hx, cy - hy)]
        feats.append(_feature(_polygon(box, "release_box", origin), "release_box",
                              centre_xy_m=[cx, cy], sides_m=list(sc.montecarlo.release_area_m),
                              release_altitude_m=sc.release.altitude_m))
    else:
        feats.append(_feature(_point((cx, cy), origin), "release_box", centre_xy_m=[cx, cy],
                              sides_m=[0.0, 0.0], release_altitude_m=sc.release.altitude_m))
    if study.carp is not None:
        c = study.carp
        feats.append(_feature(_point(c.release_xy_m, origin), "carp",
                              xy_m=[float(v) for v in c.release_xy_m],
                              aim_transition_m=float(c.aim_transition_m),
                              miss_m=float(c.miss_m), converged=bool(c.converged)))
    loc = study.line_of_control
    if loc is not None:
        xy = np.asarray(loc.impact_xy_m, float)
        ok = np.all(np.isfinite(xy), axis=1)
        if ok.sum() >= 2:
            lon, lat = local_to_lonlat(xy[ok, 0], xy[ok, 1], *origin)
            z = np.asarray(loc.transition_altitude_m, float)[ok]
            feats.append(_feature(
                {"type": "LineString", "coordinates": [[round(float(a), DIGITS),
                                                        round(float(b), DIGITS)]
                                                       for a, b in zip(lon, lat)]},
                "line_of_control", transition_altitude_m=[float(v) for v in (z[0], z[-1])]))
    t = tuple(float(v) for v in study.target_xy_m)
    feats.append(_feature(_point(t, origin), "aim_point", xy_m=list(t)))
    exclusions = list(getattr(study.distribution, "exclusions", ()) or ())
    for policy, ds in study.campaign.impacts.items():
        x = np.asarray(ds.impact_x_m.values, float)
        y = np.asarray(ds.impact_y_m.values, float)
        runs = ds["run"].values if "run" in ds.coords else np.arange(x.size)
        ok = np.isfinite(x) & np.isfinite(y)
        lon = np.full(x.size, np.nan)
        lat = np.full(x.size, np.nan)
        if ok.any():
            lon[ok], lat[ok] = local_to_lonlat(x[ok], y[ok], *origin)
        inside = np.zeros(x.size, dtype=bool)
        for r in exclusions:
            inside[ok] |= np.asarray(r.contains(x[ok], y[ok]), bool)
        for i in np.flatnonzero(ok):
            geom = {"type": "Point", "coordinates": [round(float(lon[i]), DIGITS),
                                                     round(float(lat[i]), DIGITS)]}
            props = {"policy": policy, "run": int(runs[i]), "xy_m": [float(x[i]), float(y[i])]}
            feats.append(_feature(geom, "impacts", **props))
            if inside[i]:
                feats.append(_feature(geom, "exclusion_hits", **props))
        m = study.campaign.metrics.get(policy, {})
        for level in (50, 90):
            r = m.get(f"cep{level}_m")
            if r is not None and np.isfinite(r) and r > 0:
                feats.append(_feature(_polygon(circle(t, float(r)), f"cep{level}", origin),
                                      "cep", policy=policy, level=level, radius_m=float(r),
                                      centre_xy_m=list(t)))
    return {"type": "FeatureCollection",
            "airdrop": {"origin_lat_deg": origin[0], "origin_lon_deg": origin[1],
                        "frame": "local tangent plane at the origin: x north, y east [m]"},
            "features": feats}
