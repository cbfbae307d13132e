"""Wind files the page can fly: the bundled ones and uploads kept in ``<workdir>/winds/``.

An upload is read with :func:`airdrop.weather.read_wind` (any kind it knows, sniffed from the
content) before it is kept; what the page shows of it is :func:`airdrop.weather.summary.
describe`'s rows, the reader's QC report (``field.qc``, where the reader makes one) and a plot
(:func:`airdrop.weather.summary.plot_wind`).  A scenario names an upload as ``[wind] kind =
"file", file = "winds/NAME"`` and a bundled file as ``file = "bundled:NAME"``.
"""

from __future__ import annotations

import re
import threading
from importlib import resources
from pathlib import Path

from ..errors import InputError
from .messages import PageError, strip_paths
from .paths import PathOutsideWorkdir, confined, relative_name

#: Wind files shipped with airdrop that the page offers: file name -> (scenario kind, label).
BUNDLED_WINDS = {
    "p3_dropsonde_20200117.csv": ("profile", "P-3 dropsonde profile, 17 Jan 2020 (CSV)"),
    "D20200117_143249QC.nc": ("file", "Dropsonde D20200117_143249, ASPEN QC netCDF "
                              "(pydropsonde test data)"),
    "mercator_sample_wrfout.nc": ("file", "WRF output sample, Mercator grid (xwrf-data)"),
}
BUNDLED_PREFIX = "bundled:"
WIND_FOLDER = "winds"
#: Reader kinds of gridded data (the only ones that take a ``time``).
GRIDDED_KINDS = ("wrfout", "met_em", "cf", "grib")
_LOCK = threading.RLock()  # the readers' netCDF and caches are not thread-safe


def bundled_path(name: str) -> Path:
    """The packaged file behind ``bundled:NAME`` (only the names of :data:`BUNDLED_WINDS`)."""
    base = name[len(BUNDLED_PREFIX):] if name.startswith(BUNDLED_PREFIX) else name
    if base not in BUNDLED_WINDS:
        raise PathOutsideWorkdir("wind.file", name, "must be a bundled wind ("
                                 + ", ".join(BUNDLED_PREFIX + k for k in BUNDLED_WINDS)
                                 + ") or a file in the working folder")
    return Path(str(resources.files("airdrop") / "data" / base))


def safe_wind_name(name, what: str = "wind") -> str:
    """The base name of an uploaded wind (or ``what``) file, reduced to ``[A-Za-z0-9._-]``."""
    base = re.split(r"[\\/]", str(name or ""))[-1]
    clean = re.sub(r"[^A-Za-z0-9._-]", "_", base).lstrip(".")
    if not clean or clean.lower().endswith((".toml", ".py", ".sh")):
        raise PageError(f"{what} upload name", name, "a plain file name",
                        message=f"{what.capitalize()} file name must be a plain file name "
                        "(letters, digits, '.', '_', '-')")
    return clean


def wind_path(workdir: Path, name: str) -> Path:
    """The file a scenario's ``wind.file`` names, confined to the working folder."""
    if isinstance(name, str) and name.startswith(BUNDLED_PREFIX):
        return bundled_path(name)
    return confined(workdir, name, suffixes=("",), field="wind.file")


def read(path: Path, *, time=None):
    """Read a wind file: ``(reader kind, WindField)``, the kind sniffed from the content
    (one of :data:`airdrop.weather.KINDS`)."""
    from ..weather import detect_kind, read_wind

    with _LOCK:
        kind = detect_kind(path)
        return kind, read_wind(path, kind, time=time if kind in GRIDDED_KINDS else None)


def describe_wind(kind: str, field, ref: str, workdir: Path) -> dict:
    """What ``POST /api/wind`` answers for a wind field read by reader ``kind``."""
    from ..weather.summary import describe

    rows = []
    for quantity, value in describe(field):
        if quantity == "path":
            value = ref  # never the server's path
        rows.append([quantity, strip_paths(str(value), (workdir,))])
    qc = getattr(field, "qc", None)
    qc_dict = None
    if qc is not None and hasattr(qc, "to_dict"):
        qc_dict = qc.to_dict()
        qc_dict["source"] = Path(str(qc_dict.get("source", ref))).name
    return {"file": ref, "kind": kind, "gridded": kind in GRIDDED_KINDS, "summary": rows,
            "qc": qc_dict, "plot": f"/api/wind/plot?file={ref}"}


def list_winds(workdir: Path) -> dict:
    """``GET /api/winds``."""
    folder = Path(workdir) / WIND_FOLDER
    files = []
    if folder.is_dir():
        for p in sorted(folder.iterdir()):
            if p.is_file() and not p.name.startswith("."):
                try:
                    files.append(relative_name(workdir, confined(workdir, f"{WIND_FOLDER}/"
                                                                 f"{p.name}", suffixes=("",),
                                                                 field="wind.file")))
                except InputError:
                    continue  # a link leading outside is not offered
    return {"bundled": [{"file": BUNDLED_PREFIX + k, "kind": kind, "label": label}
                        for k, (kind, label) in BUNDLED_WINDS.items()],
            "files": files}


def plot_png(path: Path, target: Path, title: str, altitude_m=None) -> None:
    """Write the profile (or a grid's horizontal slice) of ``path`` as a PNG."""
    from ..weather.summary import plot_wind

    with _LOCK:
        _, field = read(path)
        plot_wind(field, target, altitude_m=altitude_m, title=title)
