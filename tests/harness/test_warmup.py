"""`python -m harness.warmup` (the set-up's last step, and a run's first where the kernels
are not cached) compiles what a run uses: a run after it, on the same kernel cache,
compiles no kernel of ours; `cold()` tells the two caches apart; a run warms only the
variant of its workers' kernel budget (`harness.compiled`)."""

import os
import subprocess
import sys
import textwrap

import pytest

from tests.conftest import MACHINE_CORES, ROOT, TINY_SUITE, on_every_core, user_env

RUN_AND_COUNT = """
import sys
from pathlib import Path
from numba.core import event

compiled = []
class Listener(event.Listener):
    def on_start(self, ev):
        pass
    def on_end(self, ev):
        compiled.append(ev.data["dispatcher"].py_func.__module__ + "." + ev.data["dispatcher"].py_func.__name__)
event.register("numba:compile", Listener())

if __name__ == "__main__":  # every worker imports this module (as __mp_main__)
    from harness.pipeline import run
    from harness.spec.suite import load_suite
    outcome = run(load_suite(Path(sys.argv[1])), Path(sys.argv[2]), workers=int(sys.argv[3]))
    assert not outcome.failures, outcome.failures
    print("COMPILED", sorted({name for name in compiled if name.startswith("harness.")}))
    print("STAGES", sorted(outcome.seconds))
"""

LEARNERS_COUNT = RUN_AND_COUNT.split("if __name__")[0] + """
from harness import registry
registry.resolve("policy", "reward_agg").warm_models()
print("COMPILED", sorted({name for name in compiled if name.startswith("learners.")}))
"""


def _variants(cache) -> set[str]:
    """The variants of `ig_rays` numba's cache folder holds ("parallel", "serial")."""
    names = {path.name.split("-")[0] for path in cache.rglob("ig_kernels.ig_rays*.nbi")}
    return {"serial" if name.endswith("__serial") else "parallel" for name in names}


@pytest.mark.slow
def test_a_run_on_a_cold_cache_warms_it_first_and_a_run_after_compiles_nothing(tmp_path):
    """The first run on an empty kernel cache runs the warm-up (its "compiling" stage) for
    its workers' kernel budget alone (2 workers on 2 or 3 cores: one thread each, the
    serial variants); after it that budget is warm; `python -m harness.warmup` warms a
    default run's (the serial variants), with `--all` the parallel ones too; a second run,
    in this process (all threads: the parallel variants), compiles no kernel of ours."""
    import numba

    env = user_env(NUMBA_CACHE_DIR=str(tmp_path / "kernels"), PYTHONPATH=str(ROOT))  # the default workers: one per core

    def is_cold(threads: str) -> bool:
        check = [sys.executable, "-c", f"from harness.warmup import cold; print('COLD', cold({threads}))"]
        out = subprocess.run(check, env=env, preexec_fn=on_every_core, capture_output=True, text=True, cwd=ROOT).stdout
        assert "COLD" in out
        return "COLD True" in out

    assert is_cold("None") and is_cold("[1]")
    suite = tmp_path / "suite.yaml"
    suite.write_text(textwrap.dedent(TINY_SUITE).replace("  - id: random\n", "  - id: random\n  - id: rear_side_voxel\n")
                     + "isolation: none\n")
    (tmp_path / "count.py").write_text(RUN_AND_COUNT)

    def run(results: str, workers: int) -> str:
        done = subprocess.run([sys.executable, str(tmp_path / "count.py"), str(suite), str(tmp_path / results),
                               str(workers)], env=env, preexec_fn=on_every_core, capture_output=True, text=True, cwd=ROOT, timeout=900)
        assert done.returncode == 0, done.stderr[-2000:]
        return done.stdout

    def warmup(*args: str) -> None:
        done = subprocess.run([sys.executable, "-m", "harness.warmup", *args], env=env, preexec_fn=on_every_core, capture_output=True,
                              text=True, cwd=ROOT, timeout=900)
        assert done.returncode == 0 and "compiled kernels ready" in done.stdout, done.stderr

    first = run("first", 2)
    assert "'compiling'" in first, first[-2000:]
    threads = max(1, len(MACHINE_CORES) // 2)  # each of the 2 workers' kernel threads
    several = numba.config.NUMBA_NUM_THREADS >= 2
    built = {"parallel" if min(threads, numba.config.NUMBA_NUM_THREADS) > 1 else "serial"}
    assert _variants(tmp_path / "kernels") == built
    assert not is_cold(f"[{threads}]")
    warmup()  # the set-up's: a run with the default workers (one per core, one thread each)
    assert _variants(tmp_path / "kernels") == built | {"serial"}
    assert not is_cold("None")
    warmup("--all")
    assert _variants(tmp_path / "kernels") == ({"serial", "parallel"} if several else {"serial"})
    second = run("second", 1)
    assert "COMPILED []" in second and "'compiling'" not in second, second[-2000:]
    # the learners' trained policies' kernels too (a forest's prediction, in a policy process)
    learners = subprocess.run([sys.executable, "-c", LEARNERS_COUNT], env=env, preexec_fn=on_every_core, capture_output=True, text=True, cwd=ROOT,
                              timeout=300)
    assert "COMPILED []" in learners.stdout, learners.stdout + learners.stderr[-2000:]
