# expect: limits.step_seconds
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - {name: lines, world: parallel_lines, dimension: 2, test: 1}
policies:
  - id: random
limits: {step_seconds: 0}
