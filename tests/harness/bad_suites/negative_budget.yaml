# expect: problem.budget: Input should be greater than 0
name: bad
seed: 1
problem: {kind: hidden_con, T: 3, budget: -5}
datasets:
  - name: lines
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 10}
    train: 1
    test: 2
policies:
  - id: random
