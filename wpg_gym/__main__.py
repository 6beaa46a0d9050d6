"""``python -m wpg_gym``: the ``wpg-gym`` command line."""

import sys

from .cli import main

sys.exit(main())
