"""``airdrop costmap SPEC.toml -o costmap.nc --plot costmap.png``: the library behind the CLI.

Everything is validated and computed before anything is written; both outputs are written
atomically, so a failure leaves no half-written file.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from .compute import compute_costmap, spec_map
from .spec import load_costmap_spec


def run_costmap(spec_path, out, plot=None, panels=None, site_origin=None, terrain=None):
    """Compute the cost map of a TOML file's ``[costmap]`` table and write it.

    Parameters
    ----------
    spec_path : path
        TOML file holding a ``[costmap]`` table (a cost-map file or a whole scenario; a
        scenario's ``[site]`` latitude/longitude become the default origin).
    out : path
        netCDF file to write (``.nc``).
    plot, panels : path, optional
        PNGs: the final cost map (Fig. 4.20) and the components M, R, G, J with an oblique
        view (Figs. 4.12-4.21).
    terrain : Terrain or callable, optional
        The ground for ``costmap.slope_max_deg`` (see :func:`~airdrop.costmap.compute.
        steep_mask`).

    Returns
    -------
    (CostMap, dict of written paths)
    """
    import tomllib

    spec_path, out = Path(spec_path), Path(out)
    if out.suffix != ".nc":
        raise InputError("--out", str(out), "must end in .nc")
    for name, p in (("--plot", plot), ("--panels", panels)):
        if p is not None and Path(p).suffix.lower() != ".png":
            raise InputError(name, str(p), "must end in .png")
    spec = load_costmap_spec(spec_path)
    if site_origin is None and spec.origin is None:
        site = tomllib.loads(spec_path.read_text(encoding="utf-8")).get("site", {})
        if isinstance(site, dict) and {"latitude_deg", "longitude_deg"} <= site.keys():
            site_origin = (float(site["latitude_deg"]), float(site["longitude_deg"]))
    base = spec_path.resolve().parent
    cm = compute_costmap(spec, base, origin=site_origin, terrain=terrain)
    md = spec_map(spec, base, cm.origin)
    written = {"costmap": cm.to_netcdf(out)}
    if plot is not None:
        from .plot import plot_costmap

        written["plot"] = plot_costmap(cm, plot, md)
    if panels is not None:
        from .plot import plot_costmap_panels

        written["panels"] = plot_costmap_panels(cm, panels, md)
    return cm, written
