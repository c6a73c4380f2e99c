"""An Open3D cloud, estimated by vbnoise and coloured by sigma (quoted in README.md)."""
import sys

import numpy as np
import open3d as o3d
import vbnoise

mesh = o3d.geometry.TriangleMesh.create_sphere(radius=1.0)
cloud = mesh.sample_points_uniformly(number_of_points=5000)
points = np.asarray(cloud.points)                          # (n, 3) float64, no copy
points += 0.005 * np.random.default_rng(1).normal(size=points.shape)

sigma = vbnoise.estimate(points).sigma
scaled = (sigma - np.nanmin(sigma)) / (np.nanmax(sigma) - np.nanmin(sigma))
colours = np.stack([scaled, 0.2 * np.ones_like(scaled), 1 - scaled], axis=1)  # blue low, red high
cloud.points = o3d.utility.Vector3dVector(points)
cloud.colors = o3d.utility.Vector3dVector(np.nan_to_num(colours, nan=0.5))
o3d.io.write_point_cloud(sys.argv[1] if len(sys.argv) > 1 else "sigma.ply", cloud)
# o3d.visualization.draw_geometries([cloud])               # to look at it
