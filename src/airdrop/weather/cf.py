"""Generic CF-convention forecasts (GFS/ERA5-style netCDF, or GRIB through cfgrib) -> GridWind.

Variables are found by CF ``standard_name`` first, then by common short names:

* wind: ``eastward_wind`` / ``northward_wind`` (``u``, ``v``, ``ugrd``, ``vgrd``, ``U``, ``V``)
  [m s-1], optional ``upward_air_velocity`` (``w``) [m s-1];
* coordinates: ``latitude`` / ``longitude`` (1-D for a regular grid, or 2-D);
* level heights, one of: ``geopotential_height`` (``gh``, ``z`` in m) [m above sea level],
  ``geopotential`` (``z`` in m2 s-2, divided by g0 = 9.80665 m s-2), or a vertical coordinate
  with ``standard_name = height`` (or ``positive = up`` and units m), taken as height above
  ground;
* for heights above sea level, the ground: ``surface_altitude`` [m], ``surface_geopotential``
  [m2 s-2] (``orog``) or the option ``ground_elevation_m``.

Winds on latitude/longitude grids are earth-relative; no rotation is applied.  GRIB winds
relative to a projected grid are rotated (:func:`read_grib`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from .checks import MAX_GROUND_GAP_M, existing_file
from ..quality import QCReport
from .gridding import columns_to_grid, local_grid, screen_columns
from .projection import LAMBERT, POLAR, earth_relative, grid_angle, rotation_angle
from .wrf import select_time

G0 = 9.80665  # m s-2, WMO standard gravity (geopotential to geopotential height)
SURFACE_WIND_HEIGHT_M = 10.0  # m above ground, GRIB's 10 m winds (heightAboveGround 10)

_NAMES = {
    "eastward_wind": ("u", "ugrd", "UGRD", "U", "u_wind", "uwnd"),
    "northward_wind": ("v", "vgrd", "VGRD", "V", "v_wind", "vwnd"),
    "upward_air_velocity": ("w", "W", "wz"),
    "latitude": ("latitude", "lat"),
    "longitude": ("longitude", "lon"),
    "geopotential_height": ("gh", "hgt", "HGT", "zg"),
    "geopotential": ("z", "geopotential"),
    "surface_altitude": ("orog", "orography", "hgt_sfc", "surface_altitude"),
    "surface_geopotential": ("z_sfc", "surface_geopotential"),
}


def find(ds, standard_name: str):
    """The variable with this CF ``standard_name`` (or a common short name), else ``None``."""
    for name, var in ds.variables.items():
        if var.attrs.get("standard_name") == standard_name:
            return ds[name]
    for name in _NAMES.get(standard_name, ()):
        if name in ds.variables:
            var = ds[name]
            if standard_name == "geopotential" and "m2" not in str(var.attrs.get("units", "m2")):
                continue
            if standard_name == "geopotential_height" and "m2" in str(var.attrs.get("units", "")):
                continue
            return var
    return None


def read_cf(path, *, time=None, origin=None, box_m=None, resolution_m=None,
            altitude_step_m: float = 100.0, top_m=None, ground_elevation_m=None,
            out_of_bounds: str = "error", drop_altitude_m=None,
            max_ground_gap_m: float = MAX_GROUND_GAP_M):
    """Read a CF netCDF u/v forecast as a 3D wind grid (see the module docstring).

    Parameters are those of :func:`airdrop.weather.wrf.read_wrfout`, plus ``ground_elevation_m``
    [m above sea level] for files whose heights are above sea level and that carry no surface
    altitude.
    """
    import xarray as xr

    path = existing_file(path, "CF netCDF")
    try:
        ds = xr.open_dataset(path)
    except (OSError, ValueError):
        raise InputError("wind.file", str(path), "must be a netCDF file (CF u/v)") from None
    with ds:
        return from_dataset(ds.load(), path.name, str(path), "cf_netcdf", time=time,
                            origin=origin, box_m=box_m, resolution_m=resolution_m,
                            altitude_step_m=altitude_step_m, top_m=top_m,
                            ground_elevation_m=ground_elevation_m, out_of_bounds=out_of_bounds,
                            drop_altitude_m=drop_altitude_m, max_ground_gap_m=max_ground_gap_m)


#: GRIB short names read for each role (cfgrib's names), one variable at a time.
#: (``w`` on pressure levels is omega in Pa s-1, not a wind: only ``wz``, geometric vertical
#: velocity in m s-1, is used.)
GRIB_FIELDS = {"u": ("u",), "v": ("v",), "height": ("gh", "z"), "w": ("wz",)}


def read_grib(path, *, type_of_level: str = "isobaricInhPa", **options):
    """Read GRIB u/v on one level type through cfgrib, then as :func:`read_cf`.

    Each field (``u``, ``v``, ``gh`` or ``z``, optional ``wz`` [m s-1], the ground ``orog`` at
    the surface and the 10 m winds ``10u``/``10v``) is opened on its own (``filter_by_keys`` on
    ``typeOfLevel`` and ``shortName``), so a file holding many fields and level types, as NCEP's
    are, gives the isobaric set without the conflicts cfgrib meets when it merges them; cfgrib's
    log is kept off the terminal.  Where the file has them, the 10 m winds are one more level
    10 m above the ground (pressure levels alone leave the lowest few hundred metres above high
    ground without wind).  Omega (``w`` on pressure levels, Pa s-1) is not a vertical wind and
    is not used.  Winds
    relative to a projected grid (``uvRelativeToGrid = 1``: NAM, HRRR, RAP on Lambert or polar
    stereographic grids) are rotated to earth-relative with the projection's convergence angle
    (:func:`airdrop.weather.projection.rotation_angle`; tested against pyproj's
    ``meridian_convergence``).  A QC report is attached as for every reader.

    Needs the optional ``cfgrib`` package (``pip install 'airdrop[grib]'``).
    """
    path = existing_file(path, "GRIB")
    with open(path, "rb") as fh:   # a WMO bulletin header may precede the first message
        if b"GRIB" not in fh.read(4096):
            raise InputError("wind.file", str(path), "must be a GRIB file (no 'GRIB' message "
                             "in its first 4 kB)")
    try:
        import cfgrib  # noqa: F401
    except ImportError:
        raise InputError("wind.format", "grib", "needs the optional package cfgrib with "
                         "eccodes (pip install 'airdrop[grib]')") from None
    import xarray as xr

    fields, orog, near_ground = _open_grib_fields(path, type_of_level,
                                                  options.get("ground_elevation_m"))
    u, v = fields["u"], fields["v"]
    lev = _grib_level_dim(path, fields, type_of_level)
    parts = [u, v] + [fields[r] for r in ("height", "w") if fields[r] is not None]
    ds = xr.merge([p.to_dataset() for p in parts], join="left", compat="override")
    if orog is not None:
        ds["orog"] = _bare(orog)
    surface_wind = (lev is not None and fields["height"] is not None
                    and all(f is not None for f in near_ground)
                    and (orog is not None or options.get("ground_elevation_m") is not None))
    if surface_wind:
        ds = _with_10m_winds(ds, lev, fields["height"].name, *near_ground,
                             options.get("ground_elevation_m"))
    relative = int(u.attrs.get("GRIB_uvRelativeToGrid", 0)) == 1
    alpha = None
    if relative:
        alpha = grib_rotation(u.attrs, ds["latitude"].values, ds["longitude"].values, path.name)
        a = xr.DataArray(alpha, dims=ds["latitude"].dims)
        ue, vn = earth_relative(ds["u"], ds["v"], a)
        ds["u"], ds["v"] = ue.assign_attrs(u.attrs), vn.assign_attrs(v.attrs)
    grid = from_dataset(ds, path.name, str(path), "grib", grid_shape=_grib_shape(path),
                        **options)
    grid.source.update({"surface_wind_height_m": SURFACE_WIND_HEIGHT_M if surface_wind
                        else None})
    grid.source.update({"type_of_level": type_of_level, "grid_type":
                        str(u.attrs.get("GRIB_gridType", "")),
                        "uv_relative_to_grid": relative})
    if alpha is not None:
        grid.source["rotation_deg"] = (float(np.degrees(alpha).min()),
                                       float(np.degrees(alpha).max()))
    return grid


def _open_grib_fields(path, type_of_level, ground_elevation_m):
    """The :data:`GRIB_FIELDS` of ``path`` on ``type_of_level`` (role -> DataArray or None), the
    ground ``orog`` (None where ``ground_elevation_m`` is given or the file has none) and the
    10 m winds ``[10u, 10v]`` (each None where absent), each opened on its own by cfgrib with
    one shared index in a temporary folder and cfgrib's log kept off the terminal."""
    import tempfile

    fields = {}
    with _quiet("cfgrib"), tempfile.TemporaryDirectory(prefix="airdrop-grib-") as tmp:
        index = str(Path(tmp) / "{short_hash}.idx")   # one scan of the file, not one per field
        for role, names in GRIB_FIELDS.items():
            fields[role] = next((da for da in (_open_field(path, type_of_level, n, index)
                                               for n in names) if da is not None), None)
        orog = (None if ground_elevation_m is not None
                else _open_field(path, "surface", "orog", index))
        near_ground = [_open_field(path, "heightAboveGround", n, index) for n in ("10u", "10v")]
    return fields, orog, near_ground


