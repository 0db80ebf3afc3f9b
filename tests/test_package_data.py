"""Every data file of the packages ships with them: an installed ``plc`` (pip install .)
finds the shipped projects' EDS files, register maps, ST sources and the HMI's page."""

from __future__ import annotations

import subprocess
import tomllib
from fnmatch import fnmatch
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("runtime", "function_blocks", "io_config", "hmi", "tools")


def tracked_files() -> list[str]:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return out.splitlines()


def test_every_tracked_data_file_of_a_package_is_in_its_package_data() -> None:
    globs = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"]
    missing = []
    for path in tracked_files():
        package, _, inside = path.partition("/")
        # The shell scripts in tools/ set up a checkout; an installed package has no use
        # for them.
        if package not in PACKAGES or path.endswith((".py", ".sh")):
            continue
        patterns = list(globs.get("*", [])) + list(globs.get(package, []))
        # setuptools' globs are relative to the package; "*" reaches no subfolder.
        if not any(fnmatch(inside, p) and inside.count("/") == p.count("/")
                   for p in patterns):
            missing.append(path)
    assert not missing, f"not in [tool.setuptools.package-data]: {missing}"
