# Variant of fig3_2d.yaml for the saturated parallel-lines setting. At the paper's T = 30
# the clairvoyant oracle leaves random only 0.093 [0.050, 0.135] on 20 train worlds
# (0.101 on the test worlds of fig3_2d): the horizon is long enough for random to see
# nearly everything. The horizon here was chosen on train worlds only, by the rule
# "the longest T with headroom >= 0.25" (scripts/headroom.py on the first 20
# train worlds: T=5 0.517, T=10 0.360, T=15 0.275, T=20 0.206, T=30 0.093): T = 15.
# Everything else is fig3_2d's (same worlds, policies and learner settings).
name: paper_fig3_2d_t15
seed: 2017
problem: {kind: hidden_unc, T: 15}
datasets:
  - name: parallel_lines
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 300, look: random, lo: [-4.5, -4.5, 0.5], hi: [4.5, 4.5, 0.5]}
    train: 100
    test: 100
policies:
  - id: random
  - id: lawnmower
  - id: average_entropy
  - id: occlusion_aware
  - id: unobserved_voxel
  - id: unobserved_entropy
  - id: rear_side_voxel
  - id: rear_side_entropy
  - id: reward_agg
    params: {iterations: 10, label: absolute, actions: uniform, rollin_step: drawn, features: paper}
  - id: reward_ft
    params: {label: absolute, actions: uniform, rollin_step: drawn, features: paper}
  - id: oracle_greedy
report:
  compare:
    - [reward_agg, rear_side_voxel]
    - [reward_agg, average_entropy]
    - [reward_agg, unobserved_voxel]
    - [reward_agg, reward_ft]
    - [rear_side_voxel, average_entropy]
