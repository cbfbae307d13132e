"""The ``airdrop studio`` command (registered in :mod:`airdrop.cli`)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..errors import InputError


def studio(
    host: str = typer.Option("127.0.0.1", help="address to listen on (default: this machine "
                             "only; anything else exposes the working folder to the network)"),
    port: int = typer.Option(8765, min=1, max=65535, help="TCP port"),
    workdir: Path = typer.Option(Path("."), help="working folder: scenarios, uploaded maps and "
                                 "runs stay inside it"),
    tiles: Optional[str] = typer.Option(None, help="XYZ tile URL template for a background "
                                        "layer, e.g. https://tile.openstreetmap.org/{z}/{x}/{y}"
                                        ".png (default: none, fully offline)"),
):
    """Serve the web studio: draw zones or pick roads on a map, preview the cost map, save and
    load scenarios, run plan + Monte Carlo."""
    if not workdir.is_dir():
        raise InputError("--workdir", str(workdir), "must be an existing folder")
    import uvicorn

    from . import studio_hosts
    from .app import create_app

    app = create_app(workdir, tiles=tiles, port=port, allowed_hosts=studio_hosts(host, port))
    if host not in ("127.0.0.1", "localhost", "::1"):
        typer.echo(f"warning: --host {host} lets other machines read and write scenario files "
                   "in the working folder and start runs (the studio has no login)", err=True)
    typer.echo(f"airdrop studio on http://{host}:{port}/ (working folder {workdir.resolve()}); "
               "Ctrl+C stops it")
    uvicorn.run(app, host=host, port=port, log_level="warning")
