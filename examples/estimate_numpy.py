"""Estimate the noise of a numpy array and print the summary (quoted in README.md)."""
import numpy as np
import vbnoise

rng = np.random.default_rng(1)
points = rng.normal(size=(5000, 3))
points /= np.linalg.norm(points, axis=1, keepdims=True)    # a unit sphere...
points *= 1 + 0.005 * rng.normal(size=(5000, 1))           # ...with noise 0.005 along the normal

result = vbnoise.estimate(points, k=100, threads=0)
print("mean sigma", np.nanmean(result.sigma))              # about 0.005
print("d", result.mean_spacing, "fits", len(result.fits))
print(result.summary()["sigma_over_d"])
