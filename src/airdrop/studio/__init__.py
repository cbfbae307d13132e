"""``airdrop studio``: a local web page to draw cost-map scenarios, preview them, save them and
run plan + Monte Carlo on them (the thesis's Chapter 4 Custom Scenario Creator, in a browser).

The server (:func:`create_app`, FastAPI + uvicorn) listens on 127.0.0.1 by default; every
script and style of the page is in ``studio/static`` (no CDN: it works offline).  Paths from the
page are confined to the working folder and uploads are size-limited and validated; it answers
only its own address, and state-changing requests need the per-launch token of the page
(:mod:`airdrop.studio.security`).  See ``docs/studio.md``.

The web stack is imported on first use (``airdrop.studio.create_app``), so registering the
command does not slow the rest of the command line.
"""

__all__ = ["MAX_UPLOAD_BYTES", "create_app", "serve", "studio_hosts"]


def __getattr__(name):
    if name in ("MAX_UPLOAD_BYTES", "create_app"):
        from . import app

        return getattr(app, name)
    raise AttributeError(f"module 'airdrop.studio' has no attribute {name!r}")


def serve(workdir=".", host: str = "127.0.0.1", port: int = 8765, tiles: str | None = None,
          log_level: str = "warning") -> None:
    """Serve the studio with uvicorn until interrupted."""
    from pathlib import Path

    import uvicorn

    from .app import create_app

    uvicorn.run(create_app(Path(workdir), tiles=tiles, port=port,
                           allowed_hosts=studio_hosts(host, port)),
                host=host, port=port, log_level=log_level)


def studio_hosts(host: str, port: int):
    """``Host`` values the studio answers when it listens on ``host``: ``None`` (the loopback
    names of ``port``) for a loopback address, else those plus ``host:port``."""
    from .security import LOOPBACK_NAMES

    if host in ("127.0.0.1", "localhost", "::1"):
        return None
    named = f"[{host}]" if ":" in host else host
    return [f"{n}:{port}" for n in LOOPBACK_NAMES] + [f"{named}:{port}"]
