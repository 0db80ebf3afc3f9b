#!/usr/bin/env bash
# Install everything the tests need (Python packages, Debian's Chromium for the browser
# tests) and run the whole suite: ruff, mypy, pytest.
#
# The Python packages go into a virtual environment of the checkout (.venv), installed
# by tools/install.sh from the lock file requirements/test.lock (exact versions and
# hashes of every package), so that a fresh machine next month runs what CI ran today,
# whatever else is installed on it.
#
#   PLC_DEPS=latest bash tools/setup_and_test.sh   ignores the lock: the newest releases
#                                                  that pyproject.toml allows, in
#                                                  .venv-latest (drift seen before users
#                                                  see it)
#   bash tools/lock_dependencies.sh                regenerates the locks
#
# Arguments are passed to pytest (then the whole suite runs in one pytest process).
# Works as root and as a user with sudo; each set-up step that fails stops the script
# with one line that says which step and what to do.
set -euo pipefail
cd "$(dirname "$0")/.."

fail() {
  echo "setup: FAILED: $*" >&2
  exit 1
}

# Root runs apt-get itself; anyone else needs sudo (non-interactive, so CI never hangs
# on a password prompt).
as_root() {
  if [ "$(id -u)" -eq 0 ]; then
    "$@"
  elif command -v sudo >/dev/null 2>&1; then
    sudo -n "$@"
  else
    fail "installing Chromium needs root or sudo; run as root, or install Debian's 'chromium' package by hand"
  fi
}

if [ ! -x /usr/bin/chromium ]; then
  command -v apt-get >/dev/null 2>&1 \
    || fail "/usr/bin/chromium is missing and this machine has no apt-get; install Chromium so that /usr/bin/chromium exists"
  echo "setup: installing Debian's chromium for the HMI browser tests (apt-get update + install)"
  as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq \
    || fail "apt-get update did not complete (network to the Debian mirror?)"
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null \
    || fail "apt-get install chromium did not complete"
  [ -x /usr/bin/chromium ] || fail "apt-get installed chromium but /usr/bin/chromium is not there"
fi

venv="$(bash tools/install.sh test | tail -n 1)"
# Let Python and pytest keep byte code in the checkout even where the environment says
# not to (PYTHONDONTWRITEBYTECODE, set on some CI machines): each pytest process and each
# `plc` subprocess of the tests would otherwise compile and assertion-rewrite every test
# module and project module again.
export PYTHONDONTWRITEBYTECODE=
py="$venv/bin/python"
export PATH="$PWD/$venv/bin:$PATH"
"$py" -m compileall -q -j 0 tests examples >/dev/null

echo "check: ruff"
"$py" -m ruff check .
echo "check: mypy"
"$py" -m mypy
set +e
if [ "$#" -gt 0 ]; then
  echo "test: pytest $*"
  "$py" -m pytest "$@"
  rc=$?
else
  # Independent tests on every core, then the timing-sensitive ones (marker `serial`:
  # real-clock runs, cycle-time checks, fixed ports) alone, so that neither the other
  # worker's load nor its ports decide their outcome.
  workers="${PLC_TEST_WORKERS:-$(nproc)}"
  echo "test: pytest, parallel share ($workers workers)"
  "$py" -m pytest -n "$workers" -m "not serial"
  rc=$?
  echo "test: pytest, serial share"
  "$py" -m pytest -m serial
  rc2=$?
  [ "$rc" -eq 5 ] && rc=0
  [ "$rc2" -eq 5 ] && rc2=0
  [ "$rc" -eq 0 ] && rc=$rc2
fi
set -e
if [ "$rc" -eq 5 ]; then
  echo "test: no tests collected"
  rc=0
fi
exit "$rc"
