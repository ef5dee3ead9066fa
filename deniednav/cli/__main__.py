"""``python -m deniednav.cli``: the ``deniednav`` command."""

import sys

from deniednav.cli.main import main

sys.exit(main())
