"""Errors as the page shows them: the control that caused it and one line in the page's words.

Every error the studio answers is ``{"detail": "<one line>", "field": "<scenario path or
request part>"}``.  ``field`` is the scenario path (``transition.altitude_m``,
``costmap.exclusions[0].polygon``, ``wind.file``) or the request part (``save.path``,
``Host``), so the page can put the message next to the control; ``detail`` names the control
by its label on the page (:data:`FIELD_LABELS`), never by its TOML key, and holds no absolute
server path (:func:`strip_paths`) and no line of a file the request named
(:func:`redact_contents`).
"""

from __future__ import annotations

import re
from pathlib import Path

from ..errors import InputError

#: Page labels of scenario fields and request parts (the rest are spelled out from the key).
FIELD_LABELS = {
    "name": "Scenario name", "description": "Description",
    "release.altitude_m": "Release altitude", "release.x_m": "Release point north",
    "release.y_m": "Release point east", "transition.altitude_m": "Transition altitude",
    "transition.sensor_rate_hz": "Sensor rate",
    "wind": "Wind", "wind.kind": "Wind source", "wind.file": "Wind file",
    "wind.velocity_ms": "Wind (towards north, east)", "wind.time": "Wind time",
    "wind.format": "Wind file format", "wind.origin": "Wind grid origin",
    "montecarlo.runs": "Runs per policy", "montecarlo.seed": "Seed",
    "montecarlo.policies": "Policies", "montecarlo.release_area_m": "Release area",
    "montecarlo.workers": "Worker processes",
    "planner.samples": "Planner samples N", "planner.bins": "Planner bins",
    "planner.z_min_m": "Lowest transition altitude", "planner.z_max_m": "Highest transition "
    "altitude", "planner.resolution_m": "Slice spacing",
    "onboard.slices": "Slices file", "vehicle.mass_kg": "Vehicle mass",
    "site": "Site", "site.latitude_deg": "Site latitude", "site.longitude_deg": "Site longitude",
    "costmap": "Cost map", "costmap.map": "Map", "costmap.mode": "Mode",
    "costmap.shape": "Grid", "costmap.origin": "Map origin", "costmap.extent": "Grid extent",
    "costmap.roads.region": "Road-network region", "costmap.roads.impact_point": "Impact point",
    "costmap.roads.highways": "Roads counted", "costmap.roads.alpha": "α",
    "costmap.roads.beta": "β", "costmap.roads.gamma": "γ", "costmap.roads.delta": "δ",
    "costmap.levels": "Zone levels", "costmap.zones": "Zones", "costmap.exclusions":
    "Exclusion zones", "costmap.constant": "Constant-probability zones",
    "save.path": "Save path", "load.path": "Load path", "map upload": "Map file",
    "map upload name": "Map file name", "wind upload": "Wind file",
    "wind upload name": "Wind file name", "run": "Run", "body": "Request",
}

#: Cross-field checks whose library text names TOML keys: (field, pattern) -> page sentence.
SENTENCES = (
    ("transition.altitude_m", r"transition\.altitude_m .*release\.altitude_m",
     "Transition altitude must be below the release altitude"),
    ("release.altitude_m", r"planner\.z_max_m \+ z_inf \((\d+) m\)",
     "Release altitude must be above the highest transition altitude plus the canopy's "
     "inflation distance ({0} m)"),
    ("planner.z_min_m", r"planner\.z_min_m .*< ",
     "Lowest transition altitude must be below the highest transition altitude"),
    ("costmap", r"needs a \[costmap\] section|a \[costmap\] table is needed",
     "Draw zones or pick a road network first: the run needs a cost map"),
)

_UNITS = (("_deg", " [deg]"), ("_ms", " [m/s]"), ("_kg", " [kg]"), ("_hz", " [Hz]"),
          ("_m", " [m]"), ("_s", " [s]"))
_PATH_RE = re.compile(r"(?<![\w.:/-])(?:[A-Za-z]:)?[/\\](?:[^\s'\"(),;:\[\]{}]+[/\\])*"
                      r"[^\s'\"(),;:\[\]{}]*")
_KEY_RE = re.compile(r"^([a-z_]+(?:\.[a-z_0-9]+|\[\d+\])*) = ")


def base_field(field: str) -> str:
    """``field`` without the ``source:`` prefix of :func:`airdrop.scenario.parse_scenario`."""
    field = str(field or "")
    for prefix in ("scenario: ", "scenario:"):
        if field.startswith(prefix):
            field = field[len(prefix):]
    field = re.sub(r"\.(\d+)(?=\.|$)", r"[\1]", field.strip())  # pydantic's .0 -> [0]
    return field or "scenario"


