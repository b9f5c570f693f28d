# expect: problem.T: must be a number, not a boolean
name: bad
seed: 1
problem: {kind: hidden_unc, T: true}
datasets:
  - {name: lines, world: parallel_lines, dimension: 2, pose_graph: {kind: uniform, n: 10}, train: 1, test: 2}
policies: [{id: random}]
