"""Every suite file shipped in suites/ (the paper's included) loads, plans, and keeps the
fairness rules that can be checked without running it: each learner or tuned policy has
train worlds, and planned episodes are on test worlds only."""

from pathlib import Path

import pytest

from harness.running.planning import plan, trainings, worlds
from harness.spec.suite import load_suite
from tests.conftest import ROOT

SUITES = sorted((ROOT / "suites").rglob("*.yaml"))


def test_there_are_suites():
    names = {p.relative_to(ROOT / "suites").as_posix() for p in SUITES}
    assert {"quickstart.yaml", "paper/fig3_2d.yaml", "paper/desk_3d.yaml", "paper/spectrum.yaml"} <= names


RECORDED = "../data/recorded_desk"  # made by the export-tum command in the suite file


@pytest.mark.parametrize("path", SUITES, ids=lambda p: Path(p).relative_to(ROOT / "suites").as_posix())
def test_suite_loads_and_plans(path, tmp_path):
    if RECORDED in path.read_text():
        # a suite that reads a recorded sequence: run where the sequence exists (a short
        # export of the same world, next to a copy of the suite)
        from tests.conftest import exported_desk

        (tmp_path / "suites").mkdir()
        exported_desk(tmp_path / "data" / "recorded_desk", poses=60, seed=2017, noise="kinect", world="desk_objects")
        path = tmp_path / "suites" / path.name
        path.write_text((ROOT / "suites" / path.name).read_text())
    resolved = load_suite(path)
    units = plan(resolved)
    assert units and all(u.split == "test" for u in units)
    test_keys = {w.key for w in worlds(resolved, "test")}
    for training in trainings(resolved).values():
        assert training.train_worlds and not {w.key for w in training.train_worlds} & test_keys
