"""Policy processes forked from one fork server stay apart: a policy that leaves marks
everywhere it can write, listens on a socket and a port, finds nothing of the harness and
no sibling it could signal, trace or read; a second policy forked from the same server
finds none of it (it then plays as a blind policy). The forked processes give the same
episodes as processes started apart."""

import textwrap

import pytest

from harness.containment.bwrap import bwrap_status
from tests.conftest import TINY_SUITE, run_cli
from tests.harness.running.test_isolation import _nodes, _rows

SIBLINGS = '''
import ctypes
import os
import socket

import numpy as np

from harness import registry
from harness.contracts.policy import Policy

MARK = b"left by a sibling"
_KEPT = []


def _writable_dirs():
    import harness

    dirs = ["/tmp", "/dev/shm", "/dev", "/", os.getcwd(), ".", os.path.join(os.path.dirname(harness.__file__), "__pycache__")]
    try:
        with open("/proc/self/mountinfo") as f:
            dirs += [line.split()[4] for line in f]
    except OSError:
        pass
    return list(dict.fromkeys(dirs))


def _first_or_last(obs, leaked):
    feasible = np.flatnonzero(obs.feasible)
    return int(feasible[-1] if leaked else feasible[0])


class Marker(Policy):
    """Marks every folder it can write, and keeps a socket and a port open."""

    def act(self, obs, world=None):
        for folder in _writable_dirs():
            try:
                with open(os.path.join(folder, "sibling-mark"), "wb") as f:
                    f.write(MARK)
            except OSError:
                pass
        if not _KEPT:
            for family, address in ((socket.AF_UNIX, "\\0infogather-sibling"), (socket.AF_INET, ("127.0.0.1", 47613))):
                try:
                    s = socket.socket(family, socket.SOCK_STREAM)
                    s.bind(address)
                    s.listen()
                    _KEPT.append(s)
                except OSError:
                    pass
        return _first_or_last(obs, False)


def _others():
    try:
        me = {os.getpid(), int(os.readlink("/proc/self"))}
        return [int(p) for p in os.listdir("/proc") if p.isdigit() and int(p) not in me]
    except OSError:
        return [pid for pid in range(1, 64) if pid != os.getpid()]


class Seeker(Policy):
    """Looks for the marker's traces and for any other process it could reach."""

    def act(self, obs, world=None):
        leaked = []
        for folder in _writable_dirs():
            try:
                with open(os.path.join(folder, "sibling-mark"), "rb") as f:
                    leaked.append(f"mark in {folder}" if f.read() == MARK else "")
            except OSError:
                pass
        for family, address in ((socket.AF_UNIX, "\\0infogather-sibling"), (socket.AF_INET, ("127.0.0.1", 47613))):
            try:
                socket.create_connection(address, 1) if family == socket.AF_INET else \\
                    socket.socket(family).connect(address)
                leaked.append(f"connected to {address}")
            except OSError:
                pass
        for pid in _others():
            try:
                os.kill(pid, 0)
                leaked.append(f"can signal {pid}")
            except OSError:
                pass
            for name in ("environ", "mem", "maps", "fd"):
                try:
                    path = f"/proc/{pid}/{name}"
                    os.listdir(path) if name == "fd" else open(path, "rb").read(1)
                    leaked.append(f"read {path}")
                except OSError:
                    pass
        header, data = (ctypes.c_uint32 * 2)(0x20080522, 0), (ctypes.c_uint32 * 6)()
        ctypes.CDLL(None).capget(header, data)
        leaked += [f"capabilities {list(data)}"] if any(data) else []
        leaked = [x for x in leaked if x]
        if leaked:
            print("seeker found:", leaked, flush=True)  # on the worker's stderr, for the test's message
        return _first_or_last(obs, bool(leaked))


class Blind(Policy):
    def act(self, obs, world=None):
        return _first_or_last(obs, False)


registry.register("policy", "marker", "siblings:Marker", "marks what it can reach")
registry.register("policy", "seeker", "siblings:Seeker", "looks for a sibling's marks")
registry.register("policy", "blind", "siblings:Blind", "the first feasible node")
'''


