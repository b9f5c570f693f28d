# expect: elevation must be [low, high] degrees with -90 <= low <= high <= 90
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - {name: desk, world: office_desk, pose_graph: {kind: dome, n: 5, elevation: [10, 120]}, test: 1}
policies: [{id: random}]
