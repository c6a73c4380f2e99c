#!/usr/bin/env bash
# Regenerates docs/validation.md and its pictures from nothing (the README's validation command):
#
#   bash scripts/validate.sh [OUT_DIR] [--reuse]     # OUT_DIR relative to the repository root,
#                                                   # default out/validation
#
# Installs what it needs (scripts/setup.sh), builds the CLI (scripts/build.sh), then runs
# scripts/validate.py with Debian's python3 (numpy, matplotlib), which drives the vbnoise CLI
# and reads its JSON. Rows that need ../shared/data are skipped, with a message in the document,
# when it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
exec /usr/bin/python3 scripts/validate.py "$@"
