"""Rerun the thesis's Chapter 5 (and Tables 3.1-3.4) and set every result beside the thesis's.

:func:`run` writes, into one folder, ``report.md`` (tables thesis | ours | verdict, the checks
of the reproduction issue, every figure, every stand-in choice), ``results.json`` (the same
numbers, machine-readable, with the thesis's values under ``thesis``) and ``figures/*.png``, plus
each Monte Carlo case's ``metrics.json`` and ``impacts.csv``.  ``airdrop
reproduce --out DIR [--quick]`` is a thin shell over it.

Each case is a scenario dict (:mod:`.cases`) run through :func:`airdrop.study.run_study`; the
back-propagation cases use the planner and :func:`airdrop.descend_main` directly, the BVP tables
:func:`airdrop.planner.bvp_compare.compare`.  The road-network case (Table 5.2) is the bundled
Kotka road scenario of ``airdrop demo`` at the thesis's sizes (:mod:`.roads`).

Campaigns run in spawned worker processes in the full run, so a script calling :func:`run` needs
the ``if __name__ == "__main__":`` guard.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from .._version import __version__
from ..errors import InputError
from ..io import write_json, write_text
from .backprop import run_backprop
from .bvp import run_bvp
from .cases import sizes
from .dispersion import run_dispersion
from .exclusion import run_exclusion
from .learning import run_learning
from .multizone import run_multizone
from .roads import run_roads
from .part import Part
from .checks import evaluate_all
from .report import render, verdicts
from .thesis import SOURCES, THESIS

#: The parts in the order they run.
PARTS = ("backprop", "bvp", "dispersion", "exclusion", "multizone", "roads", "learning")
#: Rough wall time of each part with --quick on the 2-core machine [s], to share the parts
#: between processes.
QUICK_SECONDS = {"backprop": 12.0, "bvp": 3.0, "dispersion": 80.0, "exclusion": 52.0,
                 "multizone": 44.0, "roads": 25.0, "learning": 250.0}


def _run_part(name: str, quick: bool, out: Path, say) -> Part:
    sz = sizes(quick)
    if name == "backprop":
        return run_backprop(sz, out, say)
    if name == "bvp":
        return run_bvp(sz, say)
    if name == "dispersion":
        return run_dispersion(sz, out, say)
    if name == "exclusion":
        return run_exclusion(sz, out, say)
    if name == "learning":
        return run_learning(sz, out, say)
    if name == "roads":
        return run_roads(sz, out, say)
    return run_multizone(sz, out, say)


def _run_group(names, quick: bool, out: str, queue) -> dict:
    """Worker process: run ``names`` in turn, telling ``queue`` what happens."""
    done = {}
    for name in names:
        queue.put(("start", name, None, None))
        done[name] = _run_part(name, quick, Path(out),
                               lambda stage, d=None, t=None: queue.put(("stage", stage, d, t)))
        queue.put(("done", name, None, None))
    return done


def _groups(parts, n: int) -> list:
    """Share ``parts`` among ``n`` processes, longest first onto the least loaded."""
    groups, load = [[] for _ in range(n)], [0.0] * n
    for name in sorted(parts, key=lambda p: -QUICK_SECONDS.get(p, 10.0)):
        k = load.index(min(load))
        groups[k].append(name)
        load[k] += QUICK_SECONDS.get(name, 10.0)
    return [sorted(g, key=parts.index) for g in groups if g]


def _run_parallel(parts, quick, out, report, n) -> dict:
    """The parts in ``n`` spawned processes (each runs its campaigns serially)."""
    import multiprocessing
    import queue as queue_mod
    from concurrent.futures import ProcessPoolExecutor, wait

    from ..executors import ignore_interrupts, stop_pool

    ctx = multiprocessing.get_context("spawn")
    done, finished = {}, 0
    with ctx.Manager() as manager:
        q = manager.Queue()
        with ProcessPoolExecutor(max_workers=n, mp_context=ctx,
                                 initializer=ignore_interrupts) as pool:
            try:
                futures = [pool.submit(_run_group, g, quick, str(out), q)
                           for g in _groups(parts, n)]
                pending = set(futures)
                while pending:
                    try:
                        kind, text, d, t = q.get(timeout=0.2)
                    except queue_mod.Empty:
                        _, pending = wait(pending, timeout=0)
                        continue
                    if kind == "stage":
                        report(text, d, t)
                    else:
                        finished += kind == "done"
                        report(text, finished, len(parts))
                for f in futures:
                    done.update(f.result())
            except BaseException:  # Ctrl-C or a failed part: stop the others now
                stop_pool(pool)
                raise
    return {name: done[name] for name in parts}


def _out_dir(out) -> Path:
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", str(out), "must be a directory (or not exist yet)")
    return out


def run(out, quick: bool = False, progress=None, parts=PARTS, processes: int | None = None
        ) -> dict:
    """Rerun the reproduction into ``out``; returns the document written to results.json.

    Parameters
    ----------
    out : path
        Output folder (created).
    quick : bool
        Reduced N and runs (CI): every case, under 3 minutes on 2 cores.
    progress : callable, optional
        ``progress(stage, done, total)``.  When ``stage`` is a part's name (or ``"writing the
        report"``), ``done`` of ``total`` parts are finished; otherwise it describes a step
        inside a part, with ``done``/``total`` runs flown while a campaign flies (else None).
    parts : sequence of str
        Which parts of :data:`PARTS` to run (all by default).
    processes : int, optional
        Processes the parts are shared among.  Default: with ``quick``, up to 2 (the cores
        available), each flying its campaigns serially; the full run runs the parts one after
        the other, each campaign on all cores.  The numbers do not depend on it.
    """
    out = _out_dir(out)
    parts = list(parts)
    bad = [p for p in parts if p not in PARTS]
    if bad or not parts:
        raise InputError("parts", bad or parts, f"must be among {', '.join(PARTS)}")
    if processes is None:
        processes = min(2, os.cpu_count() or 1, len(parts)) if quick else 1
    out.mkdir(parents=True, exist_ok=True)
    report = progress or (lambda stage, done=None, total=None: None)
    t0 = time.perf_counter()
    if processes > 1:
        done = _run_parallel(parts, quick, out, report, int(processes))
    else:
        done = {}
        for k, name in enumerate(parts):
            report(name, k, len(parts))
            done[name] = _run_part(name, quick, out, report)
    report("writing the report", len(parts), len(parts))
    sz = sizes(quick)
    results = {name: part.results for name, part in done.items()}
    meta = {"quick": bool(quick), "version": __version__, "cpu_count": os.cpu_count(),
            "processes": int(processes), "seconds": time.perf_counter() - t0,
            "part_seconds": {n: p.seconds for n, p in done.items()},
            "sizes": sz.__dict__}
    vmap = verdicts(results)
    diag = {n: p.diagnostics for n, p in done.items()}
    checklist = evaluate_all(results, diag)
    doc = {**results, "meta": meta, "thesis": THESIS, "thesis_sources": SOURCES,
           "verdicts": vmap, "checks": checklist, "diagnostics": diag,
           "choices": {n: p.notes for n, p in done.items()}}
    write_json(out / "results.json", doc)
    write_text(out / "report.md", render(results, done, checklist, vmap, meta))
    return doc


__all__ = ["run", "PARTS"]
