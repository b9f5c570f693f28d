# expect: datasets[0].pose_graph.n: Input should be greater than or equal to 1
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - name: lines
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 0}
    train: 1
    test: 2
policies:
  - id: random
