"""``airdrop wind inspect`` (exit 0 with what was read, exit 2 with one error line), scenarios
with ``[wind] kind = "file"``, and (slow) ``airdrop plan`` + a 100-run ``airdrop montecarlo`` end
to end from the command line on the WRF Katrina sample and on the P-3 dropsonde netCDF."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from airdrop.cli import main
from airdrop.errors import InputError
from airdrop.scenario import load_scenario, parse_scenario
from airdrop.wind import GridWind, WindProfile

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "src/airdrop/examples"
DATA = ROOT / "tests/data/weather"
SHARED = {"wyoming": "sounding/metpy_20110522_OUN_12Z.txt",     # ../shared/data (shared_data):
          "met_em": "wind3d/met_em.d01.2005-08-28_12-00-00.nc",  # from no package distribution
          "wrf": "wind3d/mercator_sample_wrfout.nc"}


def _katrina(shared_data):
    """examples/wrf_katrina.toml pointed at the shared Katrina wrfout (the example takes the
    user's file, which airdrop does not ship)."""
    import tomllib

    data = tomllib.loads((EXAMPLES / "wrf_katrina.toml").read_text())
    data["wind"]["file"] = str(shared_data / SHARED["wrf"])
    return data


def _cli(capsys, *args):
    try:
        main([str(a) for a in args])
        code = 0
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("path, expect", [
    (DATA / "D20200117_143249.1", ["dropsonde_dfile", "GPS at splash", "drift track"]),
    ("wyoming", ["wyoming", "0.0 to 16065.0", "345.0"]),
    ("met_em", ["met_em", "41 x 41", "2994.93"]),
])
def test_inspect_prints_what_was_read(capsys, path, expect, shared_data):
    path = shared_data / SHARED[path] if path in SHARED else path
    code, out, err = _cli(capsys, "wind", "inspect", path)
    assert code == 0, err
    for text in expect:
        assert text in out, (text, out)
    assert "max speed [m/s]" in out


def test_inspect_wrf_with_time_origin_and_plot(capsys, tmp_path, wrf):
    png = tmp_path / "slice.png"
    code, out, err = _cli(capsys, "wind", "inspect", wrf, "--time", "2005-08-28T15:00",
                          "--origin", "22.8,-90.5", "--resolution", "5000", "--plot", png,
                          "--altitude", "2000")
    assert code == 0, err
    assert "wrfout" in out and "2005-08-28T15:00:00" in out and "22.8, -90.5" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    prof_png = tmp_path / "profile.png"
    code, _, err = _cli(capsys, "wind", "inspect", DATA / "D20200117_143249.1", "--plot",
                        prof_png)
    assert code == 0 and prof_png.stat().st_size > 10_000, err


@pytest.mark.parametrize("args, message", [
    (["README.md"], "is not a wind file"),
    (["wrf", "--time", "2005-09-01T00:00"], "within the file's times"),
    (["wrf", "--origin", "north"], "--origin"),
    (["wrf", "--plot", "x.jpg"], "--plot"),
    (["wrf", "--kind", "grib2"], "wind.format"),
    ([DATA / "D20200117_143249.1", "--time", "1"], "does not apply"),
])
def test_inspect_bad_input_exits_2_with_one_line(capsys, tmp_path, args, message, shared_data):
    args = [tmp_path / a if a == "README.md" else a for a in args]
    args = [shared_data / SHARED[a] if a == "wrf" else a for a in args]
    if args[0] == tmp_path / "README.md":
        args[0].write_text("# not wind data\n")
    code, out, err = _cli(capsys, "wind", "inspect", *args)
    assert code == 2
    assert err.startswith("error: ") and message in err and err.count("\n") == 1, err
    assert "Traceback" not in err


def test_example_scenarios_build_their_winds(shared_data):
    kat = parse_scenario(_katrina(shared_data))
    w = kat.wind.build(EXAMPLES, kat.release.altitude_m)
    assert isinstance(w, GridWind) and w.source["time"] == "2005-08-28T15:00:00"
    assert w.x_m[0] == -30000 and w.x_m[-1] == 30000 and w.altitude_m[-1] >= 4000
    speed = np.hypot(w.velocity_ms[..., 0], w.velocity_ms[..., 1])
    assert speed.max() < 25.0       # the drop zone lies well outside the eyewall (70 m/s)
    p3 = load_scenario(EXAMPLES / "dropsonde_p3.toml")
    prof = p3.wind.build(EXAMPLES, p3.release.altitude_m)
    assert isinstance(prof, WindProfile) and prof.track is not None
    with pytest.raises(InputError, match="drop altitude 7000"):
        p3.wind.build(EXAMPLES, 7000.0)


def test_file_wind_spec_validation(shared_data):
    wyoming = str(shared_data / SHARED["wyoming"])
    sc = parse_scenario({"wind": {"kind": "file", "file": wyoming, "format": "auto"}})
    w = sc.wind.build(ROOT)
    assert w.source["kind"] == "wyoming"
    with pytest.raises(InputError, match="wind.file is required"):
        parse_scenario({"wind": {"kind": "file"}})
    sc = parse_scenario({"wind": {"kind": "file", "file": wyoming, "time": 3}})
    with pytest.raises(InputError, match="does not apply"):
        sc.wind.build(ROOT)


def _run(*args, cwd):
    return subprocess.run([sys.executable, "-m", "airdrop.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=900)


@pytest.mark.slow
@pytest.mark.parametrize("example", ["wrf_katrina.toml", "dropsonde_p3.toml"])
def test_plan_and_100_run_montecarlo_end_to_end(tmp_path, example, shared_data):
    """~30-70 s per command on 2 busy cores (numba cache warm)."""
    sc = EXAMPLES / example
    if example == "wrf_katrina.toml":  # the example takes the user's wrfout: the shared one
        sc = tmp_path / example
        sc.write_text(parse_scenario(_katrina(shared_data)).to_toml())
    r = _run("plan", sc, "-o", tmp_path / "slices.nc", "--samples", "20000", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "slices.nc").stat().st_size > 10_000
    r = _run("montecarlo", sc, "-o", tmp_path / "mc", "--runs", "100", "--slices",
             tmp_path / "slices.nc", "--workers", "1", "--no-figures", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "mc/metrics.json").read_text())
    assert m["runs"] == 100 and set(m["metrics"]) == {"fixed", "optimized"}
    for policy in ("fixed", "optimized"):
        assert m["metrics"][policy]["runs"] == 100
        assert 0 < m["metrics"][policy]["cep50_m"] < 1000   # the drops land near the target
    rows = (tmp_path / "mc/impacts.csv").read_text().strip().splitlines()
    assert len(rows) - 1 == 200  # 100 runs x (fixed, optimized)
    assert sum(",landed," in r for r in rows) == 200
