#!/usr/bin/env bash
# Regenerate the lock files from pyproject.toml's ranges: the newest releases that
# satisfy them today, every transitive package pinned with its hashes.
#
#   requirements/test.lock     runtime + tests + build backend: what CI and
#                              tools/setup_and_test.sh install
#   requirements/runtime.lock  the runtime (+ build backend) alone, the same versions
#                              (constrained by test.lock): what the README's run
#                              command installs (tools/install.sh)
#   requirements/installer.lock  uv, which tools/install.sh installs the others with
#
# Run it when you change a dependency or want newer releases, then run
# `bash tools/setup_and_test.sh` and commit the locks only when it is green.
# `PLC_DEPS=latest bash tools/setup_and_test.sh` tries the newest releases without
# touching the locks.
set -euo pipefail
cd "$(dirname "$0")/.."

UV_VERSION="$(sed -n 's/^uv==\([0-9.]*\).*/\1/p' requirements/installer.in)"
if ! uv_version=$(uv --version 2>/dev/null) || [ "${uv_version#uv }" = "$uv_version" ] \
    || [ "$(echo "$uv_version" | cut -d' ' -f2)" != "$UV_VERSION" ]; then
  echo "lock: installing uv $UV_VERSION (the lock tool) into the user's packages"
  python3 -m pip install -q --disable-pip-version-check --user "uv==$UV_VERSION"
  PATH="$(python3 -m site --user-base)/bin:$PATH"
fi

common=(--python-version 3.11 --universal --generate-hashes --quiet
        --custom-compile-command "bash tools/lock_dependencies.sh")
uv pip compile "${common[@]}" pyproject.toml requirements/build.in --extra test \
  -o requirements/test.lock
uv pip compile "${common[@]}" pyproject.toml requirements/build.in -c requirements/test.lock \
  -o requirements/runtime.lock
uv pip compile "${common[@]}" requirements/installer.in -o requirements/installer.lock
echo "lock: wrote requirements/test.lock, requirements/runtime.lock and requirements/installer.lock"
