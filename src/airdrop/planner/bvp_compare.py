"""Rerun the thesis's BVP method comparison (Chapter 3, "Method Comparison", Tables 3.1-3.4).

500 samples of the ground joint PDF (a Gaussian desired impact distribution, mean (0, 0),
variance 1e5 m^2 on each axis, and the Appendix B uncertainty), drawn with
``discretize(..., method="random")``; z_t,max = 1,000 m; three winds:

* ``constant``: 7 m/s towards north (+x), as the thesis;
* ``stick``: the bundled dropsonde profile ``p3_dropsonde_20200117.csv`` (a real wind stick);
* ``field3d``: :func:`analytic_field`, a smooth but strongly varying analytic 3D field (the
  thesis's WRF data are not available; a real WRF field comes later).

The thesis's published tables are in :mod:`airdrop.reproduce.thesis` (``BVP_TABLES``), which
:func:`format_tables` sets beside ours when given them (``airdrop bvp-compare`` does).

Each wind is solved by the SSM, the MSSM (:mod:`airdrop.planner.bvp_thesis`) and this package's
:func:`~airdrop.planner.bvp.solve_fast`; the 3D field also by the MSSM without bounds
(Table 3.4).  The thesis solvers run at their defaults (tolerance 1 m, lambda_0 0.3 / 1, 50
iterations), ``solve_fast`` at its own (1 mm, 20 shots).  Each solver is called once on a few
samples first so that numba's compilation is not timed.

The thesis's "Average Iteration Time" is the run time per sample (its iterations / runtime row is
mean iterations divided by it: 8.78 / 0.09 s ~ 99.66); ours is the batched solver's wall time
divided by the number of samples, on this machine, so only the ratios between our columns mean
something.
"""

from __future__ import annotations

import numpy as np

from ..distributions import Gaussian, ImpactDistribution
from ..io import bundled_file
from ..uncertainty import Uncertainty
from ..wind import ConstantWind, GridWind, WindProfile
from .bvp import solve_fast
from .bvp_thesis import solve_mssm, solve_ssm
from .joint import discretize

#: z_t,max of the comparison [m] (Appendix B).
TOP_ALTITUDE_M = 1000.0
#: Bundled wind stick.
STICK_FILE = "p3_dropsonde_20200117.csv"

_ROWS = ("runs", "not_converged", "mean_iterations", "seconds_per_solve", "iterations_per_s",
         "mean_miss_m")
_ROW_NAMES = {"runs": "Total Runs", "not_converged": "Number Not Converged",
              "mean_iterations": "Average Number of Iterations",
              "seconds_per_solve": "Average Iteration Time",
              "iterations_per_s": "Average Iterations / Runtime",
              "mean_miss_m": "Average Distance to Target at Ground"}

def analytic_field(half_width_m: float = 8000.0, spacing_m: float = 200.0,
                   top_m: float = 1100.0, dz_m: float = 50.0) -> GridWind:
    """A smooth, strongly varying analytic 3D wind on a regular grid (x north, y east).

    With ``theta`` the direction the wind blows towards (from north, clockwise) and ``V`` its
    speed::

        theta = -pi/4 + (pi/2) h / 1000 m + 1.0 sin(2 pi x / 4 km) cos(2 pi y / 4 km)
        V     = 10 + 5 sin(2 pi (x + y) / 4 km + 2 pi h / 1.5 km)             [5, 15] m/s
        w_up  = 0.4 sin(2 pi x / 4 km) sin(2 pi y / 4 km) sin(pi h / 1.1 km)  [-0.4, 0.4] m/s

    i.e. the wind veers by 90 degrees from the ground to 1,000 m, meanders by +-1 rad over 4 km
    and its speed varies by a factor 3 along a horizontal wave that tilts with altitude
    (horizontal shear up to ~0.016 s-1 against a ~135 s descent, so the start point -> impact
    map is far from a translation).  The grid (200 m x 200 m x 50 m) spans +-``half_width_m``
    around the origin, enough for every comparison trajectory (targets within ~1.3 km of the
    origin, drifts up to ~2 km).  The meander amplitude and the wavelengths were picked among a
    few candidates as "strong but mostly solvable"; the comparison's outcome depends on them.
    """
    x = np.arange(-half_width_m, half_width_m + 0.5 * spacing_m, spacing_m)
    h = np.arange(0.0, top_m + 0.5 * dz_m, dz_m)
    X, Y, H = np.meshgrid(x, x, h, indexing="ij")
    theta = (-np.pi / 4 + (np.pi / 2) * H / 1000.0
             + 1.0 * np.sin(2 * np.pi * X / 4000.0) * np.cos(2 * np.pi * Y / 4000.0))
    speed = 10.0 + 5.0 * np.sin(2 * np.pi * (X + Y) / 4000.0 + 2 * np.pi * H / 1500.0)
    up = (0.4 * np.sin(2 * np.pi * X / 4000.0) * np.sin(2 * np.pi * Y / 4000.0)
          * np.sin(np.pi * H / 1100.0))
    return GridWind(x, x, h, speed * np.cos(theta), speed * np.sin(theta), up)


def comparison_winds() -> dict:
    """The three winds of the comparison, by name."""
    stick = bundled_file(STICK_FILE)
    return {"constant": ConstantWind((7.0, 0.0, 0.0)),
            "stick": WindProfile.read_csv(stick),
            "field3d": analytic_field()}


def comparison_samples(n: int = 500, seed: int = 2020):
    """``n`` samples of the ground joint PDF (Gaussian, variance 1e5 m^2; Appendix B)."""
    dist = ImpactDistribution([Gaussian((0.0, 0.0), ((1e5, 0.0), (0.0, 1e5)))])
    return discretize(dist, Uncertainty(), n, method="random", seed=seed)


