"""Probe the ``airdrop`` command with scripted bad inputs and fault injections (issue 15).

Not part of the test suite: it runs the real command (``airdrop`` on PATH, else
``python -m airdrop.cli``) once per probe, in a scratch folder, and classifies each outcome:

``exit 2 one line``
    refused with exit status 2, exactly one ``error:`` line, no traceback (bare ``airdrop``
    and ``--help`` probes: exit 2 / 0 with the help text, no traceback);
``exit 130 interrupted``
    an interrupt probe that printed ``interrupted``, exited 130 and left the earlier output
    and no temporary file behind;
``traceback``
    a Python traceback reached the user;
``exit 0 silent``
    exit 0 for input that should have been refused, or with wrong output (a post-check
    failed);
``other``
    anything else (another exit status, several error lines, an interrupt that lost data, a
    time-out).

Usage::

    python tools/probe_cli.py [--keep DIR] [-k SUBSTRING] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

SMALL = """
name = "probe"
[wind]
kind = "constant"
velocity_ms = [0.0, 5.0, 0.0]
[release]
altitude_m = 1500.0
[transition]
altitude_m = 600.0
[planner]
samples = 300
bins = [20, 20]
resolution_m = 20.0
step_m = 4.0
[montecarlo]
runs = 4
release_area_m = [0.0, 0.0]
workers = 1
"""

COSTMAP = """
[costmap]
map = "builtin:kotka"
origin = [60.53, 26.95]
mode = "zones"
shape = [40, 40]
[[costmap.zones]]
name = "a"
level = "high"
polygon = [[26.940, 60.527], [26.950, 60.527], [26.950, 60.533], [26.940, 60.533]]
"""

WIND_CSV = "altitude_m,north_ms,east_ms\n0,1,2\n1000,2,3\n3000,4,5\n"


def command() -> list[str]:
    exe = shutil.which("airdrop")
    return [exe] if exe else [sys.executable, "-m", "airdrop.cli"]


def _tmp_leftovers(folder: Path) -> list[str]:
    """Names that look like the temporary siblings of atomic writes."""
    return sorted(p.name for p in folder.rglob(".*") if p.name not in (".", ".."))


class Probe:
    def __init__(self, name, argv, files=None, *, kind="refuse", check=None, interrupt_s=None,
                 prepare=None, timeout=240):
        self.name, self.argv, self.files = name, argv, files or {}
        self.kind, self.check, self.interrupt_s = kind, check, interrupt_s
        self.prepare, self.timeout = prepare, timeout


def _rows(path, n):
    def check(d: Path):
        lines = (d / path).read_text().splitlines()
        return None if len(lines) == n + 1 else f"{path} has {len(lines) - 1} rows, not {n}"
    return check


def _untouched(*names):
    def check(d: Path):
        for n in names:
            if (d / n).read_text() != "old\n":
                return f"{n} was replaced"
        left = _tmp_leftovers(d)
        return f"temporary files left: {left}" if left else None
    return check


def _absent(*names):
    def check(d: Path):
        there = [n for n in names if (d / n).exists()]
        return f"written although the command failed: {there}" if there else None
    return check


def _toml_attr(path):
    def check(d: Path):
        import xarray as xr

        with xr.open_dataset(d / path) as ds:
            text = ds.attrs["scenario"]
        try:
            sc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            return f"scenario attribute is not valid TOML ({exc})"
        return None if sc["name"] == 'x "quoted"\nsecond line' else f"name became {sc['name']!r}"
    return check


def _old_dir(d: Path):
    (d / "study").mkdir()
    (d / "study" / "metrics.json").write_text("old\n")
    (d / "study" / "campaign.png").write_text("old\n")


def _old_files(*names):
    def prep(d: Path):
        for n in names:
            (d / n).write_text("old\n")
    return prep


def probes() -> list[Probe]:
    s = {"s.toml": SMALL}
    sl = "slow.toml"
    slow = SMALL.replace("runs = 4", "runs = 400000").replace("samples = 300", "samples = 3000000")
    p = [
        # usage errors
        Probe("bare airdrop", [], kind="usage"),
        Probe("unknown command", ["frobnicate"]),
        Probe("simulate --runs 0", ["simulate", "s.toml", "--runs", "0"], s),
        Probe("simulate --runs abc", ["simulate", "s.toml", "--runs", "abc"], s),
        Probe("simulate --seed -1", ["simulate", "s.toml", "--seed", "-1"], s),
        Probe("simulate no argument", ["simulate"]),
        Probe("simulate unknown option", ["simulate", "s.toml", "--nope"], s),
        Probe("plan without -o", ["plan", "s.toml"], s),
        Probe("montecarlo --workers 0", ["montecarlo", "s.toml", "--workers", "0"], s),
        Probe("bare wind", ["wind"], kind="usage"),
        Probe("wind inspect no file", ["wind", "inspect"]),
        Probe("studio --port 0", ["studio", "--port", "0"]),
        # scenario files
        Probe("empty scenario simulate", ["simulate", "e.toml"], {"e.toml": ""}),
        Probe("empty scenario plan", ["plan", "e.toml", "-o", "e.nc", "--samples", "100"],
              {"e.toml": ""}),
        Probe("whitespace scenario", ["simulate", "w.toml"], {"w.toml": "  \n\t\n"}),
        Probe("missing scenario", ["simulate", "nothere.toml"]),
        Probe("invalid TOML", ["simulate", "b.toml"], {"b.toml": "name = \n[x"}),
        Probe("scenario is a folder", ["simulate", "."]),
        Probe("mass -3", ["simulate", "m.toml"], {"m.toml": "[vehicle]\nmass_kg = -3\n"}),
        Probe("unknown key", ["simulate", "u.toml"], {"u.toml": "[vehicle]\nmas_kg = 3\n"}),
        Probe("name with quote and newline round-trips", ["simulate", "q.toml", "--impacts",
              "q.nc"], {"q.toml": 'name = "x \\"quoted\\"\\nsecond line"\n[montecarlo.regions]'
                        '\n"drop zone A" = { rectangle_m = [0.0, 1.0, 0.0, 1.0] }\n'},
              kind="ok", check=_toml_attr("q.nc")),
        # wind files
        Probe("wind inspect empty csv", ["wind", "inspect", "w.csv"], {"w.csv": ""}),
        Probe("wind inspect garbage", ["wind", "inspect", "w.csv"], {"w.csv": "a,b\nx,y\n"}),
        Probe("wind inspect NaN csv", ["wind", "inspect", "w.csv"],
              {"w.csv": WIND_CSV.replace("2,3", "nan,3")}),
        Probe("wind inspect --kind nonsense", ["wind", "inspect", "w.csv", "--kind", "zzz"],
              {"w.csv": WIND_CSV}),
        # output paths checked before the work
        Probe("simulate --impacts afile/x.csv", ["simulate", "s.toml", "--impacts",
              "afile/x.csv"], {**s, "afile": "x"}),
        Probe("simulate --history afile/h.nc", ["simulate", "s.toml", "--history",
              "afile/h.nc"], {**s, "afile": "x"}),
        Probe("simulate --plot afile/p.png", ["simulate", "s.toml", "--plot", "afile/p.png"],
              {**s, "afile": "x"}),
        Probe("simulate --impacts is a folder", ["simulate", "s.toml", "--impacts", "d.csv"],
              s, prepare=lambda d: (d / "d.csv").mkdir()),
        Probe("plan -o afile/x.nc", ["plan", "s.toml", "-o", "afile/x.nc"],
              {**s, "afile": "x"}),
        Probe("plan --onboard afile/x.npz", ["plan", "s.toml", "-o", "ok.nc", "--onboard",
              "afile/x.npz"], {**s, "afile": "x"}, check=_absent("ok.nc")),
        Probe("montecarlo -o afile/sub", ["montecarlo", "s.toml", "-o", "afile/sub"],
              {**s, "afile": "x"}),
        Probe("bvp-compare --out afile/x.md", ["bvp-compare", "--quick", "--samples", "5",
              "--out", "afile/x.md"], {"afile": "x"}),
        Probe("costmap -o afile/c.nc", ["costmap", "c.toml", "-o", "afile/c.nc"],
              {"c.toml": COSTMAP, "afile": "x"}),
        Probe("costmap --plot afile/p.png", ["costmap", "c.toml", "-o", "ok.nc", "--plot",
              "afile/p.png"], {"c.toml": COSTMAP, "afile": "x"}, check=_absent("ok.nc")),
        Probe("wind inspect --plot afile/p.png", ["wind", "inspect", "w.csv", "--plot",
              "afile/p.png"], {"w.csv": WIND_CSV, "afile": "x"}),
        Probe("plot-slices missing file", ["plot-slices", "no.nc", "-o", "p.png"]),
        # study folders
        Probe("montecarlo into a used folder", ["montecarlo", "s.toml", "-o", "study"], s,
              prepare=_old_dir),
        Probe("montecarlo --overwrite --no-figures", ["montecarlo", "s.toml", "-o", "study",
              "--overwrite", "--no-figures"], s, prepare=_old_dir, kind="ok",
              check=_absent("study/campaign.png")),
        # wrong output with exit 0
        Probe("simulate --impacts rows", ["simulate", "s.toml", "--runs", "5", "--impacts",
              "i.csv"], s, kind="ok", check=_rows("i.csv", 5)),
        Probe("plan --help shows [planner]", ["plan", "--help"], kind="help:[planner]"),
        Probe("montecarlo --help shows [montecarlo]", ["montecarlo", "--help"],
              kind="help:[montecarlo]"),
        # interrupts (SIGINT, as Ctrl-C sends it)
        Probe("Ctrl-C in simulate", ["simulate", sl, "--impacts", "i.csv", "--runs",
              "300000"], {sl: slow}, kind="interrupt",
              interrupt_s=25, prepare=_old_files("i.csv"), check=_untouched("i.csv")),
        Probe("Ctrl-C in plan", ["plan", sl, "-o", "p.nc"], {sl: slow}, kind="interrupt",
              interrupt_s=25, prepare=_old_files("p.nc"), check=_untouched("p.nc")),
        Probe("Ctrl-C in montecarlo (process pool)", ["montecarlo", sl, "-o", "study",
              "--samples", "300", "--runs", "400000", "--no-figures", "--overwrite"],
              {sl: slow.replace("workers = 1", "workers = 2")}, kind="interrupt",
              interrupt_s=40, prepare=_old_dir,
              check=_untouched("study/metrics.json", "study/campaign.png")),
        Probe("Ctrl-C in montecarlo --workers 2", ["montecarlo", sl, "-o", "study",
              "--workers", "2", "--samples", "300", "--runs", "400000", "--no-figures",
              "--overwrite"], {sl: slow}, kind="interrupt", interrupt_s=40, prepare=_old_dir,
              check=_untouched("study/metrics.json", "study/campaign.png")),
    ]
    return p


def classify(probe: Probe, rc, out: str, note: str | None) -> str:
    if "Traceback" in out:
        return "traceback"
    errors = [ln for ln in out.splitlines() if ln.strip().lower().startswith("error:")]
    if probe.kind == "interrupt":
        ok = rc == 130 and "interrupted" in out and note is None
        return "exit 130 interrupted" if ok else "other"
    if probe.kind == "usage":
        return "exit 2 one line" if rc == 2 and len(errors) <= 1 and "Usage" in out else "other"
    if probe.kind.startswith("help:"):
        return ("exit 2 one line" if rc == 0 and probe.kind[5:] in out
                else "exit 0 silent" if rc == 0 else "other")
    if probe.kind == "ok":
        if rc == 0:
            return "exit 0 silent" if note else "exit 2 one line"
        return "exit 2 one line" if rc == 2 and len(errors) == 1 else "other"
    if rc == 0:
        return "exit 0 silent"
    if rc == 2 and len(errors) == 1 and note is None:
        return "exit 2 one line"
    return "other"


def run_probe(probe: Probe, root: Path) -> dict:
    d = root / probe.name.replace(" ", "_").replace("/", "_")
    d.mkdir(parents=True)
    for name, text in probe.files.items():
        (d / name).write_text(text)
    if probe.prepare:
        probe.prepare(d)
    env = {**os.environ, "COLUMNS": "200", "TERM": "dumb"}
    t0 = time.perf_counter()
    proc = subprocess.Popen(command() + probe.argv, cwd=d, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=env,
                            start_new_session=True)
    if probe.interrupt_s is not None:
        try:
            proc.wait(probe.interrupt_s)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGINT)  # the whole group, as a terminal's Ctrl-C does
    try:
        out, _ = proc.communicate(timeout=probe.timeout)
        rc = proc.returncode
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        rc = "timeout"
    seconds = time.perf_counter() - t0
    note = None
    if probe.check is not None and rc != "timeout":
        try:
            note = probe.check(d)
        except Exception as exc:  # a post-check that cannot even read the output
            note = f"post-check failed: {type(exc).__name__}: {exc}"
    result = classify(probe, rc, out, note)
    if rc == "timeout":
        result = "other"
    return {"probe": probe.name, "rc": rc, "class": result, "note": note,
            "seconds": round(seconds, 1), "tail": out.strip().splitlines()[-3:]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--keep", type=Path, help="scratch folder to keep (default: a temporary one)")
    ap.add_argument("-k", default=None, help="run only probes whose name contains this")
    ap.add_argument("--json", type=Path, help="write the results here")
    args = ap.parse_args(argv)
    root = args.keep or Path(tempfile.mkdtemp(prefix="airdrop-probe-"))
    results = []
    for probe in probes():
        if args.k and args.k not in probe.name:
            continue
        r = run_probe(probe, root)
        results.append(r)
        print(f"{r['class']:22s} rc={r['rc']!s:>7} {r['seconds']:6.1f} s  {r['probe']}"
              + (f"  [{r['note']}]" if r["note"] else ""), flush=True)
    counts = {}
    for r in results:
        counts[r["class"]] = counts.get(r["class"], 0) + 1
    print("counts:", json.dumps(counts))
    if args.json:
        args.json.write_text(json.dumps({"counts": counts, "results": results}, indent=2) + "\n")
    if not args.keep:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
