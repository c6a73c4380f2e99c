"""The examples README.md quotes run as they are."""
import os
import subprocess
import sys

import pytest

from conftest import SOURCE_DIR


def run(args, **kwargs):
    return subprocess.run(args, capture_output=True, text=True, check=True, env=os.environ, **kwargs)


def test_numpy_example():
    out = run([sys.executable, str(SOURCE_DIR / "examples" / "estimate_numpy.py")]).stdout
    assert "mean sigma" in out


def test_open3d_example(tmp_path):
    try:
        import open3d  # noqa: F401
    except ImportError:
        pytest.skip("python3-open3d is not installed: the Open3D example is not run")
    run([sys.executable, str(SOURCE_DIR / "examples" / "open3d_sigma.py"), str(tmp_path / "s.ply")])
    assert (tmp_path / "s.ply").stat().st_size > 0


def test_las_example(tmp_path, cli, shared_file):
    source = shared_file("points/urban.las")
    out = run(["bash", str(SOURCE_DIR / "examples" / "las_sigma.sh"), str(source), str(tmp_path),
               os.environ["VBNOISE_CLI"]]).stdout
    assert "13511 points" in out
    assert (tmp_path / "ground_buildings.las").exists()
