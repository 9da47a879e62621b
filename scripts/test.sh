#!/usr/bin/env bash
# Install everything (system and Python packages), check the layering, run the tests.
# With no display, xvfb-run gives the window tests a virtual X server for the whole run.
# The tests run with the Python install.sh installed into (scripts/python-env.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install.sh test
. scripts/python-env.sh
python="$(hcvis_python)"
bindir="$("$python" -c 'import os, sys; print(os.path.dirname(sys.executable))')"
"$bindir/lint-imports"
"$bindir/mypy"  # [tool.mypy] in pyproject.toml: hcvis/, strict for the numerical core
if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null 2>&1; then
  # One virtual X server for the whole run, ended only after pytest has exited: with
  # pytest-xvfb's own server, stopped at pytest's unconfigure, a window still open at
  # interpreter exit made Xlib report "XIO: fatal IO error" and exit 1 after every test
  # had passed.
  exec xvfb-run -a -s "-screen 0 1280x1024x24" "$python" -m pytest -p no:xvfb "$@"
fi
exec "$python" -m pytest "$@"
