# expect: policies[0].params: training would need about
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - {name: lines, world: parallel_lines, dimension: 2, train: 2, test: 1}
policies:
  - id: qval_agg
    params: {iterations: 500, rollins: 100000, q_actions: 1000}
