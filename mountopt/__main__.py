"""``python -m mountopt`` is the ``mountopt`` command."""

import sys

from .cli import main

sys.exit(main())
