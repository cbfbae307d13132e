"""Real weather data in: readers that all end as a :class:`~airdrop.wind.WindField`.

========================  ==========================================  ==========================
kind                      file                                        result
========================  ==========================================  ==========================
``dropsonde``             ASPEN-processed dropsonde netCDF            profile + drift ``track``
``dfile``                 raw AVAPS D-file (text)                     profile + drift ``track``
``wyoming``               University of Wyoming sounding text         profile
``spc``                   SPC/SHARPpy ``%RAW%`` sounding text         profile
``igra2``                 NOAA IGRA2 station file (picks one sounding) profile
``csv``                   airdrop's profile CSV                       profile
``wrfout``                WRF output netCDF                           3D grid
``met_em``                WPS metgrid netCDF (pressure levels)        3D grid
``cf``                    CF netCDF u/v (GFS/ERA5-style)              3D grid
``grib``                  GRIB u/v through cfgrib (optional)          3D grid
``grid``                  airdrop's grid netCDF (x_m, y_m, altitude)  3D grid
========================  ==========================================  ==========================

:func:`read_wind` picks the reader from the file's content (``kind="auto"``).  Conventions
(frame x north, y east, altitude above ground; "from" directions; rotation; gridding) are in
``docs/weather.md``.
"""

from __future__ import annotations

import inspect
import logging
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..wind import GridWind, WindField
from .cf import read_cf, read_grib
from .checks import existing_file
from .dropsonde import is_dfile, read_aspen_netcdf, read_dfile
from .igra2 import is_igra2, read_igra2
from .metgrid import is_met_em, read_met_em
from .profiles import MeasuredProfile, profile_from_samples
from .spc import is_spc, read_spc
from .wrf import is_wrfout, read_wrfout
from .wyoming import is_wyoming, read_wyoming

__all__ = ["KINDS", "MeasuredProfile", "detect_kind", "read_aspen_netcdf", "read_cf",
           "read_dfile", "read_grib", "read_igra2", "read_met_em", "read_spc", "read_wind",
           "read_wrfout", "read_wyoming"]


def _read_csv(path, *, out_of_bounds="error", drop_altitude_m=None, max_ground_gap_m=100.0):
    from ..wind import read_profile_columns

    h, n, e, up = read_profile_columns(path)
    source = {"kind": "csv", "path": str(path), "altitude_reference": "AGL",
              "ground_elevation_m": None, "ground_elevation_source": "unknown (AGL file)"}
    return profile_from_samples(Path(path).name, h, n, e, up, source=source,
                                out_of_bounds=out_of_bounds, drop_altitude_m=drop_altitude_m,
                                max_ground_gap_m=max_ground_gap_m, listed_levels=True)


def _read_grid(path, *, out_of_bounds="error", drop_altitude_m=None, max_ground_gap_m=100.0):
    from .checks import altitude_reach

    g = GridWind.open_netcdf(path, out_of_bounds)
    altitude_reach(Path(path).name, float(g.altitude_m[0]), float(g.altitude_m[-1]),
                   drop_altitude_m, max_ground_gap_m)
    g.source = {"kind": "grid", "path": str(path), "altitude_reference": "AGL",
                "ground_elevation_m": None, "ground_elevation_source": "unknown (AGL file)"}
    return g


KINDS = {"dropsonde": read_aspen_netcdf, "dfile": read_dfile, "wyoming": read_wyoming,
         "spc": read_spc, "igra2": read_igra2,
         "csv": _read_csv, "wrfout": read_wrfout, "met_em": read_met_em, "cf": read_cf,
         "grib": read_grib, "grid": _read_grid}


def detect_kind(path) -> str:
    """The reader kind for a file, from its content (not its name)."""
    path = existing_file(path, "wind data")
    with open(path, "rb") as fh:
        head = fh.read(8)
    if head.startswith(b"GRIB"):
        return "grib"
    if head[:3] == b"CDF" or head[:4] == b"\x89HDF":
        import netCDF4

        try:
            with netCDF4.Dataset(path) as ds:
                names = set(ds.variables)
                attrs = {a: ds.getncattr(a) for a in ds.ncattrs()}
        except OSError:
            raise InputError("wind.file", str(path), "must be a readable netCDF file") from None
        if is_wrfout(names, attrs):
            return "wrfout"
        if is_met_em(names, attrs):
            return "met_em"
        if {"u_wind", "v_wind"} <= names:
            return "dropsonde"
        if {"north_ms", "east_ms", "x_m", "y_m", "altitude_m"} <= names:
            return "grid"
        return "cf"
    if is_dfile(path):
        return "dfile"
    if is_wyoming(path):
        return "wyoming"
    if is_spc(path):
        return "spc"
    if is_igra2(path):
        return "igra2"
    with open(path, "rb") as fh:
        text = fh.read(4096).decode("utf-8", "replace")
    if "altitude_m" in text:
        return "csv"
    raise InputError("wind.file", str(path), "is not a wind file airdrop can read (dropsonde "
                     "netCDF or D-file, Wyoming, SPC/SHARPpy or IGRA2 sounding, profile CSV, "
                     "wrfout, met_em, CF netCDF, GRIB)")


