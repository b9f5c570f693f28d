# expect: policies[0].params.lambda: must be a number, not a boolean
name: bad
seed: 1
problem: {kind: hidden_con, T: 3, budget: 4.0}
datasets:
  - {name: lines, world: parallel_lines, dimension: 2, pose_graph: {kind: uniform, n: 10}, train: 1, test: 2}
policies: [{id: average_entropy, params: {lambda: true}}]
