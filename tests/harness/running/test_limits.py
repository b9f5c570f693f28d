"""A policy process's resources are bounded: one that allocates and touches more memory
than `limits.memory_gib`, fills its private /tmp past `limits.tmp_mib` or starts more
tasks than `limits.tasks` fails its own episodes in one line each; honest policies of the
same run are stored as usual; the manifest records the limits."""

import json
import textwrap

import pytest

from harness.containment.bwrap import bwrap_status
from tests.conftest import run_cli

GREEDY = '''
import os
import time

import numpy as np

from harness import registry
from harness.contracts.policy import Policy


class _Greedy(Policy):
    def act(self, obs, world=None):
        self.take()
        return int(obs.feasible.nonzero()[0][0])


class Memory(_Greedy):
    def take(self):
        block = np.ones(3 * 2**30 // 8)  # 3 GiB, touched
        block.sum()


class Disk(_Greedy):
    def take(self):
        with open("/tmp/filler", "wb") as f:
            for _ in range(256):
                f.write(b"x" * 2**20)


class Forks(_Greedy):
    def take(self):
        children = []
        try:
            for _ in range(300):
                pid = os.fork()
                if pid == 0:
                    time.sleep(30)
                    os._exit(0)
                children.append(pid)
        finally:
            for pid in children:
                os.kill(pid, 9)
                os.waitpid(pid, 0)


for name in ("memory", "disk", "forks"):
    registry.register("policy", f"greedy_{name}", f"greedy:{name.title()}", f"takes too much {name}")
'''

SUITE = """
name: limits
seed: 2
problem: {kind: hidden_unc, T: 2}
datasets:
  - name: lines
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 10, look: random, lo: [-4, -4, 0.5], hi: [4, 4, 0.5]}
    sensor: {kind: planar_laser, n_rays: 31}
    test: 1
policies:
  - id: random
  - id: greedy_memory
  - id: greedy_disk
  - id: greedy_forks
plugins: [greedy]
isolation: sandbox
limits: {memory_gib: 2, tmp_mib: 64, tasks: 64}
"""


@pytest.mark.skipif(not bwrap_status()[0], reason="the /tmp limit is a sandbox's")
def test_a_policy_past_a_resource_limit_fails_its_own_episode(tmp_path):
    (tmp_path / "greedy.py").write_text(GREEDY)
    (tmp_path / "suite.yaml").write_text(textwrap.dedent(SUITE))
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--workers", "1", "--quiet", cwd=tmp_path)
    assert done.returncode == 1, done.stderr[-3000:]
    failed = {line.split()[0]: line for line in done.stderr.splitlines() if line.startswith("  lines/")}
    assert set(failed) == {"lines/greedy_memory", "lines/greedy_disk", "lines/greedy_forks"}, done.stderr
    assert "MemoryError" in failed["lines/greedy_memory"]
    assert "No space left on device" in failed["lines/greedy_disk"]
    assert "Resource temporarily unavailable" in failed["lines/greedy_forks"]
    manifest = json.loads((tmp_path / "r" / "limits" / "manifest.json").read_text())
    limits = manifest["isolation"]["limits"]
    assert limits["memory_bytes"] == 2 * 2**30 and limits["tmp_bytes"] == 64 * 2**20 and limits["tasks"] == 64
