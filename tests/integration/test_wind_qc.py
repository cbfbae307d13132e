"""Quality control and altitude references of the profile readers (issue 14, items 2 and 3).

Every profile reader returns a :class:`airdrop.quality.QCReport` on ``field.qc`` saying what it
dropped or repaired, with counts and altitudes; ``read_wind(qc="strict")`` refuses such data,
``qc="repair"`` keeps the repaired profile and logs one warning line; nothing non-finite or
implausible reaches the profile.  Heights say their reference and the ground elevation, which
the scenario's atmosphere takes when ``[atmosphere] ground_elevation_m`` is not given.
"""

import logging

import netCDF4
import numpy as np
import pytest

import airdrop as ad
from airdrop.errors import InputError
from airdrop.quality import MAX_PLAUSIBLE_WIND_MS, QCReport
from airdrop.scenario import parse_scenario
from airdrop.study import simulate_scenario
from airdrop.vehicle import steady_descent_rate
from airdrop.weather import KINDS, read_wind
from airdrop.weather.despike import hampel_outliers
from airdrop.weather.summary import altitude_reference, qc_rows, qc_verdict


def _items(field):
    return {it.check: it for it in field.qc.items}


@pytest.fixture
def messy_csv(tmp_path):
    """A profile CSV with one of each problem (and its altitude)."""
    rows = ["altitude_m,north_ms,east_ms",
            "0,1.0,2.0", "100,1.5,2.5", "300,2.0,3.0", "200,nan,3.0",   # unordered, non-finite
            "300,2.2,3.2",                                              # duplicate level
            "400,150.0,0.0",                                            # implausible speed
            "-50,1.0,1.0",                                              # below ground
            "500,3.0,4.0"]
    p = tmp_path / "messy.csv"
    p.write_text("\n".join(rows) + "\n")
    return p


def test_csv_problems_are_repaired_and_reported(messy_csv, caplog):
    with caplog.at_level(logging.WARNING, logger="airdrop.weather"):
        prof = read_wind(messy_csv)
    assert list(prof.altitude_m) == [0.0, 100.0, 300.0, 500.0]
    assert prof.velocity_ms[0, 0, 2, 0] == pytest.approx(2.1)   # the two 300 m rows averaged
    speed = np.hypot(prof.velocity_ms[..., 0], prof.velocity_ms[..., 1])
    assert np.isfinite(prof.velocity_ms).all() and speed.max() <= MAX_PLAUSIBLE_WIND_MS
    it = _items(prof)
    assert it["below_ground"].count == 1 and it["below_ground"].altitude_lo_m == -50.0
    assert it["implausible_speed"].count == 1 and it["implausible_speed"].altitude_lo_m == 400
    assert it["duplicate_level"].count == 1 and it["duplicate_level"].altitude_lo_m == 300
    assert it["unordered"].count == 2  # the 200 m and the -50 m rows step back
    assert it["non_finite"].count == 1 and it["non_finite"].altitude_lo_m == 200
    assert prof.qc.verdict().startswith("repaired")
    assert prof.source["altitude_reference"] == "AGL" and prof.source["ground_elevation_m"] is None
    # one warning line on the package's logger, not a Python warning
    assert [r.levelno for r in caplog.records] == [logging.WARNING]
    assert "messy.csv: repaired" in caplog.records[0].getMessage()


def test_strict_refuses_what_repair_keeps(messy_csv, input_error):
    with input_error("messy.csv: qc") as info:
        read_wind(messy_csv, qc="strict")
    assert "below ground" in str(info.value) or "below_ground" in str(info.value)
    with input_error("wind.qc"):
        read_wind(messy_csv, qc="lenient")


def test_clean_csv_is_clean_and_strict_accepts_it(tmp_path):
    p = tmp_path / "clean.csv"
    p.write_text("altitude_m,north_ms,east_ms\n0,1,2\n500,2,3\n1000,3,4\n")
    prof = read_wind(p, qc="strict")
    assert prof.qc.clean and qc_verdict(prof).startswith("clean") and qc_rows(prof) == []


