# expect: datasets[0].voxel_size: Input should be less than or equal to 10
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - {name: lines, world: parallel_lines, dimension: 2, voxel_size: 1.0e300, test: 2}
policies: [{id: random}]
