#!/usr/bin/env bash
# Sets up, builds, and runs the main job on a generated example whose true noise is known:
# a unit sphere of 20,000 points with Gaussian noise of 1.0 d along the normal.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
mkdir -p out
./build/vbnoise generate sphere -o out/sphere_noisy.ply --points 20000 --sigma 1.0 --seed 1
./build/vbnoise estimate out/sphere_noisy.ply -o out/sphere_sigma.ply --json out/sphere_summary.json
echo
echo "== the estimate against the noise actually added (bias = mean estimate / displacement RMS - 1) =="
./build/vbnoise compare out/sphere_sigma.ply out/sphere_noisy.ply | sed -n '1,7p'
echo
echo "Per-point sigma: out/sphere_sigma.ply (scalar_sigma, open it in CloudCompare)."