def _grib_level_dim(path, fields, type_of_level):
    """The level dimension of the GRIB winds (``type_of_level`` or None for a single level);
    :class:`InputError` where u or v is missing, u and v sit on different levels or the level
    heights do not cover every wind level."""
    u, v = fields["u"], fields["v"]
    if u is None or v is None:
        held = _wind_level_types(path)
        raise InputError(f"{path.name}: u/v", f"typeOfLevel {type_of_level}",
                         f"the file holds no {'u' if u is None else 'v'} wind on that level "
                         "type (option type_of_level; its u/v level types: "
                         f"{', '.join(held) if held else 'none'})")
    lev = next((d for d in u.dims if d == type_of_level), None)
    if lev is not None:
        lu, lv = u[lev].values, v[lev].values
        if lu.shape != lv.shape or not np.array_equal(np.sort(lu), np.sort(lv)):
            raise InputError(f"{path.name}: u/v levels", f"u on {_levels(lu)}, v on "
                             f"{_levels(lv)}", "u and v must sit on the same levels")
    if lev is not None and fields["height"] is not None:
        missing = np.setdiff1d(u[lev].values, fields["height"][lev].values)
        if missing.size:
            raise InputError(f"{path.name}: {fields['height'].name} levels", _levels(missing),
                             f"the level heights must cover every wind level ({type_of_level})")
    return lev


