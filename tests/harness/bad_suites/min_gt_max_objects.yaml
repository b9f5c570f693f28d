# expect: min_objects (8) must not exceed max_objects (4)
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - {name: desk, world: office_desk, params: {min_objects: 8, max_objects: 4}, test: 1}
policies: [{id: random}]
