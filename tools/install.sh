#!/usr/bin/env bash
# Install the project into a virtual environment of the checkout, from a lock file.
#
#   bash tools/install.sh            the runtime: requirements/runtime.lock -> .venv
#   bash tools/install.sh test       runtime + tests: requirements/test.lock -> .venv
#   PLC_DEPS=latest bash tools/install.sh test
#                                    ignores the locks: the newest releases that
#                                    pyproject.toml allows, into .venv-latest
#
# The locks pin every package (exact versions and hashes, the build backend included),
# so a fresh machine next month gets what CI got today, whatever else is installed on
# it; `bash tools/lock_dependencies.sh` regenerates them. Both locks hold the same
# versions, so `test` adds to a runtime .venv. Installing a lock the .venv has already
# taken does nothing; a .venv made from an older lock (or another Python) is made again.
# Prints the environment's folder on its last line.
set -euo pipefail
cd "$(dirname "$0")/.."

fail() {
  echo "setup: FAILED: $*" >&2
  exit 1
}

kind="${1:-runtime}"
case "$kind" in
  runtime|test) ;;
  *) fail "usage: bash tools/install.sh [runtime|test], found '$kind'" ;;
esac
deps="${PLC_DEPS:-locked}"
pip_q=(-q --disable-pip-version-check)

make_venv() {
  [ -x "$1/bin/python" ] || python3 -m venv "$1" \
    || fail "python3 -m venv $1 did not complete (Debian: apt-get install python3-venv)"
}

case "$deps" in
  locked)
    venv=.venv
    lock="requirements/$kind.lock"
    stamp="$(sha256sum "$lock" | cut -d' ' -f1) $(python3 -VV | tr -d '\n')"
    if [ -f "$venv/.stamp-$kind" ] && [ "$(cat "$venv/.stamp-$kind")" != "$stamp" ]; then
      echo "setup: $lock or the Python changed since $venv was made: making it again" >&2
      rm -rf "$venv"
    fi
    if [ "$(cat "$venv/.stamp-$kind" 2>/dev/null)" != "$stamp" ]; then
      make_venv "$venv"
      echo "setup: installing $lock into $venv" >&2
      # uv (itself locked, with hashes) installs the lock in seconds where pip takes a
      # minute; both check every hash.
      "$venv/bin/python" -m pip install "${pip_q[@]}" --require-hashes --no-deps \
        -r requirements/installer.lock \
        || fail "pip install -r requirements/installer.lock (uv) did not complete (network to the package index?)"
      uv_pip=("$venv/bin/uv" pip install -q --python "$venv/bin/python")
      # --compile-bytecode: uv leaves packages uncompiled (pip compiles them); without
      # .pyc files, and with PYTHONDONTWRITEBYTECODE set, every process compiled scipy's
      # and asyncua's modules again (seconds per `plc` process, a minute per pytest run).
      "${uv_pip[@]}" --compile-bytecode --require-hashes --no-deps -r "$lock" \
        || fail "uv pip install -r $lock did not complete (network to the package index?)"
      "${uv_pip[@]}" --no-deps --no-build-isolation -e . \
        || fail "installing the project itself (uv pip install -e .) did not complete"
      echo "$stamp" > "$venv/.stamp-$kind"
    fi
    ;;
  latest)
    venv=.venv-latest
    make_venv "$venv"
    extra=""
    [ "$kind" = test ] && extra="[test]"
    echo "setup: PLC_DEPS=latest: the newest releases pyproject.toml allows, into $venv" >&2
    "$venv/bin/python" -m pip install "${pip_q[@]}" --upgrade --upgrade-strategy eager \
      -e ".$extra" || fail "pip install -e .$extra did not complete (network to the package index?)"
    echo "setup: tried $("$venv/bin/python" -m pip list --format=freeze 2>/dev/null \
      | grep -iE '^(numpy|scipy|pymodbus|python-can|canopen|magpylib|aiohttp|asyncua|blark|mypy|ruff|hypothesis|pytest)==' \
      | tr '\n' ' ')" >&2
    ;;
  *)
    fail "PLC_DEPS must be 'locked' (default) or 'latest', found '$deps'"
    ;;
esac
# Byte-compile the project once: with PYTHONDONTWRITEBYTECODE set (as on some CI
# machines) every `plc` process would otherwise compile every module it imports.
"$venv/bin/python" -m compileall -q -j 0 runtime function_blocks io_config hmi tools >/dev/null
echo "$venv"
