"""Whole outputs (issue 15): study folders replaced as a whole or not at all, output paths
checked before any work, CSV tables with one row per run."""

import numpy as np
import pytest
import xarray as xr

from airdrop.errors import InputError
from airdrop.io import atomic_folder, check_output_file, check_output_folder, write_dataset


def _tree(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def _earlier_run(folder):
    folder.mkdir()
    (folder / "metrics.json").write_text("seed 1\n")
    (folder / "campaign.png").write_text("seed 1 figure\n")


def test_new_folder_appears_only_on_success(tmp_path):
    target = tmp_path / "a" / "study"
    with atomic_folder(target) as tmp:
        assert tmp.parent == target.parent and tmp.name.startswith(".study.")
        (tmp / "metrics.json").write_text("x")
        assert not target.exists()  # nothing visible under the name until the end
    assert _tree(target) == ["metrics.json"]
    assert _tree(target.parent) == ["study", "study/metrics.json"]  # no temporary left


def test_folder_with_files_is_refused_before_the_work(tmp_path):
    target = tmp_path / "study"
    _earlier_run(target)
    ran = []
    with pytest.raises(InputError, match="--out.*already holds files.*--overwrite"):
        with atomic_folder(target, field="--out"):
            ran.append(1)
    assert not ran
    assert (target / "metrics.json").read_text() == "seed 1\n"
    assert _tree(tmp_path) == ["study", "study/campaign.png", "study/metrics.json"]


def test_empty_existing_folder_is_used(tmp_path):
    target = tmp_path / "study"
    target.mkdir()
    with atomic_folder(target) as tmp:
        (tmp / "x").write_text("1")
    assert _tree(target) == ["x"]


def test_overwrite_replaces_the_folder_as_a_whole(tmp_path):
    """A --no-figures rerun must not leave the earlier run's figure beside its new metrics."""
    target = tmp_path / "study"
    _earlier_run(target)
    with atomic_folder(target, overwrite=True) as tmp:
        (tmp / "metrics.json").write_text("seed 2\n")
        assert (target / "campaign.png").exists()  # untouched until the run has succeeded
    assert _tree(target) == ["metrics.json"]
    assert (target / "metrics.json").read_text() == "seed 2\n"
    assert _tree(tmp_path) == ["study", "study/metrics.json"]


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_failure_or_interrupt_keeps_the_earlier_folder(tmp_path, exc):
    target = tmp_path / "study"
    _earlier_run(target)
    with pytest.raises(type(exc)):
        with atomic_folder(target, overwrite=True) as tmp:
            (tmp / "metrics.json").write_text("seed 2, half done\n")
            raise exc
    assert (target / "metrics.json").read_text() == "seed 1\n"
    assert _tree(tmp_path) == ["study", "study/campaign.png", "study/metrics.json"]


def test_folder_that_is_a_file_or_under_a_file(tmp_path):
    (tmp_path / "afile").write_text("x")
    with pytest.raises(InputError, match="is a file; must be a folder"):
        check_output_folder("--out", tmp_path / "afile")
    with pytest.raises(InputError, match=r"-o.*afile is a file, not a folder"):
        check_output_folder("-o", tmp_path / "afile" / "sub")
    assert not (tmp_path / "afile" / "sub").exists()


def test_check_output_file(tmp_path):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "d.csv").mkdir()
    with pytest.raises(InputError, match="--impacts.*must end in .csv or .nc"):
        check_output_file("--impacts", tmp_path / "i.txt", (".csv", ".nc"))
    with pytest.raises(InputError, match="--impacts.*is a folder"):
        check_output_file("--impacts", tmp_path / "d.csv", (".csv",))
    with pytest.raises(InputError, match="--plot.*afile is a file, not a folder"):
        check_output_file("--plot", tmp_path / "afile" / "deep" / "p.png", (".png",))
    # folders that do not exist yet are fine (they are created when the file is written)
    assert check_output_file("--out", tmp_path / "new" / "x.nc", (".nc",))
    assert not (tmp_path / "new").exists()


def test_csv_has_one_row_per_run(tmp_path):
    """The impact table of `simulate --impacts x.csv` had 3 rows per run (one per velocity
    component): vector variables now become columns."""
    n = 4
    ds = xr.Dataset({"impact_x_m": ("run", np.arange(n, dtype=float)),
                     "impact_velocity_ms": (("run", "component"), np.arange(3 * n).reshape(n, 3))},
                    coords={"run": np.arange(n), "component": ["north", "east", "up"]})
    write_dataset(ds, tmp_path / "i.csv")
    lines = (tmp_path / "i.csv").read_text().splitlines()
    assert lines[0] == ("run,impact_x_m,impact_velocity_ms_north,impact_velocity_ms_east,"
                        "impact_velocity_ms_up")
    assert len(lines) == n + 1
    assert lines[2] == "1,1.0,3,4,5"
    assert "component" in ds.dims  # the caller's dataset is left alone


def _running(pid: int) -> bool:
    """Whether process ``pid`` still runs (a zombie, ended but not yet reaped, does not)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError):  # gone (reading a vanishing entry: ESRCH)
        return False


def test_stop_pool_does_not_wait_for_the_queued_tasks():
    """On Ctrl-C, `with ProcessPoolExecutor` used to wait for every queued chunk of the
    campaign (here 6 x 60 s on 2 workers: 3 minutes) before the interrupt got through."""
    import multiprocessing
    import time
    from concurrent.futures import ProcessPoolExecutor

    from airdrop.executors import ignore_interrupts, stop_pool

    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn"),
                                 initializer=ignore_interrupts) as pool:
            futures = [pool.submit(time.sleep, 60) for _ in range(6)]
            try:
                while not any(f.running() for f in futures):
                    time.sleep(0.05)
                procs = list(pool._processes.values())
                raise KeyboardInterrupt  # what the parent's wait raises on Ctrl-C
            except BaseException:
                stop_pool(pool)
                raise
    assert time.perf_counter() - t0 < 50  # start-up of two spawned workers, not 180 s
    # terminated: a moment to exit, not the 60 s of its sleep.  Asked of the OS, not of
    # Process.is_alive(): the pool's own thread reaps the workers too, and a Process object
    # whose child was reaped by the other thread reads "alive" for ever (waitpid: ECHILD).
    deadline = time.monotonic() + 10
    while any(_running(p.pid) for p in procs) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_running(p.pid) for p in procs)
