# Variant of desk_3d.yaml for its saturated setting. At the paper's budget B = 12 m the
# budget hardly binds: on 20 train worlds the GCB oracle leaves random only 0.034
# [0.020, 0.049]. The budget here was chosen on train worlds only, by the rule
# "the budget with the largest headroom" (scripts/headroom.py on the first 20
# train worlds: B=3 0.181, B=4 0.200, B=5 0.169, B=6 0.147, B=8 0.083, B=12 0.034): B = 4 m.
# Everything else is desk_3d's (same worlds, policies, tuning candidates).
# Every learner is trained 5 times (seeds: 5, a seed per replicate derived from the root
# seed), so that its verdicts hold across retraining: the number was fixed before the run.
name: paper_desk_3d_b4
seed: 2017
problem: {kind: hidden_con, T: 10, budget: 4.0}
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
    seeds: 5
  - id: qval_agg              # the protocol the learner ladder chose at one seed per rung
    params: {label: rank}
    seeds: 5
  - id: oracle_hallucinating
  - id: oracle_gcb
report:
  compare:
    - [qval_agg, occlusion_aware]
    - [qval_agg, rear_side_entropy]
    - [qval_agg, random]
    - [qval_agg, qval_agg_paper]