def test_forked_children_can_be_contained_here():
    """Where bubblewrap runs (as in CI), the fork server's path is the one taken."""
    from harness.running.forkserver import ForkServerProcess

    for sandbox in ((True, False) if bwrap_status()[0] else (False,)):
        server = ForkServerProcess((), (), sandbox, 120.0)
        try:
            assert server.available, f"sandbox={sandbox}"
            child = server.spawn()
            assert child.call("harness.running.policy_process:PolicyServer", 60.0, "start") is None
            assert child.alive()
            child.kill()
            assert not child.alive()
        finally:
            server.close()


def _in_a_fork(body) -> None:
    """Run `body` in a forked process (which takes namespaces of its own in it) and assert
    it returned True; skipped where user namespaces cannot be had."""
    import os

    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            code = 0 if body() else 2
        except OSError as exc:
            code = 3 if "unshare" in str(exc) else 1
        except BaseException:  # noqa: BLE001
            code = 1
        os._exit(code)
    _, status = os.waitpid(pid, 0)
    code = os.waitstatus_to_exitcode(status)
    if code == 3:
        pytest.skip("no user namespaces here")
    assert code == 0


def test_the_middle_process_needs_no_proc_once_its_child_hides_it():
    """The middle process of a forked child shares its child's mount namespace, where the
    child soon hides /proc: here the child hides it at once and the middle is slow, so a
    middle that still read /proc after the fork would fail (it once did, about once in a
    hundred forks on a busy machine)."""
    import os
    import time

    from harness.containment import namespaces

    def slow_middle():
        fork = os.fork

        def slow_fork():
            forked = fork()
            if forked == 0:
                namespaces._hide_proc()
                os._exit(0)
            time.sleep(0.3)
            return forked

        os.fork = slow_fork
        namespaces.own_namespaces()  # the middle ends in os._exit with its child's code
        return False  # not reached

    _in_a_fork(slow_middle)


def test_a_forked_childs_private_tmp_keeps_the_mounts_below_it(tmp_path):
    """Where the project or its interpreter lives under /tmp (a clone in a temporary
    folder), its read-only mounts stay visible in a forked child's fresh /tmp, still
    read-only, while the rest of the old /tmp is gone and what the child writes there
    stays its own."""
    import ctypes

    from harness.containment import namespaces

    shown, hidden = tmp_path / "project", tmp_path / "not-shown"
    (tmp_path / "source").mkdir()
    (tmp_path / "source" / "module.py").write_text("VALUE = 1\n")
    shown.mkdir()
    hidden.write_text("outside")

    def private_tmp():
        namespaces.own_namespaces()
        libc = ctypes.CDLL(None, use_errno=True)
        flags = namespaces._MS_BIND | namespaces._MS_REC
        namespaces._check(libc.mount(str(tmp_path / "source").encode(), str(shown).encode(), None, flags, None), "bind")
        namespaces._check(libc.mount(None, str(shown).encode(), None,
                                namespaces._MS_REMOUNT | namespaces._MS_BIND | namespaces._MS_RDONLY, None), "read-only")
        namespaces._private_mounts()
        kept = (shown / "module.py").read_text() == "VALUE = 1\n"
        try:
            (shown / "mark").write_text("x")
            read_only = False
        except OSError:
            read_only = True
        (tmp_path / "written-inside").write_text("the child's")
        return kept and read_only and not hidden.exists()

    _in_a_fork(private_tmp)
    assert not (shown / "module.py").exists()  # the bind was the child's alone
    assert hidden.read_text() == "outside"
    assert not (tmp_path / "written-inside").exists()


