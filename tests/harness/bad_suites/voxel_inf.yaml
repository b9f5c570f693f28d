# expect: datasets[0].voxel_size: Input should be a finite number
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - {name: lines, world: parallel_lines, dimension: 2, voxel_size: .inf, test: 2}
policies: [{id: random}]
