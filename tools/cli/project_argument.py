"""The arguments every command that reads a project takes: the file and ``--set``."""

from __future__ import annotations

import argparse


def add_project_arguments(parser: argparse.ArgumentParser) -> None:
    """``CONFIG`` (the project YAML) and ``--set KEY.PATH=VALUE`` (repeatable)."""
    parser.add_argument("config", help="project YAML file")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY.PATH=VALUE", help="override a value of the project")
