"""The studio's HTTP API and page (FastAPI): :func:`create_app`.

Endpoints (JSON unless stated; bad input answers 4xx with ``{"detail": "<one line>"}`` naming the
field, the value and what is allowed):

``GET /``                     the page (HTML; its scripts and styles under ``/static/``)
``GET /api/config``           tile URL, default map, the studio's default scenario
``GET /api/map?map=REF``      a map's roads and areas as GeoJSON [lon, lat] with the OSM credit
``POST /api/map?name=FILE``   upload a map file (raw body, <= ``max_upload_bytes``), validated
``POST /api/preview``         ``[costmap]`` table -> the cost map as a base64 PNG and its bounds
``POST /api/scenario/save``   ``{"path", "scenario"}`` -> a scenario TOML in the working folder
``GET /api/scenario/load``    ``?path=`` -> the scenario as a dict
``POST /api/run``             ``{"scenario"}`` -> start plan + Monte Carlo; ``{"id"}``
``GET /api/run/{id}``         progress fraction, state, metrics and figure URLs
``GET /api/run/{id}/files/F`` a file the run wrote

Status codes: 400 bad input, 403 a path leaving the working folder, 404 unknown run or file,
409 a run still going, 413 an upload over the limit, 422 a body that is not a JSON object.
"""

from __future__ import annotations

import json
import os
import tempfile
from importlib import resources
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse
from starlette.concurrency import run_in_threadpool

from .. import io
from ..errors import InputError
from ..scenario import load_scenario, parse_scenario
from .jobs import JobBusy, JobManager
from .maps import MAP_SUFFIXES, MapStore, UploadTooLarge, safe_upload_name
from .paths import PathOutsideWorkdir, confined, relative_name
from .preview import render_preview
from .runs import default_costmap, default_scenario, run_scenario
from .scenario_files import rebase_files

#: Largest accepted map upload [bytes].
MAX_UPLOAD_BYTES = 20 * 1024 * 1024
OSM_CREDIT = "© OpenStreetMap contributors (ODbL)"
STATIC = Path(str(resources.files("airdrop") / "studio" / "static"))


def _status(exc: InputError) -> int:
    for cls, code in ((PathOutsideWorkdir, 403), (UploadTooLarge, 413), (JobBusy, 409)):
        if isinstance(exc, cls):
            return code
    return 400


