"""The bundled sample processed once per test run, shared by the test modules that need it (each
``process_study`` of the sample costs some seconds): once per process (memoized), and once for all the
run's xdist workers (``tests.shared.shared_result``); and a subject identified quickly the same way, for the
files that simulate its model and test what comes after identification."""

from __future__ import annotations

import functools

from sysid.pipeline import identify_study, process_study, subject_of_key
from tests.shared import shared_result


@functools.lru_cache(maxsize=None)
def processed_sample() -> dict:
    """``{key: ProcessedTrial}`` of every trial of the bundled sample (do not modify: frozen dataclasses)."""
    return shared_result("processed_sample", lambda: process_study("sample", workers=1))


def subject_trials(subject: str) -> dict:
    """The sample's processed trials of ``subject``."""
    return {k: p for k, p in processed_sample().items() if subject_of_key(k) == subject}


#: the ankle delays (s) of :func:`quickly_identified`: two, the scan's code path at its cheapest
QUICK_DELAYS = (0.0, 0.1)


@functools.lru_cache(maxsize=None)
def quickly_identified(subject: str) -> dict:
    """``{subject: SubjectModel}`` of ``identify_study`` on the sample's processed trials of ``subject`` with no
    bootstrap (so no draws either) and the delays :data:`QUICK_DELAYS`, once per run (do not modify)."""
    return shared_result(f"quickly_identified_{subject}", lambda: identify_study(
        subject_trials(subject), bootstrap=0, delays=list(QUICK_DELAYS), workers=1))
