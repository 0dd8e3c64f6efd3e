import os
import subprocess

import pytest


@pytest.fixture(scope="session")
def entrap_bin():
    """The entrap command of the same build (ctest sets ENTRAP_BIN)."""
    path = os.environ.get("ENTRAP_BIN")
    if not path or not os.path.exists(path):
        pytest.skip("ENTRAP_BIN is not set (run through ctest)")
    return path


@pytest.fixture
def cli(entrap_bin, tmp_path):
    def run(*args):
        out = subprocess.run([entrap_bin, *args], capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        return out

    return run
