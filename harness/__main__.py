import threading

from .cli import main
from .running.workers import exit_without_teardown

code = main()
if code in (2, 130):
    # Interrupted or stopped by an error: the store is closed and every finished episode
    # committed. Leave now, without the interpreter's exit hooks, which would try to join
    # the process pool's manager thread after its workers were terminated and print a
    # traceback.
    exit_without_teardown(code)
if threading.active_count() == 1:
    # Done, and nothing else runs: run the exit hooks, then leave without the interpreter's
    # teardown of every module and object (half a second after a run)
    import atexit

    atexit._run_exitfuncs()
    exit_without_teardown(code)
raise SystemExit(code)
