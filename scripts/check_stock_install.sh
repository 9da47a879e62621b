#!/usr/bin/env bash
# The README's first command as a newcomer meets it on stock Debian/Ubuntu: the system
# Python (/usr/bin/python3, externally managed, PEP 668) first on PATH, no virtualenv
# active, no pyenv. Runs `scripts/install.sh && hcvis demo` in a copy of this checkout
# (so its .venv and launcher touch nothing else) and checks that the demo wrote its
# picture and field; then the README's second command, `scripts/test.sh` (the whole
# suite), in the same copy and environment: tests that looked a project tool up on PATH
# passed with the CI machine's python3 but failed with the stock one, whose tools live in
# .venv/bin (issue #24). Installs Debian's python3 (and python3-venv, by install.sh) if
# missing. Used by .ci/run. HCVIS_STOCK_TESTS=0 skips the test run (the install and demo
# only); extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"
if [ ! -x /usr/bin/python3 ]; then
  echo "check_stock_install.sh: installing Debian's python3" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends python3 >/dev/null
fi
/usr/bin/python3 -c 'import sys; assert sys.prefix == sys.base_prefix'

work="$(mktemp -d /tmp/hcvis-stock.XXXXXX)"
trap 'rm -rf "$work"' EXIT
mkdir "$work/checkout" "$work/bin" "$work/run"
git ls-files -z | tar --null -T - -cf - | tar -xf - -C "$work/checkout"

# a newcomer's environment: system PATH (plus the launcher folder), nothing else of ours
stock_path="$work/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"
start=$(date +%s)
env -i HOME="$HOME" PATH="$stock_path" HCVIS_BIN_DIR="$work/bin" LANG=C.UTF-8 \
  $(env | grep -E '^PIP_' | tr '\n' ' ') \
  bash -c 'cd "$1/checkout" && scripts/install.sh && cd "$1/run" && hcvis demo' _ "$work"
echo "check_stock_install.sh: install + demo took $(( $(date +%s) - start )) s" >&2

test "$(readlink "$work/bin/hcvis")" = "$work/checkout/.venv/bin/hcvis"
test -s "$work/run/hcvis-demo.png"
test -s "$work/run/hcvis-demo.vti"
"$work/checkout/.venv/bin/python" -c 'import sys; assert sys.prefix != sys.base_prefix'
echo "check_stock_install.sh: ok: the system Python's install runs 'hcvis demo' with no activation" >&2

if [ "${HCVIS_STOCK_TESTS:-1}" != 0 ]; then
  # the whole suite, not a subset: what broke was a test's environment (PATH), which any
  # test that starts a tool can depend on; about 5 minutes here, in CI's 90
  start=$(date +%s)
  env -i HOME="$HOME" PATH="$stock_path" HCVIS_BIN_DIR="$work/bin" LANG=C.UTF-8 \
    $(env | grep -E '^PIP_' | tr '\n' ' ') \
    bash -c 'cd "$1/checkout" && shift && scripts/test.sh "$@"' _ "$work" "$@"
  echo "check_stock_install.sh: ok: scripts/test.sh passed with the stock Python's .venv" \
       "($(( $(date +%s) - start )) s)" >&2
fi
