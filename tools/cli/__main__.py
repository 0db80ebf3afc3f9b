"""``python -m tools.cli``: the ``plc`` command."""

import sys

from tools.cli import main

sys.exit(main())