def _with_10m_winds(ds, lev, height_name, u10, v10, ground_elevation_m):
    """``ds`` with the 10 m winds (``10u``, ``10v``) as one more level, 10 m above the ground
    (``orog``), as WPS's surface level is used for met_em: pressure levels alone leave the
    lowest few hundred metres above high ground without wind.  Its level coordinate is NaN."""
    import xarray as xr

    ground = (ds["orog"] if ground_elevation_m is None
              else xr.full_like(u10, float(ground_elevation_m)))
    height = ds[height_name]
    scale = G0 if "m2" in str(height.attrs.get("units", "")) else 1.0
    extra = xr.Dataset({"u": _bare(u10), "v": _bare(v10),
                        height_name: (_bare(ground) + SURFACE_WIND_HEIGHT_M) * scale})
    extra = extra.expand_dims({lev: [np.nan]})
    keep = ["u", "v", height_name] + [n for n in ("wz",) if n in ds.data_vars]
    if "wz" in ds.data_vars:
        extra["wz"] = xr.zeros_like(extra["u"])
    merged = xr.concat([ds[keep], extra[keep]], dim=lev, coords="minimal", compat="override",
                       join="override")
    for name in keep:
        merged[name].attrs = ds[name].attrs
    for name in ds.data_vars:
        if name not in keep:
            merged[name] = ds[name]
    return merged


def _bare(da):
    """``da`` without its scalar GRIB coordinates (step, level, time...) but lat/lon."""
    return da.drop_vars([c for c in da.coords if c not in da.dims
                         and c not in ("latitude", "longitude")])


def grib_rotation(attrs, lat, lon, name) -> np.ndarray:
    """Convergence angle [rad] of a GRIB grid whose u/v are grid-relative (cfgrib attributes).

    Lambert conformal and polar stereographic: the cone formula
    (:func:`~airdrop.weather.projection.rotation_angle`); Mercator and regular lat/lon: 0; any
    other grid: the angle measured on its coordinates
    (:func:`~airdrop.weather.projection.grid_angle`).
    """
    kind = str(attrs.get("GRIB_gridType", ""))
    lon2 = np.asarray(lon, float)
    if kind == "lambert":
        return rotation_angle(lon2, LAMBERT, float(attrs["GRIB_Latin1InDegrees"]),
                              float(attrs["GRIB_Latin2InDegrees"]),
                              float(attrs["GRIB_LoVInDegrees"]))
    if kind == "polar_stereographic":
        lad = float(attrs.get("GRIB_LaDInDegrees", 60.0))
        return rotation_angle(lon2, POLAR, lad, lad, float(attrs["GRIB_LoVInDegrees"]))
    if kind in ("mercator", "regular_ll", "regular_gg"):
        return np.zeros_like(lon2)
    if np.ndim(lat) == 2:
        return grid_angle(lat, lon2)
    raise InputError(f"{name}: u/v", f"grid-relative on a {kind} grid",
                     "can be rotated only on Lambert, polar stereographic, Mercator or 2-D "
                     "latitude/longitude grids")


