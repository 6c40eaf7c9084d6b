"""``python -m render OUT_DIR``: see :mod:`render.cli`."""

import sys

if __name__ == "__main__":  # not when a worker process (render/map_files.py) imports this module
    from warpsph.console import guard_standard_streams

    guard_standard_streams()  # a closed or full console must not fail the rendering (warpsph/console.py)
    from warpsph import kernel_cache

    kernel_cache.prepare()  # an unusable or damaged kernel cache costs a compile (warpsph/kernel_cache.py)
    from render.cli import main

    try:
        code = main()
    finally:
        kernel_cache.cleanup()
    sys.exit(code)
