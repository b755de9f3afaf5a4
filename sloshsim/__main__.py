"""``python -m sloshsim``: the same as the ``sloshsim`` command."""

import sys

from .cli import main

sys.exit(main())
