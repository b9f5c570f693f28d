# expect: policies[0].params: a candidate grid needs 1 to 64 combinations (got more than 64)
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - {name: lines, world: parallel_lines, dimension: 2, train: 2, test: 1}
policies:
  - id: reward_agg
    params: {iterations: [1, 2, 3, 4, 5], rollins: [1, 2, 3, 4, 5], q_actions: [1, 2, 3, 4, 5], alpha: [0.1, 0.2, 0.3, 0.4, 0.5], validation_fraction: [0.1, 0.2, 0.3, 0.4, 0.5], regressor_params: {n_estimators: [1, 2, 3, 4, 5]}}
