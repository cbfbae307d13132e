"""The ``[costmap]`` table: one frozen pydantic schema for the CLI, the studio and scenarios.

Coordinates of drawn shapes are written in ``crs``: ``"lonlat"`` (the default, GeoJSON order
``[longitude, latitude]`` in degrees, WGS84), ``"local"`` (``[x_north_m, y_east_m]`` in the
cost map's own frame, see :mod:`airdrop.costmap.geo`) or any CRS string pyproj understands
(``"EPSG:3067"``: then ``[x, y]`` in that CRS's easting/northing order).

Bad input raises :class:`~airdrop.errors.InputError` with one line naming the field, e.g.
``costmap.zones[2].polygon: self-intersecting ...`` (see :func:`parse_costmap`).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator
from pydantic import model_validator

from ..errors import InputError

MAX_CELLS_PER_SIDE = 4000
BUILTIN_KOTKA = "builtin:kotka"

#: OSM ``highway`` classes a vehicle can drive on: the default road selection.
DEFAULT_HIGHWAYS = ("motorway", "motorway_link", "trunk", "trunk_link", "primary",
                    "primary_link", "secondary", "secondary_link", "tertiary", "tertiary_link",
                    "unclassified", "residential", "living_street", "service", "track", "road")

Coord = tuple[float, float]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _check_ring(points) -> list:
    """Validate a polygon outline (in any planar coordinates): >= 3 distinct vertices, finite,
    non-zero area and no self-intersection."""
    import shapely

    pts = [tuple(p) for p in points]
    if len(pts) > 1 and pts[0] == pts[-1]:
        pts = pts[:-1]
    if len(set(pts)) < 3:
        raise ValueError(f"needs at least 3 distinct vertices, got {len(set(pts))}")
    poly = shapely.Polygon(pts)
    if not poly.is_valid:
        reason = shapely.is_valid_reason(poly)
        if reason.startswith("Self-intersection") or reason.startswith("Ring Self-intersection"):
            at = reason[reason.find("[") + 1:reason.find("]")].split()
            where = f" at [{float(at[0]):.6g}, {float(at[1]):.6g}]" if len(at) >= 2 else ""
            raise ValueError(f"self-intersecting{where}: the outline must not cross itself")
        raise ValueError(f"invalid polygon ({reason})")
    if poly.area <= 0.0:
        raise ValueError("has zero area")
    return [list(p) for p in pts]


class LevelsSpec(_Model):
    """Density levels of the drawn zones (thesis Fig. 4.3 colours)."""

    high: float = Field(0.99, ge=0, le=1, description="red zones (thesis 99 %)")
    medium: float = Field(0.66, ge=0, le=1, description="yellow zones (thesis 66 %)")
    low: float = Field(0.33, ge=0, le=1, description="green zones (thesis 33 %)")
    exclusion: float = Field(0.0, ge=0, le=1, description="black zones (thesis 0 %)")


class PolygonSpec(_Model):
    """One drawn polygon, vertices in ``costmap.crs``."""

    polygon: list[Coord] = Field(description="outline [[a, b], ...] in costmap.crs; closing "
                                 "vertex optional")
    name: str = Field("", description="label (shown in figures and the studio)")

    @field_validator("polygon")
    @classmethod
    def _valid(cls, v):
        _check_ring(v)
        return v


class ZoneSpec(PolygonSpec):
    """A draw-drop-zone polygon with its level; higher levels take precedence, exclusion
    overrides all."""

    level: Literal["high", "medium", "low", "exclusion"] = Field(description="zone level")


class RoadsSpec(_Model):
    """Road-network mode (thesis Ch. 4, "Road Network Mode" and "Scenario Computation")."""

    region: list[Coord] | None = Field(None, description="road-network region of interest in "
                                       "costmap.crs; default: the whole grid")
    impact_point: Coord | None = Field(None, description="desired impact point A in "
                                       "costmap.crs, on a road; required unless all_roads_equal")
    highways: list[str] = Field(list(DEFAULT_HIGHWAYS), min_length=1,
                                description="OSM highway classes that count as roads")
    all_roads_equal: bool = Field(False, description="J = alpha R^gamma only (Fig. 4.10)")
    alpha: float = Field(1.0, ge=0, le=1e6, description="weight of the road cost R")
    beta: float = Field(1.0, ge=0, le=1e6, description="weight of the geodesic cost G")
    gamma: float = Field(1.0, gt=0, le=100, description="power of the road cost R")
    delta: float = Field(1.0, gt=0, le=100, description="power of the geodesic cost G")
    exponent: float = Field(0.1, gt=0, le=10, description="p in R = 1/M^p, G = 1/G_dist^p "
                            "(thesis 0.1)")
    saturation: float = Field(0.95, gt=0, description="R is capped at this value before "
                              "normalizing (thesis 0.95; M^-0.1 = 0.95 at M = 1.67 m)")
    width_m: float | None = Field(None, gt=0, le=10_000, description="half-width the road "
                                  "raster is widened to for the geodesic [m]; default one cell")
    upsample: int = Field(3, ge=1, le=15, description="geodesic image pixels per cell side "
                          "(odd: a pixel sits on every cell centre)")

    @field_validator("region")
    @classmethod
    def _valid(cls, v):
        if v is not None:
            _check_ring(v)
        return v

    @field_validator("highways")
    @classmethod
    def _names(cls, v):
        for h in v:
            if not h or not all(c.isalnum() or c in "_-" for c in h):
                raise ValueError(f"{h!r} is not an OSM highway class name")
        return v

    @field_validator("upsample")
    @classmethod
    def _odd(cls, v):
        if v % 2 == 0:
            raise ValueError(f"upsample = {v} must be odd (1, 3, 5, ...)")
        return v


class CostmapSpec(_Model):
    """A cost map: the map, the frame, the grid and what is drawn on it."""

    map: str = Field(BUILTIN_KOTKA, description="map file (GeoJSON, Shapefile, GeoPackage, "
                     ".osm, .osm.bz2, .osm.pbf), relative to the TOML file's folder; "
                     "'builtin:kotka' is the bundled OpenStreetMap extract")
    origin: Coord | None = Field(None, description="frame origin [latitude, longitude] [deg, "
                                 "WGS84]; default: [site] of a scenario, else the map's centre")
    crs: str = Field("lonlat", description="coordinates of the shapes below: 'lonlat' "
                     "([lon, lat] deg), 'local' ([x_north_m, y_east_m]) or a pyproj CRS string")
    shape: tuple[int, int] = Field((250, 250), description="grid cells [north, east]")
    extent: tuple[Coord, Coord] | None = Field(
        None, description="two opposite corners of the grid in costmap.crs; default: the "
        "road region (roads mode), the drawn zones (zones mode), else the map")
    mode: Literal["zones", "roads"] = Field("roads", description="draw-drop-zone or "
                                            "road-network mode")
    levels: LevelsSpec = LevelsSpec()
    zones: list[ZoneSpec] = Field(default_factory=list, description="drawn zones (zones mode)")
    constant: list[PolygonSpec] = Field(default_factory=list,
                                        description="constant-probability regions: value 1")
    exclusions: list[PolygonSpec] = Field(default_factory=list,
                                          description="exclusion regions: value 0, override all")
    roads: RoadsSpec = RoadsSpec()
    slope_max_deg: float | None = Field(
        None, gt=0, lt=90, description="exclude ground steeper than this [deg] (value 0, "
        "overrides all), the slope computed from the terrain: a scenario's [terrain] "
        "(docs/terrain.md); default no slope criterion")

    @field_validator("shape")
    @classmethod
    def _shape(cls, v):
        if not all(2 <= n <= MAX_CELLS_PER_SIDE for n in v):
            raise ValueError(f"[{v[0]}, {v[1]}] is not allowed: each side must be in "
                             f"[2, {MAX_CELLS_PER_SIDE}] cells")
        return v

    @field_validator("origin")
    @classmethod
    def _origin(cls, v):
        if v is not None and not (-90 < v[0] < 90 and -180 <= v[1] <= 180):
            raise ValueError(f"[{v[0]:g}, {v[1]:g}] is not allowed: [latitude in (-90, 90), "
                             "longitude in [-180, 180]] deg")
        return v

    @field_validator("crs")
    @classmethod
    def _crs(cls, v):
        if v in ("lonlat", "local"):
            return v
        import pyproj

        try:
            pyproj.CRS.from_user_input(v)
        except pyproj.exceptions.CRSError:
            raise ValueError(f"{v!r} is not 'lonlat', 'local' or a CRS pyproj knows") from None
        return v

    @field_validator("extent")
    @classmethod
    def _extent(cls, v):
        if v is not None and (v[0][0] == v[1][0] or v[0][1] == v[1][1]):
            raise ValueError("the two corners must differ in both coordinates")
        return v

    @model_validator(mode="after")
    def _mode_needs(self):
        if self.mode == "roads" and not self.roads.all_roads_equal and (
                self.roads.impact_point is None):
            raise ValueError("roads.impact_point is required in roads mode unless "
                             "roads.all_roads_equal = true")
        if self.crs == "lonlat":
            for name, pts in self._points():
                for a, b in pts:
                    if not (-180 <= a <= 180 and -90 < b < 90):
                        raise ValueError(f"{name} = [{a:g}, {b:g}] is not allowed: [lon, lat] "
                                         "deg for crs = 'lonlat'")
        return self

    def _points(self):
        for i, z in enumerate(self.zones):
            yield f"zones[{i}].polygon", z.polygon
        for i, z in enumerate(self.constant):
            yield f"constant[{i}].polygon", z.polygon
        for i, z in enumerate(self.exclusions):
            yield f"exclusions[{i}].polygon", z.polygon
        if self.roads.region is not None:
            yield "roads.region", self.roads.region
        if self.roads.impact_point is not None:
            yield "roads.impact_point", [self.roads.impact_point]
        if self.extent is not None:
            yield "extent", list(self.extent)


def _loc(loc) -> str:
    out = ""
    for p in loc:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def parse_costmap(data, source: str = "costmap") -> CostmapSpec:
    """Validate a dict (a parsed ``[costmap]`` table) into a :class:`CostmapSpec`.

    Raises
    ------
    InputError
        One line naming the first offending field, e.g. ``costmap.shape = [4001, 10] is not
        allowed: ...`` or ``costmap.zones[2].polygon: self-intersecting ...``.
    """
    if isinstance(data, CostmapSpec):
        return data
    try:
        return CostmapSpec.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = _loc(err["loc"])
        field = f"costmap.{loc}" if loc else "costmap"
        msg = err["msg"]
        where = f"{source}: " if source != "costmap" else ""
        if err["type"] == "extra_forbidden":
            raise InputError(f"{where}{field}", err.get("input"),
                             "unknown key (see `airdrop schema` for the allowed keys)") from None
        if msg.startswith("Value error, "):
            text = msg[len("Value error, "):]
            if not loc:  # a cross-field check: its text names the fields
                raise InputError(field, None, text, message=f"{where}costmap.{text}") from None
            raise InputError(field, err.get("input"), text,
                             message=f"{where}{field}: {text}") from None
        raise InputError(f"{where}{field}", err.get("input"), msg) from None


def load_costmap_spec(path) -> CostmapSpec:
    """Read the ``[costmap]`` table of a TOML file (a cost-map file or a whole scenario).

    Raises
    ------
    InputError
        For a missing file, invalid TOML, no ``[costmap]`` table or an invalid table.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError("costmap spec file", str(path), "must be an existing TOML file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError("costmap spec file", str(path), f"must be valid TOML ({exc})") from None
    if not isinstance(data.get("costmap"), dict):
        raise InputError("costmap spec file", str(path), "must hold a [costmap] table")
    return parse_costmap(data["costmap"], path.name)