SOLVERS = {"ssm": lambda *a: solve_ssm(*a),
           "mssm": lambda *a: solve_mssm(*a),
           "mssm_nobounds": lambda *a: solve_mssm(*a, bounds=False),
           "fast": lambda *a: solve_fast(*a)}


def compare(n: int = 500, seed: int = 2020, quick: bool = False, *,
            winds: dict | None = None, repeats: int = 3) -> dict:
    """Rerun the comparison; ``{wind: {solver: BVPResult.summary()}}``.

    ``quick`` uses at most 60 samples (for smoke tests).  Solvers per wind: ``ssm``, ``mssm``,
    ``fast``, and for ``field3d`` also ``mssm_nobounds``.  Each summary also holds
    ``iterations_per_s`` (mean iterations / seconds per solve), ``evaluations_per_solve`` and
    ``left_wind``.  ``winds`` replaces :func:`comparison_winds` (same names).  Each solve is
    repeated ``repeats`` times (``quick``: once) and timed by the fastest run, the results being
    identical (the solvers are deterministic).
    """
    if quick:
        n = min(int(n), 60)
        repeats = 1
    samples = comparison_samples(n, seed)
    tgt, par = samples.impact_xy, samples.parameters
    warm = np.arange(min(4, n))
    results = {}
    for wname, wind in (comparison_winds() if winds is None else winds).items():
        names = ["ssm", "mssm", "fast"] + (["mssm_nobounds"] if wname == "field3d" else [])
        results[wname] = {}
        for sname in names:
            SOLVERS[sname](tgt[warm], par.take(warm), wind, TOP_ALTITUDE_M)  # compile, untimed
            runs = [SOLVERS[sname](tgt, par, wind, TOP_ALTITUDE_M)
                    for _ in range(max(1, int(repeats)))]
            r = runs[0]
            r.seconds = min(x.seconds for x in runs)
            summ = r.summary()
            summ["iterations_per_s"] = (summ["mean_iterations"] / summ["seconds_per_solve"]
                                        if summ["seconds_per_solve"] > 0 else float("nan"))
            summ["evaluations_per_solve"] = r.evaluations / max(n, 1)
            summ["left_wind"] = int(r.left_wind.sum())
            results[wname][sname] = summ
    return results


def _fmt(key, v):
    if v is None:
        return "-"
    if key in ("runs", "not_converged"):
        return f"{int(v)}"
    if key == "seconds_per_solve":
        return f"{v:.2f} s" if v >= 0.01 else f"{v * 1e3:.2g} ms"
    if key == "mean_miss_m":
        return f"{v:.2f} m" if v >= 0.01 or v == 0 else f"{v:.1e} m"
    if key == "iterations_per_s":
        return f"{v:,.0f}" if v >= 1000 else f"{v:.2f}"
    return f"{v:.2f}"


def _not_conv(summ):
    nc, runs = summ["not_converged"], summ["runs"]
    return f"{nc} ({100.0 * nc / runs:.1f} %)" if nc else "0"


def _table(title, columns):
    """``columns``: list of (header, summary dict)."""
    lines = [f"**{title}**", "", "| | " + " | ".join(h for h, _ in columns) + " |",
             "| :--- |" + " :---: |" * len(columns)]
    for key in _ROWS:
        cells = []
        for _, summ in columns:
            if key == "not_converged":
                cells.append(_not_conv(summ))
            else:
                cells.append(_fmt(key, summ.get(key)))
        lines.append(f"| {_ROW_NAMES[key]} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


#: The tables of :func:`format_tables`: (title, wind, [(header, solver)]).
TABLES = (
    ("Table 3.1: Constant wind BVP comparison", "constant",
     [("SSM", "ssm"), ("MSSM", "mssm"), ("fast", "fast")]),
    ("Table 3.2: Wind stick BVP comparison", "stick",
     [("SSM", "ssm"), ("MSSM", "mssm"), ("fast", "fast")]),
    ("Table 3.3: 3D wind BVP comparison", "field3d",
     [("SSM", "ssm"), ("MSSM", "mssm"), ("fast", "fast")]),
    ("Table 3.4: Bounds vs No Bounds BVP comparison (3D wind)", "field3d",
     [("Bounds", "mssm"), ("No Bounds", "mssm_nobounds")]),
)


def format_tables(results: dict, reference: dict | None = None,
                  reference_name: str = "thesis") -> str:
    """Markdown Tables 3.1-3.4 of :func:`compare`'s ``results``.

    ``reference`` (the same layout, ``{wind: {solver: row}}``, e.g. the thesis's published
    tables, :data:`airdrop.reproduce.thesis.BVP_TABLES`) puts a ``(reference_name)`` column
    beside each of ours where it has that solver; a table whose solvers are missing from
    ``results`` is left out.
    """
    out = []
    ref = reference or {}
    for title, wname, solvers in TABLES:
        r = results.get(wname, {})
        if not all(s in r for _, s in solvers):
            continue
        cols = []
        for header, s in solvers:
            if s in ref.get(wname, {}):
                cols.append((f"{header} ({reference_name})", ref[wname][s]))
            cols.append((f"{header} (ours)", r[s]))
        out.append(_table(title, cols))
    out.append(("Thesis: C++, one sample at a time, its WRF 3D field. " if reference else "")
               + "Ours: batched numba, time = wall time / samples on this machine; our 3D "
               "field is the analytic `analytic_field`. Miss averaged over converged samples.")
    return "\n\n".join(out)

