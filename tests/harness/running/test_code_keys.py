"""Results are keyed by the code that made them: editing a policy plug-in plays its
episodes again and nothing else; editing a world plug-in renders its worlds again and
plays every episode on them; the manifest records each plug-in's source hash. The
built-in plug-ins' keys carry no source hash (their version fields key them)."""

import json
import re
import shutil
import textwrap

import pytest

from tests.conftest import ROOT, run_cli

SUITE = """
name: edits
seed: 4
problem: {kind: hidden_unc, T: 3}
datasets:
  - name: pillars
    world: pillars
    dimension: 2
    pose_graph: {kind: uniform, n: 12, lo: [-2.8, -2.8, 0.5], hi: [2.8, 2.8, 0.5], look: random}
    test: 2
policies:
  - id: random
  - id: frontier
plugins: [pillars, frontier]
report: {snapshots: []}
"""


def _counts(done) -> tuple[int, int]:
    match = re.search(r"(\d+) episodes planned, (\d+) already stored, (\d+) run now", " ".join(done.stdout.split()))
    assert match, done.stdout + done.stderr
    return int(match.group(2)), int(match.group(3))


def _run(tmp_path):
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    return done


@pytest.mark.slow
def test_an_edited_plugin_reruns_exactly_what_it_made(tmp_path):
    for name in ("pillars.py", "frontier.py"):
        shutil.copy(ROOT / "examples" / name, tmp_path / name)
    (tmp_path / "suite.yaml").write_text(textwrap.dedent(SUITE))
    assert _counts(_run(tmp_path)) == (0, 4)
    assert _counts(_run(tmp_path)) == (4, 0)
    manifest = json.loads((tmp_path / "r" / "edits" / "manifest.json").read_text())
    assert set(manifest["plugin_code"]) == {"world pillars", "policy frontier"}
    renders = len(list((tmp_path / "r" / ".cache" / "instances").iterdir()))

    with open(tmp_path / "frontier.py", "a") as f:
        f.write("\n# an edit\n")
    assert _counts(_run(tmp_path)) == (2, 2)  # the frontier's episodes only
    assert len(list((tmp_path / "r" / ".cache" / "instances").iterdir())) == renders  # no world rendered again

    with open(tmp_path / "pillars.py", "a") as f:
        f.write("\n# an edit\n")
    assert _counts(_run(tmp_path)) == (0, 4)  # every episode on its worlds
    assert len(list((tmp_path / "r" / ".cache" / "instances").iterdir())) == 2 * renders
    edited = json.loads((tmp_path / "r" / "edits" / "manifest.json").read_text())["plugin_code"]
    assert edited["world pillars"] != manifest["plugin_code"]["world pillars"]


def test_built_in_plugins_carry_no_source_hash():
    from harness import registry

    assert registry.code_hash("world", "office_desk") is None
    assert registry.code_hash("policy", "reward_agg") is None
