# expect: voxels (at most 20,000,000)
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - name: lines
    world: parallel_lines
    dimension: 3
    voxel_size: 0.001
    pose_graph: {kind: uniform, n: 10}
    train: 1
    test: 2
policies:
  - id: random
