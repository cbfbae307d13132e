"""Background runs of the studio: plan + closed-loop Monte Carlo, one at a time.

A run goes in a daemon thread of the server process (the numerical kernels release the GIL, so
the page stays responsive); its progress, metrics and output files are read back by
``GET /api/run/{id}``.  Each run writes into its own folder ``<workdir>/studio-runs/<id>/``.
"""

from __future__ import annotations

import threading
import time
import traceback
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from ..errors import InputError

#: Share of the progress bar per stage before flying; flying fills the rest up to WRITING.
STAGE_FRACTIONS = {"costmap": 0.05, "setup": 0.10, "planning": 0.45, "flying": 0.45,
                   "writing": 0.92}


@dataclass
class Job:
    """State of one run, as reported to the page."""

    id: str
    folder: Path
    state: str = "queued"           # queued, running, done, failed
    stage: str = "queued"
    fraction: float = 0.0
    error: str | None = None
    metrics: dict = field(default_factory=dict)
    files: dict = field(default_factory=dict)  # name -> file name inside ``folder``
    started: float = field(default_factory=time.time)
    seconds: float | None = None

    def report(self) -> dict:
        return {"id": self.id, "state": self.state, "stage": self.stage,
                "fraction": round(self.fraction, 4), "error": self.error,
                "metrics": self.metrics, "seconds": self.seconds,
                "files": {k: f"/api/run/{self.id}/files/{v}" for k, v in self.files.items()}}


class JobBusy(InputError):
    """A run is still going (HTTP 409)."""


def fraction_for(stage: str, done=None, total=None) -> float:
    """Progress fraction in [0, 1] for a :func:`airdrop.study.run_study` progress call."""
    if stage == "flying" and total:
        lo, hi = STAGE_FRACTIONS["flying"], STAGE_FRACTIONS["writing"]
        return lo + (hi - lo) * min(max(done or 0, 0), total) / total
    if stage.startswith("planning"):
        return STAGE_FRACTIONS["planning"] - 0.2
    if stage == "writing":
        return STAGE_FRACTIONS["writing"]
    if stage == "costmap":
        return STAGE_FRACTIONS["costmap"]
    return STAGE_FRACTIONS["setup"]


class JobManager:
    """Runs at most one job at a time; keeps every job's state for the session."""

    def __init__(self, root: Path):
        self.root = Path(root)
        self.jobs: dict[str, Job] = {}
        self._lock = threading.Lock()

    def start(self, work: Callable[[Job, Callable], tuple[dict, dict]]) -> Job:
        """Start ``work(job, progress) -> (metrics, files)`` in a thread.

        ``progress(stage, done=None, total=None)`` updates the job.  Raises :class:`JobBusy`
        while another job runs.
        """
        with self._lock:
            busy = [j for j in self.jobs.values() if j.state in ("queued", "running")]
            if busy:
                raise JobBusy("run", busy[0].id, "one run at a time: wait until it finishes")
            jid = time.strftime("%Y%m%d-%H%M%S-") + uuid.uuid4().hex[:6]
            job = Job(jid, self.root / jid)
            self.jobs[jid] = job

        def progress(stage, done=None, total=None):
            job.stage = stage if total is None else f"{stage} {done}/{total}"
            job.fraction = max(job.fraction, fraction_for(stage, done, total))

        def target():
            job.state = "running"
            t0 = time.perf_counter()
            try:
                job.metrics, job.files = work(job, progress)
                job.fraction, job.stage, job.state = 1.0, "done", "done"
            except InputError as exc:
                job.error, job.state = str(exc), "failed"
            except Exception as exc:  # reported to the page; the server keeps serving
                job.error = f"{type(exc).__name__}: {exc}".splitlines()[0]
                job.state = "failed"
                traceback.print_exc()
            job.seconds = time.perf_counter() - t0

        threading.Thread(target=target, name=f"airdrop-studio-run-{jid}", daemon=True).start()
        return job

    def get(self, jid: str) -> Job | None:
        return self.jobs.get(jid)
