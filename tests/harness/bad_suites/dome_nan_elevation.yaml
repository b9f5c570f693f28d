# expect: datasets[0].pose_graph.elevation[0]: Input should be a finite number
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - {name: desk, world: office_desk, pose_graph: {kind: dome, n: 5, elevation: [.nan, 40]}, test: 1}
policies: [{id: random}]
