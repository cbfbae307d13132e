"""``airdrop wind ...``: the command-line face of :mod:`airdrop.weather` (a typer sub-app that
:mod:`airdrop.cli` registers)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..frame import parse_origin
from . import KINDS

app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  help="Read and inspect wind data files (dropsondes, soundings, WRF, ...).")


def _time(text):
    if text is None:
        return None
    return int(text) if text.lstrip("-").isdigit() else text


@app.command("inspect")
def inspect_cmd(
    file: Path = typer.Argument(..., help="wind file (see docs/weather.md for the formats)"),
    kind: str = typer.Option("auto", help="reader: auto or one of " + ", ".join(KINDS)),
    plot: Optional[Path] = typer.Option(None, help="write the profile or a horizontal slice "
                                        "(.png)"),
    time: Optional[str] = typer.Option(None, help="gridded data: output index or ISO time"),
    origin: Optional[str] = typer.Option(None, help="gridded data: frame origin LAT,LON [deg]"),
    resolution: Optional[float] = typer.Option(None, help="gridded data: horizontal spacing "
                                               "[m]"),
    altitude: Optional[float] = typer.Option(None, help="altitude of the plotted slice [m]"),
    qc: str = typer.Option("repair", help="repair (keep repaired data) or strict (refuse a "
                           "file with any QC problem)"),
):
    """Print what a wind file holds (kind, levels, altitude range, extent, min/max speed), its
    altitude reference and the reader's quality-control table with a verdict."""
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    from . import read_wind
    from .summary import describe, plot_wind, qc_rows, qc_verdict

    if plot is not None:
        from ..io import check_output_file

        check_output_file("--plot", plot, (".png",))
    field = read_wind(file, kind, qc=qc, time=_time(time), origin=parse_origin(origin),
                      resolution_m=resolution)
    table = Table(title=f"{file.name}")
    table.add_column("quantity")
    table.add_column("value")
    for row in describe(field):
        table.add_row(*(Text(c) for c in row))
    console = Console()
    console.print(table)
    rows = qc_rows(field)
    if rows:
        qt = Table(title="quality control (what the reader dropped or repaired)")
        for name in ("check", "action", "count", "altitudes", "detail"):
            qt.add_column(name)
        for row in rows:
            qt.add_row(*(Text(c) for c in row))
        console.print(qt)
    console.print(Text(f"QC verdict: {qc_verdict(field)}"))
    if plot is not None:
        plot_wind(field, plot, altitude, title=None)
        console.print(f"figure written to {plot}")
