import sys

from .toolbox import main

sys.exit(main())
