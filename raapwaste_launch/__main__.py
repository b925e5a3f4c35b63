"""``python -m raapwaste_launch`` is the ``raapwaste`` command."""

import sys

from raapwaste_launch.cli import main

sys.exit(main())
