"""`python -m harness.warmup` (the set-up's last step, and a run's first where the kernels
are not cached) compiles what a run uses: a run after it, on the same kernel cache,
compiles no kernel of ours; `cold()` tells the two caches apart."""

import os
import subprocess
import sys
import textwrap

import pytest

from tests.conftest import ROOT, TINY_SUITE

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

from harness.pipeline import run
from harness.suite import load_suite
outcome = run(load_suite(Path(sys.argv[1])), Path(sys.argv[2]), workers=1)
assert not outcome.failures, outcome.failures
print("COMPILED", sorted({name for name in compiled if name.startswith("harness.")}))
print("STAGES", sorted(outcome.seconds))
"""

LEARNERS_COUNT = RUN_AND_COUNT.split("from harness.pipeline")[0] + """
from harness import registry
registry.resolve("policy", "reward_agg").warm_models()
print("COMPILED", sorted({name for name in compiled if name.startswith("learners.")}))
"""


@pytest.mark.slow
def test_a_run_on_a_cold_cache_warms_it_first_and_a_run_after_compiles_nothing(tmp_path):
    """The first run on an empty kernel cache runs the warm-up (its "compiling" stage);
    after it the cache is warm, `python -m harness.warmup` only loads, and a second run
    compiles no kernel of ours."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "kernels"), PYTHONPATH=str(ROOT))
    is_cold = [sys.executable, "-c", "from harness.warmup import cold; print('COLD', cold())"]
    assert "COLD True" in subprocess.run(is_cold, env=env, capture_output=True, text=True, cwd=ROOT).stdout
    suite = tmp_path / "suite.yaml"
    suite.write_text(textwrap.dedent(TINY_SUITE).replace("  - id: random\n", "  - id: random\n  - id: rear_side_voxel\n")
                     + "isolation: none\n")
    (tmp_path / "count.py").write_text(RUN_AND_COUNT)

    def run(results: str) -> str:
        done = subprocess.run([sys.executable, str(tmp_path / "count.py"), str(suite), str(tmp_path / results)],
                              env=env, capture_output=True, text=True, cwd=ROOT, timeout=900)
        assert done.returncode == 0, done.stderr[-2000:]
        return done.stdout

    first = run("first")
    assert "'compiling'" in first, first[-2000:]
    assert any((tmp_path / "kernels").rglob("*.nbc"))  # it compiled into the (empty) cache
    assert "COLD False" in subprocess.run(is_cold, env=env, capture_output=True, text=True, cwd=ROOT).stdout
    warm = subprocess.run([sys.executable, "-m", "harness.warmup"], env=env, capture_output=True, text=True,
                          cwd=ROOT, timeout=900)
    assert warm.returncode == 0 and "compiled kernels ready" in warm.stdout, warm.stderr
    second = run("second")
    assert "COMPILED []" in second and "'compiling'" not in second, second[-2000:]
    # the learners' trained policies' kernels too (a forest's prediction, in a policy process)
    learners = subprocess.run([sys.executable, "-c", LEARNERS_COUNT], env=env, capture_output=True, text=True, cwd=ROOT,
                              timeout=300)
    assert "COMPILED []" in learners.stdout, learners.stdout + learners.stderr[-2000:]
