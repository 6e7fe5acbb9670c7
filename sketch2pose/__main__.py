"""`python -m sketch2pose`: the command line."""

import sys

from sketch2pose.cli import main

sys.exit(main())
