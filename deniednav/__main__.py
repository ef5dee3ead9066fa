"""``python -m deniednav``: the ``deniednav`` command."""

import sys

from deniednav.cli.main import main

sys.exit(main())
