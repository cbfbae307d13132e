"""Terrain readers: any raster GDAL reads (through rasterio) and WRF/WPS terrain fields.

Each returns a :class:`~airdrop.terrain.surface.Terrain` in the local frame around ``origin``
(default: the grid's centre pixel) and says in ``terrain.source`` what it read and did
(CRS or projection, no-data pixels, the projection fit of a WRF grid).

* **Rasters** (GeoTIFF, DTED, ERDAS, netCDF with CF georeferencing, ...): band 1 above sea
  level, in metres unless the band declares feet (converted); the file's no-data value (or
  ``nodata``) becomes NaN; pixel centres are
  placed by the raster's affine transform in its CRS, which pyproj maps to longitude/latitude.
* **WRF** (``wrfout``: ``HGT``) and **WPS met_em** (``HGT_M``): the model grid is regular in
  its own projection (``MAP_PROJ`` 1 Lambert conformal, 2 polar stereographic, 3 Mercator, on
  WRF's sphere of radius 6,370 km, lat/lon read as the model's ``XLAT``/``XLONG`` are), so it is
  a raster of spacing ``DX``, ``DY`` whose offset is fitted to the file's own ``XLAT``/``XLONG``;
  the fit's largest miss is recorded and must stay under a quarter of a cell.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from .surface import GridGeo, Terrain

KINDS = ("auto", "raster", "wrf")
#: Vertical units a raster band may declare (GDAL's unit type, lower case) -> metres per unit;
#: an undeclared unit is taken as metres.
VERTICAL_UNITS_M = {"": 1.0, "m": 1.0, "metre": 1.0, "meter": 1.0, "metres": 1.0,
                    "meters": 1.0, "ft": 0.3048, "foot": 0.3048, "feet": 0.3048,
                    "international foot": 0.3048, "us survey foot": 1200.0 / 3937.0,
                    "us_survey_foot": 1200.0 / 3937.0, "ftus": 1200.0 / 3937.0}
WRF_SPHERE_RADIUS_M = 6_370_000.0
_WRF_HEIGHT = ("HGT_M", "HGT")  # met_em, wrfout
_WRF_FIT_CELLS = 0.25


def _existing(path) -> Path:
    p = Path(path).expanduser()
    if not p.is_file():
        raise InputError("terrain.file", str(p), "must be an existing file (a raster GDAL "
                         "reads, a wrfout or a met_em file)")
    return p


def _netcdf_variables(path: Path):
    """The variable names of a netCDF file, or None when it is not one netCDF4 opens."""
    try:
        import netCDF4

        with netCDF4.Dataset(path) as ds:
            return set(ds.variables)
    except (OSError, ValueError):
        return None


def detect_kind(path) -> str:
    """``'wrf'`` for a netCDF file with ``HGT`` or ``HGT_M`` and ``XLAT``, else ``'raster'``."""
    p = _existing(path)
    if p.suffix.lower() in (".tif", ".tiff", ".dt0", ".dt1", ".dt2", ".img", ".asc", ".vrt"):
        return "raster"
    names = _netcdf_variables(p)
    if names and (names & set(_WRF_HEIGHT)) and (names & {"XLAT", "XLAT_M"}):
        return "wrf"
    return "raster"


def read_terrain(path, kind: str = "auto", *, origin=None, nodata=None,
                 sea_surface: bool = False) -> Terrain:
    """Read a terrain file.

    Parameters
    ----------
    path : path
        A raster GDAL reads (GeoTIFF, DTED, ...), a ``wrfout`` or a ``met_em`` file.
    kind : {'auto', 'raster', 'wrf'}
        The reader; ``'auto'`` looks at the file (:func:`detect_kind`).
    origin : (latitude, longitude), optional
        Frame origin [deg]; default the grid's centre pixel.
    nodata : float, optional
        Raster value meaning "no data" when the file does not declare one (e.g. -32767).
    sea_surface : bool
        Treat elevations below sea level as water: the surface there is the sea at 0 m (a
        topography-bathymetry grid).  Default False: below -500 m is refused.

    Returns
    -------
    Terrain

    Raises
    ------
    InputError
        One line naming the file and what is wrong (missing, unreadable, no CRS, implausible
        elevations, a WRF grid its projection attributes do not describe, ...).
    """
    if kind not in KINDS:
        raise InputError("terrain.kind", kind, f"must be one of {', '.join(KINDS)}")
    if kind == "auto":
        kind = detect_kind(path)
    if kind == "wrf":
        return read_wrf_terrain(path, origin=origin, sea_surface=sea_surface)
    return read_raster(path, origin=origin, nodata=nodata, sea_surface=sea_surface)


def read_raster(path, *, origin=None, nodata=None, band: int = 1,
                sea_surface: bool = False) -> Terrain:
    """Read band ``band`` of a georeferenced raster (metres above sea level) with rasterio."""
    import pyproj
    import rasterio
    from rasterio.errors import RasterioIOError

    import warnings

    from rasterio.errors import NotGeoreferencedWarning

    p = _existing(path)
    try:
        with warnings.catch_warnings():  # a raster without georeferencing: refused below
            warnings.simplefilter("ignore", NotGeoreferencedWarning)
            ds = rasterio.open(p)
    except RasterioIOError as exc:
        raise InputError("terrain.file", str(p), "must be a raster GDAL reads (GeoTIFF, DTED, "
                         f"...): {' '.join(str(exc).split())[:120]}") from None
    with ds:
        if ds.crs is None:
            raise InputError(f"{p.name}: CRS", None, "the raster must carry a coordinate "
                             "reference system (GDAL found none)")
        if not 1 <= band <= ds.count:
            raise InputError("terrain band", band, f"must be in [1, {ds.count}]")
        z = ds.read(band, masked=True).astype(float).filled(np.nan)
        declared = ds.nodatavals[band - 1]
        unit = (ds.units[band - 1] or "").strip()
        crs = pyproj.CRS.from_wkt(ds.crs.to_wkt())
        inv = ~ds.transform
        driver = ds.driver
    if nodata is not None:
        z[z == float(nodata)] = np.nan
    if unit.lower() not in VERTICAL_UNITS_M:
        raise InputError(f"{p.name}: band {band} unit", unit, "must be metres or feet "
                         f"({', '.join(sorted(k for k in VERTICAL_UNITS_M if k))})")
    z *= VERTICAL_UNITS_M[unit.lower()]
    if crs.is_compound or len(crs.axis_info) > 2:
        crs = crs.to_2d()
    fwd = pyproj.Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    back = pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True)
    # rasterio's transform maps pixel *corners*; pixel [row, col] is centred at (col + 0.5,
    # row + 0.5) in its index space
    affine = (inv.c - 0.5, inv.a, inv.b, inv.f - 0.5, inv.d, inv.e)
    to_grid = fwd.transform
    if crs.is_geographic:
        # longitudes as the raster counts them (0..360 grids): within 180 deg of its centre
        # (always_xy: the first coordinate is the longitude whatever the CRS's axis order)
        t = ~inv
        centre = t.c + t.a * z.shape[1] / 2 + t.b * z.shape[0] / 2

        def to_grid(lon_deg, lat_deg, _t=fwd.transform, _c=centre):
            a, b = _t(lon_deg, lat_deg)
            return _c + (np.asarray(a, float) - _c + 180.0) % 360.0 - 180.0, b
    geo = GridGeo(to_grid, back.transform, affine)
    if origin is None:
        origin = _centre_origin(geo, z.shape)
    src = {"kind": "raster", "file": p.name, "path": str(p), "driver": driver,
           "crs": _crs_text(crs), "nodata_value": nodata if nodata is not None else declared,
           "vertical_unit": unit or "m (undeclared)"}
    return Terrain.from_array(z, geo, origin, src, name=p.name, sea_surface=sea_surface)


def _crs_text(crs) -> str:
    """``EPSG:4326`` where the CRS has an authority code, else its PROJ string (shorter than
    the WKT), else its name."""
    import warnings

    auth = crs.to_authority()
    if auth is not None:
        return ":".join(auth)
    with warnings.catch_warnings():  # "may lose information": this is for a summary line
        warnings.simplefilter("ignore")
        try:
            return crs.to_proj4()
        except Exception:  # noqa: BLE001 - a CRS PROJ cannot write as a string: its name
            return crs.name


def _centre_origin(geo: GridGeo, shape) -> tuple[float, float]:
    """The centre pixel ``[nrow // 2, ncol // 2]``: the wind readers' default origin on the
    same grid (airdrop.weather.wrf), so a wrfout's wind and terrain share one frame."""
    a, b = geo.coords(shape[1] // 2, shape[0] // 2)
    lon, lat = geo.to_lonlat(a, b)
    return float(lat), (float(lon) + 180.0) % 360.0 - 180.0


def wrf_proj4(map_proj: int, truelat1: float, truelat2: float, stand_lon: float) -> str:
    """The PROJ string of a WRF/WPS projection (``MAP_PROJ`` 1, 2, 3) on WRF's sphere."""
    r = f"+R={WRF_SPHERE_RADIUS_M:.0f} +units=m +no_defs"
    if map_proj == 1:
        return (f"+proj=lcc +lat_1={truelat1!r} +lat_2={truelat2!r} +lat_0={truelat1!r} "
                f"+lon_0={stand_lon!r} {r}")
    if map_proj == 2:
        pole = 90.0 if truelat1 >= 0 else -90.0
        return f"+proj=stere +lat_0={pole!r} +lat_ts={truelat1!r} +lon_0={stand_lon!r} {r}"
    if map_proj == 3:
        return f"+proj=merc +lat_ts={truelat1!r} +lon_0={stand_lon!r} {r}"
    raise InputError("MAP_PROJ", int(map_proj), "must be 1 (Lambert conformal), 2 (polar "
                     "stereographic) or 3 (Mercator) for a WRF terrain")


def read_wrf_terrain(path, *, origin=None, time: int = 0, sea_surface: bool = False
                     ) -> Terrain:
    """Read the terrain height of a ``wrfout`` (``HGT``) or WPS ``met_em`` (``HGT_M``) file."""
    import netCDF4
    import pyproj

    p = _existing(path)
    names = _netcdf_variables(p)
    if names is None:
        raise InputError("terrain.file", str(p), "must be a netCDF file (wrfout or met_em)")
    hname = next((n for n in _WRF_HEIGHT if n in names), None)
    lat_name = "XLAT_M" if hname == "HGT_M" else "XLAT"
    lon_name = "XLONG_M" if hname == "HGT_M" else "XLONG"
    if hname is None or not {lat_name, lon_name} <= names:
        raise InputError(f"{p.name}: variables", sorted(names)[:12], "a WRF terrain file must "
                         "hold HGT (wrfout) or HGT_M (met_em) with XLAT/XLONG (_M)")
    with netCDF4.Dataset(p) as ds:
        ds.set_auto_mask(False)

        def field(name):
            v = ds.variables[name]
            a = np.asarray(v[time] if v.ndim == 3 else v[:], dtype=float)
            return a

        z, lat, lon = field(hname), field(lat_name), field(lon_name)
        attrs = {a: ds.getncattr(a) for a in ds.ncattrs()}
    missing = [k for k in ("MAP_PROJ", "DX", "DY", "TRUELAT1", "STAND_LON") if k not in attrs]
    if missing:
        raise InputError(f"{p.name}: attributes", ", ".join(missing), "a WRF terrain file must "
                         "carry its projection (MAP_PROJ, TRUELAT1, TRUELAT2, STAND_LON, DX, DY)")
    map_proj = int(attrs["MAP_PROJ"])
    dx, dy = float(attrs["DX"]), float(attrs["DY"])
    t1 = float(attrs["TRUELAT1"])
    t2 = float(attrs.get("TRUELAT2", t1))
    proj = pyproj.Proj(wrf_proj4(map_proj, t1, t2, float(attrs["STAND_LON"])))
    a, b = proj(lon, lat)
    nr, nc = z.shape
    row, col = np.meshgrid(np.arange(nr, dtype=float), np.arange(nc, dtype=float),
                           indexing="ij")
    a0, b0 = float(np.median(a - dx * col)), float(np.median(b - dy * row))
    miss = np.hypot(a - a0 - dx * col, b - b0 - dy * row)
    worst = float(miss.max())
    if not worst <= _WRF_FIT_CELLS * min(dx, dy):
        raise InputError(f"{p.name}: XLAT/XLONG", f"{worst:.0f} m off the grid",
                         f"must lie on the regular {dx:g} m x {dy:g} m grid of MAP_PROJ = "
                         f"{map_proj} (within a quarter cell); the projection attributes do "
                         "not describe this grid")

    def to_grid(lon_deg, lat_deg):
        return proj(lon_deg, lat_deg)

    def to_lonlat(a_m, b_m):
        return proj(a_m, b_m, inverse=True)

    geo = GridGeo(to_grid, to_lonlat, (-a0 / dx, 1.0 / dx, 0.0, -b0 / dy, 0.0, 1.0 / dy))
    if origin is None:  # the wind readers' default: XLAT/XLONG of the centre point
        j, i = nr // 2, nc // 2
        origin = (float(lat[j, i]), float(lon[j, i]))
    src = {"kind": "wrf", "file": p.name, "path": str(p), "variable": hname,
           "map_proj": map_proj, "proj4": proj.srs, "dx_m": dx, "dy_m": dy,
           "grid_fit_max_m": worst}
    return Terrain.from_array(z, geo, origin, src, name=p.name, sea_surface=sea_surface)
