"""The online change's compile process: load a changed project, send its ST back.

``python -m tools.run.online_change_child CONFIG --out FILE [--set KEY=VALUE ...]``
loads ``CONFIG`` as ``plc run`` does (every check of ``plc validate``, the ST sources
parsed and compiled to Python and to code objects) and writes to ``FILE``, as
:mod:`marshal` data, a dict: ``libraries``, every ST library it compiled or the errors
of those that do not compile (:func:`io_config.structured_text.prebuilt.to_wire`);
``project``, the loaded project (:func:`tools.run.project_transfer.dump_project`; None
when it does not load or pickle); ``errors``, the load's ``FILE:LINE:COL`` errors (None
when it loaded). The running PLC then takes the project as it is, or loads it itself
without parsing or compiling any ST (:mod:`tools.run.online_change_service`).
Exit code 0 when ``FILE`` was written, 1 otherwise.
"""

from __future__ import annotations

import argparse
import marshal
import os
import sys
from pathlib import Path

from io_config.structured_text.prebuilt import made, to_wire
from runtime.errors import ConfigError


def main(argv: list[str] | None = None) -> int:
    """Load the project, write its compiled ST libraries to ``--out``."""
    parser = argparse.ArgumentParser(prog="online_change_child")
    parser.add_argument("config")
    parser.add_argument("--out", required=True)
    parser.add_argument("--set", action="append", default=[], dest="overrides")
    args = parser.parse_args(argv)
    from tools.run.project_loading import load
    from tools.run.project_transfer import dump_project

    project: bytes | None = None
    errors: list[str] | None = None
    try:
        project = dump_project(load(args.config, args.overrides))
    except ConfigError as err:
        errors = list(err.issues)
    out = Path(args.out)
    tmp = out.with_suffix(f".{os.getpid()}.tmp")
    try:
        tmp.write_bytes(marshal.dumps({"libraries": to_wire(made()), "project": project,
                                       "errors": errors}))
        tmp.replace(out)
    except (OSError, ValueError) as err:
        print(f"online_change_child: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
