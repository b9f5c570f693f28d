"""The layout is the architecture: stages import only the core and earlier stages, no
module imports itself back through others (function-level imports included), `harness`
reaches the built-in plug-ins only through registry strings, and no module is long."""

import ast
import re
from pathlib import Path

import pytest

from tests.conftest import ROOT

PACKAGES = ("harness", "worlds", "heuristics", "oracles", "learners")
PLUGIN_PACKAGES = PACKAGES[1:]
MAX_LINES = 300

CORE = {"errors", "seeding", "registry", "files", "compiled", "contracts", "spec", "containment"}
ENTRY = {"pipeline", "cli", "__main__", "checks", "gym", "results", "warmup"}
# harness's top: the entry points, the episode loop and these few core modules; the rest
# lives in a subpackage named for its concern (docs/design.md, "Layout")
TOP_LIMIT = 12
# which stages a stage may import (besides itself); the order of the pipeline
ALLOWED = {
    "core": {"core"},
    "sensing": {"core"},
    "belief": {"core", "sensing"},
    "episode": {"core", "sensing", "belief"},
    "running": {"core", "sensing", "belief", "episode"},
    "reporting": {"core", "sensing", "belief", "episode", "running"},
    "entry": {"core", "sensing", "belief", "episode", "running", "reporting", "entry"},
}


def _module_files():
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            yield name, path


MODULES = dict(_module_files())


def _resolve(importer: str, is_package: bool, node) -> list[str]:
    """Project modules named by one import statement (submodules where they exist)."""
    if isinstance(node, ast.Import):
        bases = [alias.name for alias in node.names]
        names = [[] for _ in bases]
    else:
        if node.level:
            parts = importer.split(".")
            parts = parts if is_package else parts[:-1]
            parts = parts[: len(parts) - (node.level - 1)]
            base = ".".join(parts + ([node.module] if node.module else []))
        else:
            base = node.module
        bases = [base]
        names = [[alias.name for alias in node.names]]
    out = []
    for base, imported in zip(bases, names):
        subs = [f"{base}.{n}" for n in imported if f"{base}.{n}" in MODULES]
        if subs:
            out += subs
        elif base in MODULES:
            out.append(base)
        else:  # `import harness.running.store` style: the longest known prefix
            parts = base.split(".")
            while parts and ".".join(parts) not in MODULES:
                parts.pop()
            if parts:
                out.append(".".join(parts))
    return out


def _graph() -> dict[str, set[str]]:
    graph = {}
    for name, path in MODULES.items():
        tree = ast.parse(path.read_text(), str(path))
        edges = set()
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                edges.update(_resolve(name, path.name == "__init__.py", node))
        edges.discard(name)
        graph[name] = edges
    return graph


def _stage(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] != "harness" or len(parts) == 1:
        return None
    if parts[1] in ("sensing", "belief", "running", "reporting"):
        return parts[1]
    if parts[1] in CORE:
        return "core"
    if parts[1] in ENTRY:
        return "entry"
    if parts[1] == "episode":
        return "episode"
    raise AssertionError(f"{module}: not assigned to a stage in this test; add it to CORE, ENTRY or a stage")


GRAPH = _graph()


def test_the_resolver_sees_relative_and_absolute_imports():
    assert "harness.sensing.instance" in GRAPH["harness.episode"]
    assert "harness.registry" in GRAPH["harness.running.tasks"]          # from .. import registry
    assert "harness.belief.occupancy" in GRAPH["harness.belief"]         # package __init__
    assert "harness.contracts.policy" in GRAPH["harness.episode"]
    assert "harness" in GRAPH["oracles.greedy"]                          # from harness import Policy


def test_no_import_cycles():
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(GRAPH[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def test_a_cycle_would_be_found(monkeypatch):
    """The cycle check itself: a back edge from sensing to the episode is a cycle."""
    monkeypatch.setitem(GRAPH, "harness.sensing.voxels", GRAPH["harness.sensing.voxels"] | {"harness.episode"})
    with pytest.raises(AssertionError, match="import cycles"):
        test_no_import_cycles()


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.startswith("harness.")))
def test_stages_import_only_earlier_stages(module):
    mine = _stage(module)
    for target in GRAPH[module]:
        theirs = _stage(target)
        if theirs is None:
            assert target.split(".")[0] not in PLUGIN_PACKAGES, \
                f"{module} imports the plug-in {target} (harness reaches plug-ins through the registry only)"
            continue
        assert theirs == mine or theirs in ALLOWED[mine], f"{module} ({mine}) imports {target} ({theirs})"


def test_the_top_of_harness_holds_at_most_a_few_modules():
    top = sorted(p.stem for p in (ROOT / "harness").glob("*.py") if p.stem not in ("__init__", "__main__"))
    assert len(top) <= TOP_LIMIT, f"harness/ holds {len(top)} modules at its top: {top}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_module_over_300_lines(module):
    lines = len(MODULES[module].read_text().splitlines())
    assert lines <= MAX_LINES, f"{MODULES[module].relative_to(ROOT)} has {lines} lines"


def test_public_plugin_api_is_importable():
    from harness.checks import check_world  # noqa: F401
    from harness.contracts.learner import Learner, TrainSplit  # noqa: F401
    from harness.contracts.params import NoParams, Params, Range  # noqa: F401
    from harness.contracts.policy import GraphView, GroundTruth, Measurement, Observation, Policy  # noqa: F401
    from harness.registry import register  # noqa: F401
    from harness.contracts.scene import Body, Scene  # noqa: F401
    from harness.contracts.world import WorldGenerator  # noqa: F401


def test_planning_reads_no_disk_state():
    """The plan is pure: what is stored or cached already is the runner's question."""
    imported = GRAPH["harness.running.planning"]
    assert not imported & {"harness.running.training", "harness.running.store"}, imported


def test_the_report_reads_the_plan_it_is_given():
    """Reporting takes the run's plan; it does not rebuild it from the suite."""
    for module in ("harness.reporting.manifest", "harness.reporting.html", "harness.reporting.report"):
        source = MODULES[module].read_text()
        assert not re.search(r"(?<![\w.])(trainings|make_plan|plan)\(resolved", source), module
