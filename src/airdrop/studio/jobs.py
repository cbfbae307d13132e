"""Background runs of the studio: plan + closed-loop Monte Carlo, one at a time, cancellable.

A run goes in its own process (:mod:`airdrop.studio.worker`, a new process group), so that
*Cancel* stops it within a second however long its Monte Carlo is: the server kills the group,
the campaign's worker processes included.  The run writes into a hidden staging folder
``<workdir>/studio-runs/.<id>.partial/``; only a run that finished is renamed to
``studio-runs/<id>/``, with its record ``run.json`` (state, metrics, files) written last.  A run
that failed or was cancelled leaves only ``studio-runs/<id>/run.json`` saying so: no folder of
outputs that looks finished.  :meth:`JobManager.list` reads these records back, so the page
finds the runs of earlier launches too.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError
from ..io import write_text
from .messages import PageError, page_error

#: Share of the progress bar per stage before flying; flying fills the rest up to WRITING.
STAGE_FRACTIONS = {"costmap": 0.05, "setup": 0.10, "planning": 0.45, "flying": 0.45,
                   "writing": 0.92}
#: States a run can be in.
STATES = ("queued", "running", "done", "failed", "cancelled")
#: The record of a run in its folder.
RECORD = "run.json"
#: Files a finished run offers for download: link label -> file name.
LINKS = {"impacts.geojson": "impacts.geojson", "impacts.csv": "impacts.csv",
         "metrics.json": "metrics.json", "summary.md": "summary.md",
         "scenario.toml": "scenario.toml"}
#: Seconds between SIGTERM and SIGKILL of a cancelled run's processes.
KILL_GRACE_S = 2.0
_ID = re.compile(r"^\d{8}-\d{6}-[0-9a-f]{6}$")


@dataclass
class Job:
    """State of one run, as reported to the page."""

    id: str
    folder: Path
    name: str = ""
    state: str = "queued"
    stage: str = "queued"
    fraction: float = 0.0
    error: dict | None = None       # {"detail", "field"} in the page's words
    metrics: dict = field(default_factory=dict)
    files: dict = field(default_factory=dict)  # label -> file name inside ``folder``
    started: float = field(default_factory=time.time)
    seconds: float | None = None
    proc: subprocess.Popen | None = field(default=None, repr=False)
    cancel_requested: bool = False
    finished: threading.Event = field(default_factory=threading.Event, repr=False)

    @property
    def started_iso(self) -> str:
        return time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(self.started))

    def message(self) -> str:
        if self.error:
            return self.error["detail"]
        return {"done": "finished", "cancelled": "cancelled"}.get(self.state, self.stage)

    def url(self, name: str) -> str:
        return f"/api/run/{self.id}/files/{name}"

    def summary(self) -> dict:
        """One row of ``GET /api/runs``."""
        return {"id": self.id, "state": self.state, "name": self.name,
                "started": self.started_iso, "progress": round(self.fraction, 4),
                "message": self.message(), "files": dict(self.files)}

    def report(self) -> dict:
        """``GET /api/run/{id}``."""
        out = {"id": self.id, "state": self.state, "name": self.name,
               "started": self.started_iso, "stage": self.stage,
               "fraction": round(self.fraction, 4), "progress": round(self.fraction, 4),
               "message": self.message(),
               "error": self.error["detail"] if self.error else None,
               "field": self.error["field"] if self.error else None,
               "metrics": self.metrics, "seconds": self.seconds,
               "files": {k: self.url(v) for k, v in self.files.items()}}
        if self.state == "done":
            out["links"] = {k: self.url(v) for k, v in LINKS.items()
                            if v in self.files.values()}
            if "layers.geojson" in self.files.values():
                out["layers"] = f"/api/run/{self.id}/layers"
        return out

    def record(self, state: str | None = None) -> dict:
        """What ``studio-runs/<id>/run.json`` keeps (``state`` overrides the job's own)."""
        return {"id": self.id, "state": state or self.state, "name": self.name,
                "started": self.started, "seconds": self.seconds, "error": self.error,
                "metrics": self.metrics, "files": self.files}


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


def _worker_env() -> dict:
    """The server's environment, with this copy of airdrop first on the worker's path."""
    env = dict(os.environ)
    here = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join([here] + [p for p in env.get("PYTHONPATH", "").split(
        os.pathsep) if p])
    return env


def _from_record(folder: Path) -> Job | None:
    try:
        rec = json.loads((folder / RECORD).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(rec, dict) or rec.get("state") not in ("done", "failed", "cancelled"):
        return None
    job = Job(folder.name, folder, name=str(rec.get("name", "")), state=rec["state"],
              stage=rec["state"], fraction=1.0 if rec["state"] == "done" else 0.0,
              error=rec.get("error"), metrics=rec.get("metrics") or {},
              files=rec.get("files") or {}, started=float(rec.get("started") or 0.0),
              seconds=rec.get("seconds"))
    if job.state == "done":
        # what a finished run offers is what is there (a file deleted by hand is not linked)
        job.files = {k: v for k, v in job.files.items() if (folder / v).is_file()}
    job.finished.set()
    return job


class JobManager:
    """Runs at most one job at a time; knows this launch's jobs and earlier ones on disk.

    Parameters
    ----------
    root : Path
        ``<workdir>/studio-runs``.
    workdir : Path
        The working folder (the worker resolves the scenario's files against it).
    roots : sequence of Path
        Folders cut from error messages (:func:`~.messages.page_error`).
    """

    def __init__(self, root: Path, workdir: Path | None = None, roots=()):
        self.root = Path(root)
        self.workdir = Path(workdir) if workdir is not None else self.root.parent
        self.roots = tuple(roots) or (self.workdir,)
        self.jobs: dict[str, Job] = {}
        self._lock = threading.Lock()

    # -- starting and stopping ---------------------------------------------------------------
    def start(self, scenario: dict, name: str = "", files=()) -> Job:
        """Start a run of ``scenario`` (a validated scenario as a JSON-ready dict).

        ``files`` are the files the scenario names: none of their lines appears in an error.
        Raises :class:`JobBusy` while another run goes.
        """
        with self._lock:
            busy = [j for j in self.jobs.values() if j.state in ("queued", "running")]
            if busy:
                raise JobBusy("run", busy[0].id, "one run at a time: wait until it finishes "
                              "or cancel it")
            jid = time.strftime("%Y%m%d-%H%M%S-") + uuid.uuid4().hex[:6]
            job = Job(jid, self.root / jid, name=name)
            self.jobs[jid] = job
        staging = self.root / f".{jid}.partial"
        staging.mkdir(parents=True)
        write_text(staging / "job.json", json.dumps({"scenario": scenario,
                                                     "workdir": str(self.workdir)}))
        log = open(staging / "worker.log", "wb")
        try:  # -P: nothing in the working folder can shadow airdrop's modules
            job.proc = subprocess.Popen(
                [sys.executable, "-P", "-m", "airdrop.studio.worker", str(staging)],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=log,
                cwd=str(self.workdir), env=_worker_env(), start_new_session=True)
        except OSError as exc:
            job.error = {"detail": f"The run could not be started ({exc.strerror})",
                         "field": "run"}
            self._settle(job, staging, "failed")
            job.finished.set()
            return job
        finally:
            log.close()
        threading.Thread(target=self._follow, args=(job, staging, tuple(files)),
                         name=f"airdrop-studio-run-{jid}", daemon=True).start()
        return job

    def _follow(self, job: Job, staging: Path, files) -> None:
        try:
            self._follow_events(job, staging, files)
        except Exception as exc:  # the page must never see a run stuck "running"
            job.error = page_error(exc)
            self._settle(job, staging, "failed")
            job.finished.set()

    def _follow_events(self, job: Job, staging: Path, files) -> None:
        t0 = time.perf_counter()
        result, failure = None, None
        for line in job.proc.stdout:
            try:
                ev = json.loads(line)
            except ValueError:
                continue
            kind = ev.get("event")
            if kind == "progress":
                job.state = "running"
                done, total = ev.get("done"), ev.get("total")
                job.stage = ev["stage"] if total is None else f"{ev['stage']} {done}/{total}"
                job.fraction = max(job.fraction, fraction_for(ev["stage"], done, total))
            elif kind == "done":
                result = ev
            elif kind == "failed":
                failure = ev
        rc = job.proc.wait()
        job.proc.stdout.close()
        job.seconds = time.perf_counter() - t0
        if job.cancel_requested:
            state = "cancelled"
            job.error = None
        elif result is not None and rc == 0:
            state = "done"
            job.metrics, job.files = result["metrics"], result["files"]
        else:
            state = "failed"
            if failure is not None and failure.get("message"):
                exc = InputError(failure["field"], failure.get("value"), failure["allowed"],
                                 message=failure["message"])
            elif failure is not None:  # not bad input: only the exception's type is told
                exc = type(str(failure.get("type") or "Error"), (Exception,), {})()
            else:
                exc = PageError("run", None, "", message=f"The run stopped unexpectedly "
                                f"(exit code {rc}); the server's log has the details")
            job.error = page_error(exc, roots=self.roots, files=files)
            self._log_tail(staging)
        self._settle(job, staging, state)
        job.finished.set()

    def _log_tail(self, staging: Path) -> None:
        try:
            tail = (staging / "worker.log").read_text("utf-8", "replace")[-4000:]
        except OSError:
            return
        if tail.strip():
            print(f"airdrop studio: run {staging.name} failed; its log:\n{tail}",
                  file=sys.stderr)

    def _settle(self, job: Job, staging: Path, state: str) -> None:
        """Make the run's folder say what happened, whole, then let the page see ``state``.

        Outputs are kept only for a finished run; the job reads ``done``, ``failed`` or
        ``cancelled`` only once its folder is in its final form (no ``.partial`` left).
        """
        try:
            if state == "done":
                (staging / "job.json").unlink(missing_ok=True)
                write_text(staging / RECORD, json.dumps(job.record(state), allow_nan=False,
                                                        default=str))
                os.replace(staging, job.folder)
                job.fraction = 1.0
            else:
                shutil.rmtree(staging, ignore_errors=True)
                job.files = {}
                write_text(job.folder / RECORD, json.dumps(job.record(state), allow_nan=False,
                                                           default=str))
        except OSError as exc:
            state = "failed"
            job.error = {"detail": f"The run's folder could not be written ({exc.strerror})",
                         "field": "run"}
        job.state = job.stage = state

    def cancel(self, jid: str, wait_s: float = 10.0) -> Job:
        """Stop a queued or running job (its whole process group) and wait for it to end."""
        job = self.get(jid)
        if job is None:
            raise KeyError(jid)
        if job.state not in ("queued", "running") or job.proc is None:
            raise JobBusy("run", jid, f"is {job.state}: only a queued or running run can be "
                          "cancelled")
        job.cancel_requested = True
        self._kill(job.proc)
        job.finished.wait(wait_s)
        return job

    @staticmethod
    def _kill(proc: subprocess.Popen) -> None:
        for sig, grace in ((signal.SIGTERM, KILL_GRACE_S), (signal.SIGKILL, KILL_GRACE_S)):
            try:
                os.killpg(proc.pid, sig)  # the worker leads its own group
            except ProcessLookupError:
                return
            except PermissionError:
                proc.send_signal(sig)
            try:
                proc.wait(grace)
            except subprocess.TimeoutExpired:
                continue
            try:  # the campaign's own processes, if any outlived their parent
                os.killpg(proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            return

    def shutdown(self) -> None:
        """Cancel every running job (the server is stopping)."""
        for job in list(self.jobs.values()):
            if job.state in ("queued", "running") and job.proc is not None:
                job.cancel_requested = True
                self._kill(job.proc)
                job.finished.wait(5.0)

    # -- looking up --------------------------------------------------------------------------
    def get(self, jid: str) -> Job | None:
        job = self.jobs.get(jid)
        if job is None and _ID.match(str(jid)):
            job = _from_record(self.root / jid)
        return job

    def list(self) -> dict:
        """``GET /api/runs``: this launch's runs and earlier ones, newest first."""
        jobs = dict(self.jobs)
        if self.root.is_dir():
            for p in self.root.iterdir():
                if p.name not in jobs and _ID.match(p.name) and p.is_dir():
                    job = _from_record(p)
                    if job is not None:
                        jobs[p.name] = job
        rows = sorted(jobs.values(), key=lambda j: (j.started, j.id), reverse=True)
        running = next((j.id for j in rows if j.state in ("queued", "running")), None)
        return {"runs": [j.summary() for j in rows], "running": running}
