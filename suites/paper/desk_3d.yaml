# The paper's 3D office desk (section "Experimental Results") at the paper's setting:
# Hidden-Con, T = 10, travel budget B = 12 m, a dome of |A| = 50 camera poses of radius
# 1.3 m, 100 train / 50 test worlds; qval_agg against the motion-penalised heuristics,
# the random floor and the clairvoyant GCB oracle. (The recorded half, train on synthetic
# desks and test on a recorded one, is suites/desk_recorded.yaml.)
# How the settings were chosen, on the train split only (the Tuner: every candidate is
# trained or run on the train worlds and scored on their last quarter, the validation
# worlds; the best is the one evaluated on the test worlds):
#   - each heuristic's motion penalty lambda from {0.25, 0.5, 1.0};
#   - qval_agg_paper (the paper's training protocol as first built): its roll-ins per
#     iteration m from {20, 60} (the paper gives no m); k = 8 actions labelled per state;
#   - qval_agg at the training protocol the learner ladder chose at one seed per rung on
#     validation worlds of the spectrum's datasets (suites/paper/learner_ladder_q.yaml:
#     m = 60, k = 16, rank labels (spelled out: with three seeds per rung the ladder chose
#     pairwise labels, docs/results/paper/learner_ladder/LADDER.md), stratified labelled actions with the oracle's own, the
#     labelled step among the states reached, the extended features), not re-tuned here;
#   - the hallucinating oracle (a belief-only reference, not a competitor): a bank of 50
#     train worlds at its package defaults, fixed before it ran.
# Nothing else was changed after looking at any result.
name: paper_desk_3d
seed: 2017
problem: {kind: hidden_con, T: 10, budget: 12.0}
datasets:
  - name: office_desk
    world: office_desk
    params: {min_objects: 3, max_objects: 10}
    pose_graph: {kind: dome, n: 50, radius: 1.3, elevation: [15, 70]}
    train: 100
    test: 50
policies:
  - id: random
  - id: average_entropy
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: occlusion_aware
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: unobserved_voxel
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: unobserved_entropy
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: rear_side_voxel
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: rear_side_entropy
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: qval_agg              # the paper's protocol as first built, m tuned
    name: qval_agg_paper
    params: {rollins: [20, 60], q_actions: 8, label: absolute, actions: uniform, rollin_step: drawn, features: paper}
  - id: qval_agg              # the protocol the learner ladder chose at one seed per rung
    params: {label: rank}
  - id: oracle_hallucinating
  - id: oracle_gcb
report:
  compare:
    - [qval_agg, occlusion_aware]
    - [qval_agg, rear_side_entropy]
    - [qval_agg, random]
    - [qval_agg, qval_agg_paper]
