# expect: datasets[0].pose_graph.n: Input should be less than or equal to 5000
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - name: lines
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 1000000000}
    train: 1
    test: 2
policies:
  - id: random
