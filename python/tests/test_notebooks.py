"""Both notebooks run from top to bottom (nbclient, the python3 kernel)."""

import os
import pathlib

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = pathlib.Path(os.environ.get("ENTRAP_SOURCE_DIR", pathlib.Path(__file__).parents[2])) / "examples" / "notebooks"


@pytest.mark.parametrize("name", ["quickstart.ipynb", "my_controller.ipynb"])
def test_notebook_runs(name, tmp_path):
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    # The kernel inherits PYTHONPATH (build/python) from the test's environment.
    nbclient.NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
