"""Task functions for the tests of lost workers (importable by spawned workers and Dask workers)."""

import os
import signal


def square_or_die(value, die_on=None):
    """``value ** 2``; for ``value == die_on`` the worker process kills itself (as the OOM killer would)."""
    if value == die_on:
        os.kill(os.getpid(), signal.SIGKILL)
    return value * value


def small_study():
    """The bundled sample cut to subject01's first two trials: a study run of a few seconds."""
    import dataclasses

    from data_io.synthetic.sample import sample_study

    study = sample_study()
    return dataclasses.replace(study, trials=tuple(t for t in study.trials if t.subject == "subject01")[:2])


def run_small_study(output, stage="study", workers=1):
    """``run_pipeline`` on :func:`small_study`, kept short (no bootstrap, two ankle delays, a linearization
    every 10 s)."""
    from diagrams.studies import pipeline

    return pipeline.run_pipeline(small_study(), output, stage=stage, workers=workers, bootstrap=0,
                                 delays=[0.0, 0.1], stability_interval=10.0)


if __name__ == "__main__":  # python3 -m tests.crash_helpers OUTPUT STAGE: what the crash tests kill
    import sys

    outcome = run_small_study(sys.argv[1], sys.argv[2])
    sys.exit(1 if outcome["failed"] else 0)
