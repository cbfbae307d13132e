"""Figures: trajectories, impact dispersion, planner slices and Monte Carlo campaigns.

Map panels put east on the horizontal axis and north on the vertical one (the frame of
:mod:`airdrop.frame`: x north, y east [m]).  Every ``plot_*`` function writes one PNG atomically
(:func:`_save`) and returns its path; the ``*_figure`` builders behind the Chapter 5 figures
return the :class:`matplotlib.figure.Figure` instead (not registered with pyplot, so dropping it
frees it), for notebooks and tests.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from .errors import InputError  # noqa: E402
from .io import atomic_path  # noqa: E402
from .montecarlo import cep, impact_metrics  # noqa: E402


def _save(fig, target, dpi=120):
    """Lay out (unless the figure has its own layout engine), write the PNG atomically and
    close the figure."""
    if fig.get_layout_engine() is None:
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


# -- Monte Carlo campaigns (thesis Fig. 5.5, 5.8-5.13, 5.16-5.17) ------------------------------
OSM_CREDIT = "© OpenStreetMap contributors (ODbL)"
CEP_STYLE = {50: "-", 90: "--"}
#: Target-region outlines: no red (exclusions), no blue (the density), no black (impacts).
REGION_COLORS = ("tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:olive", "tab:cyan")


def _finite_impacts(ds) -> np.ndarray:
    """Landed impact points (K, 2), north and east [m], of one impacts Dataset."""
    xy = np.column_stack([ds.impact_x_m.values, ds.impact_y_m.values])
    return xy[np.all(np.isfinite(xy), axis=1)]


def _named(regions) -> list:
    """``[(name, Region)]`` from a dict name -> Region or a sequence of Regions."""
    if not regions:
        return []
    if isinstance(regions, dict):
        return list(regions.items())
    return [(f"region {k}", r) for k, r in enumerate(regions)]


def _vertices(region) -> np.ndarray:
    return np.asarray(getattr(region, "vertices", region), float)


def _line_of_control(loc):
    """Validated ``(impact_xy (K, 2), transition_altitude (K,))`` of a line of control."""
    xy = np.asarray(loc.impact_xy_m, float)
    z = np.asarray(loc.transition_altitude_m, float)
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] < 2:
        raise InputError("line_of_control.impact_xy_m", xy, "must be (K >= 2, 2) north, east [m]")
    if z.shape != (xy.shape[0],):
        raise InputError("line_of_control.transition_altitude_m", z,
                         f"must hold one altitude per point ({xy.shape[0]})")
    return xy, z


def _extent(points, pad=0.08):
    """``(north_min, north_max, east_min, east_max)`` [m] holding ``points`` (M, 2), padded."""
    p = np.vstack(points)
    lo, hi = p.min(axis=0), p.max(axis=0)
    half = 0.5 * max(float((hi - lo).max()), 100.0) * (1.0 + pad)
    c = 0.5 * (lo + hi)
    return c[0] - half, c[0] + half, c[1] - half, c[1] + half


def _circle(centre_xy, r, n=181) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, n)
    return np.column_stack([centre_xy[0] + r * np.cos(t), centre_xy[1] + r * np.sin(t)])


def _draw_cep_circles(ax, centre_xy, radii: dict, about: str = "target"):
    """Circles of radius ``radii[q]`` [m] about ``centre_xy`` (north, east), labelled."""
    for q, r in radii.items():
        c = _circle(centre_xy, r)
        ax.plot(c[:, 1], c[:, 0], "k" + CEP_STYLE.get(q, ":"), lw=1,
                label=f"CEP{q} about {about}: {r:.0f} m")


def _density(distribution, box, n=240) -> np.ndarray:
    """phi_PI [m-2] at the centres of an n x n grid over the box (rows north), zeros masked."""
    x0, x1, y0, y1 = box
    xs = x0 + (np.arange(n) + 0.5) * (x1 - x0) / n
    ys = y0 + (np.arange(n) + 0.5) * (y1 - y0) / n
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    return np.ma.masked_less_equal(distribution.pdf(X, Y), 0.0)


def _draw_density(ax, density, box):
    """The gridded density as a light image, zero left white; returns the image."""
    x0, x1, y0, y1 = box
    return ax.imshow(density, origin="lower", extent=(y0, y1, x0, x1), cmap="Blues", alpha=0.7,
                     vmin=0.0, interpolation="nearest", aspect="auto")


def _draw_map(ax, exclusions, regions, roads, loc):
    """Exclusions (red, hatched), target regions (outlined), roads, line of control."""
    for k, r in enumerate(exclusions):
        v = _vertices(r)
        ax.add_patch(Polygon(v[:, ::-1], closed=True, fill=False, ec="red", hatch="///", lw=1.2,
                             label="exclusion region" if k == 0 else None))
    for k, (name, r) in enumerate(regions):
        v = _vertices(r)
        ax.add_patch(Polygon(v[:, ::-1], closed=True, fill=False, lw=1.5,
                             ec=REGION_COLORS[k % len(REGION_COLORS)], label=str(name)))
    for k, line in enumerate(roads):
        v = np.asarray(line, float)
        ax.plot(v[:, 1], v[:, 0], color="0.45", lw=1.0, label="road" if k == 0 else None)
    if loc is not None:
        xy, z = loc
        ax.plot(xy[:, 1], xy[:, 0], color="crimson", lw=1.8, label="line of control")
        for i in (0, -1):
            ax.annotate(f"$z_t$ = {z[i]:.0f} m", (xy[i, 1], xy[i, 0]), xytext=(4, 4),
                        textcoords="offset points", fontsize=7, color="crimson")


def _metrics_text(m: dict, regions, missing: int) -> str:
    """Hits and fractions of one panel, a few short lines."""
    lines = [f"{m['runs']} impacts" + (f", {missing} not landed" if missing else "")]
    if "exclusion_hits" in m:
        lines[0] += (f", exclusion hits {m['exclusion_hits']} "
                     f"({100.0 * m['exclusion_hits'] / m['runs']:.1f} %)")
    if regions:
        lines.append(", ".join([f"{name} {100.0 * m[f'fraction_{name}']:.0f} %"
                                for name, _ in regions]
                               + [f"outside {100.0 * m['fraction_outside']:.0f} %"]))
    if "road_median_m" in m:
        lines.append(f"distance to road: median {m['road_median_m']:.0f} m, "
                     f"max {m['road_max_m']:.0f} m")
    return "\n".join(lines)


def _campaign_panel(ax, name, xy, target_xy, exclusions, regions, roads, missing):
    """Impacts, target, target-centred CEP circles and the metrics title of one policy."""
    if xy.shape[0] == 0:
        ax.set_title(f"{name}\nno impact", fontsize=9)
        return
    ax.plot(xy[:, 1], xy[:, 0], ".", color="k", ms=3, alpha=0.7, label="impacts")
    _draw_cep_circles(ax, target_xy, {q: cep(xy, target_xy, q) for q in CEP_STYLE})
    m = impact_metrics(xy, target_xy, exclusions=exclusions, regions=dict(regions) or None,
                       roads=list(roads) or None, ci=False)
    ax.set_title(f"{name}\n{_metrics_text(m, regions, missing)}", fontsize=8.5)


def campaign_figure(result, target_xy, *, distribution=None, exclusions=(), regions=(),
                    roads=(), line_of_control=None, policies=None, title=None,
                    roads_credit: str | None = OSM_CREDIT) -> Figure:
    """Monte Carlo impacts of a campaign, one panel per policy (thesis Fig. 5.5, 5.8-5.13,
    5.16-5.17).

    Parameters
    ----------
    result : CampaignResult
        From :func:`airdrop.montecarlo.run_campaign`.
    target_xy : (float, float)
        Target point, north and east [m]: centre of the CEP circles.
    distribution : ImpactDistribution, optional
        Drawn under the impacts as a light image of phi_PI [m-2] with a colour bar.
    exclusions : sequence of Region
        Outlined in red and hatched; hits counted in the panel titles.
    regions : dict name -> Region or sequence of Region
        Target regions (U1, U2 of Cases 9-10), outlined; fractions in the panel titles.
    roads : sequence of (M, 2) arrays
        Polylines, north and east [m]; the median distance to a road goes in the titles and
        ``roads_credit`` in a footer.
    line_of_control : object, optional
        With ``impact_xy_m`` (K, 2) [m] and ``transition_altitude_m`` (K,) [m]: the impacts
        reachable by varying z_t (Fig. 5.7, 5.14), drawn with z_t written at both ends.
    policies : sequence of str, optional
        Which policies of ``result.impacts``, in order; all by default.
    title : str, optional
    roads_credit : str or None
        Footer when roads are drawn; the default credits OpenStreetMap, where roads come from.

    Returns
    -------
    matplotlib.figure.Figure
        ``len(policies)`` panels with shared axes, plus one colour-bar axes with a distribution.

    Notes
    -----
    CEP radii, hits and fractions are computed from the drawn impacts about ``target_xy`` with
    :func:`airdrop.montecarlo.impact_metrics` (the function that made ``result.metrics``), so
    the figure agrees with what it shows even for a target or regions other than the
    campaign's.  Runs that did not land are left out and counted in the title.
    """
    names = list(result.impacts) if policies is None else list(policies)
    for name in names:
        if name not in result.impacts:
            raise InputError("policies", name, f"must be among {', '.join(result.impacts)}")
    if not names:
        raise InputError("policies", [], "needs at least one policy")
    target_xy = np.asarray(target_xy, float)
    regions = _named(regions)
    loc = None if line_of_control is None else _line_of_control(line_of_control)
    impacts = {n: _finite_impacts(result.impacts[n]) for n in names}
    box = _campaign_extent(target_xy, impacts, exclusions, regions, loc)
    fig = Figure(figsize=(4.8 * len(names) + 1.2, 6.8), layout="constrained")
    axes = fig.subplots(1, len(names), sharex=True, sharey=True, squeeze=False)[0]
    density = None if distribution is None else _density(distribution, box)
    image = None
    for ax, name in zip(axes, names):
        if density is not None:
            image = _draw_density(ax, density, box)
        _draw_map(ax, exclusions, regions, roads, loc)
        _campaign_panel(ax, name, impacts[name], target_xy, exclusions, regions, roads,
                        result.impacts[name].sizes["run"] - impacts[name].shape[0])
        ax.plot(target_xy[1], target_xy[0], "r*", ms=11, mec="k", label="target")
        ax.set_xlim(box[2], box[3])
        ax.set_ylim(box[0], box[1])
        ax.set_aspect("equal")
        ax.set_xlabel("east [m]")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize=7)
    axes[0].set_ylabel("north [m]")
    if image is not None:
        fig.colorbar(image, ax=list(axes), shrink=0.8, label="desired phi_PI [m-2]")
    if len(roads) and roads_credit:
        fig.get_layout_engine().set(rect=(0.0, 0.035, 1.0, 0.965))
        fig.text(0.995, 0.005, roads_credit, ha="right", va="bottom", fontsize=7, color="0.3")
    fig.suptitle(title or "Monte Carlo impacts")
    return fig


def _campaign_extent(target_xy, impacts: dict, exclusions, regions, loc):
    """The box every panel of :func:`campaign_figure` shows: the target, the impacts, the
    zones, the 90 % CEP circles and the line of control."""
    pts = [target_xy[None]] + [xy for xy in impacts.values()]
    pts += [_vertices(r) for r in exclusions] + [_vertices(r) for _, r in regions]
    pts += [_circle(target_xy, cep(xy, target_xy, 90)) for xy in impacts.values() if xy.size]
    if loc is not None:
        pts.append(loc[0])
    return _extent(pts)


def plot_campaign(result, target_xy, path, **kwargs):
    """Write :func:`campaign_figure` of a campaign to ``path`` (PNG) and return ``path``."""
    return _save(campaign_figure(result, target_xy, **kwargs), path)


# -- phi_d(z) (thesis Fig. 5.4) ----------------------------------------------------------------
def _phi_d_curve(k, item):
    """``(label, candidates (M,), phi_d (M,), z_t or None)`` from one item of ``decisions``."""
    field = f"decisions[{k}]"
    if hasattr(item, "phi_d"):
        label, d = f"decision {k}", item
    elif len(item) == 2 and hasattr(item[1], "phi_d"):
        label, d = item
    else:
        if len(item) not in (3, 4):
            raise InputError(field, item, "must be (label, candidates_m, phi_d[, z_t_m]) or "
                                          "(label, Decision)")
        z = np.asarray(item[1], float)
        p = np.asarray(item[2], float)
        chosen = float(item[3]) if len(item) == 4 else None
        return _checked_curve(field, str(item[0]), z, p, chosen)
    if d.phi_d is None or d.candidates_m is None:
        raise InputError(field, d.status, "has no phi_d (a fallback decision): nothing to plot")
    return _checked_curve(field, str(label), np.asarray(d.candidates_m, float),
                          np.asarray(d.phi_d, float), float(d.transition_altitude_m))


def _checked_curve(field, label, z, p, chosen):
    if z.ndim != 1 or z.shape != p.shape or z.size < 2:
        raise InputError(field, (z.shape, p.shape),
                         "candidates_m and phi_d must be 1-D of one length >= 2")
    return label, z, p, chosen


def phi_d_figure(decisions, *, title=None) -> Figure:
    """phi_d(z) against candidate transition altitude for one or several decisions (Fig. 5.4).

    Parameters
    ----------
    decisions : sequence
        Each item is ``(label, candidates_m, phi_d)``, ``(label, candidates_m, phi_d, z_t_m)`` or
        ``(label, Decision)`` (an :class:`airdrop.onboard.Decision`, or a Decision alone).
        ``candidates_m`` are altitudes [m], ``phi_d`` the densities the predicted drogue
        trajectory meets there [m-2].
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        One axes.

    Notes
    -----
    The chosen z_t* is marked on each curve: a Decision's ``transition_altitude_m``, a given
    ``z_t_m``, or else the arg max of phi_d (Eq. 35).
    """
    curves = [_phi_d_curve(k, item) for k, item in enumerate(decisions)]
    if not curves:
        raise InputError("decisions", [], "needs at least one decision")
    fig = Figure(figsize=(7.0, 4.5), layout="constrained")
    ax = fig.subplots()
    for k, (label, z, p, chosen) in enumerate(curves):
        color = f"C{k % 10}"
        how = "chosen" if chosen is not None else "arg max, Eq. (35)"
        zt = chosen if chosen is not None else float(z[int(np.nanargmax(p))])
        order = np.argsort(z)
        ax.plot(z[order], p[order], color=color, lw=1.3, label=label)
        ax.axvline(zt, color=color, ls=":", lw=1)
        ax.plot(zt, np.interp(zt, z[order], p[order]), "o", color=color, mec="k",
                label=f"$z_t^*$ = {zt:.0f} m ({how})")
    ax.set_xlabel("candidate transition altitude z [m]")
    ax.set_ylabel("phi_d(z) [m-2]")
    ax.legend(fontsize=8)
    ax.set_title(title or "phi_d(z) along the predicted drogue trajectory")
    return fig


def plot_phi_d(decisions, path, **kwargs):
    """Write :func:`phi_d_figure` to ``path`` (PNG) and return ``path``."""
    return _save(phi_d_figure(decisions, **kwargs), path)


# -- altitude vs downrange (thesis Fig. 5.3) ---------------------------------------------------
def _histories(histories, labels):
    """``[(label, Dataset)]`` from a Dataset, a sequence of them or a dict label -> Dataset."""
    if isinstance(histories, dict):
        return list(histories.items())
    items = [histories] if hasattr(histories, "data_vars") else list(histories)
    if labels is None:
        labels = [f"history {k}" for k in range(len(items))] if len(items) > 1 else [""]
    if len(labels) != len(items):
        raise InputError("labels", labels, f"must hold one label per history ({len(items)})")
    return list(zip(labels, items))


def _events(phase):
    """History rows of the main deployment and of the main fully open, or None.

    The main is deployed at the state of the last drogue row (its altitude and time are the
    impacts' ``transition_altitude_m`` and ``transition_time_s``): the phase changes during the
    step after it.
    """
    dep = np.flatnonzero(phase >= 1)
    full = np.flatnonzero(phase >= 2)
    return (max(int(dep[0]) - 1, 0) if dep.size else None), (int(full[0]) if full.size else None)


def altitude_downrange_figure(histories, *, runs=(0,), labels=None, title=None) -> Figure:
    """Altitude against downrange distance of a few drops (thesis Fig. 5.3).

    Parameters
    ----------
    histories : Dataset, sequence of Dataset or dict label -> Dataset
        State histories of :func:`airdrop.simulate` with ``record_history=True`` (one per
        policy, say), dimensions ``run`` and ``step``.
    runs : int or sequence of int
        Which runs of each history to draw.
    labels : sequence of str, optional
        One per history when ``histories`` is not a dict.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        One axes.

    Notes
    -----
    Downrange is the horizontal distance from the release point [m].  The main deployment
    (the transition, z_t) is marked with a circle and written next to it, the end of the
    inflation (main fully open) with a square.  Over terrain (histories whose
    ``ground_height_m`` is not all 0) the ground under each track is drawn below it and the
    altitudes are labelled above the datum.
    """
    items = _histories(histories, labels)
    runs = [int(runs)] if np.ndim(runs) == 0 else [int(r) for r in runs]
    fig = Figure(figsize=(7.5, 5.0), layout="constrained")
    ax = fig.subplots()
    many = len(items) * len(runs) > 6
    ground_drawn, bottom = False, 0.0
    for k, (label, ds) in enumerate(items):
        n = ds.sizes["run"]
        for j, r in enumerate(runs):
            if not 0 <= r < n:
                raise InputError("runs", r, f"must be in [0, {n - 1}] for history {label!r}")
            h = ds.isel(run=r)
            ok = np.isfinite(h.altitude_m.values)
            x, y = h.x_m.values[ok], h.y_m.values[ok]
            alt, phase = h.altitude_m.values[ok], h.phase.values[ok]
            down = np.hypot(x - x[0], y - y[0])
            name = f"{label} run {r}".strip() if len(runs) > 1 or not label else label
            ax.plot(down, alt, color=f"C{k % 10}", ls=("-", "--", "-.", ":")[j % 4], lw=1.2,
                    label=name)
            g = h.ground_height_m.values[ok] if "ground_height_m" in h else None
            if g is not None and np.any(g != 0.0):
                # the ground under this track (terrain): the surface the drop lands on
                ground_drawn = True
                bottom = min(bottom, float(np.nanmin(g)))
                ax.fill_between(down, np.nanmin(g) - 50.0, g, color="tan", alpha=0.35, lw=0)
                ax.plot(down, g, color="saddlebrown", lw=0.8, ls=":")
            dep, full = _events(phase)
            if dep is not None:
                ax.plot(down[dep], alt[dep], "o", color=f"C{k % 10}", mec="k")
                if not many:
                    ax.annotate(f"$z_t$ = {alt[dep]:.0f} m", (down[dep], alt[dep]),
                                xytext=(6, 2), textcoords="offset points", fontsize=7)
            if full is not None:
                ax.plot(down[full], alt[full], "s", color=f"C{k % 10}", mec="k", ms=5)
    ax.plot([], [], "o", color="w", mec="k", label="main deployment (transition)")
    ax.plot([], [], "s", color="w", mec="k", ms=5, label="main fully open")
    ax.set_xlabel("downrange distance from release [m]")
    if ground_drawn:
        ax.plot([], [], color="saddlebrown", lw=0.8, ls=":", label="ground below the track")
        datum = items[0][1].attrs.get("datum_elevation_m")
        ax.set_ylabel("altitude above the datum [m]" if datum is None else
                      f"altitude above the datum ({float(datum):.0f} m above sea level) [m]")
        ax.set_ylim(bottom=bottom - 50.0 if bottom < 0.0 else 0.0)
    else:
        ax.set_ylabel("altitude above ground [m]")
        ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=8)
    ax.set_title(title or "altitude vs downrange")
    return fig


def plot_altitude_downrange(histories, path, **kwargs):
    """Write :func:`altitude_downrange_figure` to ``path`` (PNG) and return ``path``."""
    return _save(altitude_downrange_figure(histories, **kwargs), path)


# -- terrain with the impacts (issue 19) -------------------------------------------------------
def terrain_impacts_figure(terrain, impacts, *, target_xy=None, datum_m=None,
                           title=None) -> Figure:
    """The terrain as a shaded elevation map with the impact points on it.

    Parameters
    ----------
    terrain : TerrainTable
        Ground heights above the datum (:mod:`airdrop.core.terrain`).
    impacts : Dataset or dict name -> Dataset
        Impacts of :func:`airdrop.simulate` (or a campaign's ``impacts``, one per policy);
        runs without an impact are left out.
    target_xy : (float, float), optional
        Target (north, east) [m], marked with a cross.
    datum_m : float, optional
        Elevation of the datum [m above sea level]; by default the impacts'
        ``datum_elevation_m``; the map shows elevations above sea level when known.

    Returns
    -------
    matplotlib.figure.Figure
        One map axes (east horizontal, north vertical) and a colour bar.
    """
    items = list(impacts.items()) if isinstance(impacts, dict) else [("impacts", impacts)]
    hgt = np.asarray(terrain.height_m, float)
    if hgt.ndim != 2 or hgt.size < 4 or min(hgt.shape) < 2:
        raise InputError("terrain", hgt.shape, "must be a table of at least 2 x 2 nodes to map")
    if datum_m is None:
        datum_m = items[0][1].attrs.get("datum_elevation_m") if items else None
    nx, ny = hgt.shape
    xs = terrain.x0_m + terrain.dx_m * np.arange(nx)
    ys = terrain.y0_m + terrain.dy_m * np.arange(ny)
    shown = hgt + (0.0 if datum_m is None else float(datum_m))
    fig = Figure(figsize=(7.5, 6.0), layout="constrained")
    ax = fig.subplots()
    mesh = ax.pcolormesh(ys, xs, shown, shading="nearest", cmap="terrain")
    if np.ptp(shown) > 0:
        cs = ax.contour(ys, xs, shown, levels=8, colors="k", linewidths=0.4, alpha=0.6)
        ax.clabel(cs, fontsize=6, fmt="%.0f")
    fig.colorbar(mesh, ax=ax, label="ground elevation [m above sea level]" if datum_m is not None
                 else "ground height [m above the datum]")
    for k, (name, ds) in enumerate(items):
        xy = _finite_impacts(ds)
        ax.plot(xy[:, 1], xy[:, 0], ".", ms=3, color=f"C{k % 10}", label=f"{name} ({len(xy)})")
    if target_xy is not None:
        ax.plot(target_xy[1], target_xy[0], "x", color="k", ms=10, mew=2, label="target")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(title or "impacts on the terrain")
    return fig


def plot_terrain_impacts(terrain, impacts, path, **kwargs):
    """Write :func:`terrain_impacts_figure` to ``path`` (PNG) and return ``path``."""
    return _save(terrain_impacts_figure(terrain, impacts, **kwargs), path)
