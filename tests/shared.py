"""What several test files need and is costly to compute, computed once per test run (``tests/conftest.py``).

Under pytest-xdist each worker is its own process: a ``functools.lru_cache`` alone would compute the value
once per worker. :func:`shared_result` computes it in the first worker to ask, under an exclusive lock in the
run's common temporary folder, and the other workers read that worker's pickle; in a single process it just
computes (the caller memoizes). :func:`once_per_run` is the same for an action whose result is outside the
process (numba's cache of compiled kernels on disk): the first worker runs it, the others wait for it to end.
"""

from __future__ import annotations

import fcntl
import os
import pickle
from pathlib import Path

#: the common temporary folder of this run's xdist workers, set by ``tests/conftest.py`` (None: one process)
FOLDER: list[Path | None] = [None]


def shared_result(name: str, compute):
    """``compute()``, computed once per test run and shared by its workers (see the module docstring).

    The pickle is written beside its final name and renamed into place, so a reader never sees it half
    written; the lock serializes the workers asking for ``name``, so only the first computes it.
    """
    folder = FOLDER[0]
    if folder is None:
        return compute()
    path = folder / f"{name}.pickle"
    with open(folder / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if path.is_file():
                with open(path, "rb") as stream:
                    return pickle.load(stream)
            value = compute()
            partial = path.with_name(f"{path.name}.{os.getpid()}.partial")
            with open(partial, "wb") as stream:
                pickle.dump(value, stream, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(partial, path)
            return value
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def once_per_run(name: str, action) -> None:
    """``action()`` run once per test run, by the first of its workers to ask (:func:`shared_result` of
    nothing: its lock, and its pickle as the mark that the action ended); a worker asking while it runs waits
    for its end. An action that raised leaves no mark, so the next worker to ask runs it again (and sees its
    error)."""
    shared_result(name, lambda: (action(), None)[1])
