"""The test session: the suite spread over the machine's cores, and the work its files share.

``pyproject.toml``'s ``addopts`` run the suite on pytest-xdist's workers (``-n auto --maxprocesses 4 --dist
loadgroup --no-loadscope-reorder``: one worker per core, at most four). ``--dist loadgroup`` sends the tests
of one ``xdist_group`` to one worker, in their order, and every test file is one group
(:func:`pytest_collection_modifyitems`): its module fixtures are computed once, not once per worker, and
the draws of a module-level random generator fall to the same tests as in one process. A file whose tests
share neither (``SPREAD_OVER_WORKERS = True`` in the module, e.g. the notebooks) has its tests spread one
by one. The files that take longest are handed out first (:data:`LONGEST_FIRST`), so the run does not end
on one worker finishing a long file while the other idles. For debugging, ``python3 -m pytest -n 0`` (xdist loaded, no workers) or
``python3 -m pytest -p no:xdist`` (xdist not loaded: this file then accepts the ``addopts``' xdist options
and ignores them) runs the suite in one process, as does a machine without pytest-xdist.

What several files share is computed once per run (``tests/shared.py``): the workers of one run exchange it
through the run's common temporary folder, which the session fixture below hands to ``tests.shared``.
"""

from __future__ import annotations

import pytest

from tests import shared

#: the test files that take longest (``--durations``, README's suite measurement), handed out first; the
#: other files follow in collection order. A stale list costs balance between the workers, not correctness.
LONGEST_FIRST = ()


def pytest_addoption(parser, pluginmanager):
    """Without xdist (``-p no:xdist`` or not installed), accept ``addopts``' xdist options and ignore them."""
    if pluginmanager.has_plugin("xdist"):
        return
    group = parser.getgroup("xdist-absent", "pytest-xdist not loaded: its options accepted and ignored")
    group._addoption("-n", "--numprocesses", dest="numprocesses", default=None, action="store")
    group.addoption("--maxprocesses", dest="maxprocesses", default=None, action="store")
    group.addoption("--dist", dest="dist", default="no", action="store")
    group.addoption("--no-loadscope-reorder", dest="loadscopereorder", action="store_false")


def pytest_configure(config):
    if not config.pluginmanager.has_plugin("xdist"):
        config.addinivalue_line("markers", "xdist_group(name): tests sent to one xdist worker (ignored here)")


@pytest.fixture(scope="session", autouse=True)
def _shared_folder(tmp_path_factory, request):
    """On an xdist worker, the run's temporary folder its workers have in common (``pytest-N/``)."""
    if hasattr(request.config, "workerinput"):
        shared.FOLDER[0] = tmp_path_factory.getbasetemp().parent
    yield
    shared.FOLDER[0] = None


def pytest_collection_modifyitems(config, items):
    """Every test file one ``xdist_group`` (unless ``SPREAD_OVER_WORKERS``), the longest files first."""
    for item in items:
        module = getattr(item, "module", None)
        if getattr(module, "SPREAD_OVER_WORKERS", False) or item.get_closest_marker("xdist_group"):
            continue
        item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::", 1)[0]))
    if not hasattr(config, "workerinput"):
        return  # one process: the collection order
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    order = {}  # each file's first position, so a file's tests keep their order
    for k, item in enumerate(items):
        order.setdefault(item.nodeid.split("::", 1)[0], k)
    items.sort(key=lambda item: (rank.get(item.nodeid.split("::", 1)[0].rsplit("/", 1)[-1], len(rank)),
                                 order[item.nodeid.split("::", 1)[0]]))
