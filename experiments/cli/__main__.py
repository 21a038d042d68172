"""``python -m experiments.cli``: the ``hinf-lmi`` command line."""

import sys

from experiments.cli import main

sys.exit(main())
