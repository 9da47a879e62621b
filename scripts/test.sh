#!/usr/bin/env bash
# Install everything (system and Python packages), check the layering, run the tests.
# pytest-xvfb starts a virtual X server for the window tests when there is no display.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install.sh test
lint-imports
python3 -m pytest "$@"
