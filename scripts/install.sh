#!/usr/bin/env bash
# Install everything hcvis needs on a fresh Debian/Ubuntu machine, then hcvis itself.
#   scripts/install.sh            the library, the command line and the window
#   scripts/install.sh test       ... and what the tests need
# System packages come from apt (when run as root, or with sudo); only missing ones are
# installed, so a second run costs nothing.
#
# Which Python (scripts/python-env.sh): the active virtualenv, or python3 on PATH when
# pip may install into it. When python3 is externally managed (PEP 668, as Debian 12 and
# recent Ubuntu ship it) and no virtualenv is active, hcvis goes into the virtualenv
# .venv of this checkout ($HCVIS_VENV to choose another; python3-venv is installed if
# missing), and the command `hcvis` is linked into /usr/local/bin (root or sudo) or
# ~/.local/bin, so that it runs without activating anything ($HCVIS_BIN_DIR to choose).
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/python-env.sh
extras="gui,fast,animate"
[ "${1:-}" = "test" ] && extras="gui,fast,animate,test"

sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"

# apt-get install the named packages that dpkg does not know yet
apt_install_missing() {
  command -v dpkg >/dev/null 2>&1 || return 0
  local missing=() p
  for p in "$@"; do
    dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
  done
  [ "${#missing[@]}" -gt 0 ] || return 0
  echo "install.sh: installing system packages: ${missing[*]}" >&2
  if [ -z "${_apt_updated:-}" ]; then
    $sudo apt-get update -qq
    _apt_updated=1
  fi
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
    "${missing[@]}" >/dev/null
}

packages=(
  # off-screen rendering (EGL on Mesa llvmpipe)
  libegl1 libgl1-mesa-dri
  # the Qt window, and a virtual X server for it when there is no display
  xvfb xauth libglib2.0-0 libfontconfig1 libdbus-1-3 libxkbcommon-x11-0 libxcb-cursor0
  libxcb-icccm4 libxcb-image0 libxcb-keysyms1 libxcb-render-util0 libxcb-shape0 libxcb-xkb1
  # CHOLMOD (sparse Cholesky) for scikit-sparse, with an optimised BLAS
  libsuitesparse-dev libopenblas0-pthread
)
# the browser tests (tests/test_web.py) drive Debian's chromium headless
[ "${1:-}" = "test" ] && packages+=(chromium)
[ -n "$(hcvis_base_python)" ] || packages+=(python3)
apt_install_missing "${packages[@]}"

base="$(hcvis_base_python)"
if [ -z "$base" ]; then
  echo "install.sh: no python3 found (set PYTHON=/path/to/python3)" >&2
  exit 1
fi
python="$(hcvis_python)"
venv=""
if [ "$python" != "$base" ]; then
  venv="$(hcvis_venv_dir)"
  echo "install.sh: $base is externally managed (PEP 668); installing hcvis into the" \
       "virtual environment $venv" >&2
  if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -m pip --version >/dev/null 2>&1; then
    # Debian's python3 has venv but not ensurepip until python3-venv is installed;
    # python3-dev lets the fast solver (scikit-sparse) build against this Python
    version="$("$base" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')"
    if ! "$base" -c 'import ensurepip, venv' >/dev/null 2>&1; then
      apt_install_missing "python${version}-venv"
    fi
    case "$base" in /usr/bin/*) apt_install_missing "python${version}-dev" ;; esac
    rm -rf "$venv"
    "$base" -m venv "$venv"
  fi
  python="$venv/bin/python"
fi

"$python" -m pip install --quiet --disable-pip-version-check -e ".[${extras}]" \
  || { echo "install.sh: the fast solver did not build; installing without it" >&2;
       "$python" -m pip install --quiet --disable-pip-version-check -e ".[${extras/fast,/}]"; }

if [ "${1:-}" = "test" ] && [ ! -d .tools/node_modules/gltf-validator ]; then
  # The Khronos glTF validator, for tests/test_animation.py's check of hcvis animate's .glb
  # (npm's gltf-validator, run by Debian's nodejs); without it that one test is skipped.
  command -v npm >/dev/null 2>&1 || apt_install_missing nodejs npm
  npm install --silent --no-save --no-audit --no-fund --prefix .tools \
      gltf-validator@2.0.0-dev.3.10 >/dev/null 2>&1 \
    || echo "install.sh: the glTF validator (npm gltf-validator) did not install;" \
            "tests/test_animation.py skips its check" >&2
fi

if [ -n "$venv" ]; then
  # the command on PATH without activating the virtual environment
  bindir="${HCVIS_BIN_DIR:-}"
  if [ -z "$bindir" ]; then
    if [ -z "$sudo" ] || command -v sudo >/dev/null 2>&1; then
      bindir=/usr/local/bin
    else
      bindir="$HOME/.local/bin"
      sudo=""
    fi
  else
    sudo=""
  fi
  $sudo mkdir -p "$bindir"
  $sudo ln -sfn "$venv/bin/hcvis" "$bindir/hcvis"
  found="$(command -v hcvis 2>/dev/null || true)"
  if [ "$found" != "$bindir/hcvis" ]; then
    case ":$PATH:" in
      *":$bindir:"*) echo "install.sh: note: 'hcvis' on PATH is $found, before $bindir/hcvis" >&2 ;;
      *) echo "install.sh: note: add $bindir to PATH to run 'hcvis'" >&2 ;;
    esac
  fi
  echo "install.sh: 'hcvis' is $bindir/hcvis (-> $venv/bin/hcvis)" >&2
fi
