"""SPC/SHARPpy ``%RAW%`` soundings and NOAA IGRA2 station files (issue 14, item 5).

Real files: two soundings of SHARPpy 1.4.0a5's SARS archive (tests/data/weather, BSD-3-Clause,
``LICENSE.sharppy``) and the Utqiagvik IGRA2 station file of ``../shared/data/sounding`` (three
soundings).  Levels and spot values are checked against the text parsed here independently
(numpy's ``genfromtxt`` on the comma table, as SHARPpy's own decoder does; IGRA2's fixed columns
sliced here), with the wind converted here from speed and "from" direction.
"""

from pathlib import Path

import numpy as np
import pytest

from airdrop.weather import detect_kind, read_wind

DATA = Path(__file__).resolve().parents[1] / "data" / "weather"
ABR = DATA / "sharppy_sars_hail_06072800.ABR"
AMA = DATA / "sharppy_sars_hail_00022500.AMA"
KNOT = 1852.0 / 3600.0


def _at(field, h):
    h = np.atleast_1d(np.asarray(h, float))
    return field.velocity(np.zeros_like(h), np.zeros_like(h), h)


def _towards(speed, from_deg):
    d = np.radians(from_deg)
    return -speed * np.cos(d), -speed * np.sin(d)     # (north, east)


def _spc_table(path):
    lines = [ln.strip() for ln in path.read_text().splitlines()]
    body = "\n".join(lines[lines.index("%RAW%") + 1:lines.index("%END%")])
    from io import StringIO

    return np.genfromtxt(StringIO(body), delimiter=",")


@pytest.fixture(scope="module")
def igra2(shared_data):
    return shared_data / "sounding" / "igra2_USM00070026-data.txt"


def test_spc_levels_station_and_spot_values():
    prof = read_wind(str(ABR))                          # a str path, like every reader
    t = _spc_table(ABR)
    assert prof.source["kind"] == "spc" and prof.source["station"] == "ABR"
    assert prof.source["time"] == "2006-07-28T00:00"
    assert prof.source["station_elevation_m"] == t[0, 1] == 396.0   # the surface row
    assert prof.source["altitude_reference"] == "AGL"
    assert prof.altitude_m.size == t.shape[0] == 38
    # the one QC finding: the 2.6 km between the two top levels (18.1 and 20.7 km) is flagged as
    # a gap (airdrop.weather.profiles.MAX_GAP_LEVELS_M), far above any drop altitude
    (gap,) = prof.qc.items
    assert (gap.check, gap.action, gap.altitude_lo_m) == ("gap", "flagged",
                                                          pytest.approx(t[-2, 1] - 396.0))
    assert prof.altitude_m[-1] == pytest.approx(t[-1, 1] - 396.0)
    for k in (5, 11, 30):          # 825, 700 and 150 hPa
        n, e = _towards(t[k, 5] * KNOT, t[k, 4])
        w = _at(prof, t[k, 1] - 396.0)[0]
        assert w[0] == pytest.approx(n, abs=1e-9) and w[1] == pytest.approx(e, abs=1e-9)


def test_spc_missing_winds_aloft_are_dropped_and_reported():
    prof = read_wind(AMA)
    t = _spc_table(AMA)
    missing = (t[:, 4] == -9999) | (t[:, 5] == -9999)
    assert missing.sum() == 17
    item = next(it for it in prof.qc.items if it.check == "non_finite")
    assert item.action == "dropped" and item.count == 17
    assert item.altitude_lo_m == pytest.approx(t[missing, 1].min() - t[0, 1])
    assert prof.altitude_m.size == (~missing).sum()
    assert prof.altitude_m[-1] == pytest.approx(t[~missing, 1].max() - t[0, 1])


def test_spc_surface_is_the_lowest_level_with_a_temperature():
    """Many SARS soundings list a 1000 hPa row below the ground (here -36 m, all missing); the
    surface is the first row with a temperature, as SHARPpy's Profile.get_sfc takes it.  (Found
    by running the reader over the 994 soundings of SHARPpy's supercell archive: 40 were refused
    before this, 2 now, both forecast soundings with no wind below 250 m.)"""
    f = DATA / "sharppy_sars_supercell_01061400.OAX"
    t = _spc_table(f)
    assert t[0, 1] == -36.0 and t[0, 2] == -9999 and t[1, 2] != -9999
    prof = read_wind(f)
    assert prof.source["station_elevation_m"] == t[1, 1] == 350.0
    below = next(it for it in prof.qc.items if it.check == "below_ground")
    assert below.count == 1 and below.altitude_lo_m == pytest.approx(-36.0 - 350.0)
    assert prof.altitude_m[0] == 0.0 and prof.altitude_m.size == t.shape[0] - 1 - (
        (t[2:, 4] == -9999) | (t[2:, 1] == -9999)).sum()


def test_spc_implausible_and_below_ground_levels(tmp_path):
    text = ABR.read_text().splitlines()
    raw = text.index("%RAW%")
    # one level spoiled to 300 kn (154 m/s), one level put 50 m below the station
    text[raw + 6] = "  825.00,   1748.70,     21.84,     13.28,    182.68,    300.00"
    text.insert(raw + 2, "  970.00,    346.00,     35.00,     16.67,    160.00,     10.00")
    (tmp_path / "spoiled.txt").write_text("\n".join(text) + "\n")
    prof = read_wind(tmp_path / "spoiled.txt")
    checks = {it.check: it for it in prof.qc.items}
    assert checks["implausible_speed"].count == 1
    assert checks["implausible_speed"].altitude_lo_m == pytest.approx(1748.70 - 396.0)
    assert checks["below_ground"].count == 1
    assert checks["below_ground"].altitude_lo_m == pytest.approx(-50.0)
    assert prof.altitude_m.size == 37 and prof.altitude_m[0] == 0.0
    with pytest.raises(Exception, match="strict"):
        prof.qc.enforce("strict")


