"""The studio's HTTP API and page (FastAPI): :func:`create_app`.

Endpoints (JSON unless stated).  Every request passes the checks of :mod:`.security` (own
``Host``; token and own ``Origin`` for state-changing requests; JSON bodies as
``application/json`` with size, depth and number limits).  Errors answer
``{"detail": "<one line in the page's words>", "field": "<scenario path or request part>"}``
(:mod:`.messages`), never a file's contents or an absolute server path.

``GET /``                       the page (HTML with the launch's token; scripts under /static/)
``GET /api/config``             tile URL, default map, the studio's default scenario
``GET /api/map?map=REF``        a map's roads and areas as GeoJSON [lon, lat] with the credit
``POST /api/map?name=FILE``     upload a map file (raw body, <= ``max_upload_bytes``)
``POST /api/preview``           ``[costmap]`` table -> the cost map as a base64 PNG and bounds
``POST /api/scenario/save``     ``{"path", "scenario", "overwrite"}`` -> a scenario TOML
``GET /api/scenario/load``      ``?path=`` -> the scenario as a dict
``GET /api/winds``              bundled winds and the uploads in ``winds/``
``POST /api/wind?name=FILE``    upload a wind file (raw body): kind, summary, QC, plot URL
``GET /api/wind/plot?file=F``   PNG of a wind file's profile (or a grid's slice)
``GET /api/terrains``           the terrain uploads in ``terrain/``
``POST /api/terrain?name=FILE`` upload a terrain file (raw body): kind, summary, [terrain] table
``POST /api/run``               ``{"scenario"}`` -> start plan + Monte Carlo; ``{"id"}``
``GET /api/runs``               this launch's and earlier runs, newest first; the running one
``GET /api/run/{id}``           progress, state, metrics, files, links
``POST /api/run/{id}/cancel``   stop a run
``GET /api/run/{id}/layers``    the finished run's map layers (GeoJSON, WGS84)
``GET /api/run/{id}/files/F``   a file the run wrote

Status codes: 400 bad input (or a foreign ``Host``), 403 a path leaving the working folder or
a request without the token / from another origin, 404 unknown run or file, 409 a run still
going or a save onto an existing file without ``overwrite``, 413 a body over the limit, 415 a
JSON endpoint called without ``Content-Type: application/json``.
"""

from __future__ import annotations

import html
import os
import tempfile
from contextlib import asynccontextmanager
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, Response
from starlette.concurrency import run_in_threadpool

from ..errors import InputError, in_range
from ..scenario import load_scenario, parse_scenario
from . import terrains as terrain_store
from . import winds as wind_store
from .jobs import JobBusy, JobManager
from .maps import MAP_SUFFIXES, MapStore, UploadTooLarge, safe_upload_name
from .messages import PageError, page_error
from .paths import PathOutsideWorkdir, confined, relative_name
from .preview import render_preview
from .runs import default_costmap, default_scenario
from .scenario_files import confine_files, rebase_files
from .security import MAX_JSON_BYTES, Guard, RequestRefused, is_json, new_token, parse_json_body

#: Largest accepted map or wind upload [bytes].
MAX_UPLOAD_BYTES = 20 * 1024 * 1024
OSM_CREDIT = "© OpenStreetMap contributors (ODbL)"
STATIC = Path(str(resources.files("airdrop") / "studio" / "static"))
TOKEN_META = '<meta name="airdrop-token" content="">'


class SaveExists(InputError):
    """A save onto an existing file without ``overwrite`` (HTTP 409)."""


class UnsupportedMedia(PageError):
    """A JSON endpoint called with another Content-Type (HTTP 415)."""


def _status(exc: InputError) -> int:
    if isinstance(exc, RequestRefused):
        return exc.status
    for cls, code in ((PathOutsideWorkdir, 403), (UploadTooLarge, 413), (JobBusy, 409),
                      (SaveExists, 409), (UnsupportedMedia, 415), (_NoSuchRun, 404)):
        if isinstance(exc, cls):
            return code
    return 400


