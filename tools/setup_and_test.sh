#!/usr/bin/env bash
# Install everything the tests need (Python packages, Debian's Chromium for the
# browser tests) and run the whole suite: ruff, mypy, pytest.
#
# Works as root and as a user with sudo; each set-up step that fails stops the
# script with one line that says which step and what to do.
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

echo "setup: installing the project and its test dependencies"
python3 -m pip install -q --disable-pip-version-check -e ".[test]" \
  || fail "pip install -e .[test] did not complete (network to the package index?)"

echo "check: ruff"
python3 -m ruff check .
echo "check: mypy"
python3 -m mypy
echo "test: pytest"
set +e
python3 -m pytest "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "test: no tests collected"
  rc=0
fi
exit "$rc"
