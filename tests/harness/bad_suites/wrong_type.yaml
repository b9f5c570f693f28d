# expect: datasets[0].test: Input should be a valid integer
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - name: lines
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 10}
    train: 1
    test: two
policies:
  - id: random
