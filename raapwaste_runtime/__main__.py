"""``python -m raapwaste_runtime`` is the ``raapwaste`` command."""

import sys

from raapwaste_runtime.cli import main

sys.exit(main())
