"""Open3D's .xyzn, .xyzrgb and .pts, written by Open3D itself (python3-open3d), read back by
vbnoise. Skipped with a message when Open3D is not installed (tests/io/test_open3d_text.cpp
covers the same formats with files written as Open3D writes them)."""
import numpy as np
import pytest

import vbnoise

o3d = pytest.importorskip("open3d", reason="python3-open3d is not installed: Open3D-written files are not tested")


@pytest.mark.parametrize("extension", [".xyzn", ".xyzrgb", ".pts"])
def test_reads_what_open3d_writes(tmp_path, extension):
    rng = np.random.default_rng(3)
    cloud = o3d.geometry.PointCloud()
    cloud.points = o3d.utility.Vector3dVector(rng.uniform(-1, 1, size=(100, 3)))
    cloud.normals = o3d.utility.Vector3dVector(np.tile([0.0, 0.6, 0.8], (100, 1)))
    cloud.colors = o3d.utility.Vector3dVector(rng.uniform(0, 1, size=(100, 3)))
    path = tmp_path / f"cloud{extension}"
    assert o3d.io.write_point_cloud(str(path), cloud)
    back = vbnoise.read(path)
    assert np.allclose(back["positions"], np.asarray(cloud.points), atol=1e-9)
    if extension == ".xyzn":
        assert np.allclose(back["normals"], np.asarray(cloud.normals), atol=1e-9)
    else:
        assert np.array_equal(back["red"], np.round(np.asarray(cloud.colors)[:, 0] * 255).astype(np.uint8))
