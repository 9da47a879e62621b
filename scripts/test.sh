#!/usr/bin/env bash
# Install everything (system and Python packages) and run the whole test suite.
# pytest-xvfb starts a virtual X server for the window tests when there is no display.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install.sh test
python3 -m pytest "$@"
lint-imports
