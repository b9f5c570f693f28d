# expect: datasets[0].test: Input should be less than or equal to 100000
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - name: lines
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 10}
    train: 1
    test: 1000000000
policies:
  - id: random
