"""One style per policy: distinct (colour, line style, marker) triples for 20 policies,
kinds from the policy classes, and the same style in every figure of a report."""

import numpy as np
import pytest

from harness.reporting.figures import plot_curves, plot_differences, plot_scores
from harness.reporting.styles import policy_styles

IDS = ["random", "lawnmower", "average_entropy", "occlusion_aware", "unobserved_voxel", "unobserved_entropy",
       "rear_side_voxel", "rear_side_entropy", "reward_agg", "qval_agg", "reward_ft", "qval_ft",
       "oracle_greedy", "oracle_gcb"]
POLICIES = [(i, i) for i in IDS] + [(f"agg_{k}", "reward_agg") for k in range(3)] + \
           [(f"rsv_{k}", "rear_side_voxel") for k in range(3)]


def test_twenty_policies_have_distinct_styles_by_kind():
    styles = policy_styles(POLICIES)
    assert len(styles) == 20
    triples = {(s.color, s.linestyle, s.marker) for s in styles.values()}
    assert len(triples) == 20
    assert {styles[p].kind for p in ("random", "lawnmower")} == {"floor"}
    assert styles["rear_side_voxel"].kind == "heuristic" and styles["agg_1"].kind == "learner"
    assert styles["oracle_gcb"].kind == "oracle" and styles["oracle_gcb"].linestyle == "--"
    assert not styles["oracle_greedy"].competes and styles["reward_agg"].competes
    colours = lambda kind: {s.color for s in styles.values() if s.kind == kind}
    assert not colours("heuristic") & colours("learner") and not colours("floor") & colours("oracle")


def test_builtins_keep_their_style_from_suite_to_suite():
    full = policy_styles(POLICIES)
    small = policy_styles([("oracle_greedy", "oracle_greedy"), ("qval_agg", "qval_agg"), ("random", "random")])
    for label in ("oracle_greedy", "qval_agg", "random"):
        assert small[label] == full[label]


@pytest.fixture
def rows():
    rng = np.random.default_rng(0)
    out = []
    for label, _ in POLICIES[:8] + POLICIES[12:13]:
        for world in range(5):
            curve = np.sort(rng.uniform(0, 1, 4)).tolist()
            out.append({"dataset": "d", "policy": label, "split": "test", "world_index": world,
                        "final_reward": curve[-1], "cumulative": curve})
    return out


def test_every_figure_draws_a_policy_in_its_style(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_hex

    policies = sorted({r["policy"] for r in rows}, key=[p for p, _ in POLICIES].index)
    styles = policy_styles(POLICIES)
    ax = plot_curves(rows, "d", policies, styles)
    for line in ax.get_lines():
        label = line.get_label().split(" (n=")[0]
        assert (to_hex(line.get_color()), line.get_linestyle(), line.get_marker()) == \
            (styles[label].color, styles[label].linestyle, styles[label].marker)
    plt.close(ax.figure)
    ax = plot_differences(rows, "d", policies, styles, "rear_side_voxel")
    drawn = [to_hex(c.lines[0].get_color()) for c in ax.containers]
    others = [p for p in policies if p != "rear_side_voxel"]
    assert drawn == [styles[p].color for p in reversed(others)]
    plt.close(ax.figure)
    ax = plot_scores(rows, "d", policies, styles)
    points = [to_hex(c.get_facecolor()[0]) for c in ax.collections]
    assert points == [styles[p].color for p in policies]
    plt.close(ax.figure)
