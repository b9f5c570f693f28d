# The paper's dataset 1 at small scale: 2D parallel lines, hidden_unc, uniform nodes with
# random headings and a 180-degree laser. Learned policies against the heuristics.
# All six information-gain heuristics run (unobserved_entropy has no parameters, so
# nothing was chosen for it).
name: lines_2d
seed: 11
problem: {kind: hidden_unc, T: 15}
datasets:
  - name: parallel_lines_2d
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 100, look: random, lo: [-4.5, -4.5, 0.5], hi: [4.5, 4.5, 0.5]}
    train: 32
    test: 16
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
    params: {iterations: 8, rollins: 60, label: absolute, actions: uniform, rollin_step: drawn, features: paper}
  - id: qval_agg
    params: {iterations: 6, rollins: 60, q_actions: 10, label: absolute, actions: uniform, rollin_step: drawn, features: paper}
  - id: oracle_greedy
