"""One episode, one policy process: a policy that keeps state in its module (how many
episodes it has played, what it saw on earlier worlds) starts every episode from nothing,
so its scores do not depend on how many workers ran the suite or which episodes a worker
played before. Only a built-in memoizing policy (`reuses_process`, the hallucinating
oracle's rendered bank) keeps its process; a plug-in that asks for it is not granted it."""

import json
import textwrap

import pytest

from tests.conftest import TINY_SUITE, run_cli
from tests.harness.running.test_isolation import _nodes

STATEFUL = '''
import numpy as np

from harness import registry
from harness.contracts.policy import Policy

_PLAYED = []  # module state: the episodes this process has started


class Stateful(Policy):
    """Takes the first feasible node on its process's first episode, the last on any later one."""

    reuses_process = True  # asks to keep its process: a plug-in is not granted it

    def reset(self, rng, graph, problem):
        _PLAYED.append(graph.start)

    def act(self, obs, world=None):
        feasible = np.flatnonzero(obs.feasible)
        return int(feasible[0] if len(_PLAYED) == 1 else feasible[-1])


registry.register("policy", "stateful", "stateful:Stateful", "remembers its earlier episodes")
'''


def _scores(folder):
    return (folder / "scores.csv").read_bytes()


@pytest.mark.slow
def test_a_stateful_policy_scores_the_same_on_any_worker_count(tmp_path):
    (tmp_path / "stateful.py").write_text(STATEFUL)
    suite = TINY_SUITE.replace("name: tiny\n", "name: tiny\nplugins: [stateful]\nisolation: process\n").replace(
        "  - id: random\n", "  - id: random\n  - id: stateful\n")
    (tmp_path / "suite.yaml").write_text(textwrap.dedent(suite))
    nodes, scores = {}, {}
    for workers in (1, 2):
        results = tmp_path / f"results{workers}"
        done = run_cli("run", tmp_path / "suite.yaml", "--results", results, "--workers", workers, "--quiet",
                       cwd=tmp_path)
        assert done.returncode == 0, done.stderr[-2000:]
        nodes[workers] = _nodes(results / "tiny", "stateful")
        scores[workers] = (results / "tiny" / "scores.csv").read_bytes()
    assert len(nodes[1]) == 5 and nodes[1] == nodes[2]
    assert scores[1] == scores[2]
    # each episode was its process's first: on the lines (every unvisited node feasible), the
    # lowest unvisited node at every step
    for dataset, _, sequence in nodes[1]:
        visited = json.loads(sequence)
        if dataset == "lines":
            assert all(node == min(set(range(20)) - set(visited[:k])) for k, node in enumerate(visited) if k), visited