def test_reader_without_a_report_counts_as_clean(tmp_path, monkeypatch):
    """The convention for grid readers: a result without ``qc`` is taken as clean."""
    p = tmp_path / "x.csv"
    p.write_text("altitude_m,north_ms,east_ms\n0,1,2\n")
    monkeypatch.setitem(KINDS, "csv", lambda path: ad.ConstantWind((1.0, 2.0, 0.0)))
    w = read_wind(p, "csv", qc="strict")
    assert isinstance(w.qc, QCReport) and w.qc.clean


def test_aspen_netcdf_reports_ground_and_reference(shared_data):
    path = shared_data / "sounding" / "D20200117_143249QC.nc"
    prof = read_wind(path)
    assert prof.source["altitude_reference"] == "MSL"
    assert prof.source["ground_elevation_m"] == 0.0
    assert prof.source["ground_elevation_source"] == "ASPEN's SfcAltitude attribute"
    assert "ground 0.0 m" in altitude_reference(prof)
    assert prof.source["ground_elevation_m"] == 0.0 and isinstance(prof.qc, QCReport)


def test_vertical_wind_is_a_switch(shared_data):
    """ASPEN's w_wind is off by default (a fall-model residual, docs/weather.md) and flown with
    vertical=True: then it equals the file's w_wind where the file gives the altitude."""
    path = shared_data / "sounding" / "D20200117_143249QC.nc"
    off = read_wind(path)
    on = read_wind(path, vertical=True)
    assert np.all(off.velocity_ms[..., 2] == 0.0) and on.source["vertical_wind"]
    with netCDF4.Dataset(path) as ds:
        w, alt = (np.ma.filled(ds[k][:].astype(float), np.nan) for k in ("w_wind", "alt"))
    k = np.flatnonzero(np.isfinite(w) & np.isfinite(alt))[400]
    got = on.velocity(np.zeros(1), np.zeros(1), np.array([alt[k]]))[0, 2]
    assert got == pytest.approx(w[k], abs=1e-4)
    # and vertical=False zeroes any reader's vertical wind
    assert np.all(read_wind(path, vertical=False).velocity_ms[..., 2] == 0.0)


def test_wyoming_station_elevation_is_the_atmosphere_ground(shared_data):
    path = shared_data / "sounding" / "metpy_20110522_OUN_12Z.txt"
    sc = parse_scenario({"wind": {"kind": "file", "file": str(path)}})
    wind = sc.wind.build(shared_data)
    assert wind.source["altitude_reference"] == "MSL"
    # no "Station elevation" line in this file: the surface observation's height, 345 m
    assert wind.source["ground_elevation_m"] == 345.0
    assert wind.altitude_m[0] == 0.0
    assert sc.atmosphere.build(wind).ground_elevation_m == 345.0
    assert sc.atmosphere.ground_for(wind)[1] == "the wind file's ground elevation"
    explicit = parse_scenario({"wind": {"kind": "file", "file": str(path)},
                               "atmosphere": {"ground_elevation_m": 10.0}})
    assert explicit.atmosphere.build(wind).ground_elevation_m == 10.0
    assert parse_scenario({}).atmosphere.build(ad.ConstantWind()).ground_elevation_m == 0.0


def test_ground_elevation_moves_the_descent_rate():
    """Issue 14's Melbourne case (station 119 m): Eq. (31) at the ground, 7.32 -> 7.36 m/s;
    checked against the closed form sqrt(2 m g / (rho C_d S)) with Eq. (21)'s density."""
    v = ad.Vehicle()
    rates = [steady_descent_rate(v.main, v.mass_kg, 0.0, ad.ThesisAtmosphere(g))
             for g in (0.0, 119.0)]
    assert rates[0] == pytest.approx(7.32, abs=0.005)
    assert rates[1] == pytest.approx(7.36, abs=0.005)
    rho = 1.2257 * (1 - 2.257e-5 * 119.0) ** 4.258
    closed = np.sqrt(2 * v.mass_kg * 9.81 / (rho * v.main.drag_coefficient * v.main.area_m2))
    assert rates[1] == pytest.approx(closed, rel=1e-3)      # g = 9.81 vs 9.80665


