"""The public surface is `harness.__all__`: every name in it resolves, and the built-in
plug-ins and the examples import nothing else from the harness (so its modules can move)."""

import ast

import pytest

import harness
from tests.conftest import ROOT

USERS = ("worlds", "heuristics", "oracles", "learners", "examples")
FILES = sorted(p for d in USERS for p in (ROOT / d).rglob("*.py"))
PUBLIC_MODULES = {"harness.gym"}  # a public module of its own (docs/plugins.md, docs/api.md)


def private_imports(path) -> list[str]:
    """Every import of a harness module other than `harness` itself (and the public
    `harness.gym`), or of a name not in `harness.__all__`."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.startswith("harness.") and a.name not in PUBLIC_MODULES]
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            if node.module.startswith("harness.") and node.module not in PUBLIC_MODULES:
                found.append(f"{node.module} ({', '.join(a.name for a in node.names)})")
            elif node.module == "harness":
                found += [f"harness.{a.name}" for a in node.names if a.name not in harness.__all__]
    return found


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_built_in_plugins_and_examples_use_the_public_surface_only(path):
    assert not private_imports(path), f"{path.relative_to(ROOT)} imports internals: {private_imports(path)}"


def test_a_private_import_would_be_found(tmp_path):
    sneaky = tmp_path / "sneaky.py"
    sneaky.write_text("from harness.sensing.voxels import popcount\nfrom harness import Policy, registry\n")
    assert private_imports(sneaky) == ["harness.sensing.voxels (popcount)", "harness.registry"]


def test_every_public_name_resolves_and_an_unknown_one_is_an_attribute_error():
    for name in harness.__all__:
        assert getattr(harness, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        harness.nonexistent  # noqa: B018
    assert set(harness.__all__) <= set(dir(harness))


def test_the_api_page_names_every_public_name():
    page = (ROOT / "docs" / "api.md").read_text()
    assert [n for n in harness.__all__ if f"`{n}`" not in page] == []


def test_the_belief_a_policy_receives_is_the_documented_protocol():
    import numpy as np

    from harness import METRICS, Belief
    from harness.belief import belief_factory
    from harness.sensing.voxels import Grid

    class Geometry:  # what a belief is made from: the grid and the sensor's geometry, no world
        grid = Grid((0.0, 0.0, 0.0), 0.1, (20, 20, 1))
        directions = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        image_shape = (1, 2)
        max_range = 2.0
        positions = np.array([[1.0, 1.0, 0.05], [0.5, 0.5, 0.05]])
        rotations = np.repeat(np.eye(3)[None], 2, axis=0)

    belief = belief_factory(None)(Geometry())
    assert isinstance(belief, Belief)
    values = belief.ig_nodes(np.arange(2))
    assert values.shape == (2, len(METRICS)) == (2, 6)
    assert np.array_equal(belief.metric_values(np.arange(2), list(METRICS)), values)  # columns in METRICS' order


def test_every_public_class_function_and_method_has_a_docstring():
    """What `harness.__all__` names, and the public methods and properties of its classes,
    each say what they do (docs/api.md renders them)."""
    import inspect

    missing = []
    for name in harness.__all__:
        obj = getattr(harness, name)
        if not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue
        if not inspect.getdoc(obj):
            missing.append(name)
        members = vars(obj).items() if inspect.isclass(obj) else ()
        for member, value in members:
            if member.startswith("_"):
                continue
            target = value.fget if isinstance(value, property) else getattr(value, "__func__", value)
            if inspect.isfunction(target) and not inspect.getdoc(target):
                missing.append(f"{name}.{member}")
    assert not missing, f"public names without a docstring: {missing}"