def _open_field(path, type_of_level, short_name, indexpath=""):
    """One GRIB field as a DataArray (cfgrib), ``None`` where the file holds no such
    messages."""
    import xarray as xr

    try:
        ds = xr.open_dataset(path, engine="cfgrib", backend_kwargs={
            "filter_by_keys": {"typeOfLevel": type_of_level, "shortName": short_name},
            "indexpath": indexpath})
    except Exception as exc:  # cfgrib raises a variety of errors on unreadable input
        raise InputError("wind.file", str(path), "must be a readable GRIB file "
                         f"({type(exc).__name__}: {str(exc).splitlines()[0][:120]})") from None
    with ds:
        ds = ds.load()
    if len(ds.data_vars) != 1:   # none, or cfgrib merged more than the one field
        return ds[short_name] if short_name in ds.data_vars else None
    return next(iter(ds.data_vars.values()))   # cfgrib may rename it (10u -> u10)


def _wind_level_types(path) -> list:
    """The ``typeOfLevel`` values of the file's u/v messages (eccodes, every field)."""
    import eccodes

    found = set()
    eccodes.codes_grib_multi_support_on()
    try:
        with open(path, "rb") as fh:
            while (h := eccodes.codes_grib_new_from_file(fh)) is not None:
                try:
                    if eccodes.codes_get(h, "shortName") in ("u", "v"):
                        found.add(str(eccodes.codes_get(h, "typeOfLevel")))
                finally:
                    eccodes.codes_release(h)
    except eccodes.CodesInternalError:
        pass
    finally:
        eccodes.codes_grib_multi_support_off()
    return sorted(found)


def _levels(values) -> str:
    v = np.sort(np.asarray(values, float))[::-1]
    return f"{v.size} levels ({', '.join(f'{x:g}' for x in v[:6])}{', ...' if v.size > 6 else ''})"


class _quiet:
    """Keep a library's log records (cfgrib's "skipping variable" tracebacks) off the
    terminal while it runs."""

    def __init__(self, name):
        import logging

        self.log = logging.getLogger(name)

    def __enter__(self):
        self.level, self.propagate = self.log.level, self.log.propagate
        self.log.setLevel(100)
        self.log.propagate = False

    def __exit__(self, *exc):
        self.log.setLevel(self.level)
        self.log.propagate = self.propagate


def _grib_shape(path):
    """``(Nj, Ni)`` of the first GRIB message: cfgrib gives projected grids (Mercator, Lambert)
    as a flat ``values`` dimension."""
    import eccodes

    with open(path, "rb") as fh:
        h = eccodes.codes_grib_new_from_file(fh)
        if h is None:
            return None
        try:
            ni, nj = eccodes.codes_get(h, "Ni"), eccodes.codes_get(h, "Nj")
        except eccodes.KeyValueNotFoundError:
            return None
        finally:
            eccodes.codes_release(h)
    return (int(nj), int(ni)) if ni > 0 and nj > 0 else None


