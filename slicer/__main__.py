"""``python -m slicer``: the same as the ``frepslice`` command."""

import sys

from slicer.cli.main import main

sys.exit(main())
