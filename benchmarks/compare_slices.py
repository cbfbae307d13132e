"""Slices of two source trees side by side: the planner benchmark's run, saved and compared.

Run the benchmark's planner (3D grid wind of ``airdrop.benchmarks``, 120 x 120 bins, 4 m
slices from 1,000 m to 240 m) in the tree on ``PYTHONPATH`` and save its slices and BVP
results, then compare two such files (issue 18: a change of the planner's algorithm keeps the
slices within 1e-3 relative L1 per level and the BVP misses under 0.01 m)::

    PYTHONPATH=/path/to/main/src python benchmarks/compare_slices.py save main.npz -n 200000
    PYTHONPATH=src python benchmarks/compare_slices.py save mine.npz -n 200000
    python benchmarks/compare_slices.py compare mine.npz main.npz

The relative L1 distance of a level is ``sum |P_a - P_b| / sum P_b`` over its bins, ``P`` the
probability per bin (density times bin area; the bins of both runs have the same shape and
edges within millimetres).  Wall times and descents per sample are printed with each run.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def save(path: str, samples: int) -> dict:
    from airdrop.benchmarks import _grid_wind
    from airdrop.distributions import Gaussian, ImpactDistribution
    from airdrop.planner import PlannerSettings, plan

    wind = _grid_wind(None)
    dist = ImpactDistribution([Gaussian((0.0, 0.0), ((1e5, 0.0), (0.0, 1e5)))])
    plan(dist, wind, settings=PlannerSettings(samples=2000, bins=(120, 120)))  # compile
    t = time.perf_counter()
    r = plan(dist, wind, settings=PlannerSettings(samples=samples, bins=(120, 120)))
    wall = time.perf_counter() - t
    b, s = r.bvp, r.slices
    np.savez(path, density=s.density, x_edges_m=s.x_edges_m, y_edges_m=s.y_edges_m,
             start_xy=b.start_xy, miss_m=b.miss_m, converged=b.converged,
             iterations=b.iterations)
    # before issue 18 a plan also ran a bounds and a binning pass besides the BVPs' descents
    descents = getattr(r, "descents_per_sample", b.evaluations / samples + 2.0)
    return {"wall_s": wall, "seconds": r.seconds, "descents_per_sample": descents,
            "mean_shots": float(b.iterations.mean()), "not_converged": int((~b.converged).sum()),
            "max_miss_m": float(b.miss_m[b.converged].max())}


def compare(a_path: str, b_path: str) -> dict:
    a, b = np.load(a_path), np.load(b_path)

    def prob(f):
        area = (np.diff(f["x_edges_m"], axis=1)[:, :, None]
                * np.diff(f["y_edges_m"], axis=1)[:, None, :])
        return f["density"] * area

    pa, pb = prob(a), prob(b)
    l1 = np.abs(pa - pb).sum(axis=(1, 2)) / pb.sum(axis=(1, 2))
    return {"rel_l1_max": float(l1.max()), "rel_l1_mean": float(l1.mean()),
            "rel_l1_worst_level": int(l1.argmax()),
            "edges_max_diff_m": float(max(np.abs(a["x_edges_m"] - b["x_edges_m"]).max(),
                                          np.abs(a["y_edges_m"] - b["y_edges_m"]).max())),
            "start_max_diff_m": float(np.abs(a["start_xy"] - b["start_xy"]).max()),
            "max_miss_m": [float(f["miss_m"][f["converged"]].max()) for f in (a, b)]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("save")
    s.add_argument("out")
    s.add_argument("-n", "--samples", type=int, default=200_000)
    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    args = ap.parse_args()
    res = save(args.out, args.samples) if args.cmd == "save" else compare(args.a, args.b)
    print(json.dumps(res))


if __name__ == "__main__":
    main()
