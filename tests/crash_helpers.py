"""Task functions for the tests of lost workers (importable by spawned workers and Dask workers)."""

import os
import signal


def square_or_die(value, die_on=None):
    """``value ** 2``; for ``value == die_on`` the worker process kills itself (as the OOM killer would)."""
    if value == die_on:
        os.kill(os.getpid(), signal.SIGKILL)
    return value * value
