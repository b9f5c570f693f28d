# expect: policies[0].params
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - {name: lines, world: parallel_lines, dimension: 2, train: 2, test: 1}
policies:
  - id: reward_agg
    params: {regressor_params: {n_estimators: 1.0e9}}
