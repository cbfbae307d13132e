"""The cost-map result and its netCDF file.

The file holds one 2-D variable ``cost(x_m, y_m)`` in [0, 1] (x north, y east, cell centres
[m]) plus the frame origin and the spec as attributes, so
:meth:`airdrop.distributions.Raster.read` reads it as a raster distribution directly.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io import write_dataset
from .spec import CostmapSpec, parse_costmap


@dataclass(frozen=True)
class CostMap:
    """A computed cost map (inverse cost / desired impact density, thesis Ch. 4).

    Attributes
    ----------
    x, y : ndarray
        Cell-centre coordinates north and east [m] in the local frame at ``origin``.
    values : ndarray, shape (len(x), len(y))
        ``values[i, j]`` at ``(x[i], y[j])``, in [0, 1]: 0 in exclusions, 1 in
        constant-probability regions.
    origin : tuple
        ``(latitude, longitude)`` [deg] of the frame.
    spec : CostmapSpec
        What made it.
    layers : dict
        The intermediate (nx, ny) arrays by name (road mode: ``distance_m`` M, ``road_cost``
        R, ``geodesic_cost`` G, ``combined`` J before masks; ``exclusion`` and ``constant``
        masks; zones mode: ``exclusion``, ``constant``).
    impact_xy : tuple or None
        The desired impact point [m] (road mode with an impact point).
    """

    x: np.ndarray
    y: np.ndarray
    values: np.ndarray
    origin: tuple
    spec: CostmapSpec
    layers: dict = field(default_factory=dict, repr=False)
    impact_xy: tuple | None = None

    @property
    def extent(self) -> tuple:
        """``(x_min, x_max, y_min, y_max)`` of the cell edges [m]."""
        dx = self.x[1] - self.x[0]
        dy = self.y[1] - self.y[0]
        return (self.x[0] - dx / 2, self.x[-1] + dx / 2, self.y[0] - dy / 2,
                self.y[-1] + dy / 2)

    def exclusion_rings(self) -> list:
        """The exclusion polygons (exclusion regions and exclusion-level zones) as (n, 2)
        ``[x_north, y_east]`` [m] rings in this cost map's frame."""
        from .geo import LocalFrame

        frame = LocalFrame(self.origin)
        rings = [r.polygon for r in self.spec.exclusions]
        rings += [z.polygon for z in self.spec.zones if z.level == "exclusion"]
        return [frame.from_crs(r, self.spec.crs, "costmap.exclusions") for r in rings]

    def to_dataset(self):
        """An xarray Dataset: ``cost(x_m, y_m)`` with the origin and parameters as attributes."""
        import xarray as xr

        attrs = {"title": "airdrop cost map (desired impact distribution, thesis Ch. 4)",
                 "origin_latitude_deg": float(self.origin[0]),
                 "origin_longitude_deg": float(self.origin[1]),
                 "frame": "local tangent plane at the origin: x north, y east [m]",
                 "mode": self.spec.mode,
                 "spec_json": self.spec.model_dump_json(),
                 "source": "airdrop.costmap"}
        if self.impact_xy is not None:
            attrs["impact_x_m"], attrs["impact_y_m"] = map(float, self.impact_xy)
        if self.spec.mode == "roads":
            r = self.spec.roads
            for k in ("alpha", "beta", "gamma", "delta", "exponent", "saturation"):
                attrs[k] = float(getattr(r, k))
            attrs["all_roads_equal"] = int(r.all_roads_equal)
        return xr.Dataset(
            {"cost": (("x_m", "y_m"), self.values,
                      {"long_name": "inverse cost (desired impact density), 0 = excluded",
                       "units": "1"})},
            coords={"x_m": ("x_m", self.x, {"units": "m", "long_name": "north"}),
                    "y_m": ("y_m", self.y, {"units": "m", "long_name": "east"})},
            attrs=attrs)

    def to_netcdf(self, path) -> Path:
        """Write the cost map to ``path`` (netCDF) atomically."""
        path = Path(path)
        if path.suffix != ".nc":
            raise InputError("--out", str(path), "must end in .nc")
        return write_dataset(self.to_dataset(), path)


def read_costmap(path) -> CostMap:
    """Read a file written by :meth:`CostMap.to_netcdf`.

    Raises
    ------
    InputError
        For a missing file or one that is not an airdrop cost map.
    """
    import xarray as xr

    path = Path(path)
    if not path.is_file():
        raise InputError("costmap file", str(path), "must be an existing .nc file")
    try:
        with xr.open_dataset(path) as ds:
            ds = ds.load()
    except (OSError, ValueError) as exc:
        raise InputError("costmap file", str(path), f"could not be read ({exc})") from None
    need = ("origin_latitude_deg", "origin_longitude_deg", "spec_json")
    if "cost" not in ds or any(k not in ds.attrs for k in need):
        raise InputError("costmap file", str(path), "must be a cost map from `airdrop "
                         "costmap` (variable cost, origin and spec attributes)")
    try:
        spec = parse_costmap(json.loads(ds.attrs["spec_json"]), path.name)
    except json.JSONDecodeError:
        raise InputError("costmap file", str(path), "has an unreadable spec_json") from None
    imp = ((float(ds.attrs["impact_x_m"]), float(ds.attrs["impact_y_m"]))
           if "impact_x_m" in ds.attrs else None)
    return CostMap(ds.x_m.values, ds.y_m.values, ds.cost.transpose("x_m", "y_m").values,
                   (float(ds.attrs["origin_latitude_deg"]),
                    float(ds.attrs["origin_longitude_deg"])), spec, {}, imp)
