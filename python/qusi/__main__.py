"""python -m qusi: see qusi.cli."""

import sys

from .cli import main

sys.exit(main())
