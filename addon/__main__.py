"""``python -m volplot``: the command line."""

import sys

from .cli import main

if __name__ == "__main__":  # not when a spawned worker process imports it (volplot.frames)
    sys.exit(main())