def test_scenario_wind_qc_and_vertical_fields(tmp_path, messy_csv):
    sc = parse_scenario({"wind": {"kind": "file", "file": str(messy_csv), "qc": "strict"}})
    with pytest.raises(InputError, match="qc"):
        sc.wind.build(tmp_path)
    ok = parse_scenario({"wind": {"kind": "file", "file": str(messy_csv)}})
    assert ok.wind.qc == "repair" and ok.wind.vertical is None
    assert ok.wind.build(tmp_path).qc.items
    with pytest.raises(InputError):
        parse_scenario({"wind": {"kind": "file", "file": str(messy_csv), "qc": "maybe"}})


def test_hampel_finds_spikes_on_a_falling_ramp_and_nothing_on_a_clean_one():
    rng = np.random.default_rng(14)
    t = np.arange(0.0, 200.0, 0.5)
    z = 5000.0 - 15.0 * t + rng.normal(0.0, 1.0, t.size)   # a sonde falling at 15 m/s
    assert not hampel_outliers(z, 10, floor=10.0).any()    # ends included (point reflection)
    spiky = z.copy()
    spiky[[0, 50, 51, 200, t.size - 1]] += [400.0, 60.0, -80.0, 19000.0, -300.0]
    found = np.flatnonzero(hampel_outliers(spiky, 10, floor=10.0))
    assert list(found) == [0, 50, 51, 200, t.size - 1]
    with_gaps = spiky.copy()
    with_gaps[100:110] = np.nan                             # missing samples are not outliers
    assert not hampel_outliers(with_gaps, 10, floor=10.0)[100:110].any()


def _inspect(capsys, *args):
    from airdrop.cli import main

    try:
        main(["wind", "inspect", *map(str, args)])
        code = 0
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("name", ["D20200117_143249.1", "halo_20240811/D20240811_173334.4",
                                  "halo_20240811/D20240811_174332.7"])
