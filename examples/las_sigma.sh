#!/usr/bin/env bash
# LAS in, LAS out: sigma per point as an extra-bytes dimension, on the ground and building
# classes only, with sigma per flight line in the JSON (quoted in README.md).
# Usage: bash examples/las_sigma.sh IN.las OUT_FOLDER [vbnoise executable]
set -euo pipefail
in=$1 out=$2 vbnoise=${3:-build/vbnoise}
"$vbnoise" estimate "$in" -o "$out/sigma.las" --json "$out/sigma.json"
"$vbnoise" estimate "$in" -o "$out/ground_buildings.las" --classes 2,6 --quiet
PYTHONPATH=${PYTHONPATH:-build/python} /usr/bin/python3 -c "
import sys, vbnoise
las = vbnoise.read(sys.argv[1])        # every LAS field, plus the extra bytes sigma
print(len(las['sigma']), 'points, sigma of the first:', las['sigma'][0])
" "$out/sigma.las"
