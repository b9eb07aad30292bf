import sys

from mavsail.cli import main

sys.exit(main())
