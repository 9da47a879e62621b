#!/usr/bin/env bash
# Install everything hcvis needs on a fresh Debian/Ubuntu machine, then hcvis itself.
#   scripts/install.sh            the library, the command line and the window
#   scripts/install.sh test       ... and what the tests need
# System packages come from apt (when run as root, or with sudo); only missing ones are
# installed, so a second run costs nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
extras="gui,fast"
[ "${1:-}" = "test" ] && extras="gui,fast,test"

packages=(
  # off-screen rendering (EGL on Mesa llvmpipe)
  libegl1 libgl1-mesa-dri
  # the Qt window, and a virtual X server for it when there is no display
  xvfb xauth libglib2.0-0 libfontconfig1 libdbus-1-3 libxkbcommon-x11-0 libxcb-cursor0
  libxcb-icccm4 libxcb-image0 libxcb-keysyms1 libxcb-render-util0 libxcb-shape0 libxcb-xkb1
  # CHOLMOD (sparse Cholesky) for scikit-sparse, with an optimised BLAS
  libsuitesparse-dev libopenblas0-pthread
)
missing=()
if command -v dpkg >/dev/null 2>&1; then
  for p in "${packages[@]}"; do
    dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
  done
fi
if [ "${#missing[@]}" -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  echo "install.sh: installing system packages: ${missing[*]}" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

python3 -m pip install --quiet --disable-pip-version-check -e ".[${extras}]" \
  || { echo "install.sh: the fast solver did not build; installing without it" >&2;
       python3 -m pip install --quiet --disable-pip-version-check -e ".[${extras/fast,/}]"; }
