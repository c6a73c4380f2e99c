"""Fixtures of the Python tests: the CLI, the shared data, a noisy sphere (ctest sets the
environment: PYTHONPATH to the built module, VBNOISE_CLI, VBNOISE_SHARED_DATA)."""
import os
import pathlib
import subprocess

import numpy as np
import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("VBNOISE_SOURCE_DIR", pathlib.Path(__file__).parents[2]))


@pytest.fixture
def cli():
    """Runs the vbnoise executable; returns the CompletedProcess (text)."""
    path = os.environ.get("VBNOISE_CLI", str(SOURCE_DIR / "build" / "vbnoise"))
    if not os.path.exists(path):
        pytest.skip(f"the vbnoise CLI is not built ({path})")

    def run(*args, check=True):
        return subprocess.run([path, *map(str, args)], capture_output=True, text=True, check=check)

    return run


@pytest.fixture
def shared_file():
    """A file of ../shared/data, or a skip with a message when it is absent."""
    root = pathlib.Path(os.environ.get("VBNOISE_SHARED_DATA", SOURCE_DIR.parent / "shared" / "data"))

    def get(relative):
        path = root / relative
        if not path.exists():
            pytest.skip(f"{path} is absent")
        return path

    return get


@pytest.fixture
def sphere():
    """3000 points of a unit sphere moved along the normal by Gaussian noise of 0.01."""
    rng = np.random.default_rng(7)
    p = rng.normal(size=(3000, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    return p * (1.0 + 0.01 * rng.normal(size=(3000, 1)))
