# expect: are not supported in suite files
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - name: lines
    world: parallel_lines
    params: &p {size: 10.0}
    test: 1
policies: [{id: random, params: *p}]