def read_wind(path, kind: str = "auto", *, qc: str = "repair", vertical: bool | None = None,
              **options) -> WindField:
    """Read any supported wind file as a :class:`~airdrop.wind.WindField`, quality-controlled.

    Parameters
    ----------
    path : path-like
        The file.
    kind : str
        ``"auto"`` (sniff the content) or one of :data:`KINDS`.
    qc : {"repair", "strict"}
        What to do with data the reader had to repair (see :mod:`airdrop.quality`): keep the
        repaired data and log a one-line warning on the ``airdrop.weather`` logger
        (``"repair"``), or refuse it (``"strict"``).  Either way the field's ``qc`` attribute
        holds the :class:`~airdrop.quality.QCReport`; a reader that reports none is taken as
        clean.
    vertical : bool, optional
        Fly the file's vertical wind (``True``) or not (``False``: the field's vertical
        component is set to zero); ``None`` keeps each reader's default (grids: their vertical
        wind; ASPEN dropsonde netCDF: off, see :func:`read_aspen_netcdf`; D-files, soundings
        and CSVs without one: none).
    **options
        Passed to the reader; options set to ``None`` are ignored, options the reader does not
        take are an error.  Common ones: ``drop_altitude_m`` (the data must reach it [m]),
        ``max_ground_gap_m`` (largest height of the lowest level [m], default 100),
        ``out_of_bounds``; for grids ``time``, ``origin`` (lat, lon), ``box_m``,
        ``resolution_m``, ``altitude_step_m``, ``top_m``.

    Returns
    -------
    WindField
        With ``qc`` (:class:`~airdrop.quality.QCReport`) and ``source`` (``kind``, ``path``,
        ``altitude_reference``: the file's heights, ``"MSL"`` or ``"AGL"``;
        ``ground_elevation_m``: the ground above sea level [m], ``None`` where unknown;
        ``ground_elevation_source``: how it was found).  The field's own altitudes are above
        the ground, except for a wrfout or met_em read with ``datum_m``: then they are above
        that datum (``altitude_reference = "datum"``, ``datum_elevation_m``).

    Raises
    ------
    InputError
        One line naming the file, the value and what is allowed.
    """
    from ..quality import QC_MODES, QCReport

    if qc not in QC_MODES:
        raise InputError("wind.qc", qc, f"must be one of {', '.join(QC_MODES)}")
    if kind == "auto":
        kind = detect_kind(path)
    if kind not in KINDS:
        raise InputError("wind.format", kind, f"must be 'auto' or one of {', '.join(KINDS)}")
    reader = KINDS[kind]
    allowed = [p for p in inspect.signature(reader).parameters if p != "path"]
    given = {k: v for k, v in options.items() if v is not None}
    extra = sorted(set(given) - set(allowed))
    if extra and kind != "grib":
        raise InputError(f"wind option {extra[0]!r}", given[extra[0]],
                         f"does not apply to a {kind} file (allowed: {', '.join(allowed)})")
    if vertical and "vertical" in allowed:
        given["vertical"] = True
    field = reader(path, **given)
    if vertical is False and np.any(field.velocity_ms[..., 2] != 0.0):
        field.velocity_ms[..., 2] = 0.0
        field._pack = None
        getattr(field, "source", {})["vertical_wind"] = False
    report = getattr(field, "qc", None)
    if report is None:  # a reader that reports nothing found nothing to repair
        report = field.qc = QCReport(Path(path).name, "AGL")
    report.enforce(qc)
    if not report.clean:
        _log.warning("%s: %s", report.source, report.verdict())
    return field


_log = logging.getLogger("airdrop.weather")
