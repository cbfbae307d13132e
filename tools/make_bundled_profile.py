"""Make src/airdrop/data/p3_dropsonde_20200117.csv from the NOAA P-3 dropsonde (ATOMIC/EUREC4A).

Usage: python tools/make_bundled_profile.py ../shared/data/sounding/D20200117_143249QC.nc

The ASPEN-QC netCDF holds 4 Hz samples of GPS altitude and u/v wind.  Samples with missing wind or
altitude are dropped and the rest averaged in 25 m altitude bins, which keeps the profile's
structure (the sonde's wind is itself smoothed over ~10 s) while making a small text file.  The
drop was over the ocean, so altitude above mean sea level is altitude above ground.
"""

import sys
from pathlib import Path

import numpy as np
import xarray as xr

BIN_M = 25.0


def main(src: str) -> None:
    ds = xr.open_dataset(src)
    h = ds["alt"].values.astype(float)
    u = ds["u_wind"].values.astype(float)  # eastward
    v = ds["v_wind"].values.astype(float)  # northward
    good = np.isfinite(h) & np.isfinite(u) & np.isfinite(v)
    h, u, v = h[good], u[good], v[good]
    edges = np.arange(0.0, h.max() + BIN_M, BIN_M)
    idx = np.digitize(h, edges) - 1
    rows = []
    for i in range(edges.size - 1):
        sel = idx == i
        if sel.sum() >= 2:
            rows.append((h[sel].mean(), v[sel].mean(), u[sel].mean()))
    out = Path(__file__).resolve().parents[1] / "src/airdrop/data/p3_dropsonde_20200117.csv"
    with out.open("w") as fh:
        fh.write("# NOAA WP-3D dropsonde D20200117_143249 (ATOMIC/EUREC4A), 13.63 N 56.96 W, "
                 "released 6794 m, 2020-01-17 14:32 UTC\n")
        fh.write("# ASPEN-QC winds averaged in 25 m bins by tools/make_bundled_profile.py; "
                 "altitude above sea level = above ground (ocean)\n")
        fh.write("# data: pydropsonde example data (MIT licence, see LICENSE.pydropsonde)\n")
        fh.write("altitude_m,north_ms,east_ms\n")
        for hh, n, e in rows:
            fh.write(f"{hh:.1f},{n:.3f},{e:.3f}\n")
    print(f"wrote {out} ({len(rows)} levels, {rows[0][0]:.0f}-{rows[-1][0]:.0f} m)")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else
         "../shared/data/sounding/D20200117_143249QC.nc")
