"""A study killed at any point by SIGKILL and run again ends with the files of an uninterrupted run.

The kill points are deterministic: ``SHIPBALANCE_CRASH_AFTER=k`` makes the pipeline SIGKILL itself at its
k-th crash point (``diagrams.studies.tasks.crash_point``: after each finished task, each file written into
its temporary folder, the commit, each file moved into the output, each step of the clean-up), so no test
depends on timing or machine load. The study is the bundled sample cut to one subject's two trials, run
serially (``tests/crash_helpers.py``), about 8 s a run on a quiet two-core machine.
"""

import fcntl
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from data_io.errors import ParameterError
from sysid import pipeline
from diagrams.studies.tasks import CRASH_AFTER, CRASH_TRACE

ROOT = Path(__file__).resolve().parents[1]
RNG = np.random.default_rng(31)  # issue 31: the kill points drawn below


def _run(output, stage="study", crash_after=None, trace=None):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "SOURCE_DATE_EPOCH": "0"}  # PDFs without a creation time
    env.pop(CRASH_AFTER, None)
    env.pop(CRASH_TRACE, None)
    if crash_after is not None:
        env[CRASH_AFTER] = str(crash_after)
    if trace is not None:
        env[CRASH_TRACE] = str(trace)
    return subprocess.run([sys.executable, "-m", "tests.crash_helpers", str(output), stage], cwd=ROOT, env=env,
                          capture_output=True, text=True)


def _files(folder: Path) -> dict:
    """Every file below ``folder``: relative path -> bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _assert_same_as(reference: dict, output: Path):
    files = _files(output)
    assert sorted(files) == sorted(reference)
    different = [name for name in files if files[name] != reference[name]]
    assert not different, different
    assert not list(output.parent.glob(".*partial")), "a temporary folder is left beside the output"
    assert not [p for p in output.rglob("*") if p.name.endswith((".tmp", ".new"))], "a partial file is left"


@pytest.mark.slow
def test_a_study_killed_anywhere_and_run_again_equals_an_uninterrupted_run(tmp_path):
    # the uninterrupted runs: a new output folder, and one holding an earlier run's processing (moved into
    # file by file); both end with the same files
    processed = tmp_path / "processed" / "results"
    run = _run(processed, "process")
    assert run.returncode == 0, run.stderr[-2000:]
    reference_output = tmp_path / "reference" / "results"
    shutil.copytree(processed, reference_output)
    trace = tmp_path / "trace.txt"
    run = _run(reference_output, trace=trace)
    assert run.returncode == 0, run.stderr[-2000:]
    reference = _files(reference_output)
    assert "pages/subject01_trial2.pdf" in reference and "summary.txt" in reference
    points = [line.split(" ", 1)[1] for line in trace.read_text().splitlines()]
    committed = points.index("committed") + 1  # crash points are numbered from 1
    moves = [k + 1 for k, label in enumerate(points) if label.startswith("moved ")]
    assert committed > 8 and len(moves) > 20  # tasks and files before the commit, the files after

    # (early) killed while its tasks run or it writes its temporary folder, into a new output folder
    early = int(RNG.integers(2, committed))
    # (late) killed between two of the files moved into an existing output folder, trial files newer than the
    # aggregates; and the rerun killed in turn while it completes that move
    late = int(RNG.choice(moves[1:-1]))
    # (last) killed after the move, while the temporary folder is cleaned up
    last = len(points)
    for name, start, kill, kill_rerun in (("early", None, early, None), ("late", processed, late, 2),
                                          ("last", processed, last, None)):
        output = tmp_path / name / "results"
        if start is not None:
            shutil.copytree(start, output)
        killed = _run(output, crash_after=kill)
        assert killed.returncode == -9, (name, kill, killed.stderr[-2000:])
        assert list(output.parent.glob(".*partial")), (name, kill)  # it was killed in the middle
        if kill_rerun is not None:
            assert _run(output, crash_after=kill_rerun).returncode == -9
        rerun = _run(output)
        assert rerun.returncode == 0, (name, kill, rerun.stderr[-2000:])
        _assert_same_as(reference, output)


@pytest.mark.slow
def test_process_stage_killed_after_its_first_task_and_run_again_equals_an_uninterrupted_run(tmp_path):
    reference_output = tmp_path / "reference" / "results"
    assert _run(reference_output, "process").returncode == 0
    output = tmp_path / "killed" / "results"
    assert _run(output, "process", crash_after=2).returncode == -9
    assert not output.exists() and list(output.parent.glob(".*partial"))
    assert _run(output, "process").returncode == 0
    _assert_same_as(_files(reference_output), output)


def _partial(parent: Path, output_name: str, token: str, *, lock: str | None = "ours", commit=None,
             files=()) -> Path:
    folder = parent / f".{output_name}.{token}.partial"
    folder.mkdir()
    if lock == "ours":
        (folder / ".shipbalance-run.lock").write_text("shipbalance run_pipeline pid 1 output x\n")
    elif lock is not None:
        (folder / ".shipbalance-run.lock").write_text(lock)
    for name, text in files:
        path = folder / "tree" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    if commit is not None:
        (folder / "COMMIT").write_text(json.dumps(commit))
    return folder


def test_a_rerun_completes_a_committed_move_and_deletes_only_its_own_dead_temporary_folders(tmp_path):
    output = tmp_path / "results"
    (output / "trials").mkdir(parents=True)
    (output / "trials.csv").write_text("old aggregate\n")
    (output / "trials" / "a.json").write_text("moved before the kill\n")
    committed = _partial(tmp_path, "results", "aaaa1111", files=[("trials.csv", "new aggregate\n")],
                         commit=["trials/a.json", "trials.csv"])
    dead = _partial(tmp_path, "results", "bbbb2222", files=[("trials/b.json", "never committed\n")])
    empty = tmp_path / ".results.cccc3333.partial"
    empty.mkdir()  # killed between making the folder and its lock
    foreign = _partial(tmp_path, "results", "dddd4444", lock=None, files=[("x.txt", "someone else's\n")])
    other_program = _partial(tmp_path, "results", "eeee5555", lock="another program's lock\n")
    other_output = _partial(tmp_path, "results2", "ffff6666")
    handled = pipeline.recover(output)
    assert sorted(handled) == sorted([committed, dead, empty])
    assert (output / "trials.csv").read_text() == "new aggregate\n"  # the committed move completed
    assert (output / "trials" / "a.json").read_text() == "moved before the kill\n"
    assert not (output / "trials" / "b.json").exists()  # an uncommitted run leaves nothing
    assert foreign.is_dir() and other_program.is_dir() and other_output.is_dir()  # not ours: left alone


def test_a_live_run_s_temporary_folder_is_not_touched_and_a_second_run_is_refused(tmp_path):
    output = tmp_path / "results"
    live = _partial(tmp_path, "results", "aaaa1111", files=[("trials.csv", "being written\n")])
    handle = os.open(live / ".shipbalance-run.lock", os.O_RDWR)
    fcntl.flock(handle, fcntl.LOCK_EX)  # as the live run holds it
    try:
        with pytest.raises(ParameterError, match="another run is writing into"):
            pipeline.recover(output)
        assert (live / "tree" / "trials.csv").is_file()
    finally:
        os.close(handle)
    assert pipeline.recover(output) == [live] and not live.exists()  # its run died: now it is stale
