"""The shipped type stubs of swarmtrack._core match the built module (regenerate with `make stubs`)."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

STUB = Path(__file__).resolve().parents[1] / "python" / "swarmtrack" / "_core.pyi"


def test_core_stubs_are_current(tmp_path):
    if shutil.which("pybind11-stubgen") is None:
        pytest.skip("pybind11-stubgen is not installed (pip install '.[test]')")
    subprocess.run([sys.executable, "-m", "pybind11_stubgen", "swarmtrack._core", "-o", str(tmp_path)], check=True,
                   capture_output=True)
    fresh = (tmp_path / "swarmtrack" / "_core.pyi").read_text()
    assert fresh == STUB.read_text(), "python/swarmtrack/_core.pyi is stale: run `make stubs`"
