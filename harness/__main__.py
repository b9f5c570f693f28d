import os
import sys

from .cli import main

code = main()
if code in (2, 130):
    # Interrupted or stopped by an error: the store is closed and every finished episode
    # committed. Leave now, without the interpreter's exit hooks, which would try to join
    # the process pool's manager thread after its workers were terminated and print a
    # traceback.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
raise SystemExit(code)
