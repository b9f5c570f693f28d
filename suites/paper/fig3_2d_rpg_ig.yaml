# fig3_2d.yaml's heuristics with Isler et al.'s metric semantics (belief: {semantics:
# rpg_ig}: unknown while 0.2 <= P_o <= 0.8, occupied above 0.8, Average Entropy over the
# rays that end on an occupied voxel, the end voxel's term in Rear Side Entropy), to see
# whether the choice changes a heuristic verdict of CLAIMS.md. Same worlds (same seed and
# datasets); the learners are left out (they would have to be retrained on other features).
name: paper_fig3_2d_rpg_ig
seed: 2017
problem: {kind: hidden_unc, T: 30}
datasets:
  - name: parallel_lines
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 300, look: random, lo: [-4.5, -4.5, 0.5], hi: [4.5, 4.5, 0.5]}
    train: 100
    test: 100
  - name: distributed_blocks
    world: blocks
    dimension: 2
    pose_graph: {kind: uniform, n: 300, look: random, lo: [-4.0, -4.0, 0.5], hi: [4.0, 4.0, 0.5]}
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
  - id: oracle_greedy
belief: {semantics: rpg_ig}
