"""Plug-in modules described before they are trusted. Under isolation the suite's plug-in
modules are first imported in a contained child (`harness.containment.sandbox`), which says what each
registered; the harness then imports only the modules it must run itself (those that
register worlds, sensors or metrics, learners, or clairvoyant policies: code that sees
worlds by design). A module that registers only belief-only policies is never imported in
the harness: its policies are known here by their description (`registry.register_remote`)
and run in their own processes, so its import-time code cannot touch the harness."""

from __future__ import annotations

from typing import NamedTuple

from .. import registry
from .child import Server
from ..errors import ConfigError, PluginError



class PluginSet(NamedTuple):
    """The suite's plug-in modules and how to import them: `contained` None imports them
    here; True or False first describes them in a contained child (sandboxed or a plain
    process) and imports here only those the harness must run."""

    modules: tuple
    contained: bool | None = None
    sealed: bool = False  # learners too stay out of the harness (they train and play contained)


def load_plugins(plugins, where: str = "plugins", keep_probe: bool = False):
    """Import a `PluginSet` (or a list of module names, imported here) as its `contained`
    says; with `keep_probe`, returns the probe (the caller closes it), else None."""
    if not isinstance(plugins, PluginSet):
        plugins = PluginSet(tuple(plugins), None)
    modules = list(plugins.modules)
    if plugins.contained is None or not modules:
        registry.import_plugins(modules, where)
        return None
    registry.check_plugin_names(modules, where)
    probe = Probe(modules, registry.plugin_dirs(), plugins.contained)
    try:
        for index, item in enumerate(probe.described):
            if plugins.sealed:
                check_sealed_module(item, where, index)
            if harness_side(item["entries"], plugins.sealed):
                registry.import_plugins([item["module"]], where, index)
            else:
                for entry in item["entries"]:
                    registry.register_remote(entry, probe)
    finally:
        if not keep_probe:
            probe.close()
    return probe if keep_probe else None


def _flags(cls) -> dict:
    from ..contracts.learner import is_learner

    return {"clairvoyant": getattr(cls, "clairvoyant", False) is True, "learner": bool(is_learner(cls)),
            "needs_belief": getattr(cls, "needs_belief", False) is True,
            "policy_class": isinstance(cls, type)}


class Describer(Server):
    """The child's side. Requests: ("describe", modules) -> per module the entries it added
    (kind, id, entry point, description, and a policy's flags); ("validate", id, params,
    where) -> {"params": ...} or {"error": message}."""

    def on_describe(self, modules):
        out = []
        for index, name in enumerate(modules):
            before = {kind: set(registry.ids(kind)) for kind in registry.KINDS}
            try:
                registry.import_plugins([name], where="plugins", first=index)
            except PluginError as exc:
                return {"error": str(exc)}
            added = []
            for kind in registry.KINDS:
                for id in sorted(set(registry.ids(kind)) - before[kind]):
                    entry = registry.entry(kind, id)
                    item = {"kind": kind, "id": id, "entry_point": entry.entry_point, "description": entry.description}
                    if kind == "policy":
                        try:
                            item.update(_flags(registry.resolve("policy", id)))
                        except Exception as exc:  # noqa: BLE001: reported where the suite names the id
                            item["error"] = f"{type(exc).__name__}: {exc}"
                    added.append(item)
            out.append({"module": name, "entries": added})
        return {"modules": out}

    def on_validate(self, policy_id, params, where):
        from ..spec.validation import policy_params

        try:
            return {"params": policy_params(registry.resolve("policy", policy_id), policy_id, params, where)}
        except (ConfigError, PluginError) as exc:
            return {"error": str(exc)}


def harness_side(entries: list[dict], sealed: bool = False) -> bool:
    """Whether the harness must import the module that registered `entries` itself (in a
    sealed run, a learner's is not: it trains in a sandbox and plays in policy processes)."""
    return any(e["kind"] != "policy" or e.get("clairvoyant") or (e.get("learner") and not sealed) or e.get("error")
               or not e.get("policy_class", True) for e in entries)


def check_sealed_module(item: dict, where: str, index: int) -> None:
    """In a sealed run, a module that registers a learner or a belief-only policy registers
    nothing the harness imports (a world, sensor or metric, a clairvoyant policy): the
    harness holds the key, and that code would run beside it."""
    entries = item["entries"]
    contained = [e["id"] for e in entries if e["kind"] == "policy" and not e.get("clairvoyant")]
    trusted = [f"{e['kind']} {e['id']!r}" for e in entries if e["kind"] != "policy" or e.get("clairvoyant")]
    if contained and trusted:
        raise ConfigError(f"{where}[{index}]: module {item['module']!r} registers the policy {contained[0]!r} and "
                          f"the {trusted[0]}: a sealed run imports the second in the harness, which holds the key; "
                          "put policies and learners in a module of their own")


class Probe:
    """The harness's side: one contained child that describes the modules and later
    validates parameters of the policies it described; closed with `close`."""

    def __init__(self, modules, folders, sandbox: bool):
        from .sandbox import STARTUP_SECONDS, Child, ChildError

        self._child = Child(modules, folders, (), sandbox, label="plug-in probe")
        try:
            self._child.call("harness.containment.plugin_probe:Describer", STARTUP_SECONDS, "start")
            answer = self._child.call(("describe", list(modules)), STARTUP_SECONDS, "import the plug-ins")
        except ChildError as exc:
            self._child.kill()
            raise PluginError(f"plugins: describing them in a contained process failed: {exc}") from None
        if "error" in answer:
            self._child.close()
            raise PluginError(answer["error"])
        self.described = answer["modules"]

    def validate(self, policy_id: str, params: dict, where: str) -> dict:
        from .sandbox import STARTUP_SECONDS, ChildError

        try:
            answer = self._child.call(("validate", policy_id, params, where), STARTUP_SECONDS,
                                      f"validate the parameters of {policy_id!r}")
        except ChildError as exc:
            raise PluginError(f"{where}: policy {policy_id!r}: {exc}") from None
        if "error" in answer:
            raise ConfigError(answer["error"])
        return answer["params"]

    def close(self) -> None:
        self._child.close()
