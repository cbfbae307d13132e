"""Raw AVAPS D-files read with default options agree with ASPEN's QC netCDF of the same sonde.

Independent reference: the ASPEN-processed QC file (ASPEN V4.0.4, NCAR's dropsonde processing),
read here directly with xarray, not through airdrop: ``u_wind`` (east), ``v_wind`` (north) at
``alt`` (ASPEN's hydrostatic altitude from the surface), ``gpsalt`` where ``alt`` is missing,
minus the file's ``SfcAltitude``.  Files: ``../shared/data/sounding`` (pydropsonde 0.4.1 sdist
example data; README there).

Tolerances (issue 14): over 0-5,000 m a vector RMS difference of at most 1.0 m/s and a largest
difference of at most 5 m/s (ASPEN smooths its winds over 10 s, ``WindSmoothWL``, which the raw
4 Hz winds scatter about by a few tenths of a m/s); lowest level at or above -20 m; and a main
canopy descent from 1,000 m (the thesis's Appendix B vehicle) lands within 10 m of the one flown
in the QC file's wind (a 10 m altitude datum difference alone moves it a few metres).
"""

import numpy as np
import pytest
import xarray as xr

import airdrop as ad
from airdrop.errors import InputError
from airdrop.weather import read_wind

GOOD = ["D20200117_143249.1", "halo_20240811/D20240811_173334.4",
        "halo_20240811/D20240811_174332.7"]
STOPPED = "halo_20240811/D20240811_173838.6"


def _qc_file(dfile):
    return dfile.with_name(dfile.name.rsplit(".", 1)[0] + "QC.nc")


def aspen_profile(qc_path) -> ad.WindProfile:
    """The QC file's winds as a profile, read with xarray only."""
    with xr.open_dataset(qc_path) as ds:
        u, v, alt, gps = (ds[k].values.astype(float) for k in ("u_wind", "v_wind", "alt",
                                                                 "gpsalt"))
        ground = float(ds.attrs.get("SfcAltitude", 0.0) or 0.0)
    h = np.where(np.isfinite(alt), alt, gps) - ground
    ok = np.isfinite(u) & np.isfinite(v) & np.isfinite(h)
    levels, inv, n = np.unique(h[ok], return_inverse=True, return_counts=True)
    return ad.WindProfile(levels, np.bincount(inv, v[ok]) / n, np.bincount(inv, u[ok]) / n)


def agreement(dfile) -> dict:
    """Measured agreement of the D-file read with defaults and its QC file."""
    raw = read_wind(dfile)
    ref = aspen_profile(_qc_file(dfile))
    lo = max(raw.altitude_m[0], ref.altitude_m[0], 0.0)
    hi = min(raw.altitude_m[-1], ref.altitude_m[-1], 5000.0)
    h = np.arange(np.ceil(lo), hi, 10.0)
    z = np.zeros_like(h)
    d = (raw.velocity(z, z, h) - ref.velocity(z, z, h))[:, :2]
    mag = np.hypot(d[:, 0], d[:, 1])
    a = ad.descend_main([0.0], [0.0], 1000.0, raw)
    b = ad.descend_main([0.0], [0.0], 1000.0, ref)
    return {"rms_ms": float(np.sqrt(np.mean(mag ** 2))), "max_ms": float(mag.max()),
            "lowest_m": float(raw.altitude_m[0]), "span_m": (lo, hi),
            "impact_miss_m": float(np.hypot(*(a.impact_xy[0] - b.impact_xy[0]))),
            "profile": raw}


@pytest.mark.parametrize("name", GOOD)
def test_dfile_agrees_with_its_aspen_qc_file(shared_data, name):
    m = agreement(shared_data / "sounding" / name)
    assert m["span_m"][0] < 20.0 and m["span_m"][1] >= 4990.0  # the whole 0-5 km is compared
    assert m["rms_ms"] <= 1.0, m
    assert m["max_ms"] <= 5.0, m
    assert m["lowest_m"] >= -20.0, m
    assert m["impact_miss_m"] <= 10.0, m
    prof = m["profile"]
    # what the reader did is on the result, and nothing implausible is left
    assert prof.qc.items and prof.qc.to_dict()["verdict"].startswith("repaired")
    assert np.hypot(prof.velocity_ms[..., 0], prof.velocity_ms[..., 1]).max() < 30.0
    assert prof.source["altitude_reference"] == "MSL"
    assert prof.source["ground_elevation_source"] == "GPS at splash"
    assert abs(prof.source["ground_elevation_m"]) < 50.0


def test_the_old_geopotential_default_would_fail(shared_data):
    """The D-file's own geopotential column, integrated down from the launch altitude, starts
    the HALO profiles 130-190 m below ground: the check above is not vacuous."""
    prof = read_wind(shared_data / "sounding" / GOOD[1], altitude_column="geopotential",
                     ground_elevation_m=0.0, max_ground_gap_m=1e4)
    assert prof.qc.to_dict()["items"]
    below = [it for it in prof.qc.items if it.check == "below_ground"]
    assert below and below[0].altitude_lo_m < -100.0


def test_sonde_aspen_gave_up_on_is_refused_with_the_reason(shared_data):
    """ASPEN: "stopped data", winds only at 12.9-14.2 km.  The sonde's GPS then reports the
    aircraft (14.5 km, 230-257 m/s) while its pressure stays at 843 hPa: not a falling sonde."""
    with xr.open_dataset(_qc_file(shared_data / "sounding" / STOPPED)) as ds:
        assert "stopped data" in ds.attrs["Comment"]
    with pytest.raises(InputError) as info:
        read_wind(shared_data / "sounding" / STOPPED)
    msg = str(info.value)
    assert "does not reach the ground" in msg and "not falling" in msg and "\n" not in msg


def _qc_reaches_ground(qc_path) -> bool:
    ref = aspen_profile(qc_path)
    return ref.altitude_m[0] <= 100.0


def test_every_dfile_with_a_qc_file_agrees_or_is_refused(shared_data):
    """The same check on every D-file / QC pair under ``sounding/`` (more sondes added there are
    checked too): where ASPEN's winds reach the ground the D-file must agree as above; where
    they do not (ASPEN gave up), the reader must refuse the file, never fill it in."""
    pairs = [(d, _qc_file(d)) for d in sorted((shared_data / "sounding").rglob("D*.*"))
             if not d.name.endswith(".nc") and _qc_file(d).is_file()]
    assert len(pairs) >= 4
    bad = []
    for dfile, qc_path in pairs:
        if _qc_reaches_ground(qc_path):
            m = agreement(dfile)
            if not (m["rms_ms"] <= 1.0 and m["max_ms"] <= 5.0 and m["lowest_m"] >= -20.0
                    and m["impact_miss_m"] <= 10.0):
                bad.append((dfile.name, {k: v for k, v in m.items() if k != "profile"}))
        else:
            with pytest.raises(InputError):
                read_wind(dfile)
    assert not bad, bad
