"""The re-plan path of issue 18: a dropsonde file in, the onboard table out
(``airdrop plan SCENARIO.toml --onboard table.npz``), as a crew runs it from a fresh process.

Its latency is a benchmark (``replan_200k_s``, ``replan_200k_cold_s`` in docs/benchmarks.md),
never a timed test; what is tested here is what keeps it short: with ``--onboard`` alone no
netCDF is written, and the command imports none of the libraries it does not need (xarray with
pandas and dask, matplotlib, dask.distributed: together about 1.5 s of a cold start).
"""

import json
import subprocess
import sys

import numpy as np

from airdrop.cli import run_command
from airdrop.onboard import SliceTable

#: The bundled ASPEN dropsonde (NOAA P-3, ATOMIC 2020): the reader a re-plan from a fresh
#: sonde goes through.
SCENARIO = """
name = "replan"
[wind]
kind = "file"
file = "bundled:D20200117_143249QC.nc"
format = "dropsonde"
[release]
altitude_m = 4000.0
[planner]
samples = 2000
z_max_m = 800.0
bins = [30, 30]
[planner.distribution]
components = [{ kind = "gaussian", mean_m = [0.0, 0.0] }]
"""

UNNEEDED = ("xarray", "pandas", "dask", "distributed", "matplotlib")

_CHILD = """
import json, sys
from airdrop.cli import run_command
rc = run_command(sys.argv[1:])
print(json.dumps({"rc": rc, "loaded": [m for m in %r if m in sys.modules]}))
""" % (UNNEEDED,)


def test_onboard_alone_writes_only_the_table_and_imports_no_unneeded_library(tmp_path):
    sc = tmp_path / "replan.toml"
    sc.write_text(SCENARIO)
    table = tmp_path / "table.npz"
    out = subprocess.run([sys.executable, "-c", _CHILD, "plan", str(sc), "--onboard", str(table)],
                         capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    fig = json.loads(out.stdout.strip().splitlines()[-1])
    assert fig == {"rc": 0, "loaded": []}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["replan.toml", "table.npz"]
    t = SliceTable.from_npz(table)
    assert t.z_range_m == (240.0, 800.0)
    # each slice is a density over the x-y bins: finite, non-negative, some mass at every level
    assert np.isfinite(t.density).all() and (t.density >= 0).all()
    assert (t.density.reshape(len(t), -1).sum(axis=1) > 0).all()


def test_plan_without_any_output_is_refused_in_one_line(tmp_path, capsys):
    sc = tmp_path / "replan.toml"
    sc.write_text(SCENARIO)
    assert run_command(["plan", str(sc)]) == 2
    out, err = capsys.readouterr()
    lines = [ln for ln in (out + err).splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "--out" in lines[0] and "--onboard" in lines[0], out + err
    assert "Traceback" not in out + err


def test_the_replan_benchmark_runs_the_command_path(shared_data):
    """The benchmark's re-plan figure goes through the same library calls as the command (a
    scenario API that moved once broke only the whole ``airdrop bench`` run): at N = 2,000 it
    returns every key as a positive number of seconds, the parts within the whole."""
    from airdrop.benchmarks import _replan_figures

    fig = _replan_figures(2000, 1)
    keys = ("s", "cold_s", "read_s", "plan_s", "bvp_s", "slices_s", "write_s")
    assert all(isinstance(fig[f"replan_2k_{k}"], float) and fig[f"replan_2k_{k}"] > 0
               for k in keys), fig
    assert fig["replan_2k_plan_s"] < fig["replan_2k_s"]
    assert fig["replan_2k_bvp_s"] + fig["replan_2k_slices_s"] <= fig["replan_2k_plan_s"]