def _igra2_soundings(path):
    out, cur = [], None
    for ln in path.read_text().splitlines():
        if ln.startswith("#"):
            cur = {"head": ln, "rows": []}
            out.append(cur)
        elif ln.strip():
            cur["rows"].append(ln)
    return out


def test_igra2_picks_a_sounding_by_time(igra2, input_error):
    with input_error("igra2_USM00070026-data.txt: time") as info:
        read_wind(igra2)
    assert "2010-06-01T00:00, 2010-06-01T12:00, 2010-06-02T00:00" in str(info.value)
    with input_error("time") as info:
        read_wind(igra2, time="2010-06-03T00:00")
    assert "2010-06-01T12:00" in str(info.value)
    prof = read_wind(str(igra2), time="2010-06-01T12:00")
    assert prof.source["time"] == "2010-06-01T12:00" and prof.source["station"] == "USM00070026"
    assert prof.source["latitude_deg"] == pytest.approx(71.2889)
    by_index = read_wind(igra2, time=1)
    np.testing.assert_array_equal(by_index.velocity_ms, prof.velocity_ms)
    # the levels, from the fixed columns sliced here: a wind, a height, not below the surface
    snd = _igra2_soundings(igra2)[1]
    assert snd["head"][13:26] == "2010 06 01 12"
    rows = snd["rows"]
    surface = next(r for r in rows if r[1] == "1")
    ground = float(surface[16:21])
    assert prof.source["station_elevation_m"] == ground
    ok = [r for r in rows if float(r[40:45]) > -8888 and float(r[46:51]) > -8888
          and float(r[16:21]) > -8888 and float(r[16:21]) >= ground]
    heights = sorted({float(r[16:21]) - ground for r in ok})
    np.testing.assert_allclose(prof.altitude_m, heights)
    # spot values: 850 and 500 hPa (standard levels), speed in 0.1 m/s
    for p in ("85000", "50000"):
        r = next(r for r in rows if r[9:15].strip() == p)
        n, e = _towards(float(r[46:51]) / 10.0, float(r[40:45]))
        w = _at(prof, float(r[16:21]) - ground)[0]
        assert w[0] == pytest.approx(n, abs=1e-9) and w[1] == pytest.approx(e, abs=1e-9)


def test_igra2_truncated_sounding_is_refused_saying_so(igra2, input_error):
    """The shared file (siphon's fixture) ends right after the third sounding's header, which
    announces 147 levels."""
    assert igra2.read_text().splitlines()[-1].startswith("#USM00070026 2010 06 02 00")
    with input_error("igra2_USM00070026-data.txt: sounding 2010-06-02T00:00") as info:
        read_wind(igra2, time="2010-06-02T00:00")
    assert "announces 147" in str(info.value)
    first = read_wind(igra2, time=0)
    assert first.source["time"] == "2010-06-01T00:00"
    assert not any(it.check == "level_count" for it in first.qc.items)   # 158 of 158


def test_igra2_missing_height_is_interpolated_in_log_pressure(tmp_path, igra2):
    lines = igra2.read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if ln[9:15].strip() == "70000")  # first sounding
    old = float(lines[k][16:21])
    lines[k] = lines[k][:16] + "-9999" + lines[k][21:]
    (tmp_path / "gap.txt").write_text("\n".join(lines) + "\n")
    prof = read_wind(tmp_path / "gap.txt", time=0)
    item = next(it for it in prof.qc.items if it.check == "missing_height")
    assert item.action == "repaired" and item.count == 1
    assert abs(item.altitude_lo_m - old) < 30.0   # hypsometric ln(p) interpolation, ~1 %


def test_detection_and_wrong_kind(igra2, input_error):
    assert detect_kind(ABR) == "spc" and detect_kind(igra2) == "igra2"
    with input_error("igra2_USM00070026-data.txt: layout"):
        read_wind(igra2, "spc")
    with input_error(f"{ABR.name}: header"):
        read_wind(ABR, "igra2")
    with input_error(f"{ABR.name}: header"):
        read_wind(ABR, "wyoming")
    with input_error("wind.file"):
        read_wind(ABR, "wrfout")


def test_wind_inspect_on_igra2_and_spc(igra2, capsys):
    from airdrop.cli import main

    def cli(*args):
        try:
            main(["wind", "inspect", *map(str, args)])
            code = 0
        except SystemExit as exc:
            code = exc.code
        return code, capsys.readouterr()

    code, out = cli(igra2)
    assert code == 2 and out.err.count("\n") == 1 and "Traceback" not in out.err
    assert "2010-06-01T00:00, 2010-06-01T12:00, 2010-06-02T00:00" in out.err
    code, out = cli(igra2, "--time", "2010-06-01T12")
    assert code == 0 and "igra2" in out.out and "156" in out.out, out.err
    code, out = cli(AMA)
    assert code == 0 and "spc" in out.out, out.err
