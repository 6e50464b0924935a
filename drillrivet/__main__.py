import sys

from drillrivet.cli import main

sys.exit(main())
