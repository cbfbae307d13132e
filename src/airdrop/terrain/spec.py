"""The ``[terrain]`` table of a scenario, and how a scenario's terrain becomes a kernel table.

``kind = "flat"`` (the default, and the model of a scenario without ``[terrain]``): flat
ground at ``elevation_m`` [m above sea level], by default at the datum (``[atmosphere]
ground_elevation_m``), which is today's model exactly.  ``kind = "raster"``: any raster GDAL
reads; ``kind = "wrf"``: a wrfout's ``HGT`` or a met_em's ``HGT_M``
(:mod:`airdrop.terrain.readers`).  The grid is placed in the frame of ``[site]``
(latitude/longitude), else of ``[wind] origin``, else of the wind file's own origin, else at
the terrain grid's centre.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..errors import InputError
from .readers import read_terrain
from .surface import MAX_ELEVATION_M, MIN_ELEVATION_M, Terrain


class TerrainSpec(BaseModel):
    """``[terrain]``: the ground the package lands on (docs/terrain.md)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    kind: Literal["flat", "raster", "wrf"] = Field(
        "flat", description="'flat': flat ground at elevation_m; 'raster': a raster GDAL "
        "reads (GeoTIFF, DTED, ...); 'wrf': a wrfout (HGT) or met_em (HGT_M) file")
    file: str | None = Field(None, description="kind = 'raster' or 'wrf': the file, relative "
                             "to the scenario file's folder")
    elevation_m: float | None = Field(
        None, ge=MIN_ELEVATION_M, le=MAX_ELEVATION_M, description="kind = 'flat': ground "
        "elevation [m above sea level]; default the datum ([atmosphere] ground_elevation_m)")
    nodata: float | None = Field(None, description="kind = 'raster': the value meaning 'no "
                                 "data' where the file does not declare one (e.g. -32767)")
    sea_surface: bool = Field(False, description="kind = 'raster' or 'wrf': elevations below "
                              "sea level are water, the surface there is the sea at 0 m (a "
                              "topography-bathymetry grid)")
    box_m: tuple[float, float, float, float] | None = Field(
        None, description="[x_min, x_max, y_min, y_max] [m] of the table the simulation "
        "takes; default the whole terrain")
    resolution_m: float | None = Field(None, gt=0, le=1e5, description="node spacing of "
                                       "that table [m]; default the file's own")

    @model_validator(mode="after")
    def _keys_for_kind(self):
        if self.kind == "flat":
            if self.sea_surface:
                raise ValueError("terrain.sea_surface is not allowed for terrain.kind = 'flat' "
                                 "(only elevation_m)")
            for k in ("file", "nodata", "box_m", "resolution_m"):
                if getattr(self, k) is not None:
                    raise ValueError(f"terrain.{k} is not allowed for terrain.kind = 'flat' "
                                     "(only elevation_m)")
        else:
            if not self.file:
                raise ValueError(f"terrain.file is required for terrain.kind = '{self.kind}'")
            if self.elevation_m is not None:
                raise ValueError("terrain.elevation_m is only for terrain.kind = 'flat' (the "
                                 "file gives the elevations)")
            if self.kind == "wrf" and self.nodata is not None:
                raise ValueError("terrain.nodata is only for terrain.kind = 'raster'")
        if self.box_m is not None:
            x0, x1, y0, y1 = self.box_m
            if not (x1 > x0 and y1 > y0):
                raise ValueError(f"terrain.box_m = {list(self.box_m)} is not allowed: must be "
                                 "[x_min, x_max, y_min, y_max] with x_min < x_max, y_min < "
                                 "y_max")
        return self

    def build(self, base=None, *, origin=None, datum_m: float = 0.0) -> Terrain:
        """The :class:`Terrain`; ``origin`` ``(lat, lon)`` places a file's grid (default its
        centre), ``datum_m`` is flat ground's default elevation [m above sea level]."""
        from ..io import resolve_path

        if self.kind == "flat":
            return Terrain.flat(datum_m if self.elevation_m is None else self.elevation_m)
        path = resolve_path(self.file, Path(".") if base is None else Path(base))
        return read_terrain(path, self.kind, origin=origin, nodata=self.nodata,
                            sea_surface=self.sea_surface)


def parse_terrain(data, source: str = "terrain") -> TerrainSpec:
    """Validate a dict (a parsed ``[terrain]`` table); bad input raises one-line
    :class:`~airdrop.errors.InputError` naming the field."""
    if isinstance(data, TerrainSpec):
        return data
    try:
        return TerrainSpec.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(p) for p in err["loc"])
        field = f"terrain.{loc}" if loc else "terrain"
        where = f"{source}: " if source != "terrain" else ""
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            raise InputError(f"{where}{field}", err.get("input"),
                             "unknown key (see `airdrop schema` for the allowed keys)") from None
        if msg.startswith("Value error, "):
            text = msg[len("Value error, "):]
            raise InputError(field, None, text, message=f"{where}{text}") from None
        raise InputError(f"{where}{field}", err.get("input"), msg) from None


