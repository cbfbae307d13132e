"""One studio run in its own process: ``python -m airdrop.studio.worker FOLDER``.

The server (:mod:`airdrop.studio.jobs`) writes ``FOLDER/job.json`` (``{"scenario": {...},
"workdir": "..."}``) and starts this module in a new process group, so that cancelling a run
stops it, and the campaign's worker processes with it, at once.  The worker runs
:func:`airdrop.studio.runs.run_scenario` into ``FOLDER`` and reports on its standard output,
one JSON object a line:

``{"event": "progress", "stage": ..., "done": ..., "total": ...}``
``{"event": "done", "metrics": {...}, "files": {...}}``
``{"event": "failed", "field": ..., "value": ..., "allowed": ..., "message": ...}``

It exits when its standard input closes (the server went away), so no run outlives the studio.
"""

from __future__ import annotations

import json
import os
import sys
import threading
import traceback
from pathlib import Path


def _emit(out, event: dict) -> None:
    out.write(json.dumps(event, allow_nan=False, default=str) + "\n")
    out.flush()


def _exit_with_parent() -> None:
    try:
        while sys.stdin.buffer.read(4096):
            pass
    except (OSError, ValueError):
        pass
    os._exit(3)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    folder = Path(argv[0])
    out = sys.stdout
    sys.stdout = sys.stderr  # anything the library prints goes to the log, not the protocol
    threading.Thread(target=_exit_with_parent, name="airdrop-worker-parent", daemon=True).start()
    from ..errors import InputError

    try:
        job = json.loads((folder / "job.json").read_text(encoding="utf-8"))
        from ..scenario import parse_scenario
        from .maps import MapStore
        from .runs import run_scenario

        workdir = Path(job["workdir"])
        sc = parse_scenario(job["scenario"], "scenario")

        def progress(stage, done=None, total=None):
            _emit(out, {"event": "progress", "stage": str(stage), "done": done,
                        "total": total})

        metrics, files = run_scenario(sc, workdir, folder, MapStore(workdir), progress)
        from ..io import jsonable

        _emit(out, {"event": "done", "metrics": jsonable(metrics), "files": files})
        return 0
    except InputError as exc:
        value = exc.value if isinstance(exc.value, (int, float)) else None
        _emit(out, {"event": "failed", "field": str(exc.field), "value": value,
                    "allowed": str(exc.allowed), "message": str(exc),
                    "type": type(exc).__name__})
        return 1
    except Exception as exc:
        traceback.print_exc()
        _emit(out, {"event": "failed", "field": "run", "value": None, "allowed": "",
                    "message": "", "type": type(exc).__name__})
        return 1


if __name__ == "__main__":
    code = main()
    for stream in (sys.stdout, sys.stderr, sys.__stdout__):
        stream.flush()
    os._exit(code)  # not through interpreter shutdown: the stdin watcher is still reading
