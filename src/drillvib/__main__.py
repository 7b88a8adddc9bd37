"""``python -m drillvib``: the command line."""

import sys

from drillvib.cli.main import main

sys.exit(main())
