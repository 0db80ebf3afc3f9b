"""What every ``plc`` command shares with the terminal: exit codes and the status line.

Imported by the commands and by :mod:`tools.cli`, never the other way round.
"""

from __future__ import annotations

import sys

EXIT_OK = 0
"""Success; for ``plc run``, the PLC ended in RUN or STOP."""
EXIT_FAIL = 1
"""A run ended in ERROR, a budget was missed, or a device could not be reached."""
EXIT_CONFIG = 2
"""The project or the command line is invalid (FILE:LINE:COL lines on stderr)."""
EXIT_INTERRUPTED = 130
"""A second Ctrl-C (or stop signal) cut the command short."""


def progress_line(text: str, final: bool = False) -> None:
    """A live status line on a terminal (one line per call otherwise)."""
    if sys.stderr.isatty():
        sys.stderr.write("\r\x1b[2K" + text + ("\n" if final else ""))
    else:
        sys.stderr.write(text + "\n")
    sys.stderr.flush()
