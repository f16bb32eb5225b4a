"""A task whose worker process dies (killed, out of memory) is a row with its error, counted, and the run says so.

The task functions of ``tests/crash_helpers.py`` kill their own worker (SIGKILL of ``os.getpid()``) for one
designated task, on the pipeline's process pool (``diagrams.studies.tasks.TaskPool``), the sweep's process
pool and a local Dask cluster, and in the synthetic study's pool.
"""

import csv
import functools
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import dask
import distributed  # noqa: F401 - its config defaults loaded before dask.config.set below adds to them
import numpy as np
import pyarrow.parquet as pq
import pytest

import diagrams.studies.sweep as sweep_module
from data_io.synthetic.recipe import StudyRecipe
from data_io.synthetic.sample import sample_trial_folder
from sysid import pipeline
from diagrams.studies.sweep import SweepCase, run_sweep
from diagrams.studies.synthetic.study import write_study
from diagrams.studies.tasks import TaskCounts, TaskPool
from sysid.cli import shipbalance_sweep
from tests.crash_helpers import DYING_SEED, dying_engine, dying_trial_writer, falling_trial_writer, square_or_die

ROOT = Path(__file__).resolve().parents[1]


def test_the_pool_runs_every_task_and_loses_only_the_one_that_kills_its_worker():
    counts = TaskCounts()
    with TaskPool(square_or_die, 2) as pool:
        for k in range(8):
            pool.submit(k, k, 3)
        outcomes = {o.key: counts.add(o) for o in pool.outcomes()}
    assert sorted(outcomes) == list(range(8))
    assert outcomes[3].status == "lost" and "BrokenProcessPool" in outcomes[3].error
    assert outcomes[3].retries == 1  # run again alone, where it killed its worker too
    assert all(outcomes[k].ok and outcomes[k].value == k * k for k in range(8) if k != 3)
    assert (counts.ok, counts.failed, counts.lost) == (7, 0, 1) and counts.retried >= 1
    assert counts.line().startswith("7 ok, 0 failed, 1 lost, ")


def test_run_tasks_gives_every_other_result_in_order_and_a_lost_task_for_the_dead_one():
    counts = TaskCounts()
    results = pipeline.run_tasks(square_or_die, [(k, 2) for k in range(5)], workers=2, counts=counts,
                                 labels=[f"t{k}" for k in range(5)])
    assert results[:2] == [0, 1] and results[3:] == [9, 16]
    assert isinstance(results[2], pipeline.LostTask) and results[2].label == "t2"
    assert "BrokenProcessPool" in results[2].message
    assert (counts.ok, counts.lost) == (4, 1)


def _cases(seeds=(1, 2, DYING_SEED, 4, 5)):
    return [SweepCase(duration=5.0, seed=seed) for seed in seeds]


def _check_lost_row(run, folder, error):
    statuses = {row["seed"]: row["status"] for row in run.rows}
    assert statuses == {1: "ok", 2: "ok", DYING_SEED: "lost", 4: "ok", 5: "ok"}  # in the table, in order
    assert [row["seed"] for row in run.rows] == [1, 2, DYING_SEED, 4, 5]
    lost = next(row for row in run.rows if row["seed"] == DYING_SEED)
    assert error in lost["error"] and lost["mii_count"] is None
    assert (run.ok, run.failed, run.lost) == (4, 0, 1) and run.retried >= 1
    record = json.loads((folder / "cases" / f"{lost['id']}.json").read_text())
    assert record["status"] == "lost" and record["kind"] == "worker" and record["retries"] >= 1
    assert pq.read_table(folder / "results.parquet").column("status").to_pylist() == [
        "ok", "ok", "lost", "ok", "ok"]


@pytest.mark.slow
def test_a_sweep_case_that_kills_its_process_pool_worker_is_a_lost_row_and_the_command_exits_1(
        tmp_path, monkeypatch, capsys):
    run = run_sweep(_cases(), tmp_path / "pool", backend="processes", workers=2, progress=False,
                    engine=dying_engine)
    _check_lost_row(run, tmp_path / "pool", "BrokenProcessPool")
    # the command: the summary line counts it, the exit status says so; a rerun runs the lost case again
    monkeypatch.setattr(sweep_module, "run_sweep", functools.partial(run_sweep, engine=dying_engine))
    definition = tmp_path / "sweep.toml"
    definition.write_text(f"[base]\nduration = 5.0\n[axes]\nseed = [1, {DYING_SEED}, 4]\n")
    argv = [str(definition), str(tmp_path / "command"), "--backend", "processes", "--no-progress"]
    assert shipbalance_sweep(argv) == 1
    out = capsys.readouterr().out
    assert "3 cases: 2 ok, 0 failed, 1 lost, " in out and "(3 run now, 0 finished before)" in out
    assert shipbalance_sweep(argv) == 1
    assert "(1 run now, 2 finished before)" in capsys.readouterr().out


@pytest.mark.slow
def test_a_sweep_case_that_kills_its_dask_worker_is_a_lost_row_and_the_others_retried_or_ok(tmp_path):
    # the case kills two workers, not four; distributed is imported, so that leaving this context restores its
    # one setting and not the whole "distributed" section (dask deletes a section the context created)
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        run = run_sweep(_cases(), tmp_path / "dask", backend="dask", workers=2, progress=False,
                        engine=dying_engine)
    _check_lost_row(run, tmp_path / "dask", "KilledWorker")
    lost = next(row for row in run.rows if row["seed"] == DYING_SEED)
    record = json.loads((tmp_path / "dask" / "cases" / f"{lost['id']}.json").read_text())
    assert record["retries"] == 1  # rescheduled once by Dask after the first death


