"""Impact metrics of thesis Chapter 5.

* target-centred circular error probable: the radius about the *target* (not the impacts' mean)
  that holds 50 % / 90 % of the impacts (Fig. 5.5, Table 5.1);
* hits inside exclusion regions (Table 5.1) and fractions of impacts per region (Cases 9-10);
* distance from each impact to the nearest road (Table 5.2), roads given as polylines;
* along-wind and crosswind components of the errors (:func:`wind_frame_errors`);
* percentile bootstrap confidence intervals, seeded, for any of them
  (:mod:`airdrop.montecarlo.statistics`).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError, finite_array
from .statistics import bootstrap_ci

#: Metric key (of :func:`impact_metrics`) -> (its label in tables and reports, the format of its
#: value): the one table the command line, the demo and the study's outputs read.  A region's
#: ``fraction_<name>`` is labelled by :func:`metric_rows`.
METRIC_LABELS = {
    "runs": ("runs", "{:d}"),
    "cep50_m": ("50 % CEP about the target [m]", "{:.1f}"),
    "cep90_m": ("90 % CEP about the target [m]", "{:.1f}"),
    "mean_error_north_m": ("mean error north [m]", "{:+.1f}"),
    "mean_error_east_m": ("mean error east [m]", "{:+.1f}"),
    "exclusion_hits": ("exclusion-zone hits", "{:d}"),
    "mean_time_under_main_s": ("mean time under the main [s]", "{:.1f}"),
    "road_mean_m": ("mean distance to road [m]", "{:.1f}"),
    "road_median_m": ("median distance to road [m]", "{:.1f}"),
    "road_max_m": ("max distance to road [m]", "{:.1f}"),
}


def metric_rows(keys, metrics=None) -> tuple:
    """Table rows ``(label, key, format)`` for ``keys`` (in that order, from
    :data:`METRIC_LABELS`), then, if ``metrics`` (policy -> metrics dict) is given, one row per
    ``fraction_<region>`` key any policy has, sorted."""
    rows = [(METRIC_LABELS[k][0], k, METRIC_LABELS[k][1]) for k in keys]
    if metrics is not None:
        found = sorted({k for v in metrics.values() for k in v if k.startswith("fraction_")})
        rows += [(f"fraction {k[len('fraction_'):]}", k, "{:.1%}") for k in found]
    return tuple(rows)


def _xy(impacts_xy) -> np.ndarray:
    a = finite_array("impacts_xy", impacts_xy, ndim=2)
    if a.shape[1] != 2:
        raise InputError("impacts_xy", a, "must be (N, 2) north, east [m]")
    return a


def cep(impacts_xy, target_xy, q: float = 50.0) -> float:
    """Target-centred CEP [m]: the ``q`` % quantile of the distances to ``target_xy``."""
    a = _xy(impacts_xy)
    r = np.hypot(a[:, 0] - target_xy[0], a[:, 1] - target_xy[1])
    return float(np.percentile(r, q))


def hits_in(impacts_xy, region) -> int:
    """Number of impacts inside ``region`` (an :class:`airdrop.distributions.Region`)."""
    a = _xy(impacts_xy)
    return int(np.count_nonzero(region.contains(a[:, 0], a[:, 1])))


def fraction_in(impacts_xy, region) -> float:
    """Fraction of impacts inside ``region``."""
    a = _xy(impacts_xy)
    return hits_in(a, region) / a.shape[0]


def distance_to_polylines(impacts_xy, polylines) -> np.ndarray:
    """Distance [m] from each impact to the nearest point of any polyline (roads), (N,).

    ``polylines`` is a list of (M_k, 2) vertex arrays; distances are to the segments, exactly.
    """
    a = _xy(impacts_xy)
    segs = []
    for k, line in enumerate(polylines):
        v = finite_array(f"roads[{k}]", line, ndim=2)
        if v.shape[0] < 2 or v.shape[1] != 2:
            raise InputError(f"roads[{k}]", v, "must be at least 2 [x, y] vertices")
        segs.append(np.column_stack([v[:-1], v[1:]]))
    if not segs:
        raise InputError("roads", [], "needs at least one polyline")
    s = np.vstack(segs)  # (S, 4): x0, y0, x1, y1
    best = np.full(a.shape[0], np.inf)
    for chunk in np.array_split(np.arange(s.shape[0]), max(1, s.shape[0] // 512)):
        p0 = s[chunk, :2][None]                      # (1, C, 2)
        d = (s[chunk, 2:] - s[chunk, :2])[None]      # (1, C, 2)
        rel = a[:, None, :] - p0                     # (N, C, 2)
        len2 = (d * d).sum(axis=2)
        t = np.clip((rel * d).sum(axis=2) / np.where(len2 > 0, len2, 1.0), 0.0, 1.0)
        foot = rel - t[..., None] * d
        best = np.minimum(best, np.sqrt((foot * foot).sum(axis=2)).min(axis=1))
    return best


def downwind_unit(line_of_control) -> np.ndarray:
    """Unit vector (north, east) from a line of control's z_t,min impact to its z_t,max
    impact: the direction a later deployment moves the impact, i.e. downwind."""
    d = line_of_control.impact_xy_m[-1] - line_of_control.impact_xy_m[0]
    return d / np.hypot(*d)


def wind_frame_errors(error_xy, downwind_xy) -> tuple[np.ndarray, np.ndarray]:
    """Along-wind and crosswind components [m] of impact errors.

    Parameters
    ----------
    error_xy : array_like, (..., 2)
        Impact minus target (north, east) [m]: one error, a mean error or one per run.
    downwind_xy : array_like, (2,)
        Unit vector (north, east) pointing downwind (:func:`downwind_unit`).

    Returns
    -------
    along, cross : ndarray, (...)
        ``along`` positive downwind; ``cross`` along ``(-d_east, d_north)``, i.e. positive
        to the right of downwind seen from above (south for a wind towards the east).
    """
    e = np.asarray(error_xy, float)
    d = np.asarray(downwind_xy, float)
    return e @ d, e @ np.array([-d[1], d[0]])


def road_distances(impacts_xy, polylines) -> np.ndarray:
    """Distance [m] from each run's impact to the nearest road, NaN where the run did not land
    (a non-finite impact); (N,).  See :func:`distance_to_polylines`."""
    a = np.asarray(impacts_xy, float)
    ok = np.all(np.isfinite(a), axis=1)
    out = np.full(a.shape[0], np.nan)
    out[ok] = distance_to_polylines(a[ok], polylines)
    return out


def impact_metrics(impacts_xy, target_xy, *, exclusions=(), regions=None, roads=None,
                   ci: bool = True, seed: int = 0) -> dict:
    """The Chapter 5 metrics of one campaign as a flat dict.

    Parameters
    ----------
    impacts_xy : (N, 2)
    target_xy : (2,)
        Centre of the target-centred CEPs.
    exclusions : sequence of Region
        ``exclusion_hits`` counts impacts inside any of them.
    regions : dict name -> Region, optional
        ``fraction_<name>`` for each, and ``fraction_outside`` (outside all).
    roads : list of polylines, optional
        ``road_mean_m``, ``road_median_m``, ``road_max_m``.
    ci : bool
        Add 95 % bootstrap intervals ``cep50_ci_m`` and ``cep90_ci_m``.
    """
    a = _xy(impacts_xy)
    t = np.asarray(target_xy, float)
    out = {"runs": int(a.shape[0]), "cep50_m": cep(a, t, 50), "cep90_m": cep(a, t, 90),
           "mean_error_north_m": float(a[:, 0].mean() - t[0]),
           "mean_error_east_m": float(a[:, 1].mean() - t[1])}
    if ci:
        out["cep50_ci_m"] = bootstrap_ci(a, lambda s: cep(s, t, 50), seed=seed)
        out["cep90_ci_m"] = bootstrap_ci(a, lambda s: cep(s, t, 90), seed=seed)
    if exclusions:
        inside = np.zeros(a.shape[0], dtype=bool)
        for r in exclusions:
            inside |= r.contains(a[:, 0], a[:, 1])
        out["exclusion_hits"] = int(inside.sum())
    if regions:
        anywhere = np.zeros(a.shape[0], dtype=bool)
        for name, r in regions.items():
            m = r.contains(a[:, 0], a[:, 1])
            anywhere |= m
            out[f"fraction_{name}"] = float(m.mean())
        out["fraction_outside"] = float((~anywhere).mean())
    if roads is not None:
        d = distance_to_polylines(a, roads)
        out.update(road_mean_m=float(d.mean()), road_median_m=float(np.median(d)),
                   road_max_m=float(d.max()))
    return out
