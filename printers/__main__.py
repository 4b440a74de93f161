"""``python -m printers print|simulate ...`` without the slicer's command line."""

import sys

from printers.cli import main

sys.exit(main())
