"""``airdrop terrain ...``: the command-line face of :mod:`airdrop.terrain` (a typer sub-app
that :mod:`airdrop.cli` registers)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..frame import parse_origin
from .readers import KINDS

app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  help="Read and inspect terrain files (GeoTIFF, DTED, ..., wrfout, met_em).")


@app.command("inspect")
def inspect_cmd(
    file: Path = typer.Argument(..., help="terrain file: a raster GDAL reads, a wrfout or a "
                                "met_em file (docs/terrain.md)"),
    kind: str = typer.Option("auto", help="reader: " + ", ".join(KINDS)),
    origin: Optional[str] = typer.Option(None, help="frame origin LAT,LON [deg]; default the "
                                         "grid's centre"),
    nodata: Optional[float] = typer.Option(None, help="raster value meaning no data, where "
                                           "the file declares none"),
    sea_surface: bool = typer.Option(False, "--sea-surface", help="elevations below sea "
                                     "level are water: the surface there is the sea at 0 m"),
    plot: Optional[Path] = typer.Option(None, help="write elevation and slope maps (.png)"),
):
    """Print a terrain file's extent, resolution, elevation range and slope statistics."""
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    from .readers import read_terrain
    from .summary import describe, plot_terrain

    if plot is not None:
        from ..io import check_output_file

        check_output_file("--plot", plot, (".png",))
    terrain = read_terrain(file, kind, origin=parse_origin(origin), nodata=nodata,
                           sea_surface=sea_surface)
    table = Table(title=file.name)
    table.add_column("quantity")
    table.add_column("value")
    for row in describe(terrain):
        table.add_row(*(Text(c) for c in row))
    console = Console()
    console.print(table)
    if plot is not None:
        plot_terrain(terrain, plot)
        console.print(f"figure written to {plot}")
