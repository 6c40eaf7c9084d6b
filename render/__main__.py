"""``python -m render OUT_DIR``: see :mod:`render.cli`."""

import sys

from render.cli import main

if __name__ == "__main__":   # not when a worker process (render/map_files.py) imports this module
    sys.exit(main())
