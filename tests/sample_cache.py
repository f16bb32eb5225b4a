"""The bundled sample processed once per test run, shared by the test modules that need it (each
``process_study`` of the sample costs some seconds): once per process (memoized), and once for all the
run's xdist workers (``tests.shared.shared_result``)."""

from __future__ import annotations

import functools

from sysid.pipeline import process_study
from tests.shared import shared_result


@functools.lru_cache(maxsize=None)
def processed_sample() -> dict:
    """``{key: ProcessedTrial}`` of every trial of the bundled sample (do not modify: frozen dataclasses)."""
    return shared_result("processed_sample", lambda: process_study("sample", workers=1))


def subject_trials(subject: str) -> dict:
    """The sample's processed trials of ``subject``."""
    return {k: p for k, p in processed_sample().items() if k.rsplit("_trial", 1)[0] == subject}
