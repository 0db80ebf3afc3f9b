#!/usr/bin/env bash
# Install everything the tests need (Python packages, Debian's Chromium for the
# browser tests) and run the whole suite: ruff, mypy, pytest.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ ! -x /usr/bin/chromium ]; then
  echo "setup: installing Debian's chromium for the HMI browser tests"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq && $SUDO DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi

echo "setup: installing the project and its test dependencies"
python3 -m pip install -q --disable-pip-version-check -e ".[test]"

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