def test_a_synthetic_trial_that_kills_its_worker_is_reported_and_no_study_is_written(tmp_path):
    recipe = StudyRecipe(subjects=2, trials_per_subject=3, duration=30.0)
    summary = write_study(tmp_path / "study", recipe, jobs=2, progress=False, trial_writer=dying_trial_writer)
    assert not summary["written"] and not (tmp_path / "study").exists()
    assert not list(tmp_path.glob(".*partial"))
    assert sorted((t["subject"], t["trial"]) for t in summary["lost"]) == [("subject01", 2), ("subject02", 2)]
    assert all("BrokenProcessPool" in t["error"] for t in summary["lost"])
    tasks = summary["tasks"]
    assert (tasks.ok, tasks.failed, tasks.lost) == (4, 0, 2) and tasks.retried >= 2


def test_a_subject_who_falls_is_drawn_again_while_the_other_subjects_trials_run(tmp_path):
    """Two workers: subject01's first attempt falls in its last trial while subject02's trials are still
    running; its three trials are drawn again (attempt 1) and the study is written whole, every trial from
    its subject's last attempt. (Each retry's task had a key of its own only once the pool numbered its
    submissions instead of counting the tasks still running: ``shipbalance synth --sample --seed 9202``
    stopped on a KeyError.)"""
    recipe = StudyRecipe(subjects=2, trials_per_subject=3, duration=30.0)
    summary = write_study(tmp_path / "study", recipe, jobs=2, progress=False, trial_writer=falling_trial_writer)
    assert summary["written"] and not summary["lost"]
    assert {s["subject"]: s["attempt"] for s in summary["subjects"]} == {"subject01": 1, "subject02": 0}
    for subject, attempt in (("subject01", 1), ("subject02", 0)):
        for trial in (1, 2, 3):
            marker = tmp_path / "study" / subject / f"trial{trial:02d}" / "attempt.txt"
            assert marker.read_text() == f"{attempt}\n"
    assert summary["tasks"].ok == 8  # every trial submitted runs: the fallen attempt's first two as well


@pytest.mark.slow
def test_a_study_run_with_a_failed_trial_exits_1_and_counts_it(tmp_path):
    """One trial's load-cell file replaced by the AHRS's (as tests/test_pipeline.py does): ``shipbalance process``
    leaves it out, names it in failed.csv, counts it on its last line and exits 1."""
    folder = tmp_path / "study"
    shutil.copytree(sample_trial_folder(), folder)
    with open(folder / "trials.csv", newline="") as stream:
        rows = [r for r in csv.DictReader(stream) if r["subject"] == "subject02"]
    with open(folder / "trials.csv", "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    trial = folder / "subject02" / "trial03"
    shutil.copy(trial / "ahrs.csv", trial / "load_cell.csv")
    run = subprocess.run([sys.executable, "-m", "sysid.cli", "process", str(folder), str(tmp_path / "out"),
                          "--no-progress", "--workers", "1"], capture_output=True, text=True, cwd=ROOT,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert run.returncode == 1, run.stderr[-2000:]
    assert "2 trials run, 0 skipped" in run.stdout and "1 failed, 0 lost" in run.stdout
    assert "tasks: 3 ok, 0 failed, 0 lost, 0 retried" in run.stdout
    assert "subject02_trial3" in (tmp_path / "out" / "failed.csv").read_text()


@pytest.mark.slow
def test_a_subject_whose_identification_raises_is_a_failure_row_and_the_others_go_on(tmp_path, monkeypatch):
    """An error inside a task (not a bad recording, not a dead worker) is counted as failed and recorded
    for each of that subject's trials in failed.csv; the other subject is identified and simulated."""
    import dataclasses

    from data_io.synthetic.sample import sample_study
    from sysid import pipeline

    study = sample_study()
    # one trial of each of the first two subjects
    study = dataclasses.replace(study, trials=tuple(t for t in study.trials if t.trial == 1
                                                    and t.subject in ("subject01", "subject02")))
    identify = pipeline._identify_one

    def failing(processed, subject, *args):
        if subject == "subject02":
            raise np.linalg.LinAlgError("singular instruments")
        return identify(processed, subject, *args)

    monkeypatch.setattr(pipeline, "_identify_one", failing)
    outcome = pipeline.run_pipeline(study, tmp_path / "out", stage="simulate", workers=1, bootstrap=0,
                                    delays=[0.0], calibrate=0, draws=0)  # a failure row, not the gains' bands
    assert outcome["trials"] == ["subject01_trial1"]
    assert [(f.key, f.lost) for f in outcome["failed"]] == [("subject02_trial1", False)]
    assert "LinAlgError: singular instruments" in outcome["failed"][0].message
    assert (outcome["tasks"].failed, outcome["tasks"].lost) == (1, 0) and not outcome["tasks"].all_ok
    rows = (tmp_path / "out" / "failed.csv").read_text(encoding="utf-8")
    assert "subject02_trial1" in rows and "singular instruments" in rows
    assert (tmp_path / "out" / "trials" / "subject01_trial1.json").is_file()
    assert not (tmp_path / "out" / "trials" / "subject02_trial1.json").exists()
