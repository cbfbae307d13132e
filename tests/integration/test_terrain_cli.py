"""``airdrop terrain inspect`` (issue 19): the numbers it prints, its figure, its errors."""

from __future__ import annotations

import numpy as np
import pytest

from airdrop.cli import run_command


def test_inspect_met_em_prints_extent_elevations_and_slopes(met_em, tmp_path, capsys,
                                                            monkeypatch):
    monkeypatch.setenv("COLUMNS", "220")
    png = tmp_path / "figs" / "t.png"
    assert run_command(["terrain", "inspect", str(met_em), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    # HGT_M of the file: 2994.9 to 3267.4 m (README of ../shared/data: 2,995-3,267 m)
    assert "2994.9 to 3267.4 m above sea level" in out
    assert "42 rows x 42 columns" in out and "MAP_PROJ 1" in out
    assert "slope" in out and "steeper than" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in png.parent.iterdir()] == ["t.png"]  # no temporary left behind


def test_inspect_errors_are_one_line_exit_2(tmp_path, capsys):
    assert run_command(["terrain", "inspect", str(tmp_path / "none.tif")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "terrain.file" in err and "Traceback" not in err
    (tmp_path / "x.txt").write_text("hello")
    assert run_command(["terrain", "inspect", str(tmp_path / "x.txt"), "--plot",
                        str(tmp_path / "p.jpg")]) == 2
    assert "--plot" in capsys.readouterr().err
    assert run_command(["terrain", "inspect", str(tmp_path / "x.txt")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "must be a raster GDAL reads" in err
    assert run_command(["terrain", "inspect", str(tmp_path / "x.txt"), "--origin", "abc"]) == 2
    assert "--origin" in capsys.readouterr().err


def test_inspect_plot_of_a_geotiff(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "220")
    import rasterio
    from affine import Affine

    z = np.add.outer(np.arange(30.0), np.arange(40.0)) * 3.0 + 100.0
    tif = tmp_path / "ramp.tif"
    with rasterio.open(tif, "w", driver="GTiff", height=30, width=40, count=1, dtype="float64",
                       crs="EPSG:32632", transform=Affine(30.0, 0, 500_000.0, 0, -30.0,
                                                          5_000_000.0)) as ds:
        ds.write(z, 1)
    assert run_command(["terrain", "inspect", str(tif), "--plot", str(tmp_path / "r.png")]) == 0
    out = capsys.readouterr().out
    assert "100.0 to 304.0 m" in out  # 100 + 3 (29 + 39)
    # 3 m per 30 m along both axes (UTM scale 0.9996 at the central meridian: 30.01 m on the
    # ground): slope atan(0.1 sqrt 2 / 0.9996) = 8.05 deg everywhere
    assert "median 8.05, 90 % 8.05, max 8.05 deg" in out
    assert (tmp_path / "r.png").stat().st_size > 10_000