def _write_new(path: Path, text: str, overwrite: bool) -> None:
    """Write ``text`` to ``path`` whole; without ``overwrite`` never replace an existing file
    (a hard link of the finished temporary file is created only where no file is)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        if overwrite:
            os.replace(tmp, path)
        else:
            try:
                os.link(tmp, path)
            except FileExistsError:
                raise SaveExists("save.path", path.name, "exists", message=(
                    f"{path.name} already exists: confirm to overwrite it")) from None
    finally:
        Path(tmp).unlink(missing_ok=True)


def create_app(workdir: Path, *, tiles: str | None = None,
               max_upload_bytes: int = MAX_UPLOAD_BYTES, default_map: str | None = None,
               port: int | None = None, allowed_hosts=None, token: str | None = None):
    """Build the studio application.

    Parameters
    ----------
    workdir : Path
        The working folder: scenarios are saved and loaded here, uploaded maps are kept in
        ``maps/``, uploaded winds in ``winds/``, terrains in ``terrain/``, and runs write into
        ``studio-runs/<id>/``.
        No path from the page leaves it.
    tiles : str, optional
        XYZ tile URL template (``https://.../{z}/{x}/{y}.png``) for a background layer; without
        it the page shows only the vector layers and works offline.
    max_upload_bytes : int
        Largest map, wind or terrain upload [bytes] (HTTP 413 above it).
    default_map : str, optional
        Map shown first (``costmap.map`` syntax); default the bundled Kotka extract.
    port : int, optional
        The port the studio listens on: ``Host`` must name it.  Without it, any port of
        ``127.0.0.1``, ``localhost`` or ``[::1]`` is accepted.
    allowed_hosts : sequence of str, optional
        Exact ``Host`` values to accept instead (tests; ``--host`` other than loopback).
    token : str, optional
        The token state-changing requests must carry (default: a fresh random one); the page
        finds it in ``<meta name="airdrop-token">``.  Also ``app.state.token``.

    Returns
    -------
    fastapi.FastAPI
    """
    from fastapi.staticfiles import StaticFiles

    from ..costmap import BUILTIN_KOTKA

    workdir = Path(workdir).resolve()
    if not workdir.is_dir():
        raise InputError("--workdir", str(workdir), "must be an existing folder")
    if tiles is not None and not all(k in tiles for k in ("{z}", "{x}", "{y}")):
        raise InputError("--tiles", tiles, "must be an XYZ URL template with {z}, {x} and {y}")
    default_map = default_map or BUILTIN_KOTKA
    token = token or new_token()
    guard = Guard(token, port, allowed_hosts)
    maps = MapStore(workdir)
    roots = (workdir, Path(str(resources.files("airdrop"))).resolve())
    jobs = JobManager(workdir / "studio-runs", workdir, roots)
    ctx = _Studio(workdir, roots, maps, jobs, token, tiles, default_map, max_upload_bytes)

    @asynccontextmanager
    async def lifespan(app):
        yield
        await run_in_threadpool(jobs.shutdown)

    app = FastAPI(title="airdrop studio", docs_url=None, redoc_url=None, openapi_url=None,
                  lifespan=lifespan)
    app.state.workdir, app.state.maps, app.state.jobs = workdir, maps, jobs
    app.state.token, app.state.guard = token, guard

    _guard_and_handlers(app, ctx, guard)
    app.mount("/static", StaticFiles(directory=STATIC), name="static")
    # Route order as before: page and config, maps, scenarios, winds, terrains, runs.
    _page_routes(app, ctx)
    _map_routes(app, ctx)
    _scenario_routes(app, ctx)
    _wind_routes(app, ctx)
    _terrain_routes(app, ctx)
    _run_routes(app, ctx)
    return app


class _NoSuchRun(PageError):
    """An unknown run or run file (HTTP 404)."""


@dataclass(frozen=True)
class _Studio:
    """What the route groups of one :func:`create_app` share.

    Attributes
    ----------
    workdir : Path
        The resolved working folder.
    roots : tuple of Path
        Folders whose paths an answer never shows (the working folder, the package).
    maps : MapStore
        The launch's map store.
    jobs : JobManager
        The launch's runs.
    token : str
        The token of state-changing requests (written into the page).
    tiles : str or None
        XYZ tile URL template of the background layer.
    default_map : str
        Map shown first (``costmap.map`` syntax).
    max_upload_bytes : int
        Largest map, wind or terrain upload [bytes].
    """

    workdir: Path
    roots: tuple
    maps: MapStore
    jobs: JobManager
    token: str
    tiles: str | None
    default_map: str
    max_upload_bytes: int

    def answer(self, exc: Exception, files=()) -> JSONResponse:
        """The JSON error answer to ``exc`` (:func:`.messages.page_error`) and its status."""
        body = page_error(exc, roots=self.roots, files=files)
        if isinstance(exc, SaveExists):
            body["code"] = "exists"
        return JSONResponse(body, status_code=_status(exc) if isinstance(exc, InputError)
                            else 500)

    async def upload(self, request: Request, folder: Path, fname: str, what: str, validate,
                     overwrite: bool = True):
        """Stream a raw upload into ``folder/fname`` through a temporary folder; ``validate``
        (in a thread) raises InputError to keep nothing."""
        workdir, max_upload_bytes = self.workdir, self.max_upload_bytes
        length = request.headers.get("content-length")
        if length is not None and length.isdigit() and int(length) > max_upload_bytes:
            raise UploadTooLarge(what, f"{int(length)} bytes",
                                 f"must be at most {max_upload_bytes} bytes")
        folder.mkdir(exist_ok=True)
        if folder.resolve() != (workdir / folder.name).resolve() or \
                not folder.resolve().is_relative_to(workdir):
            raise PathOutsideWorkdir(what, folder.name, "must be a folder inside the working "
                                     "folder (a symbolic link leads outside it)")
        with tempfile.TemporaryDirectory(prefix=".upload-", dir=folder) as tmp:
            part = Path(tmp) / fname
            size = 0
            with open(part, "wb") as f:
                async for chunk in request.stream():
                    size += len(chunk)
                    if size > max_upload_bytes:
                        raise UploadTooLarge(what, f"more than {max_upload_bytes} bytes",
                                             f"must be at most {max_upload_bytes} bytes")
                    f.write(chunk)
            if size == 0:
                raise InputError(what, fname, "must not be empty")
            result = await run_in_threadpool(validate, part)  # InputError: nothing is kept
            target = folder / fname
            if target.is_symlink() or (target.exists() and not target.is_file()):
                raise PathOutsideWorkdir(what, fname, "must be a plain file name in "
                                         f"{folder.name}/")
            if not overwrite and target.exists() and target.read_bytes() != part.read_bytes():
                raise SaveExists(what, fname, "exists", message=(
                    f"{folder.name}/{fname} already exists with other contents: confirm to "
                    "overwrite it"))
            os.replace(part, target)
        return target, result

    def job(self, jid: str):
        """The run ``jid``; :class:`_NoSuchRun` (HTTP 404) when there is none."""
        job = self.jobs.get(jid)
        if job is None:
            raise _NoSuchRun("run", jid, "no such run", message=f"There is no run {jid!r}")
        return job


async def _json_object(request: Request, field: str) -> dict:
    """The request's body as a JSON object (415 without the JSON Content-Type, 413 over
    :data:`.security.MAX_JSON_BYTES`, 400 when not an object)."""
    if not is_json(request.headers.get("content-type")):
        raise UnsupportedMedia("Content-Type", None, "application/json", message=(
            "Refused: this request must be sent as JSON (Content-Type: application/json)"))
    length = request.headers.get("content-length")
    if length is not None and length.isdigit() and int(length) > MAX_JSON_BYTES:
        raise UploadTooLarge(field, f"{int(length)} bytes", f"must be at most "
                             f"{MAX_JSON_BYTES} bytes")
    raw = bytearray()
    async for chunk in request.stream():
        raw += chunk
        if len(raw) > MAX_JSON_BYTES:
            raise UploadTooLarge(field, f"more than {MAX_JSON_BYTES} bytes",
                                 f"must be at most {MAX_JSON_BYTES} bytes")
    data = parse_json_body(bytes(raw), field)
    if not isinstance(data, dict):
        raise PageError(field, None, "a JSON object", message="The request must be a JSON "
                        "object")
    return data


def _scenario_of(body: dict) -> dict:
    """The ``scenario`` member of a request body (a JSON object)."""
    data = body.get("scenario")
    if not isinstance(data, dict):
        raise InputError("scenario", None, "must be a JSON object (the scenario's tables)")
    return data


def _guard_and_handlers(app: FastAPI, ctx: _Studio, guard: Guard) -> None:
    """The :mod:`.security` middleware (before every route) and the error answers."""

    @app.middleware("http")
    async def _guard(request: Request, call_next):
        try:
            guard.check(request.method, request.headers)
        except RequestRefused as exc:
            return ctx.answer(exc)
        response = await call_next(request)
        response.headers.setdefault("X-Content-Type-Options", "nosniff")
        response.headers.setdefault("Referrer-Policy", "no-referrer")
        return response

    @app.exception_handler(InputError)
    async def _bad_input(request, exc: InputError):
        return ctx.answer(exc, getattr(request.state, "files", ()))

    @app.exception_handler(RequestValidationError)
    async def _bad_body(request, exc: RequestValidationError):
        err = exc.errors()[0] if exc.errors() else {"loc": ("query",), "msg": "invalid"}
        where = ".".join(str(p) for p in err.get("loc", ()))
        return JSONResponse({"detail": f"{where}: {err.get('msg', 'invalid')}",
                             "field": where}, status_code=400)


def _page_routes(app: FastAPI, ctx: _Studio) -> None:
    """``GET /`` (the page with the token) and ``GET /api/config``."""
    from ..costmap import DEFAULT_HIGHWAYS

    @app.get("/", include_in_schema=False)
    def page():
        text = (STATIC / "index.html").read_text(encoding="utf-8")
        meta = f'<meta name="airdrop-token" content="{html.escape(ctx.token, quote=True)}">'
        if TOKEN_META in text:
            text = text.replace(TOKEN_META, meta)
        else:
            text = text.replace("<head>", "<head>\n" + meta, 1)
        return HTMLResponse(text, headers={"Cache-Control": "no-store"})

    @app.get("/api/config")
    def config():
        sc = default_scenario(ctx.default_map, ctx.maps)
        return {"tiles": ctx.tiles, "default_map": ctx.default_map, "credit": OSM_CREDIT,
                "max_upload_bytes": ctx.max_upload_bytes, "map_suffixes": list(MAP_SUFFIXES),
                "default_scenario": sc.model_dump(mode="json", exclude_none=True),
                "default_costmap": default_costmap(ctx.default_map, ctx.maps),
                "default_highways": list(DEFAULT_HIGHWAYS)}


def _map_routes(app: FastAPI, ctx: _Studio) -> None:
    """``GET``/``POST /api/map`` and ``POST /api/preview``."""
    maps = ctx.maps

    @app.get("/api/map")
    def get_map(map: str | None = None):
        ref = map or ctx.default_map
        return maps.describe(ref)

    @app.post("/api/map")
    async def upload_map(request: Request, name: str = "upload.geojson"):
        fname = safe_upload_name(name)
        target, _ = await ctx.upload(request, ctx.workdir / "maps", fname, "map upload",
                                     maps.validate)
        ref = relative_name(ctx.workdir, target)
        maps.forget(ref)
        return maps.describe(ref)

    @app.post("/api/preview")
    async def preview(request: Request):
        data = await _json_object(request, "costmap")
        return await run_in_threadpool(render_preview, data, maps)


def _scenario_routes(app: FastAPI, ctx: _Studio) -> None:
    """``POST /api/scenario/save`` and ``GET /api/scenario/load``."""
    workdir = ctx.workdir

    @app.post("/api/scenario/save")
    async def save_scenario(request: Request):
        body = await _json_object(request, "body")
        path = confined(workdir, body.get("path"), suffixes=(".toml",), field="save.path")
        overwrite = body.get("overwrite", False)
        if not isinstance(overwrite, bool):
            raise InputError("save.overwrite", overwrite, "must be true or false")
        data = _scenario_of(body)
        confine_files(data, workdir)
        data = rebase_files(data, workdir, path.parent)
        sc = parse_scenario(data, "scenario")
        await run_in_threadpool(_write_new, path, sc.to_toml(), overwrite)
        return {"path": relative_name(workdir, path), "bytes": path.stat().st_size}

    @app.get("/api/scenario/load")
    def load(path: str = ""):
        full = confined(workdir, path, suffixes=(".toml",), field="load.path")
        if not full.is_file():
            raise InputError("load.path", path, "must name an existing scenario file in the "
                             "working folder")
        sc = load_scenario(full)
        data = rebase_files(sc.model_dump(mode="json", exclude_none=True), full.parent, workdir)
        return {"path": relative_name(workdir, full), "scenario": data}


def _wind_routes(app: FastAPI, ctx: _Studio) -> None:
    """``GET /api/winds``, ``POST /api/wind`` and ``GET /api/wind/plot``."""
    workdir, roots = ctx.workdir, ctx.roots

    @app.get("/api/winds")
    def winds():
        return wind_store.list_winds(workdir)

    @app.post("/api/wind")
    async def upload_wind(request: Request, name: str = "wind", time: str | None = None,
                          overwrite: bool = False):
        fname = wind_store.safe_wind_name(name)
        ref = f"{wind_store.WIND_FOLDER}/{fname}"

        def validate(part: Path):
            try:
                kind, field = wind_store.read(part, time=time or None)
            except InputError as exc:  # answered without the file's contents or its path
                said = page_error(PageError("wind.file", None, "", message=(
                    f"{fname}: {exc.allowed}")), roots=roots + (part.parent,), files=(part,))
                raise PageError("wind.file", None, exc.allowed,
                                message=said["detail"]) from None
            return wind_store.describe_wind(kind, field, ref, workdir)

        _, answer = await ctx.upload(request, workdir / wind_store.WIND_FOLDER, fname,
                                     "wind upload", validate, overwrite=overwrite)
        return answer

    @app.get("/api/wind/plot")
    def wind_plot(file: str, altitude_m: float | None = None):
        if altitude_m is not None:
            in_range("altitude_m", altitude_m, 0.0, 100_000.0)
        path = wind_store.wind_path(workdir, file)
        if not path.is_file():
            raise InputError("wind.file", file, "must name a wind file in the working folder")
        with tempfile.TemporaryDirectory(prefix="airdrop-wind-plot-") as tmp:
            target = Path(tmp) / "wind.png"
            try:
                wind_store.plot_png(path, target, f"{Path(file).name}", altitude_m)
            except InputError as exc:
                if exc.field == "--altitude":
                    raise InputError("altitude_m", altitude_m, exc.allowed) from None
                raise InputError("wind.file", None, exc.allowed) from None
            png = target.read_bytes()
        return Response(png, media_type="image/png", headers={"Cache-Control": "no-store"})


def _terrain_routes(app: FastAPI, ctx: _Studio) -> None:
    """``GET /api/terrains`` and ``POST /api/terrain``."""
    workdir, roots = ctx.workdir, ctx.roots

    @app.get("/api/terrains")
    def terrains():
        return terrain_store.list_terrains(workdir)

    @app.post("/api/terrain")
    async def upload_terrain(request: Request, name: str = "terrain", overwrite: bool = False):
        fname = terrain_store.safe_terrain_name(name)
        ref = f"{terrain_store.TERRAIN_FOLDER}/{fname}"

        def validate(part: Path):
            try:
                kind, terrain = terrain_store.read(part)
            except InputError as exc:  # answered without the file's contents or its path
                said = page_error(PageError("terrain.file", None, "", message=(
                    f"{fname}: {exc.allowed}")), roots=roots + (part.parent,), files=(part,))
                raise PageError("terrain.file", None, exc.allowed,
                                message=said["detail"]) from None
            return terrain_store.describe_terrain(kind, terrain, ref, workdir)

        _, answer = await ctx.upload(request, workdir / terrain_store.TERRAIN_FOLDER, fname,
                                     "terrain upload", validate, overwrite=overwrite)
        return answer


def _run_routes(app: FastAPI, ctx: _Studio) -> None:
    """``POST /api/run``, ``GET /api/runs`` and the ``/api/run/{id}...`` routes."""
    workdir, jobs = ctx.workdir, ctx.jobs

    @app.post("/api/run")
    async def run(request: Request):
        body = await _json_object(request, "body")
        data = _scenario_of(body)
        files = confine_files(data, workdir, must_exist=True)
        request.state.files = files
        sc = parse_scenario(data, "scenario")
        job = jobs.start(sc.model_dump(mode="json", exclude_none=True), name=sc.name,
                         files=files)
        return {"id": job.id}

    @app.get("/api/runs")
    def runs():
        return jobs.list()

    @app.get("/api/run/{jid}")
    def run_state(jid: str):
        return ctx.job(jid).report()

    @app.post("/api/run/{jid}/cancel")
    async def cancel(jid: str):
        ctx.job(jid)
        job = await run_in_threadpool(jobs.cancel, jid)
        return {"id": job.id, "state": job.state}

    @app.get("/api/run/{jid}/layers")
    def run_layers(jid: str):
        job = ctx.job(jid)
        if job.state != "done" or "layers.geojson" not in job.files.values():
            raise _NoSuchRun("run", jid, "not finished", message=(
                f"Run {jid} has no map layers: it has not finished ({job.state})"))
        path = confined(job.folder, "layers.geojson", suffixes=(".geojson",))
        return Response(path.read_bytes(), media_type="application/geo+json")

    @app.get("/api/run/{jid}/files/{name}")
    def run_file(jid: str, name: str):
        job = jobs.get(jid)
        if job is None or name not in job.files.values():
            raise _NoSuchRun("file", name, "not written by this run", message=(
                f"{name} was not written by run {jid}"))
        return FileResponse(confined(job.folder, name, suffixes=("",)))
