"""Task functions for the tests of lost workers (importable by spawned workers and Dask workers)."""

import os
import signal

import numpy as np


def square_or_die(value, die_on=None):
    """``value ** 2``; for ``value == die_on`` the worker process kills itself (as the OOM killer would)."""
    if value == die_on:
        os.kill(os.getpid(), signal.SIGKILL)
    return value * value


#: the sweep case seed whose engine kills its worker (dying_engine)
DYING_SEED = 13


def dying_engine(case):
    """A stand-in for ``simulate_case`` without the physics; the case of seed :data:`DYING_SEED` kills its
    worker process, as the OOM killer would."""
    from diagrams.studies.sweep import RESULT_COLUMNS

    if case.seed == DYING_SEED:
        os.kill(os.getpid(), signal.SIGKILL)
    row = {name: {"bool": False, "int": 0, "str": "", "float": case.seed + 0.5}[kind]
           for name, (kind, _) in RESULT_COLUMNS.items()}
    return row, {"time": np.arange(3.0) * case.seed}


def dying_trial_writer(recipe, subject, attempt, trial, staging, compress):
    """A stand-in for ``write_one_trial`` that writes nothing; trial 2 kills its worker process."""
    if trial == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    return {"subject": f"subject{subject:02d}", "trial": trial, "direction_deg": 0.0,
            "folder": f"subject{subject:02d}/trial{trial:02d}", "seconds": 0.0, "outside_stance": 0,
            "beyond_feet": 0}


def falling_trial_writer(recipe, subject, attempt, trial, staging, compress):
    """A stand-in for ``write_one_trial`` without the physics: writes a marker file where the trial's
    recordings go; subject 1's first attempt falls in its last trial (raises ``SubjectFell``), so that its
    trials are drawn again while the other subject's are still running."""
    from pathlib import Path

    from diagrams.studies.synthetic.fall import SubjectFell

    if (subject, attempt, trial) == (1, 0, 3):
        raise SubjectFell("subject01 trial01 (attempt 0): fell (a stand-in)")
    folder = Path(staging) / f"subject{subject:02d}" / f"trial{trial:02d}"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "attempt.txt").write_text(f"{attempt}\n")
    return {"subject": f"subject{subject:02d}", "trial": trial, "direction_deg": 0.0,
            "folder": f"subject{subject:02d}/trial{trial:02d}", "seconds": 0.0, "outside_stance": 0,
            "beyond_feet": 0}


def small_study():
    """The bundled sample cut to subject01's first two trials: a study run of a few seconds."""
    import dataclasses

    from data_io.synthetic.sample import sample_study

    study = sample_study()
    return dataclasses.replace(study, trials=tuple(t for t in study.trials if t.subject == "subject01")[:2])


def run_small_study(output, stage="study", workers=1):
    """``run_pipeline`` on :func:`small_study`, kept short (no bootstrap, two ankle delays, a linearization
    every 10 s) and without the gains' uncertainty (no calibration, no draws): the crash tests run it about
    ten times and compare files, and the calibration's resimulations were three quarters of each run's CPU
    without a crash point or a file of their own (the bands are arrays in the trial files every run writes;
    ``tests/test_pipeline.py`` checks them)."""
    from sysid import pipeline

    return pipeline.run_pipeline(small_study(), output, stage=stage, workers=workers, bootstrap=0,
                                 delays=[0.0, 0.1], stability_interval=10.0, calibrate=0, draws=0)


if __name__ == "__main__":  # python3 -m tests.crash_helpers OUTPUT STAGE: what the crash tests kill
    import sys

    outcome = run_small_study(sys.argv[1], sys.argv[2])
    sys.exit(1 if outcome["failed"] else 0)
