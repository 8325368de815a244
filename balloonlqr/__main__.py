"""``python -m balloonlqr``: the same as the ``balloonlqr`` command."""

import sys

from .cli.main import main

sys.exit(main())
