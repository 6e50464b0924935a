import sys

from drillrivet.cli.main import main

sys.exit(main())
