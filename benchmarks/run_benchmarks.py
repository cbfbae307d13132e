"""Run airdrop's throughput benchmarks and write benchmarks/results.json.

Usage: python benchmarks/run_benchmarks.py [--quick] [--peers] [--skip-planner] [--out FILE.json]

The figures come from :func:`airdrop.benchmarks.run` (the same code as ``airdrop bench``); see
its docstring for what each figure measures.  Speed is measured here, never in timed tests.
"""

import argparse
import json
from pathlib import Path

from airdrop.benchmarks import run
from airdrop.io import write_text


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller batches")
    ap.add_argument("--out", type=Path, default=Path(__file__).with_name("results.json"))
    ap.add_argument("--skip-planner", action="store_true",
                    help="keep the planner figures already in --out, rerun the rest")
    ap.add_argument("--peers", action="store_true",
                    help="also RocketPy and solve_ivp side by side (pip install 'airdrop[peers]')")
    args = ap.parse_args()
    figures = run(quick=args.quick, planner=not args.skip_planner, peers=args.peers)
    if args.skip_planner and args.out.is_file():
        old = json.loads(args.out.read_text())
        figures = {**{k: v for k, v in old.items() if k.startswith(("planner", "bvp"))},
                   **figures}
    write_text(args.out, json.dumps(figures, indent=2) + "\n")
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
