"""The Chapter 5 cases as scenario dicts, their sizes, and the stand-ins for what the thesis
leaves out.

Each Monte Carlo case is one scenario dict (the schema of :mod:`airdrop.scenario`, see
docs/scenario.md) run by :func:`airdrop.study.run_study`; the builders here are the only place
where a case's settings are written down.  Where the thesis does not give a setting, the choice
is made here, once, and described by the ``*_CHOICE`` texts that the report quotes.

Frame (:mod:`airdrop.frame`): x north, y east [m], altitude above ground.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..defaults import FIXED_TRANSITION_ALTITUDE_M

#: The bundled real wind stick (NOAA WP-3D dropsonde, 2020-01-17), stand-in for Yuma's.
STICK = "bundled:p3_dropsonde_20200117.csv"
#: Fig. 5.5 / 5.6 setup: Gaussian inverse cost map at (0, 1300) m, variances 1e5 m2, wind 7 m/s
#: towards the east (+y), uniform in altitude.
FIG55_TARGET = (0.0, 1300.0)
FIG55_WIND = (0.0, 7.0, 0.0)
FIG55_FIXED_M = FIXED_TRANSITION_ALTITUDE_M
FIG55_CEP50_M = 81.0          # what the release range is calibrated to (thesis, fixed policy)
#: Gaussian smoothing of the Fig. 5.5 / 5.6 slices [bins of the lowest slice] (ours, not the
#: thesis's: docs/scenario.md, "2 removes most estimator noise for broad inverse-cost maps";
#: not used where zones have sharp edges, Cases 5-10).
FIG55_SMOOTH_BINS = 2.0
#: The learning policy's exclusion penalty wherever it flies beside an exclusion zone (Case 7,
#: the learning part's Table 5.1 setup): a hit valued at minus the map's peak
#: (:func:`airdrop.montecarlo.learning.ground_map`).  Chosen on tuning campaigns of other seeds
#: (1234 and 4321, 500 runs each, the learning part's Table 5.1 setup, correlated error) as the
#: smallest of 0, 1, 2, 4 whose hits were at most half the thesis policy's: thesis 35 hits,
#: learning 22 / 14 / 10 for 0 / 1 / 2 (4: 4 hits against 17 on seed 1234 alone), CEP50
#: ~185 / 192 / 195 m against the thesis's 193 m.
EXCLUSION_PENALTY = 1.0
#: Cases 3 and 4 (Fig. 5.3): release y of the two example trajectories [m] (thesis text).
CASE3_Y, CASE4_Y = 150.0, 350.0
#: Fig. 5.4: phi_d(z) is shown at this altitude of Case 4's drogue descent [m].
FIG54_ALTITUDE_M = 2000.0
#: Cases 5-8: Gaussian inverse cost map at (0, 0), the stand-in exclusion rectangle
#: [x_min, x_max, y_min, y_max] [m].
EXCL_TARGET = (0.0, 0.0)
EXCL_RECT = (60.0, 140.0, -75.0, 75.0)
#: Cases 9-10: release point (thesis), fixed comparison altitude (thesis) [m].
MZ_RELEASE = (0.0, 1016.0)
MZ_FIXED_M = 773.0
#: Cases 9-10 geometry relative to the reachable span of the line of control (see
#: MULTIZONE_CHOICE) [m]: crosswind half-width (3 sigma of the crosswind scatter), how far the
#: zones reach past the span's ends (~4 sigma of the along-wind scatter under the main), and
#: Case 10's gap between the zones.
MZ_HALF_WIDTH_M = 300.0
MZ9_MARGIN_M = 150.0
MZ10_MARGIN_M, MZ10_GAP_M = 100.0, 40.0
#: Cases 1-2 (Fig. 5.1, 5.2): target, exclusion rectangle (the one of
#: tests/acceptance/test_backprop_cases.py), altitude of the back-propagation [m].
BP_TARGET = (1000.0, 700.0)
BP_EXCL_RECT = (1000.0, 1400.0, 700.0, 1100.0)
BP_ALTITUDE_M = 700.0


@dataclass(frozen=True)
class Sizes:
    """How big each part of the reproduction is (:func:`sizes`)."""

    quick: bool
    workers: int | None
    bvp_samples: int
    backprop_samples: int
    backprop_validation: int
    dispersion_samples: int
    dispersion_runs: int
    reference_runs: int
    reference_draws: int
    trade_points: tuple
    trade_runs: int
    fig54_samples: tuple
    matched_variant: bool
    exclusion_samples: int
    exclusion_runs: int
    multizone_samples: int
    case9_runs: int
    case10_runs: int
    case9_nominal_runs: int
    roads_samples: int
    roads_bins: int
    roads_runs: int


FULL = Sizes(quick=False, workers=None, bvp_samples=500, backprop_samples=500_000,
             backprop_validation=100_000, dispersion_samples=500_000, dispersion_runs=500,
             reference_runs=500, reference_draws=32,
             trade_points=tuple((n, dr) for n in (100_000, 250_000, 500_000, 1_250_000)
                                for dr in (4.0, 8.0, 20.0, 40.0)),
             trade_runs=500, fig54_samples=(250_000, 1_250_000), matched_variant=True,
             exclusion_samples=500_000, exclusion_runs=500, multizone_samples=500_000,
             case9_runs=300, case10_runs=250, case9_nominal_runs=1000,
             roads_samples=2_000_000, roads_bins=120, roads_runs=300)

#: --quick: every case, reduced N and runs (CI, under 3 minutes on 2 cores).  One worker: a
#: spawned pool costs seconds to start, more than it saves on campaigns this small.  A campaign
#: of the onboard optimizer costs ~6 s per chunk of up to 128 runs whatever their number (the
#: optimizer's per-update cost), so --quick keeps one chunk per campaign and cuts campaigns
#: instead: three trade-study points, and a 4-run reference.
QUICK = Sizes(quick=True, workers=1, bvp_samples=60, backprop_samples=12_000,
              backprop_validation=8_000, dispersion_samples=40_000, dispersion_runs=100,
              reference_runs=4, reference_draws=4,
              trade_points=((15_000, 4.0), (40_000, 4.0), (40_000, 20.0)), trade_runs=100,
              fig54_samples=(15_000, 40_000), matched_variant=False,
              exclusion_samples=40_000, exclusion_runs=100,
              multizone_samples=40_000, case9_runs=100, case10_runs=100, case9_nominal_runs=100,
              roads_samples=40_000, roads_bins=120, roads_runs=60)


def sizes(quick: bool) -> Sizes:
    return QUICK if quick else FULL


def _planner(samples, components, *, purpose="inverse_cost", exclusions=(), resolution_m=4.0):
    return {"samples": int(samples), "resolution_m": float(resolution_m),
            "distribution": {"purpose": purpose, "components": list(components),
                             "exclusions": [{"rectangle_m": list(r)} for r in exclusions]}}


def _gaussian(mean):
    return {"kind": "gaussian", "mean_m": list(mean), "covariance_m2": [[1e5, 0.0], [0.0, 1e5]]}


def fig55_scenario(sz: Sizes, *, centre_y_m: float, half_width_m: float, samples: int,
                   resolution_m: float = 4.0, runs: int | None = None,
                   policies=("fixed", "optimized"), seed: int = 55,
                   matched_uncertainty: bool = False,
                   smooth_bins: float = FIG55_SMOOTH_BINS) -> dict:
    """Fig. 5.5 / 5.6: constant 7 m/s east wind, Gaussian inverse cost map at (0, 1300) m,
    release x = 0 and y uniform over ``centre_y_m +- half_width_m``, C_d and wind magnitude
    perturbed, fixed policy at 625 m.  ``matched_uncertainty`` plans without the wind-direction
    uncertainty, which the runs do not draw (a variant; the thesis plans with all three)."""
    extra = ({"uncertainty": {"wind_direction_offset_rad": {
        "distribution": "norm", "params": {"loc": 0.0, "scale": 0.0}}}}
        if matched_uncertainty else {})
    return {**extra,
        "name": "fig5.5-dispersion",
        "description": "Thesis Fig. 5.5: dispersion reduction, constant wind",
        "wind": {"kind": "constant", "velocity_ms": list(FIG55_WIND)},
        "release": {"altitude_m": 4000.0},
        "transition": {"altitude_m": FIG55_FIXED_M},
        "simulation": {"seed": seed},
        "planner": {**_planner(samples, [_gaussian(FIG55_TARGET)], resolution_m=resolution_m),
                    "smooth_bins": float(smooth_bins)},
        "montecarlo": {"runs": int(runs or sz.dispersion_runs), "seed": seed,
                       "release_centre": [0.0, float(centre_y_m)],
                       "release_area_m": [0.0, 2.0 * float(half_width_m)],
                       "perturb": ["main_drag_coefficient", "wind_magnitude_scale"],
                       "policies": list(policies), "target_m": list(FIG55_TARGET),
                       "workers": sz.workers, "reference_draws": sz.reference_draws},
    }


def exclusion_scenario(sz: Sizes, *, with_exclusion: bool, policies,
                       release_centre="carp") -> dict:
    """Cases 5-8: wind stick (bundled dropsonde), Gaussian inverse cost map at (0, 0), release
    uniform over 500 m x 500 m about ``release_centre`` ("carp" or (north, east) [m]; the
    reproduction passes the point from which the fixed 625 m drop lands on the target), all
    three parameters perturbed."""
    return {
        "name": "cases5-8-exclusion" if with_exclusion else "case6-no-exclusion",
        "description": "Thesis Table 5.1: exclusion regions, wind stick",
        "wind": {"kind": "profile", "file": STICK},
        "release": {"altitude_m": 4000.0},
        "transition": {"altitude_m": FIG55_FIXED_M},
        "simulation": {"seed": 58},
        "planner": _planner(sz.exclusion_samples, [_gaussian(EXCL_TARGET)],
                            exclusions=[EXCL_RECT] if with_exclusion else []),
        "montecarlo": {"runs": sz.exclusion_runs, "seed": 58,
                       "release_centre": (release_centre if isinstance(release_centre, str)
                                          else [float(v) for v in release_centre]),
                       "release_area_m": [500.0, 500.0], "policies": list(policies),
                       "target_m": list(EXCL_TARGET), "workers": sz.workers},
    }


def multizone_geometry(case: int, span_y_m) -> dict:
    """U1 and U2 rectangles [x_min, x_max, y_min, y_max] [m] over the reachable span
    ``span_y_m = (lo, hi)`` of the nominal line of control (z_t over the whole window).

    The zones cover the span and reach past its ends (U1 upwind), so every reachable impact
    falls in one of them, and their reachable parts hold the same 2 : 1 (Case 9) or
    1.5 : 1 (Case 10, area) ratio as the zones themselves: the desired split is achievable.
    Case 9: equal areas meeting at the span's middle.  Case 10: a gap between them, the span
    left of it split 3 : 2, the margins 3 : 2 too.
    """
    lo, hi = float(span_y_m[0]), float(span_y_m[1])
    w = MZ_HALF_WIDTH_M
    if case == 9:
        b, m = 0.5 * (lo + hi), MZ9_MARGIN_M
        return {"U1": (-w, w, lo - m, b), "U2": (-w, w, b, hi + m)}
    reach = hi - lo - MZ10_GAP_M
    s1 = lo + 0.6 * reach
    m2 = MZ10_MARGIN_M
    return {"U1": (-w, w, lo - 1.5 * m2, s1), "U2": (-w, w, s1 + MZ10_GAP_M, hi + m2)}


def multizone_scenario(sz: Sizes, case: int, span_y_m, boundary_y_m: float) -> dict:
    """Cases 9-10: U1 (density level 2) and U2 (level 1) as a desired statistical distribution
    (Eq. 36), constant 7 m/s east wind, every run released at (0, 1016) m, all three parameters
    perturbed; the fixed comparison at 773 m."""
    geo = multizone_geometry(case, span_y_m)
    comps = [{"kind": "uniform", "rectangle_m": list(geo["U1"]), "level": 2.0},
             {"kind": "uniform", "rectangle_m": list(geo["U2"]), "level": 1.0}]
    return {
        "name": f"case{case}-multizone",
        "description": f"Thesis Case {case}: two uniform zones, probabilistic z_t* (Eq. 36)",
        "wind": {"kind": "constant", "velocity_ms": [0.0, 7.0, 0.0]},
        "release": {"x_m": MZ_RELEASE[0], "y_m": MZ_RELEASE[1], "altitude_m": 4000.0},
        "transition": {"altitude_m": MZ_FIXED_M},
        "simulation": {"seed": 90 + case},
        "planner": _planner(sz.multizone_samples, comps, purpose="distribution"),
        "montecarlo": {"runs": sz.case9_runs if case == 9 else sz.case10_runs,
                       "seed": 90 + case, "release_centre": "release",
                       "release_area_m": [0.0, 0.0],
                       "policies": ["fixed", "optimized", "learning"],
                       "target_m": [0.0, float(boundary_y_m)],
                       "regions": {k: {"rectangle_m": list(v)} for k, v in geo.items()},
                       "workers": sz.workers},
    }


# -- the stand-ins, as the report states them ---------------------------------------------------
FIG55_CHOICE = (
    "The thesis gives the Fig. 5.5 release only as 'y randomly varied according to a uniform "
    "distribution' (x fixed).  Ours: x = 0; the centre of the y range is where the fixed 625 m "
    "policy's nominal drop lands on the target (release y = 1300 m minus its nominal drift, "
    "{drift:.1f} m), so the fixed policy is unbiased as in the thesis's figure; the half-width "
    "is then calibrated by bisection on fixed-policy campaigns (the same seed and runs as the "
    "study) until the fixed policy's 50 % CEP is the thesis's 81 m: half-width "
    "{half_width:.1f} m, i.e. y uniform over [{y0:.1f}, {y1:.1f}] m.  Every policy then flies "
    "these draws.  The slices are smoothed by {smooth:g} bins (`planner.smooth_bins`, ours, "
    "not the thesis's) against estimator noise; the planner propagates all three Appendix B "
    "uncertainties, as the thesis assumes throughout Chapter 5, although the runs perturb only "
    "C_d and the wind magnitude.  The Fig. 5.6 trade study (and Fig. 5.4) uses unsmoothed "
    "slices, as the thesis's: N and Delta r act through the slices' noise, which smoothing "
    "would hide.  Cases 3 and 4 are released at y = 150 m and 350 m, as in the thesis, with "
    "one draw of C_d and wind magnitude each.")
REFERENCE_CHOICE = (
    "The reference is the brute-force expected-value policy "
    "(`airdrop.montecarlo.ExpectedValuePolicy`: every candidate z_t scored by flying {draws} "
    "parameter draws to the ground at each decision).  {where}")
EXCLUSION_CHOICE = (
    "Wind: the thesis's Yuma dropsonde profile is not available; the bundled NOAA WP-3D "
    "dropsonde profile (2020-01-17, east of Barbados, easterly trade winds of 6-8 m/s below "
    "2 km) stands in.  Its line of control runs east-west.  The thesis does not give the "
    "exclusion rectangle of Fig. 5.7; ours is x (north) in [{x0:g}, {x1:g}] m, y (east) in "
    "[{y0:g}, {y1:g}] m: 80 m across the wind and 150 m along it, just north of the target, "
    "over the lines of control of the releases 60-140 m north of the nominal one, so that, as "
    "in the thesis, a fixed policy puts some impacts in it and an optimizer that ignores it "
    "(Case 6) pushes more impacts into it.  (A 300 m long rectangle, tried first, sent the "
    "runs that must avoid it ~150 m or more along the wind: 201 m CEP in Case 7.)  Release: uniform over 500 m x 500 m about ({cx:.1f}, {cy:.1f}) m, the point "
    "from which the fixed 625 m policy's nominal drop lands on the target (as in Fig. 5.5: "
    "the fixed policy is unbiased; a box about the mid-window CARP would put its impacts "
    "{bias:.0f} m upwind, since the optimizer's z_t = 625 m deploys the main z_inf higher); "
    "C_d, wind magnitude and direction perturbed (Appendix B).  Case 6 flies the same draws as Cases 5, 7 and 8.")
MULTIZONE_CHOICE = (
    "The thesis does not give the U1/U2 geometry; it reports no impact outside both zones in "
    "Case 9, fixed or optimized, so its zones held every reachable impact.  Ours are laid along "
    "the line of control from the thesis's release point (0, 1016) m (wind 7 m/s east), whose "
    "reachable span (z_t {zmin:g}-{zmax:g} m, nominal parameters) is y in [{lo:.1f}, {hi:.1f}] "
    "m, x in +-{w:g} m (3 sigma of the crosswind scatter), U1 upwind.  Case 9: equal areas "
    "meeting at the span's middle (y = {b9:.1f} m) and reaching {m9:g} m past its ends "
    "(~4 sigma of the along-wind scatter under the main), so U1 twice as dense gives 2/3 and "
    "1/3 both over the zones and over their reachable parts.  Case 10: 'non-adjacent, slightly "
    "smaller' zones with the same densities and A1 = 1.5 A2 (so 3/4 and 1/4): a {gap:g} m gap "
    "at y = [{g0:.1f}, {g1:.1f}] m, the span on either side split 3 : 2, the margins "
    "{m10a:g} m and {m10b:g} m.  The fixed {fixed:g} m comparison's nominal impact is "
    "y = {yb:.1f} m.  N: the thesis does not say; we use the Fig. 5.5 value.")
BACKPROP_CHOICE = (
    "Wind as the thesis: w_y = 2 m/s everywhere, a w_x = 5 m/s jet for y in [700, 800] m, as "
    "a 3D grid.  The Case 2 exclusion rectangle is not given; ours is x in [1000, 1400], y in "
    "[700, 1100] m (the quarter of the Gaussian north-east of its mean), as in "
    "tests/acceptance/test_backprop_cases.py.  Drop points are drawn from phi_xy^700 bin by "
    "bin (exact for the histogram density, instead of rejection sampling) with fresh parameter "
    "draws, and flown to the ground under the main canopy.")
BVP_CHOICE = (
    "The thesis's WRF 3D field is not available; `airdrop.planner.bvp_compare.analytic_field` "
    "(a smooth analytic field that veers 90 degrees and varies in speed by a factor 3) stands "
    "in, so Table 3.3/3.4 numbers compare methods, not the same problem.  The wind stick is "
    "the bundled dropsonde profile.  Times are this machine's batched numba solvers divided "
    "by the number of samples; only ratios between our columns mean something.")
ROADS_CHOICE = (
    "Map: the thesis's road network (Fig. 5.14, no location given) is not available; the "
    "bundled OpenStreetMap extract of Kotka/Karhula, Finland stands in (map data © "
    "OpenStreetMap contributors, ODbL), the drivable classes ({n_roads} polylines clipped to a "
    "1,400 m x 1,400 m region about A), the same scenario as `airdrop demo` "
    "(`airdrop/examples/roads_kotka.toml`).  Desired impact point A = ({ax:.1f}, {ay:.1f}) m, "
    "a vertex of Hurukselantie, a secondary road running NNW-SSE across the line of "
    "control.  Inverse cost map: the Custom Scenario Creator's road-network mode "
    "(docs/costmap.md) with the thesis's defaults, J = R + G (R = 1/M^0.1 from the distance M "
    "to the nearest road, G = 1/G_dist^0.1 from the geodesic distance along the roads to A), "
    "{nx} x {ny} cells of {cell:.0f} m: high along the roads, decreasing away from them and "
    "along them away from A, maximal at A; no constant-probability region and no exclusion "
    "(the thesis's Fig. 5.15 shows neither).  Wind: the thesis's WRF Salinas Valley field is "
    "not available, and the one real 3D field bundled (WRF, Hurricane Katrina, 10 km cells, "
    "winds up to 70 m/s) neither varies over a 2 km drop zone nor is a drop wind; the bundled "
    "NOAA WP-3D dropsonde profile of Cases 5-8 stands in (easterly 6-8 m/s below 2 km, so the "
    "line of control runs east-west, across Hurukselantie).  Release: uniform over 500 m x "
    "500 m about ({cx:.1f}, {cy:.1f}) m, the point from which the fixed 625 m policy's "
    "nominal drop lands on A (as for Cases 5-8); C_d, wind magnitude and direction perturbed "
    "(Appendix B); both policies fly the same draws.  Distance to road: exact, from each "
    "impact to the nearest segment of the cost map's road polylines (`montecarlo.roads_m`).")


def roads_scenario(sz: Sizes, *, release_centre=None) -> dict:
    """Table 5.2: the bundled Kotka road scenario (``airdrop/examples/roads_kotka.toml``,
    the demo's) at the sizes of ``sz`` (N, p x q bins, runs), released uniformly over 500 m x
    500 m about ``release_centre`` ((north, east) [m]; default the file's release point),
    fixed 625 m against optimized (Eq. 35), and the learning policy beyond the thesis.  ``montecarlo.roads_m`` is left to the caller
    (the cost map's road polylines, :func:`airdrop.reproduce.roads.road_polylines`)."""
    import tomllib
    from importlib import resources

    text = (resources.files("airdrop") / "examples" / "roads_kotka.toml").read_text("utf-8")
    data = tomllib.loads(text)
    data["name"] = "table5.2-roads"
    data["description"] = "Thesis Table 5.2: complex drop zone on a road network"
    data["simulation"]["runs"] = 1
    data["planner"]["samples"] = int(sz.roads_samples)
    data["planner"]["bins"] = [int(sz.roads_bins), int(sz.roads_bins)]
    mc = data["montecarlo"]
    mc["runs"] = int(sz.roads_runs)
    mc["workers"] = sz.workers
    mc["policies"] = ["fixed", "optimized", "learning"]
    if release_centre is not None:
        mc["release_centre"] = [float(v) for v in release_centre]
    if mc.get("workers") is None:
        mc.pop("workers")
    return data
