# expect: datasets: Input should be a valid list
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets: {name: lines}
policies:
  - id: random
