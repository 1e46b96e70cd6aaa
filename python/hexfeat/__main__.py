import sys

from hexfeat.cli import main

sys.exit(main())