def test_inspect_prints_the_qc_table_verdict_and_reference(capsys, shared_data, name,
                                                           monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    code, out, err = _inspect(capsys, shared_data / "sounding" / name)
    assert code == 0, err
    assert "quality control" in out and "flagged_record" in out
    assert "QC verdict: repaired:" in out
    assert "GPS at splash" in out and "[atmosphere] ground_elevation_m" in out
    code, out, err = _inspect(capsys, shared_data / "sounding" / name, "--qc", "strict")
    assert code == 2 and "qc = 'strict' is not allowed" in err and "Traceback" not in err


def test_inspect_refuses_the_stopped_sonde_in_one_line(capsys, shared_data):
    code, out, err = _inspect(capsys, shared_data / "sounding/halo_20240811/D20240811_173838.6")
    assert code == 2 and "Traceback" not in err
    line = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(line) == 1 and "does not reach the ground" in line[0]


def test_gaps_are_flagged_with_their_span(tmp_path):
    p = tmp_path / "gappy.csv"
    p.write_text("altitude_m,north_ms,east_ms\n0,1,2\n500,2,3\n3000,3,4\n3500,3,4\n")
    prof = read_wind(p)
    gap = _items(prof)["gap"]
    assert gap.action == "flagged" and (gap.altitude_lo_m, gap.altitude_hi_m) == (500, 3000)
    with pytest.raises(InputError, match="gap"):
        read_wind(p, qc="strict")


def _p3_lines(shared_data):
    return (shared_data / "sounding" / "D20200117_143249.1").read_text().splitlines()


def _with_time(line, seconds_after):
    """An S00 line of the P-3 file moved to 14:42:17.25 + ``seconds_after`` (same day)."""
    p = line.split()
    secs = 14 * 3600 + 42 * 60 + 17.25 + seconds_after
    p[4] = f"{int(secs // 3600):02d}{int(secs % 3600 // 60):02d}{secs % 60:05.2f}"
    return " ".join(p)


def test_dfile_ground_from_surface_records(shared_data, tmp_path):
    """A sonde that keeps transmitting at rest where its fall ended (over land): the ground is
    the GPS altitude of those surface records.  Made from the real P-3 file by appending 20 s
    of its last PTU record, at rest 300 m above sea level."""
    lines = _p3_lines(shared_data)
    last = next(ln for ln in reversed(lines) if ln.split()[1] == "S00")
    assert last.split()[4] == "144217.25"
    rest = []
    for k in range(1, 41):
        p = _with_time(last, 0.5 * k).split()
        p[19] = "290.00"   # GPS altitude [m] at rest, below the last falling fix (-10 m + 300 m)
        rest.append(" ".join(p))
    shifted = []
    for ln in lines:  # lift the whole drop by 300 m so the rest lies at its bottom
        p = ln.split()
        if ln.startswith("AVAPS-D") and p[1].startswith("S") and p[19] != "99999.00":
            p[19] = f"{float(p[19]) + 300.0:.2f}"
            ln = " ".join(p)
        shifted.append(ln)
    f = tmp_path / "D_rest.1"
    f.write_text("\n".join(shifted + rest) + "\n")
    prof = read_wind(f)
    assert prof.source["ground_elevation_source"] == "surface records (sonde at rest)"
    assert prof.source["ground_elevation_m"] == pytest.approx(290.0)
    assert _items(prof)["not_falling"].count >= 20   # the records at rest are not winds
    assert 0.0 <= prof.altitude_m[0] < 20.0


def test_dfile_that_ends_aloft_has_no_ground(shared_data, tmp_path, input_error):
    """A sonde whose data end 2 km up: no splash, no surface records: refused as not reaching
    the ground, with the unknown ground in the reason; given a ground it reads."""
    lines = _p3_lines(shared_data)
    cut = [ln for ln in lines if not (ln.startswith("AVAPS-D") and ln.split()[1][0] == "S"
                                      and ln.split()[4] > "143900.00")]
    f = tmp_path / "D_aloft.1"
    f.write_text("\n".join(cut) + "\n")
    with input_error("D_aloft.1: altitude range") as info:
        read_wind(f)
    assert "ground unknown" in str(info.value)
    prof = read_wind(f, ground_elevation_m=0.0, max_ground_gap_m=5000.0)
    assert prof.source["ground_elevation_source"] == "given" and prof.altitude_m[0] > 1000.0


def test_scenario_simulate_flies_the_density_of_the_soundings_ground(shared_data):
    """A drop through the Norman sounding (ground 345 m) reaches the ground at the Eq. (31)
    rate of 345 m above sea level (7.44 m/s), not of sea level (7.32 m/s), unless
    ``[atmosphere] ground_elevation_m`` says otherwise."""
    v = ad.Vehicle()
    spec = {"wind": {"kind": "file",
                     "file": str(shared_data / "sounding" / "metpy_20110522_OUN_12Z.txt")},
            "release": {"altitude_m": 3000.0}, "transition": {"altitude_m": 600.0},
            "simulation": {"runs": 1, "perturb": False}}
    for given, ground in ((None, 345.0), (0.0, 0.0)):
        sc = parse_scenario({**spec, **({} if given is None else
                                        {"atmosphere": {"ground_elevation_m": given}})})
        vz = float(simulate_scenario(sc).impacts["impact_velocity_ms"].values[0, 2])
        steady = steady_descent_rate(v.main, v.mass_kg, 0.0, ad.ThesisAtmosphere(ground))
        assert -vz == pytest.approx(steady, abs=0.01)   # quasi-steady at the ground
    assert steady_descent_rate(v.main, v.mass_kg, 0.0, ad.ThesisAtmosphere(345.0)) > 7.43
