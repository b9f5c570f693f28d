# expect: lo must not exceed hi on any axis
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - {name: lines, world: parallel_lines, dimension: 2, pose_graph: {kind: uniform, n: 5, lo: [3, 0, 0.5], hi: [1, 2, 0.5]}, test: 1}
policies: [{id: random}]
