#!/usr/bin/env bash
# Install everything (system and Python packages), check the layering, run the tests.
# pytest-xvfb starts a virtual X server for the window tests when there is no display.
# The tests run with the Python install.sh installed into (scripts/python-env.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install.sh test
. scripts/python-env.sh
python="$(hcvis_python)"
bindir="$("$python" -c 'import os, sys; print(os.path.dirname(sys.executable))')"
"$bindir/lint-imports"
"$python" -m pytest "$@"
