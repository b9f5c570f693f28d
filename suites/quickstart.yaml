# Quickstart: three small datasets, both hidden problem kinds; floor baselines (random,
# lawnmower), three information-gain heuristics, a learner (reward_agg, few iterations)
# and the clairvoyant greedy oracle.
name: quickstart
seed: 7
problem: {kind: hidden_unc, T: 10}
datasets:
  - name: office_desk_3d
    world: office_desk
    pose_graph: {kind: dome, n: 30, radius: 1.3, elevation: [20, 65]}
    problem: {kind: hidden_unc, T: 4}
    train: 3
    test: 6
  - name: lines_2d
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 80, look: random, lo: [-4.5, -4.5, 0.5], hi: [4.5, 4.5, 0.5]}
    train: 3
    test: 6
  - name: blocks_2d_budget
    world: blocks
    dimension: 2
    problem: {kind: hidden_con, T: 10, budget: 20.0}
    train: 3
    test: 6
policies:
  - id: random
  - id: lawnmower
  - id: average_entropy
  - id: rear_side_voxel
  - id: occlusion_aware
  - id: reward_agg             # trained on each dataset's train split (3 worlds), stored;
                               # the paper's training protocol spelled out (docs/policies.md)
    params: {iterations: 2, rollins: 8, label: absolute, actions: uniform, rollin_step: drawn, features: paper}
  - id: oracle_greedy
report:
  snapshots: [1, 2, 5, 10]   # steps shown in snapshots_<dataset>.png (clamped to each T)