def from_dataset(ds, name, path, kind, *, time=None, origin=None, box_m=None,
                 resolution_m=None, altitude_step_m=100.0, top_m=None, ground_elevation_m=None,
                 out_of_bounds="error", drop_altitude_m=None, max_ground_gap_m=MAX_GROUND_GAP_M,
                 grid_shape=None):
    """Grid an xarray Dataset holding CF u/v (the common part of :func:`read_cf` and
    :func:`read_grib`).  ``grid_shape`` ``(nj, ni)`` reshapes a flat point dimension (cfgrib's
    ``values`` for projected grids) into the model grid."""
    ds, u, v, lat, lon, w = _cf_winds(ds, name)
    horiz = tuple(dict.fromkeys(lat.dims + lon.dims))
    at_time, when = _time_slicer(ds, u, time)
    u, v, w = at_time(u), at_time(v), at_time(w)
    vdims = [d for d in u.dims if d not in horiz]
    if len(vdims) != 1:
        raise InputError(f"{name}: eastward_wind dims", list(u.dims),
                         "must be (level, latitude, longitude) plus an optional time")
    vdim = vdims[0]
    order = (vdim,) + horiz
    height_msl, height_agl = _heights(ds, at_time, vdim, order, name)
    ground = np.zeros(tuple(ds.sizes[d] for d in horiz))
    if height_agl is None:
        ground = _ground(ds, at_time, horiz, name, ground_elevation_m)
        height_agl = height_msl - ground[None]
    below = height_agl < 0.0
    height_agl = np.where(height_agl >= 0.0, height_agl, np.nan)  # only levels above ground
    U = u.transpose(*order).values.astype(float)
    V = v.transpose(*order).values.astype(float)
    Wv = np.zeros_like(U) if w is None else w.transpose(*order).values.astype(float)
    LAT, LON, U, V, Wv, height_agl, below, ground = _horizontal_grid(
        lat, lon, horiz, grid_shape, name, U, V, Wv, height_agl, below, ground)
    LON = (LON + 180.0) % 360.0 - 180.0
    x, y, origin, box_m = local_grid(LAT, LON, origin, box_m)
    if resolution_m is None:
        resolution_m = float(np.median(np.abs(np.diff(x, axis=0))))
    nz = U.shape[0]
    wind = np.stack([V, U, Wv], axis=-1).reshape(nz, -1, 3).transpose(1, 0, 2)
    qc = QCReport(name, "AGL")
    height = screen_columns(qc, height_agl.reshape(nz, -1).T, wind,
                            below_ground=below.reshape(nz, -1).T)
    grid = columns_to_grid(name, x, y, height, wind,
                           box=box_m, resolution_m=float(resolution_m),
                           altitude_step_m=float(altitude_step_m), top_m=top_m,
                           out_of_bounds=out_of_bounds, drop_altitude_m=drop_altitude_m,
                           max_ground_gap_m=max_ground_gap_m)
    grid.qc = qc
    grid.source = {"kind": kind, "path": path, "time": when, "origin": tuple(origin),
                   "altitude_reference": "AGL",
                   "ground_elevation_m": float(np.ravel(ground)[np.argmin(x.ravel() ** 2
                                                                          + y.ravel() ** 2)]),
                   "box_m": tuple(float(b) for b in box_m), "levels": int(nz),
                   "level_dim": vdim}
    return grid


def _cf_winds(ds, name):
    """``ds`` sorted to ascending latitude and longitude (regular grids) and its CF winds
    ``u``, ``v``, ``latitude``, ``longitude`` and ``upward_air_velocity`` (None where absent or
    in Pa s-1, omega); :class:`InputError` where u/v or latitude/longitude are missing."""
    u, v = find(ds, "eastward_wind"), find(ds, "northward_wind")
    if u is None or v is None:
        raise InputError(f"{name}: variables", sorted(map(str, ds.data_vars))[:12],
                         "must include eastward_wind and northward_wind (standard_name) or "
                         "u and v")
    lat, lon = find(ds, "latitude"), find(ds, "longitude")
    if lat is None or lon is None:
        raise InputError(f"{name}: coordinates", sorted(map(str, ds.coords))[:12],
                         "must include latitude and longitude")
    # order: ascending latitude and longitude for regular grids
    if lat.ndim == 1 and lat.dims[0] in ds.dims:
        ds = ds.sortby(lat.dims[0])
    if lon.ndim == 1 and lon.dims[0] in ds.dims:
        ds = ds.sortby(lon.dims[0])
    u, v = find(ds, "eastward_wind"), find(ds, "northward_wind")
    lat, lon = find(ds, "latitude"), find(ds, "longitude")
    w = find(ds, "upward_air_velocity")
    if w is not None and "Pa" in str(w.attrs.get("units", "")):
        w = None   # omega (pressure tendency), not a vertical wind: taken as zero
    return ds, u, v, lat, lon, w


