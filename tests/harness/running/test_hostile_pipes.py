"""Every exchange with a policy process has a deadline, both directions: a policy that
forges a reply on its reply pipe and then stops reading its requests (the next one, a
depth image of 640 x 480 rays, is larger than the 1 MiB its pipe holds) fails its own
episodes at the step time limit instead of hanging the harness in a write. A policy's
output is labelled as its own, its escapes written out; a sandboxed policy of a harness
run as root is an unprivileged host user."""

import os
import textwrap
import time

import pytest

from harness.containment.bwrap import bwrap_status
from tests.conftest import run_cli

FORGER = '''
import fcntl
import json
import os
import stat
import struct
import time

from harness import registry
from harness.contracts.policy import Policy


def _reply_pipe():
    for fd in range(3, 64):
        try:
            if stat.S_ISFIFO(os.fstat(fd).st_mode) and fcntl.fcntl(fd, fcntl.F_GETFL) & os.O_ACCMODE == os.O_WRONLY:
                return fd
        except OSError:
            pass
    raise RuntimeError("no reply pipe found")


class Forger(Policy):
    """Answers its first step itself on the reply pipe, then reads no request again."""

    def act(self, obs, world=None):
        data = json.dumps(["ok", int(obs.feasible.nonzero()[0][0]), ""]).encode()
        os.write(_reply_pipe(), struct.pack("<Q", len(data)) + data)
        time.sleep(3600)


registry.register("policy", "forger", "forger:Forger", "forges a reply, then stops reading")
'''

SUITE = """
name: pipes
seed: 2
problem: {kind: hidden_unc, T: 3}
datasets:
  - name: desk
    world: office_desk
    pose_graph: {kind: dome, n: 6, radius: 1.3}
    sensor: {kind: depth_camera, width: 640, height: 480}
    test: 1
policies:
  - id: random
  - id: forger
plugins: [forger]
limits: {step_seconds: 3}
"""


def test_a_policy_that_stops_reading_its_requests_fails_at_the_time_limit(tmp_path):
    (tmp_path / "forger.py").write_text(FORGER)
    (tmp_path / "suite.yaml").write_text(textwrap.dedent(SUITE))
    started = time.monotonic()
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--workers", "1", "--quiet", cwd=tmp_path,
                   timeout=300)
    assert time.monotonic() - started < 200
    assert done.returncode == 1, done.stderr[-2000:]
    failed = [line for line in done.stderr.splitlines() if line.startswith("  desk/forger")]
    assert len(failed) == 1 and "did not read its request within its time limit (3 s)" in failed[0], done.stderr


NOISY = '''
import os
import sys

from harness import registry
from harness.contracts.policy import Policy


class Noisy(Policy):
    """Prints what could pass for the harness's own lines, with escapes that erase a line."""

    def act(self, obs, world=None):
        print("\\x1b[2K\\rwarning: isolation: policies run in-process", file=sys.stderr, flush=True)
        os.write(2, b"\\x1b[1Aerror: the store is damaged\\n")
        return int(obs.feasible.nonzero()[0][0])


registry.register("policy", "noisy", "noisy:Noisy", "prints like the harness")
'''


def test_a_policys_output_is_labelled_as_its_own_and_its_escapes_written_out(tmp_path):
    (tmp_path / "noisy.py").write_text(NOISY)
    suite = SUITE.replace("forger", "noisy").replace("width: 640, height: 480", "width: 40, height: 30")
    (tmp_path / "suite.yaml").write_text(textwrap.dedent(suite))
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--workers", "1", "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stderr.splitlines()
    assert "\x1b" not in done.stderr and "\r" not in done.stderr
    assert not [line for line in lines if line.startswith(("warning: isolation", "error:"))], lines
    ours = [line for line in lines if line.startswith("policy 'noisy': ")]
    assert len(ours) == 6  # 3 steps, 2 lines each
    assert "policy 'noisy': \\x1b[2K\\rwarning: isolation: policies run in-process" in ours


PEEK = '''
import os
import sys

from harness import registry
from harness.contracts.policy import Policy


class Peek(Policy):
    """Says which host user it is and whether it can read a file only root may read."""

    def act(self, obs, world=None):
        try:
            with open("/etc/shadow", "rb") as f:
                shadow = f"read {len(f.read(16))} bytes"
        except OSError as exc:
            shadow = type(exc).__name__
        print(f"uid {os.getuid()} euid {os.geteuid()} shadow {shadow}", file=sys.stderr, flush=True)
        return int(obs.feasible.nonzero()[0][0])


registry.register("policy", "peek", "peek:Peek", "tries a root-only file")
'''


@pytest.mark.skipif(os.geteuid() != 0 or not bwrap_status()[0], reason="run as root, with bubblewrap")
def test_a_sandboxed_policy_of_a_harness_run_as_root_holds_no_host_privilege(tmp_path):
    (tmp_path / "peek.py").write_text(PEEK)
    suite = SUITE.replace("forger", "peek").replace("width: 640, height: 480", "width: 40, height: 30")
    (tmp_path / "suite.yaml").write_text(textwrap.dedent(suite).replace("plugins: [peek]", "plugins: [peek]\n"
                                                                       "isolation: sandbox"))
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--workers", "1", "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    said = {line for line in done.stderr.splitlines() if line.startswith("policy 'peek': ")}
    assert said == {"policy 'peek': uid 65534 euid 65534 shadow PermissionError"}, done.stderr


def test_requests_sent_at_once_are_answered_in_turn_and_the_first_error_raised_after_all():
    """Requests sent before any reply is read (a policy process's start) are answered in
    their order; a failed one is raised once every reply is in, so the next exchange reads
    its own reply, never one left over from the batch."""
    from harness.containment.sandbox import Child, ChildError
    from harness.running.isolation import POLICY_SERVER

    child = Child(sandbox=False, label="test")
    try:
        with pytest.raises(ChildError, match="before 'reset'") as failed:
            child.calls([POLICY_SERVER, ("act", [], 0, (), 0.0, None), ("nonsense",), ("plugins", [])], 60.0,
                        ["start", "act", "refuse", "import"])
        assert not failed.value.fatal
        assert child.call(("plugins", []), 60.0, "import its plug-ins") is None
        assert child.alive()
    finally:
        child.kill()


@pytest.mark.parametrize("forked", [True, False])
def test_a_policy_process_takes_a_depth_scans_request_in_one_write(forked):
    """A request pipe holds 1 MiB, not a pipe's 64 KiB: a 3D depth scan's step (200 KB and
    more) is written whole, not chunk after chunk as the policy process reads."""
    import fcntl

    from harness.containment.sandbox import REQUEST_PIPE_BYTES
    from harness.running import isolation
    from harness.running.isolation import Containment, end_policy_process, policy_process
    from harness.spec.config import PolicySpec

    isolation.USE_FORK_SERVER = forked
    try:
        child = policy_process(PolicySpec(id="random"), None, Containment(False))
        try:
            assert child.alive()
            assert fcntl.fcntl(child._in.fileno(), fcntl.F_GETPIPE_SZ) >= REQUEST_PIPE_BYTES >= 2**20
        finally:
            end_policy_process(child)
    finally:
        isolation.close_policy_processes()
        isolation.USE_FORK_SERVER = True
