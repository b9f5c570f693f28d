# How the learners' defaults were checked: validation scores only (the last quarter of
# each dataset's train worlds; the Tuner records every candidate in the model's history
# and the manifest's `training` section). The one test world per dataset exists because a
# suite needs one; its result is not part of this study and was not read.
# Candidates: roll-ins per iteration m in {20 (the default), 60}, on three built-in
# settings with headroom: 2D parallel lines (T = 15), 2D distributed blocks (T = 30), and
# the budgeted 3D desk (B = 4 m) for qval_agg.
name: paper_defaults
seed: 99
problem: {kind: hidden_unc, T: 15}
datasets:
  - name: lines_2d
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 300, look: random, lo: [-4.5, -4.5, 0.5], hi: [4.5, 4.5, 0.5]}
    train: 40
    test: 1
  - name: blocks_2d
    world: blocks
    dimension: 2
    pose_graph: {kind: uniform, n: 300, look: random, lo: [-4.0, -4.0, 0.5], hi: [4.0, 4.0, 0.5]}
    problem: {kind: hidden_unc, T: 30}
    train: 40
    test: 1
  - name: desk_3d_b4
    world: office_desk
    pose_graph: {kind: dome, n: 50, radius: 1.3, elevation: [15, 70]}
    problem: {kind: hidden_con, T: 10, budget: 4.0}
    train: 40
    test: 1
policies:
  - id: reward_agg
    datasets: [lines_2d, blocks_2d]
    params: {rollins: [20, 60], label: absolute, actions: uniform, rollin_step: drawn, features: paper}
  - id: qval_agg
    datasets: [desk_3d_b4]
    params: {rollins: [20, 60], q_actions: [8, 16], label: absolute, actions: uniform, rollin_step: drawn, features: paper}