def _time_slicer(ds, u, time):
    """``(at_time, when)``: a function that takes a variable at the requested ``time``
    (linear between the two nearest steps of ``u``'s time dimension; variables without it
    unchanged, None stays None) and the chosen time as text (or the dataset's scalar
    ``valid_time``/``time``; None where neither is known)."""
    time_dim = next((d for d in u.dims if d in ("time", "valid_time", "Time", "t")), None)
    when = None
    sel = {}
    if time_dim is not None:
        times = ds[time_dim].values if time_dim in ds.coords else np.arange(ds.sizes[time_dim])
        (i0, i1), f = select_time(times, time) if np.issubdtype(times.dtype, np.datetime64) \
            else (select_time(np.arange(len(times)), time if time is not None else 0))
        sel = {"i0": i0, "i1": i1, "f": f, "dim": time_dim}
        t = times[i0] + (times[i1] - times[i0]) * f if f else times[i0]
        when = str(t)

    def at_time(var):
        if var is None:
            return None
        if sel and sel["dim"] in var.dims:
            a = var.isel({sel["dim"]: sel["i0"]}).values.astype(float)
            if sel["f"]:
                a = (1 - sel["f"]) * a + sel["f"] * var.isel({sel["dim"]: sel["i1"]}).values
            return var.isel({sel["dim"]: 0}, drop=True).copy(data=a)
        return var

    if when is None:
        for c in ("valid_time", "time"):
            if c in ds.coords and ds[c].ndim == 0 and np.issubdtype(ds[c].dtype, np.datetime64):
                when = str(np.datetime64(ds[c].values, "s"))
                break
    return at_time, when


def _horizontal_grid(lat, lon, horiz, grid_shape, name, U, V, Wv, height_agl, below, ground):
    """Latitude and longitude on the model grid [deg] and the level arrays on it: a flat point
    dimension (a projected grid stored flat) is reshaped to ``grid_shape``, 1-D axes are
    meshed, 2-D grids kept; :class:`InputError` for a flat grid of unknown shape."""
    flat = lat.ndim == 1 and lat.dims == lon.dims
    if flat:  # one point dimension: a projected grid stored flat
        npts = lat.size
        if grid_shape is None or grid_shape[0] * grid_shape[1] != npts:
            raise InputError(f"{name}: grid", f"{npts} points without a grid shape",
                             "latitude and longitude must be 1-D axes or 2-D grids")
        LAT, LON = lat.values.reshape(grid_shape), lon.values.reshape(grid_shape)
        U, V, Wv = (a.reshape((nz_flat := a.shape[0],) + tuple(grid_shape)) for a in (U, V, Wv))
        height_agl = height_agl.reshape((nz_flat,) + tuple(grid_shape))
        below = below.reshape((nz_flat,) + tuple(grid_shape))
        ground = ground.reshape(grid_shape)
    elif lat.ndim == 1:
        LAT, LON = np.meshgrid(lat.values, lon.values, indexing="ij")
    else:
        LAT, LON = lat.transpose(*horiz).values, lon.transpose(*horiz).values
    return LAT, LON, U, V, Wv, height_agl, below, ground


def _heights(ds, at_time, vdim, order, name):
    gh = at_time(find(ds, "geopotential_height"))
    if gh is not None and vdim in gh.dims:
        return gh.transpose(*order).values.astype(float), None
    gp = at_time(find(ds, "geopotential"))
    if gp is not None and vdim in gp.dims:
        return gp.transpose(*order).values.astype(float) / G0, None
    coord = ds[vdim] if vdim in ds.variables else None
    if coord is not None and (coord.attrs.get("standard_name") == "height" or (
            coord.attrs.get("positive") == "up" and str(coord.attrs.get("units")) == "m")):
        shape = tuple(ds.sizes[d] for d in order)
        return None, np.broadcast_to(coord.values.astype(float)[:, None, None], shape).copy()
    raise InputError(f"{name}: level heights", vdim, "need geopotential_height, geopotential "
                     "(standard_name) or a vertical coordinate with standard_name = height")


def _ground(ds, at_time, horiz, name, ground_elevation_m):
    if ground_elevation_m is not None:
        return np.full(tuple(ds.sizes[d] for d in horiz), float(ground_elevation_m))
    sa = at_time(find(ds, "surface_altitude"))
    if sa is not None:
        return sa.transpose(*horiz).values.astype(float)
    sg = at_time(find(ds, "surface_geopotential"))
    if sg is not None:
        return sg.transpose(*horiz).values.astype(float) / G0
    raise InputError(f"{name}: ground", "no surface_altitude", "heights are above sea level: "
                     "the file needs surface_altitude or surface_geopotential, or pass "
                     "ground_elevation_m")
