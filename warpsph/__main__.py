import gc
import sys

from .console import guard_standard_streams

guard_standard_streams()  # before any file is opened: a closed or full console must not fail the run

from . import kernel_cache  # noqa: E402  (after the console guard, on purpose)

kernel_cache.prepare()  # before Warp initialises: an unusable or damaged kernel cache costs a compile, not the run

from .cli import main  # noqa: E402  (after the kernel cache is prepared)

# The objects made by the imports (Warp's builtins and kernels: most of the process's) live as
# long as the process: keep the garbage collector from scanning them again and again during the
# run (0.07 s of a 400-particle tube).
gc.freeze()
code = main()
kernel_cache.cleanup()
# A normal exit: exit handlers (Dask's clean-up, temporary folders) run and the streams are
# flushed. Leaving with os._exit to skip the interpreter's teardown saved nothing measurable
# (whole-process wall time of the lab tube, 10 alternating runs: 0.99x); the console streams drop
# what they cannot write (warpsph/console.py), so the final flush cannot fail.
sys.exit(code)