def _origin(scenario, wind):
    s = getattr(scenario, "site", None)
    if s is not None and s.latitude_deg is not None and s.longitude_deg is not None:
        return (float(s.latitude_deg), float(s.longitude_deg))
    w = getattr(scenario, "wind", None)
    if w is not None and getattr(w, "origin", None) is not None:
        return tuple(float(v) for v in w.origin)
    o = getattr(wind, "source", {}).get("origin") if wind is not None else None
    return None if o is None else (float(o[0]), float(o[1]))


def scenario_terrain(scenario, base=None, wind=None) -> Terrain:
    """A scenario's :class:`Terrain` (``[terrain]``; flat at the datum when absent).

    Parameters
    ----------
    scenario : airdrop.scenario.Scenario
    base : path, optional
        The scenario file's folder (relative ``terrain.file``).
    wind : WindField, optional
        The scenario's built wind: its ground elevation can be the datum
        (:meth:`~airdrop.scenario.AtmosphereSpec.ground_for`) and its grid's origin the frame
        origin when neither ``[site]`` nor ``[wind] origin`` gives one.
    """
    spec = getattr(scenario, "terrain", None) or TerrainSpec()
    datum = scenario.atmosphere.ground_for(wind)[0]
    return spec.build(base, origin=_origin(scenario, wind), datum_m=datum)


def scenario_datum(scenario, terrain: Terrain | None = None, wind=None) -> tuple[float, str]:
    """The datum of a scenario [m above sea level] and where it comes from.

    The one rule (docs/terrain.md, "The datum"): ``[atmosphere] ground_elevation_m`` when
    given; else, with a terrain read from a file (``kind = "raster"`` or ``"wrf"``), the
    terrain's elevation at the frame origin (the drop zone's centre: heights in the tables stay
    small and ground at the origin is at altitude 0), or the terrain's lowest elevation when the
    origin lies outside it; else the wind file's ground elevation, else sea level
    (:meth:`~airdrop.scenario.AtmosphereSpec.ground_for`), today's flat-ground model exactly.
    """
    spec = getattr(scenario, "terrain", None)
    if (scenario.atmosphere.ground_elevation_m is None and terrain is not None
            and spec is not None and spec.kind != "flat"):
        x0, x1, y0, y1 = terrain.extent_m()
        if x0 <= 0.0 <= x1 and y0 <= 0.0 <= y1:
            return (float(terrain.elevation_m(0.0, 0.0)),
                    "the terrain's elevation at the frame origin")
        return (float(np.nanmin(terrain.elevation_grid_m)),
                "the terrain's lowest elevation (the frame origin is outside it)")
    return scenario.atmosphere.ground_for(wind)


def scenario_terrain_table(scenario, base=None, wind=None, datum_m: float | None = None):
    """A scenario's terrain as the kernels take it: heights above the datum on ``[terrain]
    box_m`` at ``resolution_m``.

    ``datum_m`` [m above sea level] defaults to the scenario's datum (:func:`scenario_datum`:
    ``[atmosphere] ground_elevation_m``, else a file terrain's elevation at the frame origin,
    else the wind file's ground, else 0).

    Returns
    -------
    (TerrainTable, Terrain, float)
        The table, the terrain it was sampled from and the datum [m above sea level].  A
        scenario without ``[terrain]`` gives ``flat_table(0.0)``: today's model.
    """
    spec = getattr(scenario, "terrain", None) or TerrainSpec()
    if spec.kind == "flat":
        datum = scenario.atmosphere.ground_for(wind)[0] if datum_m is None else float(datum_m)
        terrain = spec.build(base, origin=_origin(scenario, wind), datum_m=datum)
    else:
        terrain = spec.build(base, origin=_origin(scenario, wind))
        datum = scenario_datum(scenario, terrain, wind)[0] if datum_m is None else float(datum_m)
    return terrain.table(datum, spec.box_m, spec.resolution_m), terrain, datum


def toml_terrain(path):
    """The ``[terrain]`` table of a TOML file (a scenario) as a callable ``origin -> Terrain``
    (what :func:`airdrop.costmap.compute_costmap` takes for ``slope_max_deg``), or None when
    the file has no ``[terrain]`` table."""
    import tomllib

    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return None  # the cost-map reader reports an unreadable file in its own words
    if not isinstance(data.get("terrain"), dict):
        return None
    spec = parse_terrain(data["terrain"], path.name)
    base = path.resolve().parent
    return lambda origin: spec.build(base, origin=origin)
