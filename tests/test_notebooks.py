"""Every notebook runs end to end (short durations; they hold no model code)."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
#: the notebook the fast subset (``-m "not slow"``) runs: a kernel starts, the package imports, a recording
#: is read and drawn; the others take seconds each and run in the full suite
FAST_NOTEBOOK = "motion_capture.ipynb"
#: each notebook runs in its own kernel and shares nothing with the others: spread over the xdist workers
#: one by one rather than run on one worker as one file (tests/conftest.py)
SPREAD_OVER_WORKERS = True


def test_there_are_notebooks():
    assert NOTEBOOKS, "notebooks/ holds no notebook"
    assert FAST_NOTEBOOK in {p.name for p in NOTEBOOKS}


@pytest.mark.parametrize("path", [p if p.name == FAST_NOTEBOOK else pytest.param(p, marks=pytest.mark.slow)
                                  for p in NOTEBOOKS], ids=lambda p: p.name)
def test_notebook_runs(path):
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}})
    client.execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