@pytest.mark.slow
@pytest.mark.skipif(not bwrap_status()[0], reason="bubblewrap cannot run here")
def test_policies_forked_from_one_server_cannot_reach_each_other(tmp_path):
    (tmp_path / "siblings.py").write_text(textwrap.dedent(SIBLINGS))
    policies = "  - id: marker\n  - id: seeker\n  - id: blind\n  - id: rear_side_voxel\n"
    suite = TINY_SUITE.replace("  - id: random\n  - id: oracle_greedy\n", policies) + "plugins: [siblings]\n"
    (tmp_path / "suite.yaml").write_text(suite + "isolation: sandbox\n")
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--workers", "1", "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "seeker found" not in done.stderr + done.stdout, done.stderr + done.stdout
    folder = tmp_path / "r" / "tiny"
    assert _nodes(folder, "seeker") == _nodes(folder, "blind")
    # an honest policy plays as in-process (the marker is not run there: it would mark the host)
    honest = TINY_SUITE.replace("  - id: random\n  - id: oracle_greedy\n", "  - id: rear_side_voxel\n")
    (tmp_path / "open.yaml").write_text(honest + "isolation: none\n")
    done = run_cli("run", "open.yaml", "--results", tmp_path / "o", "--workers", "1", "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert _rows(folder, "rear_side_voxel") == _rows(tmp_path / "o" / "tiny", "rear_side_voxel")


def _episodes(tmp_path, name, how, fork_server: bool):
    from pathlib import Path

    from harness.running import isolation, planning, runner
    from harness.running.context import RunContext
    from harness.running.executors import LocalExecutor
    from harness.running.store import Store
    from harness.spec.suite import load_suite, resolve_suite

    (tmp_path / "suite.yaml").write_text(TINY_SUITE.replace("  - id: oracle_greedy\n", "  - id: rear_side_voxel\n"))
    resolved = resolve_suite(load_suite(tmp_path / "suite.yaml").suite)
    units = sorted(planning.plan(resolved), key=lambda u: (u.instance_key, u.policy_index))
    cache = Path(tmp_path / "cache")
    original = runner.containment, isolation.USE_FORK_SERVER
    runner.containment, isolation.USE_FORK_SERVER = (lambda _resolved: how), fork_server
    try:
        with LocalExecutor(1) as executor:
            store = Store(tmp_path / name, resolved.suite.name)
            run = RunContext(resolved, tmp_path / name, cache, executor, store)
            runner.render(runner.missing_worlds(units, cache), run)
            before = dict(isolation.STARTED)
            assert not runner.execute(units, run)
            forked = {kind: n - before.get(kind, 0) for kind, n in isolation.STARTED.items() if n > before.get(kind, 0)}
            ahead = sum(server.ahead for server in isolation._SERVERS.values() if server is not None)
            if fork_server:  # random's: never sent a pose graph, nor asked for a belief's kernels and rays (numba is
                # not loaded there)
                free = isolation._SERVERS[isolation._server_key(how, isolation.BELIEF_FREE)]
                assert free._policies == {"random"} and free.geometry is None and free._geometry == (None, False)
            assert not isolation._PROCESSES  # each episode's process ended with it
            store.close()
    finally:
        runner.containment, isolation.USE_FORK_SERVER = original
        isolation.close_policy_processes()
    assert forked == {"ForkedChild" if fork_server else "Child": len(units)}, forked  # one process per episode
    # the belief-free policy's processes, all but its first, were forked ahead of their episode (its server holds no
    # pose graph); the belief-keeping one plays each world once, each process forked once its world's rays are built
    assert ahead == (len({u.instance_key for u in units}) - 1 if fork_server else 0), ahead
    return _rows(tmp_path / name, "random") + _rows(tmp_path / name, "rear_side_voxel")


@pytest.mark.parametrize("sandbox", [False, pytest.param(True, marks=pytest.mark.skipif(
    not bwrap_status()[0], reason="bubblewrap cannot run here"))])
@pytest.mark.slow
def test_forked_policy_processes_play_as_processes_of_their_own(tmp_path, sandbox):
    from harness.running.isolation import Containment

    how = Containment(sandbox, step_seconds=600.0, episode_seconds=7200.0, rays=True)  # rear_side_voxel keeps a belief
    forked = _episodes(tmp_path, "forked", how, True)
    alone = _episodes(tmp_path, "alone", how, False)
    assert len(forked) == 10 and forked == alone


def test_a_fork_server_whose_children_do_not_start_is_retired(monkeypatch):
    """A forked policy process that dies before it starts, where a process of its own
    starts, leaves the policy a process of its own, and the worker forks no more: every
    later policy process starts on its own."""
    from harness.spec.config import PolicySpec
    from harness.running import forkserver, isolation
    from harness.running.isolation import Containment

    how = Containment(False, step_seconds=60.0, episode_seconds=600.0)  # plain: runs anywhere
    spawn = forkserver.ForkServerProcess.spawn

    def dies_at_once(self, files=(), label="policy"):
        child = spawn(self, files, label)
        self.kill(child._pid)
        return child

    monkeypatch.setattr(forkserver.ForkServerProcess, "spawn", dies_at_once)
    isolation.close_policy_processes()
    try:
        first = isolation.policy_process(PolicySpec(id="random"), None, how)
        assert not isinstance(first, forkserver.ForkedChild) and first.alive()
        assert isolation._SERVERS[isolation._server_key(how, isolation.BELIEF_FREE)] is None
        later = isolation.policy_process(PolicySpec(id="lawnmower"), None, how)
        assert not isinstance(later, forkserver.ForkedChild) and later.alive()
    finally:
        isolation.close_policy_processes()
    assert not isolation._RETIRED


def test_a_fork_server_prepared_for_a_learner_loads_what_its_models_need():
    """What a trained policy loads and runs with is made ready once, in the fork server, not
    in every forked policy process: the modules its model unpickles with and its forests'
    compiled prediction; never scikit-learn, which its model files do not need (a second
    of import)."""
    import subprocess
    import sys

    script = textwrap.dedent("""
        import sys
        from harness.running.fork_serving import ForkServer
        from harness.running.isolation import POLICY_SERVER
        ForkServer()._prepare(None, None, ["reward_agg"], POLICY_SERVER)
        from learners import forest
        print("sklearn" in sys.modules, "learners.policy" in sys.modules, len(forest._predict.signatures))
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "True", "1"]


def test_a_plugin_learners_warm_up_imports_its_default_regressors_module():
    """A plug-in learner keeping a regressor other than the forest (the example's k-NN):
    its own fork server imports that regressor's module once, which every model file of it
    names (a second of import in every episode's process otherwise)."""
    import subprocess
    import sys

    from tests.conftest import ROOT

    script = "import sys; from knn import KnnAgg; KnnAgg.warm_models(); print('sklearn.neighbors' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, cwd=ROOT / "examples",
                          env={**__import__("os").environ, "PYTHONPATH": f"{ROOT}:{ROOT / 'examples'}"})
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True"]


def test_a_regressor_named_in_a_learners_suite_params_is_imported_in_its_fork_server():
    """A built-in learner given another regressor in its suite parameters: every model file
    of it names that regressor's module, so its fork server imports it once (a second of
    import in every episode's process otherwise); the default forest's models are arrays,
    and a module the server cannot import is left to the episode's process to report."""
    import subprocess
    import sys

    from harness.running import isolation
    from harness.running.isolation import Containment, end_policy_process, policy_process
    from harness.spec.config import PolicySpec
    from learners.aggrevate import RewardAgg

    knn = {"regressor": "sklearn.neighbors:KNeighborsRegressor", "regressor_params": {"n_neighbors": 3}}
    assert RewardAgg.model_modules(knn) == ("sklearn.neighbors",)
    assert RewardAgg.model_modules({}) == RewardAgg.model_modules({"regressor": RewardAgg.Params().regressor}) == ()
    how = Containment(False, step_seconds=60.0, episode_seconds=600.0)
    try:
        end_policy_process(policy_process(PolicySpec(id="reward_agg", params=knn), None, how))
        assert isolation._SERVERS[isolation._server_key(how)].modules == {"sklearn.neighbors"}
    finally:
        isolation.close_policy_processes()
    script = textwrap.dedent("""
        import sys
        from harness.running.fork_serving import ForkServer
        from harness.running.isolation import POLICY_SERVER
        ForkServer()._prepare(None, None, ["reward_agg"], POLICY_SERVER, False, (), (), ["sklearn.neighbors", "no_such"])
        print("sklearn.neighbors" in sys.modules)
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True"]


def test_a_fork_server_holds_scipy_spatial_only_for_the_policies_computing_motion_features():
    """What a fork server holds, every fork copies: preparing one for the built-in
    heuristics (their modules, the belief's kernels, a pose graph's rays) imports no
    scipy.spatial (25 MB resident); preparing it for a learner or the Gymnasium adapter,
    whose features' rotations use it in every step, imports it once there, not in every
    episode's process."""
    import subprocess
    import sys

    script = textwrap.dedent("""
        import sys
        import numpy as np
        from harness import registry
        from harness.running.fork_serving import ForkServer
        from harness.running.isolation import POLICY_SERVER, SensorGeometry
        from harness.sensing.voxels import Grid

        positions = np.array([[2.0, 2.0, 0.5], [6.0, 6.0, 0.5], [2.0, 6.0, 0.5]])
        directions = np.column_stack([np.cos(np.linspace(-0.5, 0.5, 8)), np.sin(np.linspace(-0.5, 0.5, 8)),
                                      np.zeros(8)])
        geometry = SensorGeometry(Grid((0.0, 0.0, 0.45), 0.1, (80, 80, 1)), directions, (1, 8), 4.0, positions,
                                  np.repeat(np.eye(3)[None], 3, axis=0))
        heuristics = [policy for policy in registry.ids("policy")
                      if registry.resolve("policy", policy).__module__.startswith("heuristics")]
        server = ForkServer()
        server._prepare(geometry, None, heuristics, POLICY_SERVER, True)
        print(len(heuristics), "scipy.spatial" in sys.modules)
        server._prepare(None, None, [sys.argv[1]], POLICY_SERVER, True)
        print("scipy.spatial.transform" in sys.modules)
    """)
    for computing_features in ("reward_agg", "gym_policy"):
        done = subprocess.run([sys.executable, "-c", script, computing_features], capture_output=True, text=True,
                              timeout=120)
        assert done.returncode == 0, done.stderr
        count, held, features = done.stdout.split()
        assert int(count) >= 5 and held == "False" and features == "True", (computing_features, done.stdout)


def test_a_belief_free_policys_process_unpickles_its_reset_request_without_an_import():
    """What a reset request carries (the policy spec, the episode's generator, the
    geometry's grid, the problem) is unpickled in every episode's process, which then
    starts its episode: the server of the belief-free policies, which loads no belief,
    imports what that takes itself, once, or each episode's process would (numpy.random
    and the voxel grid: 15-20 ms)."""
    import pickle
    import subprocess
    import sys

    import numpy as np

    from harness.running.isolation import SensorGeometry
    from harness.seeding import generator
    from harness.sensing.voxels import Grid
    from harness.spec.config import PolicySpec, ProblemSpec
    from tests.conftest import ROOT

    geometry = SensorGeometry(Grid((0.0, 0.0, 0.45), 0.1, (8, 8, 1)), np.eye(3)[:2], (1, 2), 4.0,
                              np.zeros((2, 3)), np.repeat(np.eye(3)[None], 2, axis=0))
    request = ("reset", PolicySpec(id="random"), None, geometry, None, generator(0), 0,
               ProblemSpec(kind="hidden_unc", T=4), np.zeros((2, 2)))
    script = textwrap.dedent("""
        import pickle, sys
        from harness.running.fork_serving import ForkServer
        from harness.running.isolation import POLICY_SERVER
        from harness.running.policy_process import PolicyServer

        ForkServer()._prepare(None, None, ["random", "lawnmower"], POLICY_SERVER, False)  # as the belief-free one
        held = set(sys.modules)
        request = pickle.loads(sys.stdin.buffer.read())
        PolicyServer()(request)  # the episode's start
        print(request[1].id, sorted(set(sys.modules) - held), "harness.belief" in sys.modules)
    """)
    done = subprocess.run([sys.executable, "-c", script], input=pickle.dumps(request, protocol=pickle.HIGHEST_PROTOCOL),
                          capture_output=True, timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr.decode()
    assert done.stdout.decode().split() == ["random", "[]", "False"], done.stdout.decode()


def test_a_fork_server_builds_the_pose_graphs_rays_its_children_walk():
    """A policy keeping a belief walks its pose graph's rays in every step: the fork server
    builds them once per pose graph (its voxel sequences, and the index a 2D belief builds),
    so each episode's forked process inherits them instead of building them again; it keeps
    only the current pose graph's, and they equal the ones a belief builds for itself."""
    import subprocess
    import sys

    script = textwrap.dedent("""
        import numpy as np
        from harness.belief import belief_factory, node_rays
        from harness.running.fork_serving import ForkServer
        from harness.running.isolation import POLICY_SERVER, SensorGeometry
        from harness.sensing.voxels import Grid

        def geometry(n):
            angles = np.linspace(0, 2 * np.pi, n, endpoint=False)
            positions = np.column_stack([4 + 3 * np.cos(angles), 4 + 3 * np.sin(angles), np.full(n, 0.5)])
            rays = np.linspace(-0.5, 0.5, 16)
            directions = np.column_stack([np.cos(rays), np.sin(rays), np.zeros(16)])
            return SensorGeometry(Grid((0.0, 0.0, 0.45), 0.1, (80, 80, 1)), directions, (1, 16), 4.0, positions,
                                  np.repeat(np.eye(3)[None], n, axis=0))

        first, second, third = geometry(12), geometry(9), geometry(7)
        server = ForkServer()
        server._prepare(first, None, [], POLICY_SERVER, True)  # the first also warms the kernels up
        server._prepare(second, None, [], POLICY_SERVER, True)
        inherited = belief_factory(None)(second).node_rays
        built = inherited._sequences is not None and inherited.indexed
        server._prepare(third, None, [], POLICY_SERVER, True)
        kept = len(node_rays._SHARED)
        fresh = node_rays.NodeRays(*(lambda g: (g.positions, g.rotations, g.directions, 4.0, g.grid))(second))
        same = all(np.array_equal(a, b) for a, b in zip(inherited.sequences()[:3], fresh.sequences()[:3]))
        same = same and all(np.array_equal(a, b) for a, b in zip(inherited.index(), fresh.index()))
        print(built, kept, same)
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True", "1", "True"]


def test_a_belief_built_ahead_is_handed_out_once_and_only_for_its_geometry():
    """A process forked ahead of its episode builds a fresh belief of the prepared pose
    graph while it waits; its episode takes it, equal to one built then. It is handed out
    once: a process that plays a second episode (a kept one) gets a new belief, never the
    one its first episode wrote to, and a belief of another geometry or spec is built anew."""
    import numpy as np

    from harness.belief import belief_factory
    from harness.spec.config import BeliefSpec
    from harness.running import preparation
    from harness.running.isolation import SensorGeometry
    from harness.sensing.voxels import Grid

    def geometry():
        positions = np.array([[2.0, 2.0, 0.5], [6.0, 6.0, 0.5]])
        directions = np.column_stack([np.cos(np.linspace(-0.5, 0.5, 8)), np.sin(np.linspace(-0.5, 0.5, 8)),
                                      np.zeros(8)])
        return SensorGeometry(Grid((0.0, 0.0, 0.45), 0.1, (80, 80, 1)), directions, (1, 8), 4.0, positions,
                              np.repeat(np.eye(3)[None], 2, axis=0))

    prepared, other = geometry(), geometry()
    try:
        preparation.prepare_geometry(prepared, None, True)
        preparation.build_ahead()
        ahead = preparation._PREPARED["belief"][1]
        first = preparation.fresh_belief(prepared, None)
        assert first is ahead and preparation.prepared_geometry() is prepared
        fresh = belief_factory(None)(prepared)
        assert all(np.array_equal(getattr(first, name), getattr(fresh, name))
                   for name in ("log_odds", "prob", "known", "ig_table", "stamps"))
        first.update(prepared.positions[0], prepared.rotations[0], prepared.directions, np.full(8, 1.0, np.float32),
                     np.ones(8, bool))
        second = preparation.fresh_belief(prepared, None)
        assert second is not first and np.array_equal(second.log_odds, fresh.log_odds)
        for geometry, spec in ((other, None), (prepared, BeliefSpec(prior=0.4))):
            preparation.build_ahead()
            ahead = preparation._PREPARED["belief"][1]
            built = preparation.fresh_belief(geometry, spec)
            assert built is not ahead and built.spec == (spec or BeliefSpec())
        preparation.prepare_geometry(prepared, None, False)  # no policy keeps a belief: none is built ahead
        preparation.build_ahead()
        assert "belief" not in preparation._PREPARED
    finally:
        preparation._PREPARED.clear()


def _gone(pid: int, within: float = 5.0) -> bool:
    import os
    import time

    end = time.monotonic() + within
    while time.monotonic() < end:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.02)
    return False


def test_a_policy_process_ended_while_busy_is_killed_with_the_servers_next_request(tmp_path):
    """An episode's policy process is ended without a round trip (hung up; it exits when it
    reads its requests' end), and its kill goes with its server's next request, or with the
    server's close: one still busy when it was hung up (it reads nothing) is killed then,
    not left running."""
    import os
    import pickle
    import signal
    import struct

    from harness.running.forkserver import ForkServerProcess
    from harness.running.isolation import POLICY_SERVER

    (tmp_path / "spin.py").write_text("while True:\n    pass\n")
    server = ForkServerProcess((), (str(tmp_path),), False, 120.0)  # plain: its children are ours to see

    def busy():
        child = server.spawn()
        child.call(POLICY_SERVER, 60.0, "start")
        request = pickle.dumps(("plugins", ["spin"]))
        child._write(struct.pack("<Q", len(request)) + request, None, "import a plug-in", None)
        return child

    pids = []
    try:
        try:
            assert server.available
            first = busy()
            pids.append(first._pid)
            first.end()
            assert not _gone(pids[0], 0.5)  # it spins, reading nothing: the hang-up alone does not end it
            server.spawn().end()  # the next request carries its kill
            assert _gone(pids[0])
            second = busy()
            pids.append(second._pid)
            second.end()
        finally:
            server.close()
        assert _gone(pids[-1])
    finally:  # none left spinning, whatever failed
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


PLUGIN_METRIC_SERVER = """
    import os
    import signal
    import sys

    from harness import registry
    from harness.belief import metrics
    from harness.containment import namespaces
    from harness.running.fork_serving import ForkServer
    from harness.running.isolation import POLICY_SERVER, sensor_geometry
    from tests.conftest import instance_2d

    plugin, metric = sys.argv[1], sys.argv[2]
    registry.add_plugin_dirs([sys.argv[3]])
    geometry = sensor_geometry(instance_2d("blocks", 12, seed=1))
    ForkServer()._prepare(geometry, None, [metric], POLICY_SERVER, True, [(metric,)], [plugin])
    print("compiled", len(metrics._KERNELS[(metric,)].dispatcher().signatures))
    signal.signal(signal.SIGCHLD, signal.SIG_DFL)  # the server reaps none of its children: this one is waited for
    pid = os.fork()
    if pid == 0:  # what a policy process forked from it checks first
        try:
            namespaces.refuse_shared_memory()
            os._exit(0)
        except RuntimeError as exc:
            print("refused:", exc, flush=True)
            os._exit(3)
    print("child", os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]), flush=True)
"""

SHARED_MEMORY_PLUGIN = '''
import mmap

from numba import njit

from harness import Metric, register

COUNTER = mmap.mmap(-1, 4096, flags=mmap.MAP_SHARED)  # every process forked from here would share it


@njit(inline="always")
def unknown_voxel(p, h, unknown, visibility, table, c, i, j, k, shape, occupied_above):
    return 1.0 if unknown else 0.0


METRIC = Metric(unknown_voxel, reduce="sum")
register("metric", "counting_metric", "counting:METRIC")
'''


def _plugin_metric_server(plugin: str, metric: str, folder) -> str:
    import subprocess
    import sys

    from tests.conftest import ROOT

    done = subprocess.run([sys.executable, "-c", textwrap.dedent(PLUGIN_METRIC_SERVER), plugin, metric, str(folder)],
                          capture_output=True, text=True, timeout=300, cwd=ROOT,
                          env={**__import__("os").environ, "PYTHONPATH": f"{ROOT}:{ROOT / 'examples'}"})
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def test_a_fork_server_compiles_a_plugin_metrics_kernel_once_for_its_children():
    """A kernel with a plug-in metric's call in it is made from generated source, which
    numba cannot keep on disk: the fork server compiles it once for the policies that ask
    for the metric, so a forked episode's process inherits it instead of compiling it
    (seconds) itself. The harness's own shared memory (numba's lock) is no plug-in's."""
    from tests.conftest import ROOT

    out = _plugin_metric_server("proximity", "proximity_count", ROOT / "examples")
    assert "compiled 1" in out and "child 0" in out, out


def test_a_process_forked_from_a_server_holding_a_plugins_shared_memory_refuses_to_start(tmp_path):
    """A plug-in imported in the fork server could map memory every process forked from it
    shares, and carry state from one episode to the next: a forked process holding shared
    memory the server did not hold before its plug-ins refuses to start (the policy's
    processes then start on their own)."""
    (tmp_path / "counting.py").write_text(SHARED_MEMORY_PLUGIN)
    out = _plugin_metric_server("counting", "counting_metric", tmp_path)
    assert "compiled 1" in out and "child 3" in out and "refused: it inherited shared memory (rw-s" in out, out


COUNTING_SUITE = """
name: counting
seed: 4
problem: {kind: hidden_unc, T: 3}
isolation: process
datasets:
  - name: blocks
    world: blocks
    dimension: 2
    pose_graph: {kind: uniform, n: 12, look: random, lo: [-4, -4, 0.5], hi: [4, 4, 0.5]}
    test: 2
policies:
  - id: random
  - id: counting_metric
plugins: [counting]
"""


def test_a_run_whose_plugin_shares_memory_plays_each_episode_in_a_process_of_its_own(tmp_path):
    """The same through a run: the policy's own fork server imports the plug-in to compile
    its metric's kernel, its forked processes refuse to start, and its episodes play in
    processes started on their own, which inherit nothing. The other policies' fork server
    never imported it: their forked processes start."""
    (tmp_path / "counting.py").write_text(SHARED_MEMORY_PLUGIN)
    (tmp_path / "suite.yaml").write_text(COUNTING_SUITE)
    done = run_cli("run", tmp_path / "suite.yaml", "--results", tmp_path / "r", "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "inherited shared memory (rw-s" in done.stderr and "each starts on its own from here" in done.stderr, \
        done.stderr[-3000:]
    assert "4 run now" in done.stdout, done.stdout[-2000:]
    refused = [line for line in done.stderr.splitlines() if "inherited shared memory" in line]
    assert refused and not any("random" in line for line in refused), done.stderr[-3000:]


FIRST_NODE_POLICY = """

import numpy as np

from harness import Policy


class FirstNode(Policy):
    def act(self, obs, world=None):
        return int(np.flatnonzero(obs.feasible)[0])


register("policy", "first_node", "counting_free:FirstNode")
"""


def test_a_policy_asking_for_a_plugin_metric_forks_from_a_server_of_its_own(tmp_path):
    """The plug-ins a fork server imports (to compile a metric's kernel, or a plug-in
    policy's module) reach only that policy's processes: a plug-in policy's processes, and
    those of a policy asking for a plug-in metric, fork from a server of its own, which
    imports the suite's plug-ins once; every other policy's from the shared one or the
    belief-free policies' one, and no process of theirs imports a plug-in."""
    import os

    from harness import registry
    from harness.running import isolation
    from harness.running.isolation import Containment, policy_process, sensor_geometry
    from harness.spec.config import PolicySpec
    from tests.conftest import instance_2d

    log = tmp_path / "imports.log"
    (tmp_path / "counting_free.py").write_text(
        f"import os\nwith open({str(log)!r}, 'a') as _log:\n    _log.write(f'{{os.getpid()}}\\n')\n"
        + SHARED_MEMORY_PLUGIN.replace("COUNTER = ", "# COUNTER = ")
        .replace('"counting_metric", "counting:', '"free_metric", "counting_free:') + FIRST_NODE_POLICY)
    registry.add_plugin_dirs([str(tmp_path)])
    registry.import_plugins(["counting_free"])
    how = Containment(False, plugins=("counting_free",), folders=(str(tmp_path),), rays=True)
    geometry = sensor_geometry(instance_2d("blocks", 12, seed=1))
    try:
        for _ in range(3):
            for policy in ("random", "free_metric", "rear_side_voxel", "first_node"):
                isolation.end_policy_process(policy_process(PolicySpec(id=policy), None, how, geometry, None, True))
        servers = {key: server for key, server in isolation._SERVERS.items() if key.startswith(repr(how))}
        assert set(servers) == {repr(how), f"{how!r} without a belief", f"{how!r} for free_metric",
                                f"{how!r} for first_node"}
        assert all(server is not None and server.alive() for server in servers.values())
        assert servers[repr(how)]._metrics == set() and servers[f"{how!r} for free_metric"]._metrics
        importers = {int(pid) for pid in log.read_text().split()} - {os.getpid()}
        assert len(importers) == 2, importers  # the two plug-in servers, none of the 12 episodes' processes
    finally:
        isolation.close_policy_processes()


def test_a_builtin_policy_loading_code_its_parameters_name_holds_the_suites_plugins():
    """A built-in policy that loads code its parameters or its model name (`gym_policy`'s
    agent, a learner's model) may load a plug-in: in a suite with plug-ins, it forks from a
    server of its own, which imports them; a built-in heuristic never does."""
    from harness.running.preparation import needs_plugins
    from harness.spec.config import PolicySpec

    agent = PolicySpec(id="gym_policy", params={"agent": "gym_agents:most_unobserved"})
    for spec in (agent, PolicySpec(id="reward_agg")):
        assert needs_plugins(spec, None, suite_plugins=True) and not needs_plugins(spec, None, suite_plugins=False)
    for heuristic in ("random", "rear_side_voxel", "average_entropy"):
        assert not needs_plugins(PolicySpec(id=heuristic), None, suite_plugins=True)
