# The paper's 3D office desk at small scale: hidden_con with a travel budget, a dome of
# 50 camera poses, T = 10. Learned policies against the motion-penalised heuristics.
# Training needs data: with 12 train worlds and 20 roll-ins per iteration qval_agg only
# matched occlusion_aware; with 32 worlds and 80 roll-ins it beats it (about 6 min here).
name: desk_3d_budget
seed: 5
problem: {kind: hidden_con, T: 10, budget: 5.0}
datasets:
  - name: office_desk_3d
    world: office_desk
    params: {min_objects: 5, max_objects: 12}
    pose_graph: {kind: dome, n: 50, radius: 1.3, elevation: [15, 70]}
    train: 32
    test: 12
policies:
  - id: random
  - id: average_entropy
  - id: occlusion_aware
  - id: unobserved_voxel
  - id: rear_side_voxel
  - id: rear_side_entropy
  - id: reward_agg
    params: {iterations: 8, rollins: 80}
  - id: qval_agg
    params: {iterations: 8, rollins: 80, q_actions: 16}
  - id: oracle_gcb
