# Which Python hcvis is installed into and run with (sourced by install.sh and test.sh).
#
# * An active virtual environment, or a Python that is not externally managed (pyenv,
#   conda, a self-built one): that Python itself.
# * An externally managed Python (PEP 668: Debian 12, Ubuntu 23.04 and later), outside a
#   virtual environment: the virtual environment $HCVIS_VENV (default: .venv in the
#   checkout), which install.sh creates.
#
# $PYTHON names the base interpreter (default: python3 on PATH).

hcvis_base_python() {
  command -v "${PYTHON:-python3}" 2>/dev/null || true
}

# exit status 0 if $1 runs inside a virtual environment
hcvis_in_venv() {
  "$1" -c 'import sys; sys.exit(0 if sys.prefix != sys.base_prefix else 1)'
}

# exit status 0 if $1 is externally managed (PEP 668: EXTERNALLY-MANAGED in its stdlib)
hcvis_externally_managed() {
  "$1" -c 'import os, sys, sysconfig
sys.exit(0 if os.path.isfile(os.path.join(sysconfig.get_path("stdlib"), "EXTERNALLY-MANAGED")) else 1)'
}

hcvis_venv_dir() {
  echo "${HCVIS_VENV:-$PWD/.venv}"
}

# the Python to install into / run with; "" when there is no Python at all
hcvis_python() {
  local base
  base="$(hcvis_base_python)"
  [ -n "$base" ] || return 0
  if hcvis_in_venv "$base" || ! hcvis_externally_managed "$base"; then
    echo "$base"
  else
    echo "$(hcvis_venv_dir)/bin/python"
  fi
}