def label(field: str) -> str:
    """The page's name of a field: :data:`FIELD_LABELS`, else the key spelled out."""
    plain = re.sub(r"\[\d+\]", "", field)
    parts = plain.split(".")
    for n in range(len(parts), 0, -1):  # the longest labelled prefix
        head = ".".join(parts[:n])
        if head in FIELD_LABELS:
            rest = parts[n:]
            out = FIELD_LABELS[head]
            if rest:
                out += ": " + " ".join(_spell(p) for p in rest)
            idx = re.findall(r"\[(\d+)\]", field)
            return out + (f" (number {int(idx[0]) + 1})" if idx else "")
    return " ".join(_spell(p) for p in parts).capitalize() or "Scenario"


def _spell(key: str) -> str:
    for suffix, unit in _UNITS:
        if key.endswith(suffix) and len(key) > len(suffix):
            return key[: -len(suffix)].replace("_", " ") + unit
    return key.replace("_", " ")


def strip_paths(text: str, roots=()) -> str:
    """``text`` with ``roots`` (folders, e.g. the working folder) cut to relative names and any
    other absolute path reduced to its last part."""
    for root in sorted((str(r) for r in roots if r), key=len, reverse=True):
        for sep in ("/", "\\"):
            text = text.replace(root.rstrip("/\\") + sep, "")
        text = text.replace(root, ".")
    return _PATH_RE.sub(lambda m: Path(m.group(0).replace("\\", "/")).name or "…", text)


def _paths(files):
    return [f[1] if isinstance(f, tuple) else f for f in files]


def redact_contents(text: str, files=()) -> str:
    """``text`` without any line of the given files (first 64 kB each) or any of their
    comma/space separated fields of 8 characters or more."""
    pieces = set()
    for f in _paths(files):
        try:
            with open(f, "rb") as fh:
                head = fh.read(65536).decode("utf-8", "replace")
        except OSError:
            continue
        for line in head.splitlines():
            line = line.strip()
            if len(line) >= 4:
                pieces.add(line)
            pieces.update(p for p in re.split(r"[,;\s]+", line) if len(p) >= 8)
    for p in sorted(pieces, key=len, reverse=True):
        if p in text:
            text = text.replace(p, "[file contents]")
    return text


def _words(allowed: str) -> str:
    text = re.sub(r"^Input should be ", "must be ", allowed.strip())
    text = text.replace("Input should be", "must be")
    # TOML keys in the explanation become page labels
    return re.sub(r"\b([a-z_]+\.[a-z_]+(?:\.[a-z_]+)*)\b",
                  lambda m: label(m.group(1)).lower() if m.group(1) in FIELD_LABELS
                  or m.group(1).split(".")[0] in ("release", "transition", "planner",
                                                    "montecarlo", "wind", "costmap")
                  else m.group(1), text)


class PageError(InputError):
    """An error whose text is already written for the page (one line, no TOML keys)."""


def page_error(exc: Exception, *, roots=(), files=()) -> dict:
    """``{"detail", "field"}`` for an error, in the page's words.

    Parameters
    ----------
    exc : Exception
        Usually an :class:`~airdrop.errors.InputError`; anything else becomes a generic line
        with the exception's type (its text may hold server details).
    roots : sequence of path-like
        Folders whose absolute names are cut from the text (the working folder).
    files : sequence of path-like or of (field, path)
        Files the request named: none of their lines appears in the answer; an error whose
        field starts with one's file name is put on that file's scenario field.
    """
    if not isinstance(exc, InputError):
        return {"detail": f"The run failed inside airdrop ({type(exc).__name__}); the server's "
                          "log has the details", "field": "run"}
    field, allowed = base_field(exc.field), str(exc.allowed)
    for f in files:  # a reader names the file ("x.csv: columns"): the control is its field
        if isinstance(f, tuple) and re.match(re.escape(Path(f[1]).name) + r"(\b|$)", field):
            field = f[0]
            break
    if isinstance(exc, PageError):
        detail = str(exc)
    else:
        m = _KEY_RE.match(allowed)  # a cross-field check: its text names its field first
        if m:
            field = m.group(1)
            if base_field(exc.field) == "costmap" and not field.startswith("costmap"):
                field = "costmap." + field
            allowed = allowed.split("is not allowed:", 1)[-1]
        detail = None
        for f, pattern, sentence in SENTENCES:
            hit = re.search(pattern, str(exc))
            if hit and (field.startswith(f) or f == "costmap"):
                detail, field = sentence.format(*hit.groups()), f
                break
        if detail is None:
            words = _words(allowed.split("is not allowed:", 1)[-1])
            value = exc.value
            shown = ""
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                shown = f" (got {value:g})"
            if words.startswith("must "):
                detail = f"{label(field)} {words}{shown}"
            else:
                detail = f"{label(field)}: {words}{shown}"
    detail = redact_contents(strip_paths(detail, roots), files)
    return {"detail": " ".join(detail.split()), "field": field}
