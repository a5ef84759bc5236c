"""``python -m empact_ws.cli``: the ``empact`` command without its console script (tests run it this way)."""

import sys

from empact_ws.cli import main

sys.exit(main())
