"""The example notebooks (examples/*.ipynb) run from top to bottom
(nbclient, a fresh kernel each, in examples/ as Jupyter runs them), so
they cannot rot; they are stored without outputs."""
import os
import time

import nbclient            # the test extra (pyproject.toml) installs nbclient, nbformat, ipykernel
import nbformat
import pytest

EXAMPLES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "examples")
NOTEBOOKS = sorted(f for f in os.listdir(EXAMPLES) if f.endswith(".ipynb"))
LIMIT_S = 180            # each is meant to take under a minute on 2 cores; the limit leaves room


def test_there_are_examples():
    assert len(NOTEBOOKS) >= 3


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_stored_without_outputs(name):
    nb = nbformat.read(os.path.join(EXAMPLES, name), as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None, f"{name}: clear the outputs"


@pytest.mark.slow
@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_runs(name, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(os.path.join(EXAMPLES, name), as_version=4)
    t0 = time.perf_counter()
    nbclient.NotebookClient(nb, timeout=LIMIT_S, kernel_name="python3",
                            resources={"metadata": {"path": EXAMPLES}}).execute()
    wall = time.perf_counter() - t0
    print(f"{name}: {wall:.1f} s")
    assert wall < LIMIT_S
