"""Bad suite files: one-line message naming the place, exit code 2, nothing written."""

import pytest

from harness.spec.suite import load_suite
from harness.errors import ConfigError, HarnessError, PluginError, UnknownId
from tests.conftest import TINY_SUITE, run_cli

BAD = {
    "unknown_top_key": (TINY_SUITE + "colour: red\n", "colour: unknown key"),
    "unknown_nested_key": (TINY_SUITE.replace("T: 4}", "T: 4, horizon: 3}"), "problem.horizon: unknown key"),
    "wrong_type": (TINY_SUITE.replace("test: 3", "test: many"), "datasets[0].test"),
    "negative_train": (TINY_SUITE.replace("train: 1", "train: -1"), "datasets[0].train"),
    "zero_horizon": (TINY_SUITE.replace("T: 4}", "T: 0}"), "problem.T"),
    "negative_budget": (TINY_SUITE.replace("budget: 3.0", "budget: -5"), "datasets[1].problem.budget"),
    "budget_missing": (TINY_SUITE.replace(", budget: 3.0", ""), "needs a 'budget'"),
    "unknown_world": (TINY_SUITE.replace("world: office_desk", "world: ofice_desk"), "did you mean 'office_desk'"),
    "unknown_policy": (TINY_SUITE.replace("id: oracle_greedy", "id: oracle_gredy"), "did you mean 'oracle_greedy'"),
    "unknown_sensor": (TINY_SUITE.replace("kind: planar_laser", "kind: planar_lazer"), "did you mean 'planar_laser'"),
    "sensor_wrong_dimension": (TINY_SUITE.replace("kind: planar_laser, n_rays: 61", "kind: depth_camera"), "is for 3D"),
    "bad_sensor_param": (TINY_SUITE.replace("n_rays: 61", "n_rays: 0"), "datasets[0].sensor.n_rays"),
    "bad_world_param": (TINY_SUITE.replace("    dimension: 2\n", "    dimension: 2\n    params: {spacing: 3}\n", 1),
                        "datasets[0].params.spacing"),
    "zero_nodes": (TINY_SUITE.replace("n: 20", "n: 0"), "datasets[0].pose_graph.n"),
    "huge_grid": (TINY_SUITE.replace("    dimension: 2\n", "    dimension: 2\n    voxel_size: 0.0001\n", 1), "voxels"),
    "missing_plugin": (TINY_SUITE + "plugins: [no_such_module_xyz]\n", "plugins[0]: cannot import module"),
    "duplicate_dataset": (TINY_SUITE.replace("name: desk", "name: lines"), "datasets[1].name: duplicate"),
    "bad_policy_param": (TINY_SUITE.replace("  - id: random\n", "  - id: average_entropy\n    params: {lambda: -1}\n"),
                         "policies[0].params.lambda"),
    "unknown_policy_param": (TINY_SUITE.replace("  - id: random\n", "  - id: rear_side_voxel\n    params: {lamda: 1}\n"),
                             "policies[0].params.lamda: unknown key"),
    "policy_unknown_dataset": (TINY_SUITE.replace("  - id: random\n", "  - id: random\n    datasets: [lines, dsk]\n"),
                               "policies[0].datasets[1]: unknown dataset id 'dsk'; did you mean 'desk'"),
    "bad_belief": (TINY_SUITE + "belief: {p_hit: 0.3}\n", "belief.p_hit"),
    "empty": ("", "empty"),
    "not_yaml": ("name: [unclosed\n", "not valid YAML"),
    "wrong_shape": ("- just\n- a list\n", "expected a mapping"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_suite_raises_one_line_error(case, write_suite):
    text, expected = BAD[case]
    path = write_suite(text)
    with pytest.raises(HarnessError) as info:
        load_suite(path)
    message = str(info.value)
    assert expected in message
    assert "\n" not in message
    assert str(path) in message


def test_unknown_id_lists_closest():
    error = UnknownId("world", "forrest", ["forest", "blocks", "office_desk"])
    assert error.suggestions == ["forest"]


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="no such suite file"):
        load_suite(tmp_path / "nope.yaml")


def test_plugin_failing_on_import(write_suite, tmp_path, monkeypatch):
    (tmp_path / "broken_plugin.py").write_text("raise RuntimeError('boom')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(PluginError, match="fails on import: RuntimeError: boom"):
        load_suite(write_suite(TINY_SUITE + "plugins: [broken_plugin]\n"))


def test_plugin_registers_a_world(write_suite, tmp_path, monkeypatch):
    (tmp_path / "my_plugin.py").write_text(
        "from harness import registry\n"
        "registry.register('world', 'my_lines', 'worlds.parallel_lines:WORLD', 'a copy')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    resolved = load_suite(write_suite(TINY_SUITE.replace("world: parallel_lines", "world: my_lines")
                                      + "plugins: [my_plugin]\n"))
    assert resolved.datasets[0].world == "my_lines"


def test_defaults_are_filled(tiny_suite):
    resolved = load_suite(tiny_suite)
    desk = resolved.datasets[1]
    assert desk.problem.budget == 3.0
    assert desk.sensor == {"kind": "depth_camera", "width": 40, "height": 30, "fov": 60.0, "near": 0.05, "far": 4.0,
                           "backend": "pybullet"}
    assert desk.voxel_size == 0.025
    assert resolved.datasets[0].problem.T == 4


@pytest.mark.parametrize("case", ["unknown_world", "wrong_type", "empty", "not_yaml", "unknown_top_key"])
def test_cli_exit_code_2_no_traceback_nothing_written(case, write_suite, tmp_path):
    path = write_suite(BAD[case][0])
    results = tmp_path / "results"
    done = run_cli("run", path, "--results", results)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert "Traceback" not in done.stderr + done.stdout
    assert not results.exists()


def test_cli_missing_file(tmp_path):
    done = run_cli("run", tmp_path / "missing.yaml", "--results", tmp_path / "r")
    assert done.returncode == 2
    assert "no such suite file" in done.stderr
    assert not (tmp_path / "r").exists()


def test_cli_unknown_preview_world(tmp_path):
    done = run_cli("preview", "forst", "-o", tmp_path / "x.png")
    assert done.returncode == 2
    assert "did you mean 'forest'" in done.stderr
    assert not (tmp_path / "x.png").exists()


def test_policy_restricted_to_datasets_plans_only_there(write_suite):
    from harness.running.planning import plan, trainings

    text = TINY_SUITE.replace("  - id: random\n", "  - id: random\n    datasets: [desk]\n") + \
        "  - id: reward_agg\n    datasets: [lines]\n    params: {iterations: 1, rollins: 2}\n"
    resolved = load_suite(write_suite(text))
    units = plan(resolved)
    by_policy = {}
    for u in units:
        by_policy.setdefault(u.policy, set()).add(u.dataset)
    assert by_policy == {"random": {"desk"}, "oracle_greedy": {"lines", "desk"}, "reward_agg": {"lines"}}
    assert [resolved.datasets[d].name for d, _, _ in trainings(resolved)] == ["lines"]
    # a policy on every dataset keeps the unit ids it had before the field existed
    plain = {u.unit_id for u in plan(load_suite(write_suite(TINY_SUITE)))}
    assert {u.unit_id for u in units if u.policy == "oracle_greedy"} <= plain


def test_cli_preview_of_a_suite_file(tiny_suite, tmp_path):
    done = run_cli("preview", tiny_suite, "-o", tmp_path / "pics", "--seed", 1)
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in (tmp_path / "pics").iterdir()) == ["desk.png", "lines.png"]
    assert all(p.stat().st_size > 10_000 for p in (tmp_path / "pics").iterdir())
    beyond = run_cli("preview", tiny_suite, "-o", tmp_path / "none", "--seed", 2)
    assert beyond.returncode == 2 and "'desk' has 2 test worlds" in beyond.stderr
    assert not (tmp_path / "none").exists()
