# expect: datasets[0].train: 'reward_agg' is trained or tuned: it needs at least one train world
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - {name: lines, world: parallel_lines, dimension: 2, train: 0, test: 1}
policies: [{id: reward_agg}]
