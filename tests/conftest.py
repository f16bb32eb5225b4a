"""The test session: the suite spread over the machine's cores, and the work its files share.

``pyproject.toml``'s ``addopts`` leave out the tests marked slow (``-m slow`` runs them alone, ``-m ""``
all; ``.ci/run`` runs the default suite, then the slow tests) and run the suite on pytest-xdist's workers
(``-n auto --maxprocesses 4 --dist loadgroup --no-loadscope-reorder``: one worker per core, at most four).
``--dist loadgroup`` sends the tests
of one ``xdist_group`` to one worker, in their order, and every test file is one group
(:func:`pytest_collection_modifyitems`): its module fixtures are computed once, not once per worker, and
the draws of a module-level random generator fall to the same tests as in one process. A file with
``SPREAD_OVER_WORKERS = True`` (its tests draw no shared random numbers) is spread instead: the tests that
share a module-scoped fixture, directly or through another, form one group, so the fixture is still
computed once, and every other test of the file goes to whichever worker is free. The files that take longest are handed out first (:data:`LONGEST_FIRST`), so the run does not end
on one worker finishing a long file while the other idles. For debugging, ``python3 -m pytest -n 0`` (xdist loaded, no workers) or
``python3 -m pytest -p no:xdist`` (xdist not loaded: this file then accepts the ``addopts``' xdist options
and ignores them) runs the suite in one process, as does a machine without pytest-xdist.

What several files share is computed once per run (``tests/shared.py``): the workers of one run exchange it
through the run's common temporary folder, which the session fixture below hands to ``tests.shared``. So are
the package's numba kernels (:func:`_kernels_compiled_once`): on a fresh clone every worker, and every
``shipbalance`` subprocess a test starts, would otherwise compile the same kernels at the same time.
"""

from __future__ import annotations

import pytest

from tests import shared

#: the test files that take longest (``--durations``, README's suite measurement), handed out first; the
#: other files follow in collection order. A stale list costs balance between the workers, not correctness.
LONGEST_FIRST = ("test_pipeline.py", "test_notebooks.py", "test_crash_safety.py", "test_synthetic_reproducible.py",
                 "test_identification.py", "test_diagnostics.py", "test_delay.py", "test_lost_workers.py",
                 "test_summary_figures.py", "test_coverage.py", "test_sea_trial.py", "test_planning.py",
                 "test_validation.py", "test_batch.py", "test_sweep.py", "test_prediction.py", "test_lab_exports_cli.py",
                 "test_hull_rao.py", "test_short_crested.py", "test_synthetic_sample_trial.py", "test_atlas.py")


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


@pytest.fixture(scope="session", autouse=True)
def _kernels_compiled_once(_shared_folder, request):
    """On xdist workers, the kernels of ``diagrams.studies.kernels.compile_kernels`` compiled into numba's cache
    once per run (``tests.shared.once_per_run``), each part by the first worker to ask, the workers starting
    at different parts so that they compile side by side; a worker loads from the cache what another compiled
    when a test first calls it. With a warm cache this is a load of each part. In one process (``-n 0``) the
    kernels are compiled where a test first needs them, as before."""
    if shared.FOLDER[0] is None:
        yield
        return
    # imported here, not at the top: the controlling process (which runs no test) need not load Drake
    from diagrams.studies.kernels import PARTS, compile_kernels

    worker = request.config.workerinput.get("workerid", "gw0")[2:]
    long = [part for part in PARTS if part != "processing"]  # the one-second part last, by whoever comes first
    start = int(worker) % len(long) if worker.isdigit() else 0
    for part in long[start:] + long[:start] + ["processing"]:
        shared.once_per_run(f"kernels_{part}", lambda part=part: compile_kernels((part,)))
    yield


def _module_fixtures(item) -> set:
    """The fixtures of a wider scope than the test (module, class, package) that ``item`` uses, directly or
    through other fixtures; the session's are computed once per worker whatever the grouping."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return set()
    return {name for name, defs in info.name2fixturedefs.items()
            if defs and defs[-1].scope in ("module", "class", "package")}


def _groups_of_a_spread_file(items) -> dict:
    """``{item: group}`` for the tests of one spread file that share a module fixture (union-find over the
    fixtures, so that tests linked through any chain of them are one group); the others are left out."""
    parent = {}

    def find(name):
        while parent.setdefault(name, name) != name:
            name = parent[name]
        return name

    uses = {item: _module_fixtures(item) for item in items}
    for names in uses.values():
        names = sorted(names)
        for other in names[1:]:
            parent[find(other)] = find(names[0])
    return {item: f"{item.nodeid.split('::', 1)[0]}::{find(min(names))}" for item, names in uses.items() if names}


def pytest_collection_modifyitems(config, items):
    """Every test file one ``xdist_group`` (a ``SPREAD_OVER_WORKERS`` file: one per module fixture shared),
    the longest files first."""
    spread = {}
    for item in items:
        if item.get_closest_marker("xdist_group"):
            continue
        if getattr(getattr(item, "module", None), "SPREAD_OVER_WORKERS", False):
            spread.setdefault(item.nodeid.split("::", 1)[0], []).append(item)
        else:
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::", 1)[0]))
    for file_items in spread.values():
        for item, group in _groups_of_a_spread_file(file_items).items():
            item.add_marker(pytest.mark.xdist_group(group))
    if not hasattr(config, "workerinput"):
        return  # one process: the collection order
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    order = {}  # each file's first position, so a file's tests keep their order
    for k, item in enumerate(items):
        order.setdefault(item.nodeid.split("::", 1)[0], k)
    items.sort(key=lambda item: (rank.get(item.nodeid.split("::", 1)[0].rsplit("/", 1)[-1], len(rank)),
                                 order[item.nodeid.split("::", 1)[0]]))
