import gc
import os
import sys

from .console import guard_standard_streams

guard_standard_streams()  # before any file is opened: a closed or full console must not fail the run

from . import kernel_cache

kernel_cache.prepare()  # before Warp initialises: an unusable or damaged kernel cache costs a compile, not the run

from .cli import main

# The objects made by the imports (Warp's builtins and kernels: most of the process's) live as
# long as the process: keep the garbage collector from scanning them again and again during the
# run (0.07 s of a 400-particle tube).
gc.freeze()
code = main()
kernel_cache.cleanup()
# Every file of the run is written, closed and synced by now: leave without the interpreter's
# teardown, which frees Warp's modules and kernels object by object (0.2-0.5 s on this machine,
# a quarter of a 400-particle tube's whole process). The console streams drop what they cannot
# write (warpsph/console.py), so these flushes cannot fail.
sys.stdout.flush()
sys.stderr.flush()
os._exit(code)