def create_app(workdir: Path, *, tiles: str | None = None,
               max_upload_bytes: int = MAX_UPLOAD_BYTES, default_map: str | None = None):
    """Build the studio application.

    Parameters
    ----------
    workdir : Path
        The working folder: scenarios are saved and loaded here, uploaded maps are kept in
        ``maps/`` and runs write into ``studio-runs/<id>/``.  No path from the page leaves it.
    tiles : str, optional
        XYZ tile URL template (``https://.../{z}/{x}/{y}.png``) for a background layer; without
        it the page shows only the vector layers and works offline.
    max_upload_bytes : int
        Largest map upload [bytes] (HTTP 413 above it).
    default_map : str, optional
        Map shown first (``costmap.map`` syntax); default the bundled Kotka extract.

    Returns
    -------
    fastapi.FastAPI
    """
    from fastapi.staticfiles import StaticFiles

    from ..costmap import BUILTIN_KOTKA, DEFAULT_HIGHWAYS

    workdir = Path(workdir).resolve()
    if not workdir.is_dir():
        raise InputError("--workdir", str(workdir), "must be an existing folder")
    if tiles is not None and not all(k in tiles for k in ("{z}", "{x}", "{y}")):
        raise InputError("--tiles", tiles, "must be an XYZ URL template with {z}, {x} and {y}")
    default_map = default_map or BUILTIN_KOTKA
    maps = MapStore(workdir)
    jobs = JobManager(workdir / "studio-runs")
    app = FastAPI(title="airdrop studio", docs_url=None, redoc_url=None, openapi_url=None)
    app.state.workdir, app.state.maps, app.state.jobs = workdir, maps, jobs

    @app.exception_handler(InputError)
    async def _bad_input(request, exc: InputError):
        return JSONResponse({"detail": str(exc)}, status_code=_status(exc))

    @app.exception_handler(RequestValidationError)
    async def _bad_body(request, exc: RequestValidationError):
        err = exc.errors()[0] if exc.errors() else {"loc": ("body",), "msg": "invalid"}
        where = ".".join(str(p) for p in err.get("loc", ()))
        return JSONResponse({"detail": f"{where}: {err.get('msg', 'invalid')}"},
                            status_code=422)

    async def _json_object(request: Request, field: str) -> dict:
        try:
            data = json.loads(await request.body() or b"null")
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise InputError(field, None, f"must be a JSON object ({exc})") from None
        if not isinstance(data, dict):
            raise InputError(field, data, "must be a JSON object")
        return data

    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.get("/", include_in_schema=False)
    def page():
        return FileResponse(STATIC / "index.html", media_type="text/html")

    @app.get("/api/config")
    def config():
        sc = default_scenario(default_map, maps)
        return {"tiles": tiles, "default_map": default_map, "credit": OSM_CREDIT,
                "max_upload_bytes": max_upload_bytes, "map_suffixes": list(MAP_SUFFIXES),
                "default_scenario": sc.model_dump(mode="json", exclude_none=True),
                "default_costmap": default_costmap(default_map, maps),
                "default_highways": list(DEFAULT_HIGHWAYS)}

    @app.get("/api/map")
    def get_map(map: str | None = None):
        ref = map or default_map
        return maps.describe(ref)

    @app.post("/api/map")
    async def upload_map(request: Request, name: str = "upload.geojson"):
        fname = safe_upload_name(name)
        length = request.headers.get("content-length")
        if length is not None and length.isdigit() and int(length) > max_upload_bytes:
            raise UploadTooLarge("map upload", f"{int(length)} bytes",
                                 f"must be at most {max_upload_bytes} bytes")
        folder = workdir / "maps"
        folder.mkdir(exist_ok=True)
        with tempfile.TemporaryDirectory(prefix=".upload-", dir=folder) as tmp:
            part = Path(tmp) / fname
            size = 0
            with open(part, "wb") as f:
                async for chunk in request.stream():
                    size += len(chunk)
                    if size > max_upload_bytes:
                        raise UploadTooLarge("map upload", f"more than {max_upload_bytes} bytes",
                                             f"must be at most {max_upload_bytes} bytes")
                    f.write(chunk)
            if size == 0:
                raise InputError("map upload", fname, "must not be empty")
            await run_in_threadpool(maps.validate, part)  # InputError: nothing is kept
            target = folder / fname
            os.replace(part, target)
        ref = relative_name(workdir, target)
        maps.forget(ref)
        return maps.describe(ref)

    @app.post("/api/preview")
    async def preview(request: Request):
        data = await _json_object(request, "costmap")
        return await run_in_threadpool(render_preview, data, maps)

    @app.post("/api/scenario/save")
    async def save_scenario(request: Request):
        body = await _json_object(request, "body")
        path = confined(workdir, body.get("path"), suffixes=(".toml",))
        data = body.get("scenario")
        if not isinstance(data, dict):
            raise InputError("scenario", data, "must be a JSON object (the scenario's tables)")
        data = rebase_files(data, workdir, path.parent)
        sc = parse_scenario(data, path.name)
        io.write_text(path, sc.to_toml())
        return {"path": relative_name(workdir, path), "bytes": path.stat().st_size}

    @app.get("/api/scenario/load")
    def load(path: str = ""):
        full = confined(workdir, path, suffixes=(".toml",))
        if not full.is_file():
            raise InputError("path", path, "must name an existing scenario file in the working "
                             "folder")
        sc = load_scenario(full)
        data = rebase_files(sc.model_dump(mode="json", exclude_none=True), full.parent, workdir)
        return {"path": relative_name(workdir, full), "scenario": data}

    @app.post("/api/run")
    async def run(request: Request):
        body = await _json_object(request, "body")
        data = body.get("scenario")
        if not isinstance(data, dict):
            raise InputError("scenario", data, "must be a JSON object (the scenario's tables)")
        sc = parse_scenario(data, "scenario")
        job = jobs.start(lambda job, progress: run_scenario(sc, workdir, job.folder, maps,
                                                            progress))
        return {"id": job.id}

    @app.get("/api/run/{jid}")
    def run_state(jid: str):
        job = jobs.get(jid)
        if job is None:
            return JSONResponse({"detail": f"run = {jid!r} is not allowed: no such run"},
                                status_code=404)
        return job.report()

    @app.get("/api/run/{jid}/files/{name}")
    def run_file(jid: str, name: str):
        job = jobs.get(jid)
        if job is None or name not in job.files.values():
            return JSONResponse({"detail": f"file = {name!r} is not allowed: not written by "
                                 f"run {jid!r}"}, status_code=404)
        return FileResponse(confined(job.folder, name, suffixes=("",)))

    return app
