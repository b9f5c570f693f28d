"""One style per policy across every figure of a report: a colour, a line style and a
marker chosen from the policy's kind — floor baselines grey, information-gain heuristics
one palette, learners another, clairvoyant oracles black and dashed (a reference, not a
competitor), belief-only references (the hallucinating oracle) purple and dashed (not a
competitor either). Built-in ids keep the same style in every suite; other policies take the
next free style of their kind, in suite order. No two policies of a report share a
(colour, line style, marker) triple, for up to 24 policies of a kind."""

from __future__ import annotations

from dataclasses import dataclass

from .. import registry
from ..contracts.learner import is_learner

KINDS = ("floor", "heuristic", "learner", "oracle", "reference")
PALETTES = {
    "floor": ("#7f7f7f", "#4d4d4d", "#a6a6a6", "#333333", "#bfbfbf", "#666666"),
    "heuristic": ("#1f77b4", "#2ca02c", "#17becf", "#9467bd", "#8c564b", "#bcbd22"),
    "learner": ("#d62728", "#ff7f0e", "#e377c2", "#b8860b", "#ff1493", "#a0522d"),
    "oracle": ("#000000", "#404040", "#5c5c5c", "#262626", "#737373", "#1a1a1a"),
    "reference": ("#6a3d9a", "#9e7cc1", "#4b2873", "#b39ddb", "#7e57c2", "#311b92"),
}
WHAT = {"oracle": "clairvoyant", "reference": "belief-only reference"}  # what a reference kind is
LINESTYLES = ("-", "--", "-.", ":")
MARKERS = ("o", "s", "^", "D", "v", "P", "X")
# the built-ins' places in their kind's sequence: stable from suite to suite
BUILTIN_SLOTS = {
    "random": 0, "lawnmower": 1,
    "average_entropy": 0, "occlusion_aware": 1, "unobserved_voxel": 2, "unobserved_entropy": 3,
    "rear_side_voxel": 4, "rear_side_entropy": 5,
    "reward_agg": 0, "qval_agg": 1, "reward_ft": 2, "qval_ft": 3,
    "oracle_greedy": 0, "oracle_gcb": 1, "oracle_hallucinating": 0,
}


@dataclass(frozen=True)
class Style:
    kind: str
    color: str
    linestyle: str
    marker: str
    floor: bool = False  # the policy declares it is the floor (`Policy.floor`: the headroom's base)

    @property
    def competes(self) -> bool:
        """Oracles see the world and the hallucinating oracle a prior of worlds: they are
        references, not competitors."""
        return self.kind not in WHAT

    @property
    def what(self) -> str:
        """What a reference is ("clairvoyant", "belief-only reference"); "" for a competitor."""
        return WHAT.get(self.kind, "")

    @property
    def tag(self) -> str:
        """What a legend adds to a reference's name."""
        return f" [{self.what}]" if self.what else ""

    def line(self) -> dict:
        """Keyword arguments for `Axes.plot`."""
        return {"color": self.color, "linestyle": self.linestyle, "marker": self.marker, "markersize": 4,
                "lw": 1.6 if self.competes else 2.0}


def policy_kind(policy_id: str) -> str:
    """floor, heuristic, learner or oracle, from the policy class (a `kind` attribute wins)."""
    cls = registry.resolve("policy", policy_id)
    declared = getattr(cls, "kind", None)
    if declared in KINDS:
        return declared
    if getattr(cls, "clairvoyant", False):
        return "oracle"
    if is_learner(cls):
        return "learner"
    return "heuristic" if getattr(cls, "needs_belief", False) else "floor"


def _style(kind: str, slot: int, floor: bool = False) -> Style:
    palette = PALETTES[kind]
    linestyle = "--" if kind in WHAT else LINESTYLES[(slot // len(palette)) % len(LINESTYLES)]
    return Style(kind, palette[slot % len(palette)], linestyle, MARKERS[slot % len(MARKERS)], floor)


def declared(policy_id: str, role: str, default=None):
    """What the policy class declares as `role` (a `Policy` attribute); `default` for an
    id this process does not know (a store read without its plug-ins)."""
    from ..errors import HarnessError

    try:
        return getattr(registry.resolve("policy", policy_id), role, default)
    except HarnessError:
        return default


def is_floor(policy_id: str) -> bool:
    """Whether the policy class declares it is the floor (`Policy.floor`)."""
    return declared(policy_id, "floor") is True


def ceiling(labelled: dict, kind: str) -> str | None:
    """The label ({label: policy id}) of the clairvoyant oracle that normalises problem
    `kind` (`Policy.normalises`), else of any oracle that normalises some kind; None if
    none ran."""
    kinds_of = {label: tuple(declared(pid, "normalises", ()) or ()) for label, pid in sorted(labelled.items())}
    return (next((label for label, kinds in kinds_of.items() if kind in kinds), None)
            or next((label for label, kinds in kinds_of.items() if kinds), None))


def policy_styles(policies: list[tuple[str, str]]) -> dict[str, Style]:
    """{label: Style} for `policies` given as (label, id) pairs in suite order."""
    taken = {kind: set() for kind in KINDS}
    kinds = {label: policy_kind(policy_id) for label, policy_id in policies}
    slots = {}
    for label, policy_id in policies:  # built-ins first, so they keep their slots
        slot = BUILTIN_SLOTS.get(policy_id)
        if slot is not None and slot not in taken[kinds[label]]:
            slots[label] = slot
            taken[kinds[label]].add(slot)
    for label, _ in policies:
        if label not in slots:
            slot = next(s for s in range(len(slots) + len(BUILTIN_SLOTS) + 1) if s not in taken[kinds[label]])
            slots[label] = slot
            taken[kinds[label]].add(slot)
    return {label: _style(kinds[label], slots[label], is_floor(policy_id)) for label, policy_id in policies}
