"""``python -m harness ...`` is the ``uavgym`` command (:func:`harness.cli.main`)."""

import sys

from harness.cli import main

sys.exit(main())
